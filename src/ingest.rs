//! `poulaine ingest`: captures as tables (`trials`, `markers` in long
//! format, `events`) for labs that analyse markers in polars, pandas or
//! DuckDB, and for the later stages. Coordinates are converted to mm.

use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use crate::c3d;
use crate::gait::frame::find_vertical;
use crate::gait::gait_input;
use crate::markerset::MarkerSet;
use crate::tables::{Table, Values};

/// The hex sha256 of `bytes`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Reads the capture at `path` and the sha256 of its bytes (read once).
pub fn read_capture(path: &Path) -> c3d::Result<(c3d::C3d, String)> {
    let bytes = std::fs::read(path).map_err(|e| c3d::Error::io(path, "cannot read", e))?;
    let c = c3d::read_bytes(&bytes).map_err(|e| e.with_path(path))?;
    Ok((c, sha256_hex(&bytes)))
}

/// The trial id of a file: the first 16 hex digits of its sha256.
pub fn trial_id(sha256: &str) -> String {
    sha256[..16].to_string()
}

/// Columns of `markers`.
#[derive(Clone, Debug, Default)]
pub struct MarkerRows {
    trial: Vec<String>,
    frame: Vec<i64>,
    time_s: Vec<f64>,
    marker: Vec<String>,
    role: Vec<Option<String>>,
    x: Vec<Option<f64>>,
    y: Vec<Option<f64>>,
    z: Vec<Option<f64>>,
    residual: Vec<f64>,
    valid: Vec<bool>,
}

/// Columns of `events`.
#[derive(Clone, Debug, Default)]
pub struct EventRows {
    trial: Vec<String>,
    label: Vec<String>,
    context: Vec<String>,
    time_s: Vec<f64>,
    frame: Vec<i64>,
}

/// Columns of `trials`.
#[derive(Clone, Debug, Default)]
pub struct TrialRows {
    trial: Vec<String>,
    path: Vec<String>,
    sha256: Vec<String>,
    subject: Vec<Option<String>>,
    rate: Vec<f64>,
    frames: Vec<i64>,
    first_frame: Vec<i64>,
    units: Vec<Option<String>>,
    vertical: Vec<Option<String>>,
    markers: Vec<i64>,
    processing: [Vec<Option<f64>>; 10],
}

impl TrialRows {
    /// Adds the trial of capture `c` read from `path` (its `sha256`, its
    /// decoded gait input `g`, its `markers` trajectories).
    pub fn push(
        &mut self,
        path: &Path,
        c: &c3d::C3d,
        sha: String,
        vertical: Option<crate::gait::frame::Vertical>,
        markers: usize,
    ) {
        let t = self;
        t.trial.push(trial_id(&sha));
        t.path.push(path.display().to_string());
        t.sha256.push(sha);
        t.subject.push(c.subject());
        t.rate.push(c.rate);
        t.frames.push(c.points.frames as i64);
        t.first_frame.push(i64::from(c.first_frame));
        t.units.push(c.units.clone());
        t.vertical.push(vertical.map(|v| v.name()));
        t.markers.push(markers as i64);
        for (col, name) in t.processing.iter_mut().zip(PROCESSING) {
            col.push(
                c.parameters
                    .get("PROCESSING", name)
                    .and_then(|p| p.as_f64()),
            );
        }
    }

    /// Appends the rows of `u`.
    pub fn append(&mut self, u: TrialRows) {
        let t = self;
        t.trial.extend(u.trial);
        t.path.extend(u.path);
        t.sha256.extend(u.sha256);
        t.subject.extend(u.subject);
        t.rate.extend(u.rate);
        t.frames.extend(u.frames);
        t.first_frame.extend(u.first_frame);
        t.units.extend(u.units);
        t.vertical.extend(u.vertical);
        t.markers.extend(u.markers);
        for (a, b) in t.processing.iter_mut().zip(u.processing) {
            a.extend(b);
        }
    }

    /// The `trials` table.
    pub fn table(self) -> Table {
        let t = self;
        let [bm, h, ll, rl, lk, rk, la, ra, asis, md] = t.processing;
        Table {
            name: "trials",
            columns: vec![
                ("trial", Values::Str(t.trial)),
                ("path", Values::Str(t.path)),
                ("sha256", Values::Str(t.sha256)),
                ("subject", Values::OptStr(t.subject)),
                ("rate_hz", Values::F64(t.rate)),
                ("frames", Values::I64(t.frames)),
                ("first_frame", Values::I64(t.first_frame)),
                ("units", Values::OptStr(t.units)),
                ("vertical", Values::OptStr(t.vertical)),
                ("markers", Values::I64(t.markers)),
                ("bodymass_kg", Values::OptF64(bm)),
                ("height_mm", Values::OptF64(h)),
                ("leg_length_l_mm", Values::OptF64(ll)),
                ("leg_length_r_mm", Values::OptF64(rl)),
                ("knee_width_l_mm", Values::OptF64(lk)),
                ("knee_width_r_mm", Values::OptF64(rk)),
                ("ankle_width_l_mm", Values::OptF64(la)),
                ("ankle_width_r_mm", Values::OptF64(ra)),
                ("inter_asis_mm", Values::OptF64(asis)),
                ("marker_diameter_mm", Values::OptF64(md)),
            ],
        }
    }
}

/// PROCESSING parameters of the trials table, in column order.
const PROCESSING: [&str; 10] = [
    "Bodymass",
    "Height",
    "LLegLength",
    "RLegLength",
    "LKneeWidth",
    "RKneeWidth",
    "LAnkleWidth",
    "RAnkleWidth",
    "InterAsisDistance",
    "MarkerDiameter",
];

/// All rows of an ingest.
#[derive(Clone, Debug, Default)]
pub struct IngestTables {
    /// `trials`.
    pub trials: TrialRows,
    /// `markers`.
    pub markers: MarkerRows,
    /// `events`.
    pub events: EventRows,
}

/// Adds the capture at `path` to `out`.
pub fn ingest_file(path: &Path, set: &MarkerSet, out: &mut IngestTables) -> c3d::Result<()> {
    let (c, sha) = read_capture(path)?;
    let id = trial_id(&sha);
    let traj = crate::fill::markers::trajectories(&c);
    let scale = c.mm_per_unit();
    let g = gait_input(&c, set);
    let role_of: Vec<Option<String>> = traj
        .labels
        .iter()
        .map(|l| {
            g.roles
                .iter()
                .find(|(_, (label, _))| label == l)
                .map(|(r, _)| r.to_string())
        })
        .collect();
    out.trials
        .push(path, &c, sha, find_vertical(&g), traj.labels.len());
    let m = &mut out.markers;
    for f in 0..c.points.frames {
        let frame = f as i64 + i64::from(c.first_frame);
        for (k, &p) in traj.points.iter().enumerate() {
            let s = c.points.sample(f, p);
            let valid = traj.valid[f * traj.points.len() + k];
            m.trial.push(id.clone());
            m.frame.push(frame);
            m.time_s.push((frame - 1) as f64 / c.rate);
            m.marker.push(traj.labels[k].clone());
            m.role.push(role_of[k].clone());
            let v = |x: f32| valid.then(|| f64::from(x) * scale);
            m.x.push(v(s[0]));
            m.y.push(v(s[1]));
            m.z.push(v(s[2]));
            m.residual.push(if s[3] < 0.0 {
                -1.0
            } else {
                f64::from(s[3]) * scale
            });
            m.valid.push(valid);
        }
    }
    let e = &mut out.events;
    for ev in &c.events {
        e.trial.push(id.clone());
        e.label.push(ev.label.clone());
        e.context.push(ev.context.clone());
        e.time_s.push(ev.time);
        e.frame
            .push(c.frame_of_time(ev.time) + i64::from(c.first_frame));
    }
    Ok(())
}

impl IngestTables {
    /// The three tables, in their schemas' column order.
    pub fn tables(self) -> [Table; 3] {
        let t = self.trials;
        let m = self.markers;
        let e = self.events;
        [
            t.table(),
            Table {
                name: "markers",
                columns: vec![
                    ("trial", Values::Str(m.trial)),
                    ("frame", Values::I64(m.frame)),
                    ("time_s", Values::F64(m.time_s)),
                    ("marker", Values::Str(m.marker)),
                    ("role", Values::OptStr(m.role)),
                    ("x_mm", Values::OptF64(m.x)),
                    ("y_mm", Values::OptF64(m.y)),
                    ("z_mm", Values::OptF64(m.z)),
                    ("residual", Values::F64(m.residual)),
                    ("valid", Values::Bool(m.valid)),
                ],
            },
            Table {
                name: "events",
                columns: vec![
                    ("trial", Values::Str(e.trial)),
                    ("label", Values::Str(e.label)),
                    ("context", Values::Str(e.context)),
                    ("time_s", Values::F64(e.time_s)),
                    ("frame", Values::I64(e.frame)),
                ],
            },
        ]
    }
}

/// What a run over a folder of captures did with the ones that failed,
/// for its messages: `verb` is what they could not be ("read",
/// "extracted", "built"), `kept` what the others were ("written",
/// "committed"), `keeps` what `--keep-going` does with them ("writes",
/// "commits").
#[derive(Clone, Copy, Debug)]
pub struct RunWords {
    /// What a failed capture could not be.
    pub verb: &'static str,
    /// What happens to the others' outputs.
    pub kept: &'static str,
    /// What `--keep-going` does with the others.
    pub keeps: &'static str,
}

/// The error of a run over `total` captures of which those of `failed`
/// (each message naming its file) failed and nothing was kept: with one
/// capture, its failure alone; else every failure, then how many, with
/// the hint that `--keep-going` keeps the others when it was not given.
pub fn failed_captures_message(
    failed: &[&str],
    total: usize,
    words: RunWords,
    keep_going: bool,
) -> String {
    if let ([one], 1) = (failed, total) {
        return one.to_string();
    }
    format!(
        "{}\n{} of {total} captures could not be {}; nothing was {}{}",
        failed.join("\n"),
        failed.len(),
        words.verb,
        words.kept,
        if keep_going {
            String::new()
        } else {
            format!(" (--keep-going {} the others)", words.keeps)
        }
    )
}

/// The error closing a `--keep-going` run over `total` captures whose
/// `failed` ones could not be `verb`, the others' output being `place`.
pub fn kept_going_message(failed: usize, total: usize, verb: &str, place: &str) -> String {
    format!("{failed} of {total} captures could not be {verb}; the others are in {place}")
}

/// The C3D files of `paths`: files as given, folders' `.c3d` files
/// (sorted), recursively, except below the folders of `exclude` (an output
/// folder inside an input one: its copies are not captures).
pub fn expand(paths: &[PathBuf], exclude: &[&Path]) -> std::io::Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for p in paths {
        if p.is_dir() {
            out.extend(c3d_below(p, exclude)?.into_iter().map(|rel| p.join(rel)));
        } else {
            out.push(p.clone());
        }
    }
    Ok(out)
}

/// The `.c3d` files (any case) below `dir`, recursively, as paths relative
/// to it, sorted; the folders of `exclude` (an output folder inside the
/// input, say) are not searched. Symbolic links are followed, but a folder
/// already seen is not entered again, so a link loop cannot hang the walk.
pub fn c3d_below(dir: &Path, exclude: &[&Path]) -> std::io::Result<Vec<PathBuf>> {
    let skip: Vec<PathBuf> = exclude
        .iter()
        .filter_map(|p| p.canonicalize().ok())
        .collect();
    let mut seen = std::collections::HashSet::new();
    let mut out = Vec::new();
    walk(dir, Path::new(""), &skip, &mut seen, &mut out)?;
    out.sort();
    Ok(out)
}

fn walk(
    root: &Path,
    rel: &Path,
    skip: &[PathBuf],
    seen: &mut std::collections::HashSet<PathBuf>,
    out: &mut Vec<PathBuf>,
) -> std::io::Result<()> {
    let here = root.join(rel);
    let canonical = here.canonicalize()?;
    if skip.contains(&canonical) || !seen.insert(canonical) {
        return Ok(());
    }
    for e in std::fs::read_dir(&here)? {
        let e = e?;
        let (path, name) = (e.path(), e.file_name());
        if path.is_dir() {
            walk(root, &rel.join(&name), skip, seen, out)?;
        } else if path
            .extension()
            .is_some_and(|x| x.eq_ignore_ascii_case("c3d"))
        {
            out.push(rel.join(name));
        }
    }
    Ok(())
}

/// Ingests every file of `files` on `threads` threads (calling `progress`
/// after each), in the files' order; the first file that cannot be read
/// is the error, and nothing is returned for the others.
pub fn ingest_files(
    files: &[PathBuf],
    set: &MarkerSet,
    threads: usize,
    progress: &(dyn Fn() + Sync),
) -> c3d::Result<IngestTables> {
    let mut out = IngestTables::default();
    for part in ingest_each(files, set, threads, progress) {
        out.append(part?);
    }
    Ok(out)
}

/// Ingests every file of `files` on `threads` threads (calling `progress`
/// after each): each file's tables or why it could not be read, in the
/// files' order.
pub fn ingest_each(
    files: &[PathBuf],
    set: &MarkerSet,
    threads: usize,
    progress: &(dyn Fn() + Sync),
) -> Vec<c3d::Result<IngestTables>> {
    crate::parallel::map(
        files,
        threads,
        &|path: &PathBuf| {
            let mut t = IngestTables::default();
            ingest_file(path, set, &mut t).map(|()| t)
        },
        progress,
    )
}

impl IngestTables {
    /// Appends the rows of `o`.
    pub fn append(&mut self, o: IngestTables) {
        self.trials.append(o.trials);
        let (m, n) = (&mut self.markers, o.markers);
        m.trial.extend(n.trial);
        m.frame.extend(n.frame);
        m.time_s.extend(n.time_s);
        m.marker.extend(n.marker);
        m.role.extend(n.role);
        m.x.extend(n.x);
        m.y.extend(n.y);
        m.z.extend(n.z);
        m.residual.extend(n.residual);
        m.valid.extend(n.valid);
        let (e, f) = (&mut self.events, o.events);
        e.trial.extend(f.trial);
        e.label.extend(f.label);
        e.context.extend(f.context);
        e.time_s.extend(f.time_s);
        e.frame.extend(f.frame);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_walk_finds_nested_captures_and_survives_a_link_loop() {
        let root = std::env::temp_dir().join(format!("poulaine-walk-{}", std::process::id()));
        std::fs::create_dir_all(root.join("S01/Session 1")).unwrap();
        std::fs::create_dir_all(root.join("out")).unwrap();
        for f in [
            "a.c3d",
            "S01/b.C3D",
            "S01/Session 1/c.c3d",
            "S01/notes.txt",
            "out/d.c3d",
        ] {
            std::fs::write(root.join(f), b"").unwrap();
        }
        // A link back to the top: followed once, never again.
        #[cfg(unix)]
        std::os::unix::fs::symlink(&root, root.join("S01/loop")).unwrap();
        let found = c3d_below(&root, &[&root.join("out")]).unwrap();
        let want: Vec<PathBuf> = ["S01/Session 1/c.c3d", "S01/b.C3D", "a.c3d"]
            .iter()
            .map(PathBuf::from)
            .collect();
        assert_eq!(found, want);
        let all = expand(std::slice::from_ref(&root), &[]).unwrap();
        assert_eq!(all.len(), 4);
        let all = expand(std::slice::from_ref(&root), &[&root.join("out")]).unwrap();
        assert_eq!(all.len(), 3);
        std::fs::remove_dir_all(&root).unwrap();
    }
}
