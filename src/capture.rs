//! Captures as every stage meets them: a C3D file read once with the
//! sha256 of its bytes (the identity the tables and the database key on),
//! which of its points are marker trajectories rather than model outputs,
//! the C3D files below a folder, and the messages of a run over many
//! captures. Ingest, fill, extract, the database build and the pipeline
//! all go through here, so a folder is searched, and a capture
//! identified, the same way by each.

use std::path::{Path, PathBuf};

use crate::c3d::{self, C3d};
use crate::hash::sha256_hex;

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

/// C3D point groups Vicon and pyCGM2 use for model outputs (angles,
/// forces, moments, powers...): not trajectories, never filled nor donors.
const OUTPUT_GROUPS: [&str; 7] = [
    "ANGLES",
    "FORCES",
    "MOMENTS",
    "POWERS",
    "SCALARS",
    "REACTIONS",
    "MODELED",
];

/// Whether point `i` of `c3d` is a model output listed in POINT:ANGLES,
/// POINT:FORCES, ... (labels compared without prefix).
pub fn is_model_output(c3d: &C3d, i: usize) -> bool {
    let label = c3d.normalised_label(i);
    OUTPUT_GROUPS.iter().any(|g| {
        c3d.parameters.get("POINT", g).is_some_and(|p| {
            p.as_strings()
                .iter()
                .any(|s| crate::c3d::normalise_label(s.trim()) == label)
        })
    })
}

/// The number of marker trajectories of `c3d` (its points that are not
/// model outputs), without decoding them.
pub fn marker_count(c3d: &C3d) -> usize {
    (0..c3d.points.count)
        .filter(|&i| !is_model_output(c3d, i))
        .count()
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
