"""Reads Parquet files with pyarrow, an implementation independent of
poulaine's writer (polars), and prints what it saw as JSON.

Usage: python3 read_parquet.py FILE [COLUMN...]

One JSON object: rows, the columns' names and Arrow types, the number of
nulls per column, and the values of the COLUMNs asked for.
"""
import json
import sys

import pyarrow.parquet as pq


def main():
    table = pq.read_table(sys.argv[1])
    out = {
        "rows": table.num_rows,
        "columns": [f.name for f in table.schema],
        "types": {f.name: str(f.type) for f in table.schema},
        "nulls": {f.name: table.column(f.name).null_count for f in table.schema},
        "values": {c: table.column(c).to_pylist() for c in sys.argv[2:]},
    }
    print(json.dumps(out))


main()
