//! `poulaine fill` on files and folders: read, fill, write the C3D whole
//! or not at all, report.

use std::path::{Path, PathBuf};

use super::cascade::{FillOptions, fill};
use super::report::{FillReport, build};
use super::self_test::{LENGTHS_S, self_test};
use super::{apply, markers};
use crate::c3d;

/// Fills `input` into `output` (written atomically) and returns the report.
/// With `with_self_test`, the report carries the self-test table; with a
/// marker set, rigid donors come from the marker's segment and the set's
/// labels the file lacks are a warning.
pub fn fill_file(
    input: &Path,
    output: &Path,
    o: &FillOptions,
    with_self_test: bool,
    set: Option<&super::markerset::MarkerSet>,
) -> c3d::Result<FillReport> {
    let mut c = c3d::read_file(input)?;
    // The reader refuses a frame rate that is not a positive number.
    let mut t = markers::trajectories(&c);
    let lacking = set.map(|s| (s.name.clone(), t.apply_marker_set(s)));
    let m = t.markers();
    let fills = fill(&m, o);
    let mut report = build(
        &input.display().to_string(),
        &t,
        c.first_frame,
        o.max_gap_s,
        &o.methods,
        &fills,
    );
    report.skipped_points = (0..c.points.count)
        .filter(|i| !t.points.contains(i))
        .map(|i| c.normalised_label(i).to_string())
        .collect();
    report
        .warnings
        .extend(c.warnings.iter().map(|w| w.to_string()));
    if let Some((name, lacking)) = lacking
        && !lacking.is_empty()
    {
        report.warnings.push(format!(
            "marker set {name}: {} of its labels are not in the file: {}",
            lacking.len(),
            lacking.join(", ")
        ));
    }
    if with_self_test {
        report.self_test = Some(self_test(&m, &LENGTHS_S, &o.methods, 20));
    }
    apply(&mut c, &t, &fills);
    let storage = c.storage;
    c3d::write_file(&c, output, storage)?;
    Ok(report)
}

/// The C3D files directly in `dir` (any case of the extension), sorted.
pub fn c3d_files(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && p.extension().is_some_and(|e| e.eq_ignore_ascii_case("c3d")))
        .collect();
    v.sort();
    Ok(v)
}

/// Fills every C3D of `dir` into `out_dir` (same names) on `threads`
/// threads, calling `progress` after each file; one result per file, in
/// the folder's order.
pub fn fill_folder(
    files: &[PathBuf],
    out_dir: &Path,
    o: &FillOptions,
    with_self_test: bool,
    set: Option<&super::markerset::MarkerSet>,
    threads: usize,
    progress: &(dyn Fn(&Path) + Sync),
) -> Vec<c3d::Result<FillReport>> {
    crate::parallel::map(
        files,
        threads,
        &|input: &PathBuf| {
            let name = input.file_name().unwrap_or_default();
            let r = fill_file(input, &out_dir.join(name), o, with_self_test, set);
            progress(input);
            r
        },
        &|| {},
    )
}
