"""Reads every table of a poulaine database with pyarrow alone (no
poulaine code): CURRENT, the manifest, each object's sha256, and each
table's rows and column types against schemas/tables/. Prints one JSON
object; exits 1 with the problems listed if any.

Usage: python3 read_db.py DB SCHEMAS_DIR
"""
import hashlib
import json
import os
import sys

import pyarrow as pa
import pyarrow.parquet as pq

# The Arrow types a schema type may come back as (polars writes strings
# as string views and lists as large lists).
STRINGS = ("string", "large_string", "string_view")
ARROW = {
    "string": STRINGS,
    "float64": ("double",),
    "int64": ("int64",),
    "bool": ("bool",),
    "list<float64>": tuple(f"{l}<{e}: double>" for l in ("list", "large_list") for e in ("item", "element")),
    "list<string>": tuple(f"{l}<{e}: {s}>" for l in ("list", "large_list") for e in ("item", "element") for s in STRINGS),
}


def main():
    db, schemas = sys.argv[1], sys.argv[2]
    current = open(os.path.join(db, "CURRENT")).read().strip()
    manifest = json.load(open(os.path.join(db, "versions", current + ".json")))
    problems, out = [], {"version": manifest["version"], "tables": {}}
    for name, entry in manifest["tables"].items():
        schema = json.load(open(os.path.join(schemas, name + ".json")))
        parts = []
        for part in entry["parts"]:
            path = os.path.join(db, "objects", part["object"] + ".parquet")
            data = open(path, "rb").read()
            if hashlib.sha256(data).hexdigest() != part["object"]:
                problems.append(f"{name}: object {part['object']} does not hash to its name")
            t = pq.read_table(path)
            if t.num_rows != part["rows"]:
                problems.append(f"{name}: object {part['object']} has {t.num_rows} rows, manifest {part['rows']}")
            parts.append(t)
        rows = sum(t.num_rows for t in parts)
        if rows != entry["rows"]:
            problems.append(f"{name}: {rows} rows, manifest {entry['rows']}")
        types = {}
        if parts:
            table = pa.concat_tables(parts)
            names = [f.name for f in table.schema]
            want = [c["name"] for c in schema["columns"]]
            if names != want:
                problems.append(f"{name}: columns {names}, schema {want}")
            for c in schema["columns"]:
                if c["name"] not in names:
                    continue
                got = str(table.schema.field(c["name"]).type)
                types[c["name"]] = got
                if got not in ARROW[c["type"]]:
                    problems.append(f"{name}.{c['name']}: {got}, schema {c['type']}")
                nulls = table.column(c["name"]).null_count
                if nulls and not c["nullable"]:
                    problems.append(f"{name}.{c['name']}: {nulls} nulls, schema allows none")
        out["tables"][name] = {"rows": rows, "objects": len(parts), "types": types}
    out["problems"] = problems
    print(json.dumps(out))
    sys.exit(1 if problems else 0)


main()
