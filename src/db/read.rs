//! Reading a database: making an empty one, reading a version's tables
//! (each object's hash and schema checked), the log, and export to plain
//! Parquet files.

use std::path::Path;

use super::manifest::{self, FORMAT, FORMAT_VERSION, Manifest, TABLES, TableEntry};
use super::{Db, DbError};
use crate::tables::rows::{ModelRow, SpeedProfileRow};
use crate::tables::{self, Frame};

/// Creates an empty database at `root`: version 0, with every table
/// empty. An existing database is an error.
pub fn init(root: &Path) -> Result<Db, DbError> {
    match init_if_absent(root)? {
        (db, true) => Ok(db),
        (_, false) => Err(DbError::Store {
            db: root.display().to_string(),
            message: "a database is already there".into(),
        }),
    }
}

/// The database at `root`, created empty if there is none; whether it
/// was created. The check is made under the writers' lock, so two
/// processes creating the same database make one.
pub fn init_if_absent(root: &Path) -> Result<(Db, bool), DbError> {
    let db = Db::at(root);
    if db.exists() {
        return Ok((db, false));
    }
    db.refuse_lost_current()?;
    db.create_layout()?;
    let _lock = db.lock()?;
    if db.exists() {
        return Ok((db, false));
    }
    db.refuse_lost_current_locked()?;
    let m = Manifest {
        format: FORMAT.into(),
        format_version: FORMAT_VERSION,
        version: 0,
        parent: None,
        created_at: manifest::now_utc(),
        tool: format!("poulaine {}", env!("CARGO_PKG_VERSION")),
        message: "init".into(),
        settings: serde_json::json!({}),
        sources: Vec::new(),
        tables: TABLES
            .iter()
            .map(|t| {
                (
                    t.to_string(),
                    TableEntry {
                        schema: tables::schema_id(t).unwrap_or_default(),
                        rows: 0,
                        parts: Vec::new(),
                    },
                )
            })
            .collect(),
    };
    db.write_manifest(&m)?;
    db.set_current(0)?;
    Ok((db, true))
}

/// Table `name` of manifest `m`: its parts read, their hashes and
/// schemas checked, concatenated.
pub fn read_table(db: &Db, m: &Manifest, name: &str) -> Result<Frame, DbError> {
    read_table_noting(db, m, name, &mut Vec::new())
}

/// Every row of table `R` of manifest `m`, typed ([`read_table`], then
/// the table's codec).
pub fn read_rows<R: crate::tables::rows::Row>(db: &Db, m: &Manifest) -> Result<Vec<R>, DbError> {
    let f = read_table(db, m, R::TABLE)?;
    R::decode(&f).map_err(|e| DbError::Table {
        db: db.root.display().to_string(),
        version: m.version,
        table: R::TABLE.to_string(),
        message: e.to_string(),
    })
}

/// One part of table `name` of manifest `m`, whose entry is under schema
/// `schema`: its hash, schema and rows checked as [`read_table`] checks
/// the whole table's.
pub fn read_part(
    db: &Db,
    m: &Manifest,
    name: &str,
    schema: &str,
    part: &super::manifest::Part,
) -> Result<Frame, DbError> {
    let one = Manifest {
        tables: std::iter::once((
            name.to_string(),
            TableEntry {
                schema: schema.to_string(),
                rows: part.rows,
                parts: vec![part.clone()],
            },
        ))
        .collect(),
        sources: Vec::new(),
        ..m.clone()
    };
    read_table(db, &one, name)
}

/// [`read_table`], with a note in `notes` for each defect of an earlier
/// writer that it tolerated ([`tables::decode_parquet_noting`]).
pub fn read_table_noting(
    db: &Db,
    m: &Manifest,
    name: &str,
    notes: &mut Vec<String>,
) -> Result<Frame, DbError> {
    let fail = |message: String| DbError::Table {
        db: db.root.display().to_string(),
        version: m.version,
        table: name.to_string(),
        message,
    };
    let entry = m
        .tables
        .get(name)
        .ok_or_else(|| fail("the manifest has no such table".into()))?;
    let known = tables::schema_id(name).ok_or_else(|| fail("no schema of that name".into()))?;
    // The columns a part's schema lacks against the current one: none for
    // the current schema, those earlier.json lists for an earlier one.
    let lacks = |schema: &str| -> Result<Vec<String>, DbError> {
        if schema == known {
            return Ok(Vec::new());
        }
        tables::earlier_schema_lacks(name, schema).ok_or_else(|| {
            fail(format!(
                "written under schema {schema}, which this poulaine does not know (it knows {known}); a newer poulaine wrote it: upgrade"
            ))
        })
    };
    lacks(&entry.schema)?;
    let mut out = Frame::empty(name).ok_or_else(|| fail("no schema of that name".into()))?;
    for part in &entry.parts {
        let bytes = db.get_object(&part.object)?;
        let schema = part.schema.as_deref().unwrap_or(&entry.schema);
        let lacking = lacks(schema)?;
        if !lacking.is_empty() {
            notes.push(format!(
                "table {name}, object {}: written under the earlier schema {schema}; its column(s) {} read as null",
                part.object,
                lacking.join(", ")
            ));
        }
        let f = tables::decode_parquet_lacking(
            &bytes,
            name,
            &format!("table {name}, object {}", part.object),
            &lacking,
            notes,
        )
        .map_err(|e| fail(e.to_string()))?;
        if f.rows() as u64 != part.rows {
            return Err(fail(format!(
                "object {} holds {} rows, the manifest says {}",
                part.object,
                f.rows(),
                part.rows
            )));
        }
        out.append(f).map_err(|e| fail(e.to_string()))?;
    }
    if out.rows() as u64 != entry.rows {
        return Err(fail(format!(
            "{} rows, the manifest says {}",
            out.rows(),
            entry.rows
        )));
    }
    Ok(out)
}

/// One line per version, newest first: version, date, what it added, its
/// totals, its message.
pub fn log(db: &Db) -> Result<Vec<String>, DbError> {
    let current = db.current()?;
    let mut lines = Vec::new();
    for v in (0..=current).rev() {
        let m = db.manifest(v)?;
        let added = m.sources.iter().filter(|s| s.added_in == v).count();
        let subjects: std::collections::BTreeSet<&str> = m
            .sources
            .iter()
            .filter(|s| s.added_in == v)
            .map(|s| s.subject.as_str())
            .collect();
        let walks = m.tables.get("walks").map_or(0, |t| t.rows);
        lines.push(format!(
            "v{v:04}  {}  +{added} trials ({} subjects)  total {} trials, {walks} walks  {}",
            m.created_at,
            subjects.len(),
            m.sources.len(),
            m.message
        ));
    }
    Ok(lines)
}

/// Writes every table of `version` (default: current) as
/// `out/<table>.parquet`, and its manifest as `out/manifest.json`.
pub fn export(db: &Db, version: Option<u32>, out: &Path) -> Result<Vec<String>, DbError> {
    let v = match version {
        Some(v) => v,
        None => db.current()?,
    };
    let m = db.manifest(v)?;
    let werr = |p: &Path, e: String| DbError::Store {
        db: db.root.display().to_string(),
        message: format!("cannot write {}: {e}", p.display()),
    };
    // Every table is read and checked before anything is written, and the
    // folder appears as one unit: a corrupted object leaves no output.
    let mut files = Vec::new();
    let mut written = Vec::new();
    for t in TABLES {
        let f = read_table(db, &m, t)?;
        let bytes = f.encode().map_err(|e| werr(out, e.to_string()))?;
        written.push(format!(
            "{}: {} rows",
            out.join(format!("{t}.parquet")).display(),
            f.rows()
        ));
        files.push((format!("{t}.parquet"), bytes));
    }
    let mut bytes = serde_json::to_vec_pretty(&m).map_err(|e| werr(out, e.to_string()))?;
    bytes.push(b'\n');
    files.push(("manifest.json".to_string(), bytes));
    let by = format!("poulaine {} db export", env!("CARGO_PKG_VERSION"));
    (|| {
        let mut w = crate::atomic::FolderWriter::new(out, &by)?;
        for (name, bytes) in &files {
            w.write(name, bytes)?;
        }
        w.finish()
    })()
    .map_err(|e| werr(out, e.to_string()))?;
    Ok(written)
}

/// What a version holds (`db show`): its manifest's fields, each table's
/// rows and objects, the models' fit errors and the speed profiles' errors
/// against the walks. Serialised, it is `db show --json`.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Summary {
    /// The database's folder.
    pub database: String,
    /// The version shown.
    pub version: u32,
    /// The current version.
    pub current: u32,
    /// The version it was made from.
    pub parent: Option<u32>,
    /// When it was made (UTC, ISO 8601).
    pub created_at: String,
    /// The tool and version that made it.
    pub tool: String,
    /// Its message.
    pub message: String,
    /// Subjects.
    pub subjects: usize,
    /// Captures (sources).
    pub sources: usize,
    /// Captures this version added.
    pub added: usize,
    /// Per table: rows, objects, schema id.
    pub tables: std::collections::BTreeMap<String, TableSummary>,
    /// The Coons models' fit errors.
    pub fit: FitSummary,
    /// Each speed profile's error against the walks.
    pub speed_profile: Vec<ProfileSummary>,
    /// The settings the version was made with.
    pub settings: serde_json::Value,
}

/// One table of a version.
#[derive(Clone, Debug, serde::Serialize)]
pub struct TableSummary {
    /// Rows.
    pub rows: u64,
    /// Objects (parts).
    pub objects: usize,
    /// Schema id.
    pub schema: Option<String>,
}

/// The models' fit errors over a version's walks, mm (None: no walk).
#[derive(Clone, Debug, serde::Serialize)]
pub struct FitSummary {
    /// Walks modelled.
    pub walks: usize,
    /// Mean of the walks' RMS distances to their model.
    pub mean_rms_mm: Option<f64>,
    /// The worst walk's RMS distance.
    pub worst_rms_mm: Option<f64>,
    /// The largest distance of any sample.
    pub worst_max_mm: Option<f64>,
    /// Mean distance of the curve off the sampled path.
    pub mean_excursion_mm: Option<f64>,
    /// The worst walk's.
    pub worst_excursion_mm: Option<f64>,
    /// Mean gap between a cycle's start and end before closure.
    pub mean_closure_gap_mm: Option<f64>,
}

/// One speed profile against the walks (RMS relative to each walk's mean
/// speed).
#[derive(Clone, Debug, serde::Serialize)]
pub struct ProfileSummary {
    /// Which profile (`cycle`, or a segment).
    pub profile: String,
    /// Chebyshev degree.
    pub degree: i64,
    /// Mean over walks.
    pub mean_rms_rel: f64,
    /// Worst walk.
    pub worst_rms_rel: f64,
}

impl Summary {
    /// `db show --json`: pretty JSON, keys sorted.
    pub fn to_json(&self) -> String {
        serde_json::to_value(self)
            .and_then(|v| serde_json::to_string_pretty(&v))
            .unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }
}

/// A summary of `version` (default: current).
pub fn show(db: &Db, version: Option<u32>) -> Result<Summary, DbError> {
    let v = match version {
        Some(v) => v,
        None => db.current()?,
    };
    let m = db.manifest(v)?;
    let models: Vec<ModelRow> = read_rows(db, &m)?;
    let col = |f: fn(&ModelRow) -> f64| models.iter().map(f).collect::<Vec<f64>>();
    let rms = col(|r| r.fit_rms_mm);
    let max = col(|r| r.fit_max_mm);
    let gap = col(|r| r.closure_gap_mm);
    let excursion = col(|r| r.fit_excursion_mm);
    let mean = |v: &[f64]| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
    let worst = |v: &[f64]| v.iter().copied().reduce(f64::max);
    let speed_profile = read_rows::<SpeedProfileRow>(db, &m)?
        .into_iter()
        .map(|p| ProfileSummary {
            profile: p.profile,
            degree: p.degree,
            mean_rms_rel: p.mean_rms_rel,
            worst_rms_rel: p.worst_rms_rel,
        })
        .collect();
    let subjects: std::collections::BTreeSet<&str> =
        m.sources.iter().map(|s| s.subject.as_str()).collect();
    Ok(Summary {
        database: db.root.display().to_string(),
        version: v,
        current: db.current()?,
        parent: m.parent,
        created_at: m.created_at.clone(),
        tool: m.tool.clone(),
        message: m.message.clone(),
        subjects: subjects.len(),
        sources: m.sources.len(),
        added: m.sources.iter().filter(|s| s.added_in == v).count(),
        tables: TABLES
            .iter()
            .map(|t| {
                let e = m.tables.get(*t);
                (
                    t.to_string(),
                    TableSummary {
                        rows: e.map_or(0, |e| e.rows),
                        objects: e.map_or(0, |e| e.parts.len()),
                        schema: e.map(|e| e.schema.clone()),
                    },
                )
            })
            .collect(),
        fit: FitSummary {
            walks: rms.len(),
            mean_rms_mm: mean(&rms),
            worst_rms_mm: worst(&rms),
            worst_max_mm: worst(&max),
            mean_excursion_mm: mean(&excursion),
            worst_excursion_mm: worst(&excursion),
            mean_closure_gap_mm: mean(&gap),
        },
        speed_profile,
        settings: m.settings.clone(),
    })
}

/// [`show`]'s summary as text.
pub fn render_show(s: &Summary) -> String {
    use std::fmt::Write;
    let mut o = String::new();
    // A value JSON cannot hold (NaN) is shown as missing, as in the JSON.
    let f = |v: Option<f64>| {
        v.filter(|x| x.is_finite())
            .map_or("-".to_string(), |x| format!("{x:.2}"))
    };
    let pc = |x: f64| {
        if x.is_finite() {
            format!("{:.1} %", 100.0 * x)
        } else {
            "-".to_string()
        }
    };
    let _ = writeln!(
        o,
        "{} v{:04} (current v{:04}), {}, {}",
        s.database, s.version, s.current, s.created_at, s.tool
    );
    let _ = writeln!(o, "message: {}", s.message);
    let _ = writeln!(
        o,
        "{} subjects, {} captures ({} added by this version)",
        s.subjects, s.sources, s.added
    );
    let _ = writeln!(o, "tables:");
    for name in TABLES {
        if let Some(e) = s.tables.get(name) {
            let _ = writeln!(o, "  {name:<14} {} rows in {} objects", e.rows, e.objects);
        }
    }
    let fit = &s.fit;
    let _ = writeln!(
        o,
        "Coons fit over {} walks: RMS mean {} mm, worst {} mm; largest distance {} mm; curve off the path by {} mm on average, {} at worst; mean closure gap {} mm",
        fit.walks,
        f(fit.mean_rms_mm),
        f(fit.worst_rms_mm),
        f(fit.worst_max_mm),
        f(fit.mean_excursion_mm),
        f(fit.worst_excursion_mm),
        f(fit.mean_closure_gap_mm)
    );
    let _ = writeln!(
        o,
        "speed profiles against each walk (RMS relative to its mean speed):"
    );
    for p in &s.speed_profile {
        let _ = writeln!(
            o,
            "  {:<9} degree {}: mean {}, worst {}",
            p.profile,
            p.degree,
            pc(p.mean_rms_rel),
            pc(p.worst_rms_rel)
        );
    }
    o
}
