//! `db commit`: extracted walks into a new version. Under the writers'
//! lock: the captures already in the current version are skipped, each
//! new walk is modelled, each subject's rows become new objects, the
//! tables over all walks are rebuilt, and the manifest then `CURRENT`
//! are written last, so that a crash at any point leaves the previous
//! version current and intact.

use std::collections::{BTreeMap, HashMap, HashSet};
use std::path::Path;

use super::manifest::{self, FORMAT, FORMAT_VERSION, Manifest, Part, Source, TableEntry};
use super::read::{read_part, read_table};
use super::store::crash_point;
use super::{Db, DbError};
use crate::model::{self, WalkModel};
use crate::tables::{self, Frame, Values};

/// The rows `extract` makes: `trials`, `cycles` and `poulaines`.
#[derive(Clone, Debug)]
pub struct Extracted {
    /// `trials`.
    pub trials: Frame,
    /// `cycles`.
    pub cycles: Frame,
    /// `poulaines`.
    pub poulaines: Frame,
    /// Trial id → why that capture gave no walk (as extract says it); a
    /// trial without walks that is not here gets a reason from the
    /// commit.
    pub no_walks: HashMap<String, String>,
    /// Trial id → the marker set its labels were read by.
    pub markersets: HashMap<String, String>,
}

impl Extracted {
    /// No rows.
    pub fn empty() -> Extracted {
        let e = |n| {
            Frame::empty(n).unwrap_or(Frame {
                name: n.to_string(),
                columns: Vec::new(),
            })
        };
        Extracted {
            trials: e("trials"),
            cycles: e("cycles"),
            poulaines: e("poulaines"),
            no_walks: HashMap::new(),
            markersets: HashMap::new(),
        }
    }

    /// Reads an extract folder (`poulaine extract -o DIR`), checking that
    /// its tables belong together (written by one run, its seal says so,
    /// and every walk has its trial and its samples) and each against its
    /// schema.
    pub fn read_dir(dir: &Path) -> Result<Extracted, DbError> {
        if !dir.join("cycles.parquet").is_file() {
            return Err(DbError::Input(format!(
                "{}: no cycles.parquet (make the folder with `poulaine extract CAPTURES -o {}`)",
                dir.display(),
                dir.display()
            )));
        }
        let [trials, cycles, poulaines]: [Frame; 3] =
            tables::read_all(dir, &["trials", "cycles", "poulaines"])
                .map_err(|e| {
                    DbError::Input(format!(
                        "{e} (`poulaine extract CAPTURES -o {}`)",
                        dir.display()
                    ))
                })?
                .try_into()
                .map_err(|_| DbError::Input("three tables expected".into()))?;
        let e = Extracted {
            trials,
            cycles,
            poulaines,
            no_walks: HashMap::new(),
            markersets: HashMap::new(),
        };
        e.check_together()
            .map_err(|m| DbError::Input(format!("{}: {m}", dir.display())))?;
        Ok(e)
    }

    /// Whether the three tables tell of the same walks: each cycle's trial
    /// is in `trials`, and the walks of `cycles` and of `poulaines` are
    /// the same.
    fn check_together(&self) -> Result<(), String> {
        let e = |e: crate::tables::ReadError| e.to_string();
        let trials: HashSet<&str> = self
            .trials
            .str("trial")
            .map_err(e)?
            .iter()
            .map(String::as_str)
            .collect();
        let walks = |f: &Frame| -> Result<HashSet<String>, String> {
            let (t, s, c) = (
                f.str("trial").map_err(e)?,
                f.str("side").map_err(e)?,
                f.i64s("cycle").map_err(e)?,
            );
            Ok((0..t.len())
                .map(|i| model::walk_id(&t[i], &s[i], c[i]))
                .collect())
        };
        if let Some(t) = self
            .cycles
            .str("trial")
            .map_err(e)?
            .iter()
            .find(|t| !trials.contains(t.as_str()))
        {
            return Err(format!(
                "cycles.parquet has walks of trial {t}, which trials.parquet does not list: the tables are not of one run"
            ));
        }
        let (a, b) = (walks(&self.cycles)?, walks(&self.poulaines)?);
        if let Some(w) = a.symmetric_difference(&b).next() {
            return Err(format!(
                "walk {w} is in {} but not in {}: the tables are not of one run",
                if a.contains(w) {
                    "cycles.parquet"
                } else {
                    "poulaines.parquet"
                },
                if a.contains(w) {
                    "poulaines.parquet"
                } else {
                    "cycles.parquet"
                },
            ));
        }
        Ok(())
    }

    /// Drops the rows that repeat a trial, a walk or a walk's sample
    /// already in the input (the same capture given twice, as a file and
    /// inside a folder, as a copy under another name, or an extract folder
    /// given twice): a walk id is unique in a version. Returns a note per
    /// capture dropped, naming the one kept.
    pub fn dedupe(&mut self) -> Result<Vec<String>, DbError> {
        let e = |e: crate::tables::ReadError| DbError::Input(e.to_string());
        let first = |keys: Vec<String>| {
            let mut seen = HashSet::new();
            keys.into_iter()
                .enumerate()
                .filter_map(|(i, k)| seen.insert(k).then_some(i))
                .collect::<Vec<usize>>()
        };
        let ids = self.trials.str("trial").map_err(e)?;
        let paths = self.trials.str("path").map_err(e)?;
        let trials = first(ids.to_vec());
        let mut notes = Vec::new();
        let mut kept: HashMap<&str, &str> = HashMap::new();
        for (id, path) in ids.iter().zip(paths) {
            match kept.get(id.as_str()) {
                Some(first) => notes.push(format!(
                    "{path}: the same bytes as {first}, skipped (one capture, stored once)"
                )),
                None => {
                    kept.insert(id, path);
                }
            }
        }
        let c = &self.cycles;
        let (ct, cs, cc) = (
            c.str("trial").map_err(e)?,
            c.str("side").map_err(e)?,
            c.i64s("cycle").map_err(e)?,
        );
        let cycles = first(
            (0..ct.len())
                .map(|i| model::walk_id(&ct[i], &cs[i], cc[i]))
                .collect(),
        );
        let p = &self.poulaines;
        let (pt, ps, pc, pn) = (
            p.str("trial").map_err(e)?,
            p.str("side").map_err(e)?,
            p.i64s("cycle").map_err(e)?,
            p.i64s("sample").map_err(e)?,
        );
        let samples = first(
            (0..pt.len())
                .map(|i| format!("{}#{}", model::walk_id(&pt[i], &ps[i], pc[i]), pn[i]))
                .collect(),
        );
        let whole = trials.len() == self.trials.rows()
            && cycles.len() == self.cycles.rows()
            && samples.len() == self.poulaines.rows();
        if !whole {
            self.trials = self.trials.take(&trials);
            self.cycles = self.cycles.take(&cycles);
            self.poulaines = self.poulaines.take(&samples);
        }
        Ok(notes)
    }

    /// Appends `o`'s rows, except those of a capture already here (the
    /// same capture in two extract folders, perhaps extracted otherwise:
    /// its rows come from the first folder alone, never a mix of both).
    /// Returns a note per capture left out.
    pub fn append(&mut self, o: Extracted) -> Result<Vec<String>, DbError> {
        let e = |e: crate::tables::ReadError| DbError::Input(e.to_string());
        let here: HashSet<String> = self
            .trials
            .str("trial")
            .map_err(e)?
            .iter()
            .cloned()
            .collect();
        let mut notes = Vec::new();
        let mut o = o;
        let ids = o.trials.str("trial").map_err(e)?;
        if ids.iter().any(|t| here.contains(t)) {
            let paths = o.trials.str("path").map_err(e)?;
            for (t, p) in ids.iter().zip(paths) {
                if here.contains(t) {
                    notes.push(format!(
                        "{p}: the same bytes as a capture of an earlier folder, skipped (its rows are taken from that folder alone)"
                    ));
                }
            }
            let keep = |f: &Frame| -> Result<Frame, DbError> {
                let t = f.str("trial").map_err(e)?;
                let rows: Vec<usize> = (0..t.len()).filter(|&i| !here.contains(&t[i])).collect();
                Ok(f.take(&rows))
            };
            o.trials = keep(&o.trials)?;
            o.cycles = keep(&o.cycles)?;
            o.poulaines = keep(&o.poulaines)?;
        }
        self.trials.append(o.trials).map_err(e)?;
        self.cycles.append(o.cycles).map_err(e)?;
        self.no_walks.extend(o.no_walks);
        self.markersets.extend(o.markersets);
        self.poulaines.append(o.poulaines).map_err(e)?;
        Ok(notes)
    }
}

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
/// the `settings` of the stages that made it; models are fitted on
/// `threads` threads.
pub fn commit(
    db: &Db,
    input: Extracted,
    message: &str,
    settings: serde_json::Value,
    threads: usize,
) -> Result<CommitOutcome, DbError> {
    let mut input = input;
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
    out.notes.extend(input.dedupe()?);

    // Which trials are new, and which were made with other settings (their
    // walks are re-extracted and replace the old ones).
    let key = manifest::settings_key(&settings);
    let known: HashMap<&str, (u32, Option<&str>)> = pm
        .sources
        .iter()
        .map(|s| (s.sha256.as_str(), (s.added_in, s.settings_key.as_deref())))
        .collect();
    let mut replacing: HashSet<String> = HashSet::new();
    let t = &input.trials;
    let (ids, paths, shas) = (
        t.str("trial").map_err(input_err)?,
        t.str("path").map_err(input_err)?,
        t.str("sha256").map_err(input_err)?,
    );
    let subjects = t.strs("subject").map_err(input_err)?;
    let mut new_rows = Vec::new();
    for i in 0..ids.len() {
        match known.get(shas[i].as_str()) {
            Some((v, old)) if !other_settings(key.as_deref(), *old) => {
                out.notes.push(format!(
                    "{}: already in the database (sha256 {}…, added in v{v:04}), skipped",
                    paths[i],
                    shas[i].get(..12).unwrap_or(&shas[i])
                ));
            }
            Some((v, _)) => {
                out.notes.push(format!(
                    "{}: in the database since v{v:04} under other settings: re-extracted, its walks replace the old ones",
                    paths[i]
                ));
                replacing.insert(ids[i].clone());
                new_rows.push(i);
            }
            None => new_rows.push(i),
        }
    }
    if new_rows.is_empty() {
        out.notes.push(format!(
            "nothing new: v{parent:04} stays current, no version made"
        ));
        return Ok(out);
    }
    let version = parent + 1;
    let rate_of: HashMap<&str, f64> = {
        let rates = t.f64s("rate_hz").map_err(input_err)?;
        new_rows
            .iter()
            .map(|&i| (ids[i].as_str(), rates[i]))
            .collect()
    };
    let subject_of_new: HashMap<String, String> = new_rows
        .iter()
        .map(|&i| (ids[i].clone(), subject_key(subjects[i], &ids[i])))
        .collect();

    // Model every new walk.
    let c = &input.cycles;
    let ct = c.str("trial").map_err(input_err)?;
    let cs = c.str("side").map_err(input_err)?;
    let cc = c.i64s("cycle").map_err(input_err)?;
    let cf = c.i64s("first_frame").map_err(input_err)?;
    let pf = [
        c.i64s("p1_frame").map_err(input_err)?,
        c.i64s("p2_frame").map_err(input_err)?,
        c.i64s("p3_frame").map_err(input_err)?,
        c.i64s("p4_frame").map_err(input_err)?,
    ];
    let samples = model::samples_by_walk(&input.poulaines).map_err(input_err)?;
    let cycle_rows: Vec<usize> = (0..ct.len())
        .filter(|&i| subject_of_new.contains_key(&ct[i]))
        .collect();
    let empty = Vec::new();
    let fitted = crate::parallel::map(
        &cycle_rows,
        threads,
        &|&i: &usize| {
            let walk = model::walk_id(&ct[i], &cs[i], cc[i]);
            let s = samples.get(&walk).unwrap_or(&empty);
            let rate = rate_of.get(ct[i].as_str()).copied().unwrap_or(f64::NAN);
            let frames = [pf[0][i], pf[1][i], pf[2][i], pf[3][i]];
            model::model_walk((&walk, &ct[i], &cs[i], cc[i]), s, cf[i], frames, rate)
                .map_err(|e| format!("walk {walk}: cannot be modelled ({e}), left out"))
        },
        &|| {},
    );
    let mut models: HashMap<String, WalkModel> = HashMap::new();
    for r in fitted {
        match r {
            Ok(m) => {
                models.insert(m.walk.clone(), m);
            }
            Err(note) => out.notes.push(note),
        }
    }

    // Each subject's rows, one part per table.
    let pt = input.poulaines.str("trial").map_err(input_err)?;
    let ps = input.poulaines.str("side").map_err(input_err)?;
    let pc = input.poulaines.i64s("cycle").map_err(input_err)?;
    let mut by_subject: BTreeMap<&str, [Vec<usize>; 3]> = BTreeMap::new();
    for &i in &new_rows {
        by_subject.entry(&subject_of_new[&ids[i]]).or_default()[0].push(i);
    }
    for &i in &cycle_rows {
        if models.contains_key(&model::walk_id(&ct[i], &cs[i], cc[i])) {
            by_subject.entry(&subject_of_new[&ct[i]]).or_default()[1].push(i);
        }
    }
    for i in 0..pt.len() {
        if let Some(s) = subject_of_new.get(&pt[i])
            && models.contains_key(&model::walk_id(&pt[i], &ps[i], pc[i]))
        {
            by_subject.entry(s).or_default()[2].push(i);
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
                let trial = f.str("trial").map_err(input_err)?;
                let keep: Vec<usize> = (0..f.rows())
                    .filter(|&r| !replacing.contains(&trial[r]))
                    .collect();
                if keep.len() == f.rows() {
                    kept_parts.push(part.clone());
                } else if !keep.is_empty() {
                    let g = f.take(&keep);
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
    let mut new_walks =
        Frame::empty("walks").ok_or_else(|| DbError::Input("no walks schema".into()))?;
    let mut new_models: Vec<WalkModel> = Vec::new();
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
    let enc = |f: &Frame| f.encode().map_err(|e| DbError::Input(e.to_string()));
    for (subject, [trial_rows, walk_rows, sample_rows]) in &by_subject {
        out.subjects.push(subject.to_string());
        let trials = input.trials.take(trial_rows);
        let mut walks = input.cycles.take(walk_rows);
        let walk_ids: Vec<String> = walk_rows
            .iter()
            .map(|&i| model::walk_id(&ct[i], &cs[i], cc[i]))
            .collect();
        walks
            .columns
            .insert(0, ("walk".into(), Values::Str(walk_ids.clone())));
        walks.name = "walks".into();
        let poulaines = input.poulaines.take(sample_rows);
        let subject_models: Vec<WalkModel> = walk_ids
            .iter()
            .filter_map(|w| models.get(w).cloned())
            .collect();
        let models_frame = Frame::from(model::models_table(&subject_models));
        for (name, f) in [
            ("trials", &trials),
            ("walks", &walks),
            ("poulaines", &poulaines),
            ("models", &models_frame),
        ] {
            store(name, enc(f)?, f.rows(), Some(subject), &mut out)?;
        }
        out.trials_added += trials.rows();
        out.walks_added += walks.rows();
        out.fit_rms_mm
            .extend(subject_models.iter().map(|m| m.fit.rms_mm));
        new_walks.append(walks).map_err(input_err)?;
        new_models.extend(subject_models);
    }

    // The tables over all walks.
    let mut sources = pm.sources.clone();
    // Every new capture gives walks or says why it gave none.
    let mut walks_of: HashMap<&str, usize> = HashMap::new();
    for &i in &cycle_rows {
        if models.contains_key(&model::walk_id(&ct[i], &cs[i], cc[i])) {
            *walks_of.entry(ct[i].as_str()).or_default() += 1;
        }
    }
    let cycles_of = |trial: &str| ct.iter().filter(|t| t.as_str() == trial).count();
    for &i in &new_rows {
        let no_walk = (walks_of.get(ids[i].as_str()).copied().unwrap_or(0) == 0).then(|| {
            input
                .no_walks
                .get(&ids[i])
                .cloned()
                .unwrap_or_else(|| match cycles_of(&ids[i]) {
                    0 => "no cycle was extracted from it".to_string(),
                    n => format!("none of its {n} cycles could be modelled (the notes say why)"),
                })
        });
        if let Some(why) = &no_walk {
            out.no_walks.push((paths[i].clone(), why.clone()));
        }
        sources.push(Source {
            path: paths[i].clone(),
            sha256: shas[i].clone(),
            subject: subject_of_new[&ids[i]].clone(),
            trial: ids[i].clone(),
            added_in: version,
            no_walk,
            markerset: input.markersets.get(&ids[i]).cloned(),
            settings_key: key.clone(),
        });
    }
    let subject_of: HashMap<String, String> = sources
        .iter()
        .map(|s| (s.trial.clone(), s.subject.clone()))
        .collect();
    let mut all_trials = read_table(db, &pm, "trials")?;
    all_trials
        .append(input.trials.take(&new_rows))
        .map_err(input_err)?;
    let mut all_walks = read_table(db, &pm, "walks")?;
    all_walks.append(new_walks).map_err(input_err)?;
    let subjects_table = Frame::from(
        model::subjects_table(&all_trials, &all_walks, &subject_of).map_err(input_err)?,
    );
    let parent_models = read_table(db, &pm, "models")?;
    let mut profiles = model::profiles_of(&parent_models).map_err(input_err)?;
    profiles.extend(new_models.iter().map(WalkModel::walk_profile));
    let profile_table = Frame::from(model::speed_profile_table(&profiles));
    for (name, f) in [
        ("subjects", &subjects_table),
        ("speed_profile", &profile_table),
    ] {
        store(name, enc(f)?, f.rows(), None, &mut out)?;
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
