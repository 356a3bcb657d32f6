//! Nothing lost, nothing half-written, no panic (issue 17) and no
//! database ever broken (issue 16, item 1): each test reproduces one way
//! a hostile or unlucky user broke a guarantee, through the binary.

use crate::common;

use std::path::Path;
use std::process::Command;

use common::{assert_fails_naming, poulaine, root, tmp};

fn ok(o: &std::process::Output) -> String {
    assert!(
        o.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).to_string()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn fixture(name: &str) -> std::path::PathBuf {
    root().join("fixtures").join(name)
}

/// Reads every table of the database's current version with pyarrow
/// (an independent Parquet reader), through `db export`: each table's
/// row count and the type of each column, as pyarrow names it.
fn pyarrow_types(export: &Path) -> serde_json::Value {
    let script = r#"
import json, sys, pathlib, pyarrow.parquet as pq
out = {}
for p in sorted(pathlib.Path(sys.argv[1]).glob("*.parquet")):
    t = pq.read_table(p)
    out[p.stem] = {"rows": t.num_rows, "types": {f.name: str(f.type) for f in t.schema}}
print(json.dumps(out))
"#;
    let o = Command::new(std::env::var("POULAINE_PYTHON").unwrap_or_else(|_| "python3".into()))
        .args(["-c", script, s(export)])
        .output()
        .expect("python3 with pyarrow");
    serde_json::from_slice(&ok(&o).into_bytes()).unwrap()
}

#[test]
fn a_capture_with_no_walk_leaves_a_database_every_reader_opens() {
    // A static calibration trial beside a walk: the version holds walks
    // of one capture, and its empty per-subject parts keep their types.
    let db = tmp("static-db");
    ok(&poulaine(&[
        "db",
        "build",
        s(&db),
        s(&fixture("static_trial.c3d")),
        s(&fixture("walks/S01_W1.c3d")),
    ]));
    ok(&poulaine(&["db", "verify", s(&db)]));
    ok(&poulaine(&["db", "show", s(&db)]));
    let out = tmp("static-export");
    ok(&poulaine(&["db", "export", s(&db), "-o", s(&out)]));
    let t = pyarrow_types(&out);
    assert!(t["walks"]["rows"].as_u64().unwrap() > 0, "{t}");
    // The static trial alone: no walk at all, and still every table typed
    // as its schema says (pyarrow's names for list<float64>).
    let db2 = tmp("static-only-db");
    ok(&poulaine(&[
        "db",
        "build",
        s(&db2),
        s(&fixture("static_trial.c3d")),
    ]));
    ok(&poulaine(&["db", "verify", s(&db2)]));
    let out2 = tmp("static-only-export");
    ok(&poulaine(&["db", "export", s(&db2), "-o", s(&out2)]));
    let t = pyarrow_types(&out2);
    assert_eq!(t["models"]["rows"], 0, "{t}");
    for (table, column) in [("models", "v_star"), ("speed_profile", "coefficients")] {
        let ty = t[table]["types"][column].as_str().unwrap();
        assert!(
            ty.contains("list<") && ty.ends_with(": double>"),
            "{table}.{column}: {ty}"
        );
    }
}

#[test]
fn a_database_written_with_null_typed_empty_columns_still_opens() {
    // What poulaine up to stop 14 wrote for a version without walks: the
    // models object's empty list columns typed null. Rewritten here by
    // pyarrow (an independent writer), renamed to its new sha256, and the
    // manifest pointed at it.
    let db = tmp("legacy-db");
    ok(&poulaine(&[
        "db",
        "build",
        s(&db),
        s(&fixture("static_trial.c3d")),
    ]));
    let script = r#"
import hashlib, json, pathlib, sys
import pyarrow as pa, pyarrow.parquet as pq
db = pathlib.Path(sys.argv[1])
name = (db / "CURRENT").read_text().strip()
mpath = db / "versions" / f"{name}.json"
m = json.loads(mpath.read_text())
part = m["tables"]["models"]["parts"][0]
t = pq.read_table(db / "objects" / f"{part['object']}.parquet")
fields = [pa.field(f.name, pa.null()) if pa.types.is_large_list(f.type) or pa.types.is_list(f.type) else f for f in t.schema]
t = pa.table({f.name: pa.array([], type=f.type) for f in fields})
sink = pa.BufferOutputStream()
pq.write_table(t, sink)
data = sink.getvalue().to_pybytes()
sha = hashlib.sha256(data).hexdigest()
(db / "objects" / f"{sha}.parquet").write_bytes(data)
for p in m["tables"]["models"]["parts"]:
    p["object"] = sha
mpath.write_text(json.dumps(m, indent=2))
print(sha)
"#;
    let o = Command::new(std::env::var("POULAINE_PYTHON").unwrap_or_else(|_| "python3".into()))
        .args(["-c", script, s(&db)])
        .output()
        .expect("python3 with pyarrow");
    let sha = ok(&o).trim().to_string();
    let v = ok(&poulaine(&["db", "verify", s(&db)]));
    let all = format!(
        "{v}{}",
        String::from_utf8_lossy(&poulaine(&["db", "verify", s(&db)]).stderr)
    );
    assert!(
        all.contains(&sha[..12]) && all.contains("null type"),
        "{all}"
    );
    ok(&poulaine(&["db", "show", s(&db)]));
    ok(&poulaine(&[
        "db",
        "export",
        s(&db),
        "-o",
        s(&tmp("legacy-export")),
    ]));
}

#[test]
fn the_same_capture_twice_is_stored_once() {
    // dup/a/x.c3d and dup/b/y.c3d hold the same bytes, and x.c3d is also
    // named alone: one capture, its walks once.
    let dup = tmp("dup");
    for sub in ["a", "b"] {
        std::fs::create_dir_all(dup.join(sub)).unwrap();
    }
    std::fs::copy(fixture("walks/S01_W1.c3d"), dup.join("a/x.c3d")).unwrap();
    std::fs::copy(fixture("walks/S01_W1.c3d"), dup.join("b/y.c3d")).unwrap();
    let alone = tmp("dup-alone-db");
    ok(&poulaine(&[
        "db",
        "build",
        s(&alone),
        s(&dup.join("a/x.c3d")),
    ]));
    let db = tmp("dup-db");
    let out = ok(&poulaine(&[
        "db",
        "build",
        s(&db),
        s(&dup),
        s(&dup.join("a/x.c3d")),
    ]));
    let walks = |db: &Path| {
        let v: serde_json::Value =
            serde_json::from_str(&ok(&poulaine(&["db", "show", s(db), "--json"]))).unwrap();
        v["tables"]["walks"]["rows"].as_u64().unwrap()
    };
    assert!(walks(&alone) > 0);
    assert_eq!(walks(&db), walks(&alone), "{out}");
    ok(&poulaine(&["db", "verify", s(&db)]));
    // An extract folder given twice to db commit: the same.
    let e = tmp("dup-extract");
    ok(&poulaine(&[
        "extract",
        s(&dup.join("a/x.c3d")),
        "-o",
        s(&e),
    ]));
    let db3 = tmp("dup-commit-db");
    ok(&poulaine(&["db", "init", s(&db3)]));
    ok(&poulaine(&[
        "db",
        "commit",
        s(&db3),
        "--from",
        s(&e),
        "--from",
        s(&e),
    ]));
    assert_eq!(walks(&db3), walks(&alone));
    ok(&poulaine(&["db", "verify", s(&db3)]));
}

#[test]
fn verify_finds_a_walk_stored_twice() {
    // A version written by an earlier poulaine with a walk id twice:
    // the walks table rewritten by pyarrow with its rows doubled.
    let db = tmp("twice-db");
    ok(&poulaine(&[
        "db",
        "build",
        s(&db),
        s(&fixture("walks/S01_W1.c3d")),
    ]));
    let script = r#"
import hashlib, json, pathlib, sys
import pyarrow as pa, pyarrow.parquet as pq
db = pathlib.Path(sys.argv[1])
name = (db / "CURRENT").read_text().strip()
mpath = db / "versions" / f"{name}.json"
m = json.loads(mpath.read_text())
e = m["tables"]["walks"]
part = e["parts"][0]
t = pq.read_table(db / "objects" / f"{part['object']}.parquet")
t = pa.concat_tables([t, t])
sink = pa.BufferOutputStream()
pq.write_table(t, sink)
data = sink.getvalue().to_pybytes()
sha = hashlib.sha256(data).hexdigest()
(db / "objects" / f"{sha}.parquet").write_bytes(data)
part["object"] = sha
part["rows"] = t.num_rows
e["rows"] = t.num_rows
mpath.write_text(json.dumps(m, indent=2))
"#;
    let o = Command::new(std::env::var("POULAINE_PYTHON").unwrap_or_else(|_| "python3".into()))
        .args(["-c", script, s(&db)])
        .output()
        .expect("python3 with pyarrow");
    ok(&o);
    assert_fails_naming(
        &poulaine(&["db", "verify", s(&db)]),
        &["table walks", "more than once"],
    );
}
