"""Validates JSON files against a JSON Schema (draft 2020-12) with the
`jsonschema` package, an implementation independent of poulaine.

Usage: python3 validate_json.py SCHEMA FILE...
Prints one line per invalid file and exits 1 if any is invalid.
"""
import json
import sys

import jsonschema


def main():
    schema = json.load(open(sys.argv[1]))
    jsonschema.Draft202012Validator.check_schema(schema)
    validator = jsonschema.Draft202012Validator(schema)
    bad = 0
    for path in sys.argv[2:]:
        errors = list(validator.iter_errors(json.load(open(path))))
        for e in errors[:3]:
            print("%s: %s at %s" % (path, e.message[:200], "/".join(str(p) for p in e.path)))
        bad += bool(errors)
    print("%d files, %d invalid" % (len(sys.argv) - 2, bad))
    sys.exit(1 if bad else 0)


main()
