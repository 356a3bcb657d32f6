//! `db commit`: modelled walks into a new version. Under the writers'
//! lock: the captures already in the current version are skipped, each
//! subject's new rows become new objects, the tables over all walks are
//! rebuilt, and the manifest then `CURRENT` are written last, so that a
//! crash at any point leaves the previous version current and intact.
//! The rows come typed from the stages (extract, then the modelling
//! stage); the store encodes them with the tables' codec.

use std::collections::{BTreeMap, HashMap, HashSet};

use super::manifest::{self, FORMAT, FORMAT_VERSION, Manifest, Part, Source, TableEntry};
use super::read::{read_part, read_rows};
use super::store::crash_point;
use super::{Db, DbError};
use crate::model::{self, Modelled, WalkModel};
use crate::tables::rows::{ModelRow, OfTrial, PoulaineRow, Row, TrialRow, WalkRow};
use crate::tables::{self, Frame};

pub use crate::tables::extracted::Extracted;

/// What a commit did.
#[derive(Clone, Debug, Default)]
pub struct CommitOutcome {
    /// The new version, None when nothing was new.
    pub version: Option<u32>,
    /// Trials added.
    pub trials_added: usize,
    /// Subjects with new trials.
    pub subjects: Vec<String>,
    /// Walks added (modelled).
    pub walks_added: usize,
    /// Objects written, and objects that were already stored.
    pub objects_written: usize,
    /// Objects of this version that were already there.
    pub objects_reused: usize,
    /// Notes: captures skipped, walks that could not be modelled.
    pub notes: Vec<String>,
    /// The new version's walks' fit RMS, mm (for the summary).
    pub fit_rms_mm: Vec<f64>,
    /// The new captures that gave no walk (path, why): named on stderr and
    /// in the manifest's sources.
    pub no_walks: Vec<(String, String)>,
}

/// Whether a capture recorded under settings `old` must be made again
/// under `now`: both known and different. A commit without settings
/// (`db commit --from`), or a source recorded without them, keeps it.
pub(crate) fn other_settings(now: Option<&str>, old: Option<&str>) -> bool {
    matches!((now, old), (Some(a), Some(b)) if a != b)
}

/// The subject key of a trial: its name, or `unnamed-<trial>`.
fn subject_key(subject: Option<&str>, trial: &str) -> String {
    match subject {
        Some(s) if !s.trim().is_empty() => s.trim().to_string(),
        _ => format!("unnamed-{trial}"),
    }
}

/// Commits `input` to `db` as version current + 1, with `message` and
/// the `settings` of the stages that made it.
pub fn commit(
    db: &Db,
    input: Modelled,
    message: &str,
    settings: serde_json::Value,
) -> Result<CommitOutcome, DbError> {
    let Modelled {
        extracted: mut input,
        mut models,
        failed,
    } = input;
    let _lock = db.lock()?;
    let parent = db.current()?;
    let pm = db.manifest(parent)?;
    // The parts the parent holds, checked when it was made: the read-back
    // below reads the others, this commit's.
    let parent_parts: HashSet<(String, String)> = pm
        .tables
        .iter()
        .flat_map(|(t, e)| e.parts.iter().map(move |p| (t.clone(), p.object.clone())))
        .collect();
    let mut out = CommitOutcome::default();
    let input_err = |e: crate::tables::ReadError| DbError::Input(e.to_string());
    // The same bytes twice are one capture: its first rows are kept, and
    // the note below names each copy.
    out.notes.extend(input.dedupe());

    // Which trials are new, and which were made with other settings (their
    // walks are re-extracted and replace the old ones).
    let key = manifest::settings_key(&settings);
    let known: HashMap<&str, (u32, Option<&str>)> = pm
        .sources
        .iter()
        .map(|s| (s.sha256.as_str(), (s.added_in, s.settings_key.as_deref())))
        .collect();
    let mut replacing: HashSet<String> = HashSet::new();
    let mut new_trials: Vec<TrialRow> = Vec::new();
    for t in std::mem::take(&mut input.trials) {
        match known.get(t.sha256.as_str()) {
            Some((v, old)) if !other_settings(key.as_deref(), *old) => {
                out.notes.push(format!(
                    "{}: already in the database (sha256 {}…, added in v{v:04}), skipped",
                    t.path,
                    t.sha256.get(..12).unwrap_or(&t.sha256)
                ));
            }
            Some((v, _)) => {
                out.notes.push(format!(
                    "{}: in the database since v{v:04} under other settings: re-extracted, its walks replace the old ones",
                    t.path
                ));
                replacing.insert(t.trial.clone());
                new_trials.push(t);
            }
            None => new_trials.push(t),
        }
    }
    if new_trials.is_empty() {
        out.notes.push(format!(
            "nothing new: v{parent:04} stays current, no version made"
        ));
        return Ok(out);
    }
    let version = parent + 1;
    let subject_of_new: HashMap<String, String> = new_trials
        .iter()
        .map(|t| (t.trial.clone(), subject_key(t.subject.as_deref(), &t.trial)))
        .collect();

    // The new captures' walks, with the models the modelling stage made.
    out.notes.extend(
        failed
            .into_iter()
            .filter(|(trial, _)| subject_of_new.contains_key(trial))
            .map(|(_, note)| note),
    );
    let new_cycles: Vec<_> = std::mem::take(&mut input.cycles)
        .into_iter()
        .filter(|c| subject_of_new.contains_key(&c.trial))
        .collect();
    // Cycles and walks per new trial, for the sources' no-walk reasons.
    let mut cycles_of: HashMap<String, usize> = HashMap::new();
    for c in &new_cycles {
        *cycles_of.entry(c.trial.clone()).or_default() += 1;
    }
    let mut walks_of: HashMap<String, usize> = HashMap::new();

    // Each subject's rows, one part per table.
    #[derive(Default)]
    struct Rows {
        trials: Vec<TrialRow>,
        walks: Vec<WalkRow>,
        poulaines: Vec<PoulaineRow>,
        models: Vec<ModelRow>,
    }
    let mut by_subject: BTreeMap<String, Rows> = BTreeMap::new();
    for t in &new_trials {
        by_subject
            .entry(subject_of_new[&t.trial].clone())
            .or_default()
            .trials
            .push(t.clone());
    }
    let mut new_models: Vec<WalkModel> = Vec::new();
    for c in new_cycles {
        let walk = c.walk_id();
        if let Some(m) = models.remove(&walk) {
            *walks_of.entry(c.trial.clone()).or_default() += 1;
            let rows = by_subject
                .entry(subject_of_new[&c.trial].clone())
                .or_default();
            rows.models.push(m.row());
            rows.walks.push(c.into_walk(walk));
            new_models.push(m);
        }
    }
    let modelled: HashSet<&str> = new_models.iter().map(|m| m.walk.as_str()).collect();
    for p in std::mem::take(&mut input.poulaines) {
        if let Some(s) = subject_of_new.get(&p.trial)
            && modelled.contains(p.walk_id().as_str())
        {
            by_subject.entry(s.clone()).or_default().poulaines.push(p);
        }
    }
    let mut tables = pm.tables.clone();
    // The rows of the captures re-extracted leave the parts that hold them.
    if !replacing.is_empty() {
        for name in ["trials", "walks", "poulaines", "models"] {
            let Some(entry) = tables.get_mut(name) else {
                continue;
            };
            let mut kept_parts = Vec::new();
            for part in &entry.parts {
                let f = read_part(db, &pm, name, &entry.schema, part)?;
                let kept = match name {
                    "trials" => without::<TrialRow>(&f, &replacing),
                    "walks" => without::<WalkRow>(&f, &replacing),
                    "poulaines" => without::<PoulaineRow>(&f, &replacing),
                    _ => without::<ModelRow>(&f, &replacing),
                }
                .map_err(input_err)?;
                match kept {
                    None => kept_parts.push(part.clone()),
                    Some(g) if g.rows() > 0 => {
                        let (sha, _) =
                            db.put_object(&g.encode().map_err(|e| DbError::Input(e.to_string()))?)?;
                        kept_parts.push(Part {
                            object: sha,
                            rows: g.rows() as u64,
                            subject: part.subject.clone(),
                            schema: (entry.schema != tables::schema_id(name).unwrap_or_default())
                                .then(|| tables::schema_id(name).unwrap_or_default()),
                        });
                    }
                    Some(_) => {}
                }
            }
            // A part rewritten is under the current schema; one kept under
            // the table's earlier one says so.
            let current = tables::schema_id(name).unwrap_or_default();
            if entry.schema != current {
                for p in &mut kept_parts {
                    match &p.schema {
                        Some(s) if *s == current => p.schema = None,
                        None => p.schema = Some(entry.schema.clone()),
                        _ => {}
                    }
                }
                entry.schema = current;
            }
            entry.rows = kept_parts.iter().map(|p| p.rows).sum();
            entry.parts = kept_parts;
        }
    }
    // The parent as it stands without them: what the tables over all walks
    // are rebuilt from.
    let pm = Manifest {
        tables: tables.clone(),
        sources: pm
            .sources
            .iter()
            .filter(|s| !replacing.contains(&s.trial))
            .cloned()
            .collect(),
        ..pm
    };
    let mut new_walks: Vec<WalkRow> = Vec::new();
    let mut store = |name: &str,
                     bytes: Vec<u8>,
                     rows: usize,
                     subject: Option<&str>,
                     out: &mut CommitOutcome| {
        let (sha, written) = db.put_object(&bytes)?;
        if written {
            out.objects_written += 1;
        } else {
            out.objects_reused += 1;
        }
        let entry = tables
            .entry(name.to_string())
            .or_insert_with(|| TableEntry {
                schema: tables::schema_id(name).unwrap_or_default(),
                rows: 0,
                parts: Vec::new(),
            });
        // Parts kept from the parent under an earlier schema say so, the
        // table's schema becoming the current one.
        let current = tables::schema_id(name).unwrap_or_default();
        if entry.schema != current {
            for p in &mut entry.parts {
                p.schema.get_or_insert_with(|| entry.schema.clone());
            }
            entry.schema = current;
        }
        if subject.is_none() {
            // A table over all walks: one part, replaced.
            entry.parts.clear();
            entry.rows = 0;
        }
        entry.rows += rows as u64;
        entry.parts.push(Part {
            object: sha,
            rows: rows as u64,
            subject: subject.map(str::to_string),
            schema: None,
        });
        Ok::<(), DbError>(())
    };
    let enc = |f: Frame| -> Result<(Vec<u8>, usize), DbError> {
        let bytes = f.encode().map_err(|e| DbError::Input(e.to_string()))?;
        Ok((bytes, f.rows()))
    };
    for (subject, rows) in by_subject {
        out.subjects.push(subject.clone());
        out.trials_added += rows.trials.len();
        out.walks_added += rows.walks.len();
        out.fit_rms_mm
            .extend(rows.models.iter().map(|m| m.fit_rms_mm));
        new_walks.extend(rows.walks.iter().cloned());
        for (name, f) in [
            ("trials", TrialRow::encode(rows.trials)),
            ("walks", WalkRow::encode(rows.walks)),
            ("poulaines", PoulaineRow::encode(rows.poulaines)),
            ("models", ModelRow::encode(rows.models)),
        ] {
            let (bytes, n) = enc(Frame::from(f))?;
            store(name, bytes, n, Some(&subject), &mut out)?;
        }
    }

    // The tables over all walks.
    let mut sources = pm.sources.clone();
    // Every new capture gives walks or says why it gave none.
    for t in &new_trials {
        let no_walk = (walks_of.get(&t.trial).copied().unwrap_or(0) == 0).then(|| {
            input.no_walks.get(&t.trial).cloned().unwrap_or_else(|| {
                match cycles_of.get(&t.trial).copied().unwrap_or(0) {
                    0 => "no cycle was extracted from it".to_string(),
                    n => format!("none of its {n} cycles could be modelled (the notes say why)"),
                }
            })
        });
        if let Some(why) = &no_walk {
            out.no_walks.push((t.path.clone(), why.clone()));
        }
        sources.push(Source {
            path: t.path.clone(),
            sha256: t.sha256.clone(),
            subject: subject_of_new[&t.trial].clone(),
            trial: t.trial.clone(),
            added_in: version,
            no_walk,
            markerset: input.markersets.get(&t.trial).cloned(),
            settings_key: key.clone(),
        });
    }
    let subject_of: HashMap<String, String> = sources
        .iter()
        .map(|s| (s.trial.clone(), s.subject.clone()))
        .collect();
    let mut all_trials: Vec<TrialRow> = read_rows(db, &pm)?;
    all_trials.extend(new_trials);
    let mut all_walks: Vec<WalkRow> = read_rows(db, &pm)?;
    all_walks.extend(new_walks);
    let subjects = model::subjects_of(&all_trials, &all_walks, &subject_of);
    let mut profiles: Vec<model::WalkProfile> = read_rows::<ModelRow>(db, &pm)?
        .into_iter()
        .map(model::WalkProfile::of)
        .collect();
    profiles.extend(new_models.iter().map(WalkModel::walk_profile));
    for (name, f) in [
        (
            "subjects",
            crate::tables::rows::SubjectRow::encode(subjects),
        ),
        ("speed_profile", model::speed_profile_table(&profiles)),
    ] {
        let (bytes, n) = enc(Frame::from(f))?;
        store(name, bytes, n, None, &mut out)?;
    }

    let m = Manifest {
        format: FORMAT.into(),
        format_version: FORMAT_VERSION,
        version,
        parent: Some(parent),
        created_at: manifest::now_utc(),
        tool: format!("poulaine {}", env!("CARGO_PKG_VERSION")),
        message: message.to_string(),
        settings,
        sources,
        tables,
    };
    // Read back what this commit wrote (each new part: its hash, schema and
    // rows) and every table's row count: a version its own reader would
    // refuse never becomes current (the objects stay, unreferenced, and
    // are harmless). The parent's parts were read back when it was made,
    // so a commit costs what it adds, not what the database holds.
    let refused = |e: String| DbError::Store {
        db: db.root.display().to_string(),
        message: format!(
            "version {version} would not read back, so it was not made ({e}); v{parent:04} stays current"
        ),
    };
    for name in manifest::TABLES {
        let entry = m
            .tables
            .get(name)
            .ok_or_else(|| refused(format!("no table {name}")))?;
        if entry.parts.iter().map(|p| p.rows).sum::<u64>() != entry.rows {
            return Err(refused(format!(
                "table {name}: its parts' rows do not add up to {}",
                entry.rows
            )));
        }
        for part in &entry.parts {
            if parent_parts.contains(&(name.to_string(), part.object.clone())) {
                continue;
            }
            read_part(db, &m, name, &entry.schema, part).map_err(|e| refused(e.to_string()))?;
        }
    }
    db.write_manifest(&m)?;
    crash_point();
    db.set_current(version)?;
    out.version = Some(version);
    Ok(out)
}

/// The rows of `f` (a table of rows `R`) whose trial is not in `trials`:
/// None when none is (the part is kept as it is), else the rows left, as
/// the table.
fn without<R: Row + OfTrial>(
    f: &Frame,
    trials: &HashSet<String>,
) -> Result<Option<Frame>, crate::tables::ReadError> {
    let rows = R::decode(f)?;
    if !rows.iter().any(|r| trials.contains(r.trial())) {
        return Ok(None);
    }
    let kept: Vec<R> = rows
        .into_iter()
        .filter(|r| !trials.contains(r.trial()))
        .collect();
    Ok(Some(Frame::from(R::encode(kept))))
}
