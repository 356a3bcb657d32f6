//! `poulaine ingest`: captures as tables (`trials`, `markers` in long
//! format, `events`) for labs that analyse markers in polars, pandas or
//! DuckDB, and for the later stages. Coordinates are converted to mm.

use std::path::{Path, PathBuf};

use crate::c3d;
use crate::gait::frame::find_vertical;
use crate::gait::gait_input;
use crate::markerset::MarkerSet;
use crate::tables::rows::{EventRow, MarkerRow};
use crate::tables::trials::TrialRows;
use crate::tables::{Table, TableError, TableWriter};

use crate::capture::{read_capture, trial_id};

/// Rows of `markers`, a batch at a time.
#[derive(Clone, Debug, Default)]
pub struct MarkerRows(Vec<MarkerRow>);

impl MarkerRows {
    /// The number of rows.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// No rows, room for `rows`.
    fn with_capacity(rows: usize) -> MarkerRows {
        MarkerRows(Vec::with_capacity(rows))
    }

    /// These rows as a batch of the `markers` table.
    pub fn table(self) -> Table {
        MarkerRow::encode(self.0)
    }
}

/// Rows of `events`.
#[derive(Clone, Debug, Default)]
pub struct EventRows(Vec<EventRow>);

impl EventRows {
    /// Appends the rows of `o`.
    pub fn append(&mut self, o: EventRows) {
        self.0.extend(o.0);
    }

    /// The `events` table.
    pub fn table(self) -> Table {
        EventRow::encode(self.0)
    }
}

/// Rows of `markers` per row group, at least (the last one excepted): a
/// batch is whole frames, of one capture or several, written as one row
/// group. Made and encoded, a batch takes some 400 bytes a row (measured
/// with 2^20-row batches: about 400 MB above the rest), so about 50 MB
/// at this size; large enough for zstd and for readers (polars writes row groups
/// of up to 262,144 rows, DuckDB of 122,880).
pub const MARKER_ROWS_PER_GROUP: usize = 1 << 17;

/// What `ingest` keeps of a capture between reading it and writing the
/// tables: its `trials` row, its `events` rows, and what making its
/// `markers` rows again takes. Those rows (one per frame and marker) are
/// not kept: a long capture's would not fit in memory; they are made
/// again from the file, a batch at a time, by [`write_tables`].
#[derive(Clone, Debug)]
pub struct Ingested {
    /// The capture's row of `trials`.
    pub trials: TrialRows,
    /// The capture's rows of `events`.
    pub events: EventRows,
    markers: MarkerSource,
}

/// Where a capture's `markers` rows come from: the file, the sha256 its
/// bytes had when first read, its marker points and their labels and
/// roles.
#[derive(Clone, Debug)]
struct MarkerSource {
    path: PathBuf,
    sha256: String,
    /// C3D point index of each marker (the points that are not model
    /// outputs).
    points: Vec<usize>,
    /// Their labels, without subject prefix.
    labels: Vec<String>,
    /// Their roles in the marker set, if any.
    roles: Vec<Option<String>>,
}

/// Reads the capture at `path` for `ingest` with marker set `set`: its
/// `trials` row and `events` rows, and which of its points are the
/// markers of `markers` (every point that is not a model output).
pub fn ingest_file(path: &Path, set: &MarkerSet) -> c3d::Result<Ingested> {
    let (c, sha) = read_capture(path)?;
    let id = trial_id(&sha);
    let points: Vec<usize> = (0..c.points.count)
        .filter(|&i| !crate::capture::is_model_output(&c, i))
        .collect();
    let labels: Vec<String> = points
        .iter()
        .map(|&p| c.normalised_label(p).to_string())
        .collect();
    let g = gait_input(&c, set);
    let roles: Vec<Option<String>> = labels
        .iter()
        .map(|l| {
            g.roles
                .iter()
                .find(|(_, (label, _))| label == l)
                .map(|(r, _)| r.to_string())
        })
        .collect();
    let vertical = find_vertical(&g);
    drop(g);
    let mut trials = TrialRows::default();
    trials.push(
        path,
        &c,
        sha.clone(),
        vertical.map(|v| v.name()),
        points.len(),
    );
    let mut events = EventRows::default();
    for ev in &c.events {
        events.0.push(EventRow {
            trial: id.clone(),
            label: ev.label.clone(),
            context: ev.context.clone(),
            time_s: ev.time,
            frame: c.frame_of_time(ev.time) + i64::from(c.first_frame),
        });
    }
    Ok(Ingested {
        trials,
        events,
        markers: MarkerSource {
            path: path.to_path_buf(),
            sha256: sha,
            points,
            labels,
            roles,
        },
    })
}

impl MarkerSource {
    /// Reads the capture again and adds its `markers` rows to `batch`,
    /// frame by frame and marker by marker, giving `batch` to `out` as a
    /// row group each time it holds [`MARKER_ROWS_PER_GROUP`] rows or
    /// more (whole frames: a row group may span captures). A file whose
    /// bytes are no longer those first read is an error naming it.
    fn write(
        &self,
        batch: &mut MarkerRows,
        out: &mut TableWriter<impl std::io::Write>,
    ) -> Result<(), TableError> {
        let input = |message: String| TableError::Input { message };
        let (c, sha) = read_capture(&self.path).map_err(|e| input(e.to_string()))?;
        if sha != self.sha256 {
            return Err(input(format!(
                "{}: changed while it was being ingested (its sha256 is no longer the one first read); nothing was written, ingest it again",
                self.path.display()
            )));
        }
        if self.points.is_empty() {
            return Ok(());
        }
        let id = trial_id(&sha);
        for f in 0..c.points.frames {
            self.push_frame(&c, &id, f, batch);
            if batch.len() >= MARKER_ROWS_PER_GROUP {
                out.write(std::mem::take(batch).table())?;
            }
        }
        Ok(())
    }

    /// Adds the `markers` rows of frame `f` (0-based) of capture `c`,
    /// whose trial id is `id`, to `m`: coordinates in mm, null where the
    /// sample is invalid (negative residual) or not finite.
    fn push_frame(&self, c: &c3d::C3d, id: &str, f: usize, m: &mut MarkerRows) {
        if m.is_empty() {
            let rows = MARKER_ROWS_PER_GROUP + self.points.len();
            *m = MarkerRows::with_capacity(rows);
        }
        let scale = c.mm_per_unit();
        let frame = f as i64 + i64::from(c.first_frame);
        for ((&p, label), role) in self.points.iter().zip(&self.labels).zip(&self.roles) {
            let s = c.points.sample(f, p);
            let valid = s[3] >= 0.0 && s[..3].iter().all(|x| x.is_finite());
            let v = |x: f32| valid.then(|| f64::from(x) * scale);
            m.0.push(MarkerRow {
                trial: id.to_string(),
                frame,
                time_s: (frame - 1) as f64 / c.rate,
                marker: label.clone(),
                role: role.clone(),
                x_mm: v(s[0]),
                y_mm: v(s[1]),
                z_mm: v(s[2]),
                residual: if s[3] < 0.0 {
                    -1.0
                } else {
                    f64::from(s[3]) * scale
                },
                valid,
            });
        }
    }
}

/// Writes the tables of `captures` (read by [`ingest_file`], in their
/// order) into the folder `dir` as one unit, `command` naming the writer
/// in the seal: `markers` first, in row groups made from each capture's
/// file again, a batch of whole frames at a time, so that memory stays
/// bounded by a batch and one capture's samples whatever the captures'
/// lengths and number; then `trials` and `events`, which are small, whole.
/// A capture that changed since it was read is an error naming it, and
/// the folder is not written.
pub fn write_tables(dir: &Path, captures: Vec<Ingested>, command: &str) -> Result<(), TableError> {
    let mut trials = TrialRows::default();
    let mut events = EventRows::default();
    let mut sources = Vec::with_capacity(captures.len());
    for c in captures {
        trials.append(c.trials);
        events.append(c.events);
        sources.push(c.markers);
    }
    crate::tables::write_all_streaming(
        dir,
        "markers",
        |out| {
            let mut batch = MarkerRows::default();
            for s in &sources {
                s.write(&mut batch, out)?;
            }
            out.write(batch.table())
        },
        &[trials.table(), events.table()],
        command,
    )
}

/// Reads every file of `files` for `ingest` ([`ingest_file`]) on
/// `threads` threads (calling `progress` after each): what it keeps of
/// each file or why it could not be read, in the files' order.
pub fn ingest_each(
    files: &[PathBuf],
    set: &MarkerSet,
    threads: usize,
    progress: &(dyn Fn() + Sync),
) -> Vec<c3d::Result<Ingested>> {
    crate::parallel::map(
        files,
        threads,
        &|path: &PathBuf| ingest_file(path, set),
        progress,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_capture_changed_between_its_two_reads_is_named_and_nothing_is_written() {
        let root = std::env::temp_dir().join(format!("poulaine-changed-{}", std::process::id()));
        std::fs::create_dir_all(&root).unwrap();
        let path = root.join("a.c3d");
        let capture = |x: f32| {
            let points = c3d::Points {
                count: 1,
                frames: 3,
                values: [x, 0.0, 0.0, 0.5].repeat(3),
                camera_masks: vec![0; 3],
            };
            c3d::C3d::new(100.0, "mm", vec!["M1".into()], points)
        };
        let set = MarkerSet::plug_in_gait();
        c3d::write_file(&capture(1.0), &path, c3d::Storage::Float).unwrap();
        let read = ingest_file(&path, &set).unwrap();
        c3d::write_file(&capture(2.0), &path, c3d::Storage::Float).unwrap();
        let out = root.join("out");
        let e = write_tables(&out, vec![read], "ingest").unwrap_err();
        assert!(matches!(e, TableError::Input { .. }), "{e}");
        assert!(e.to_string().contains(&path.display().to_string()), "{e}");
        assert!(!out.exists());
        // Nothing left beside it either (the staging folder).
        assert_eq!(std::fs::read_dir(&root).unwrap().count(), 1);
        // Into an existing folder: it stays as it was, sealed.
        let files = ["markers.parquet", "trials.parquet", "events.parquet"];
        write_tables(&out, vec![ingest_file(&path, &set).unwrap()], "ingest").unwrap();
        let before = crate::atomic::read_sealed(&out, &files).unwrap();
        let read = ingest_file(&path, &set).unwrap();
        c3d::write_file(&capture(3.0), &path, c3d::Storage::Float).unwrap();
        assert!(write_tables(&out, vec![read], "ingest").is_err());
        assert_eq!(crate::atomic::read_sealed(&out, &files).unwrap(), before);
        assert_eq!(std::fs::read_dir(&out).unwrap().count(), 4);
        std::fs::remove_dir_all(&root).unwrap();
    }
}
