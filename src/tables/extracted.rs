//! What extract hands on, as typed rows: the `trials`, `cycles` and
//! `poulaines` of a run over captures, why the captures without walks gave
//! none, and the marker set each was read by. Built in memory by `db
//! build` and the pipeline, or read back from an extract folder (`db
//! commit --from`), it is what the modelling stage takes and what the
//! store stores.

use std::collections::{HashMap, HashSet};
use std::path::Path;

use super::ReadError;
use super::rows::{CycleRow, OfTrial, PoulaineRow, TrialRow};

/// Extracted walks, typed.
#[derive(Clone, Debug, Default)]
pub struct Extracted {
    /// `trials`.
    pub trials: Vec<TrialRow>,
    /// `cycles`.
    pub cycles: Vec<CycleRow>,
    /// `poulaines`.
    pub poulaines: Vec<PoulaineRow>,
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
        Extracted::default()
    }

    /// Reads an extract folder (`poulaine extract -o DIR`), checking that
    /// its tables belong together (written by one run, its seal says so,
    /// and every walk has its trial and its samples) and each against its
    /// schema.
    pub fn read_dir(dir: &Path) -> Result<Extracted, ReadError> {
        let fail = |message: String| ReadError {
            source_name: dir.display().to_string(),
            message,
        };
        if !dir.join("cycles.parquet").is_file() {
            return Err(fail(format!(
                "no cycles.parquet (make the folder with `poulaine extract CAPTURES -o {}`)",
                dir.display()
            )));
        }
        let [trials, cycles, poulaines]: [super::Frame; 3] =
            super::read_all(dir, &["trials", "cycles", "poulaines"])
                .map_err(|e| {
                    fail(format!(
                        "{e} (`poulaine extract CAPTURES -o {}`)",
                        dir.display()
                    ))
                })?
                .try_into()
                .map_err(|_| fail("three tables expected".into()))?;
        let e = Extracted {
            trials: TrialRow::decode(&trials)?,
            cycles: CycleRow::decode(&cycles)?,
            poulaines: PoulaineRow::decode(&poulaines)?,
            no_walks: HashMap::new(),
            markersets: HashMap::new(),
        };
        e.check_together().map_err(fail)?;
        Ok(e)
    }

    /// Whether the three tables tell of the same walks: each cycle's trial
    /// is in `trials`, and the walks of `cycles` and of `poulaines` are
    /// the same.
    fn check_together(&self) -> Result<(), String> {
        let trials: HashSet<&str> = self.trials.iter().map(|t| t.trial.as_str()).collect();
        if let Some(c) = self
            .cycles
            .iter()
            .find(|c| !trials.contains(c.trial.as_str()))
        {
            return Err(format!(
                "cycles.parquet has walks of trial {}, which trials.parquet does not list: the tables are not of one run",
                c.trial
            ));
        }
        let a: HashSet<String> = self.cycles.iter().map(CycleRow::walk_id).collect();
        let b: HashSet<String> = self.poulaines.iter().map(PoulaineRow::walk_id).collect();
        if let Some(w) = a.symmetric_difference(&b).next() {
            let (here, not) = if a.contains(w) {
                ("cycles.parquet", "poulaines.parquet")
            } else {
                ("poulaines.parquet", "cycles.parquet")
            };
            return Err(format!(
                "walk {w} is in {here} but not in {not}: the tables are not of one run"
            ));
        }
        Ok(())
    }

    /// Drops the rows that repeat a trial, a walk or a walk's sample
    /// already in the input (the same capture given twice, as a file and
    /// inside a folder, as a copy under another name, or an extract folder
    /// given twice): a walk id is unique in a version. Returns a note per
    /// capture dropped, naming the one kept.
    pub fn dedupe(&mut self) -> Vec<String> {
        let mut notes = Vec::new();
        let mut kept: HashMap<String, String> = HashMap::new();
        self.trials.retain(|t| match kept.get(&t.trial) {
            Some(first) => {
                notes.push(format!(
                    "{}: the same bytes as {first}, skipped (one capture, stored once)",
                    t.path
                ));
                false
            }
            None => {
                kept.insert(t.trial.clone(), t.path.clone());
                true
            }
        });
        let mut seen = HashSet::new();
        self.cycles.retain(|c| seen.insert(c.walk_id()));
        let mut seen = HashSet::new();
        self.poulaines
            .retain(|p| seen.insert(format!("{}#{}", p.walk_id(), p.sample)));
        notes
    }

    /// Appends `o`'s rows, except those of a capture already here (the
    /// same capture in two extract folders, perhaps extracted otherwise:
    /// its rows come from the first folder alone, never a mix of both).
    /// Returns a note per capture left out.
    pub fn append(&mut self, o: Extracted) -> Vec<String> {
        let here: HashSet<String> = self.trials.iter().map(|t| t.trial.clone()).collect();
        let mut notes = Vec::new();
        for t in o.trials.iter().filter(|t| here.contains(&t.trial)) {
            notes.push(format!(
                "{}: the same bytes as a capture of an earlier folder, skipped (its rows are taken from that folder alone)",
                t.path
            ));
        }
        fn new<R: OfTrial>(rows: Vec<R>, here: &HashSet<String>) -> impl Iterator<Item = R> {
            rows.into_iter().filter(move |r| !here.contains(r.trial()))
        }
        self.trials.extend(new(o.trials, &here));
        self.cycles.extend(new(o.cycles, &here));
        self.no_walks.extend(o.no_walks);
        self.markersets.extend(o.markersets);
        self.poulaines.extend(new(o.poulaines, &here));
        notes
    }
}
