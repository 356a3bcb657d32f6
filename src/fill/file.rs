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
    let report = fill_capture(&mut c, &input.display().to_string(), o, with_self_test, set);
    let storage = c.storage;
    c3d::write_file(&c, output, storage)?;
    Ok(report)
}

/// Fills the decoded capture `c` in place (named `name` in the report)
/// and returns the report: what [`fill_file`] does between reading and
/// writing, for callers that hold the capture already (`db build`, the
/// pipeline).
pub fn fill_capture(
    c: &mut c3d::C3d,
    name: &str,
    o: &FillOptions,
    with_self_test: bool,
    set: Option<&super::markerset::MarkerSet>,
) -> FillReport {
    // The reader refuses a frame rate that is not a positive number.
    let mut t = markers::trajectories(c);
    let lacking = set.map(|s| (s.name.clone(), t.apply_marker_set(s)));
    let m = t.markers();
    let fills = fill(&m, o);
    let mut report = build(name, &t, c.first_frame, o.max_gap_s, &o.methods, &fills);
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
    apply(c, &t, &fills);
    report
}

/// Why a folder cannot be filled: each variant names the folder.
///
/// The cause is part of the message and not a
/// [`std::error::Error::source`], so that it shows once whether the error
/// is printed alone or as a chain.
#[derive(Debug, thiserror::Error)]
pub enum FolderError {
    /// The output folder is the input folder.
    #[error(
        "{}: the output folder is the input folder; the captures would be replaced by their filled copies",
        output.display()
    )]
    SameFolder {
        /// The output folder.
        output: PathBuf,
    },
    /// The input folder could not be listed.
    #[error("{}: cannot list the folder: {io}", input.display())]
    List {
        /// The input folder.
        input: PathBuf,
        /// The listing's error.
        io: std::io::Error,
    },
    /// No capture in the input folder.
    #[error("{}: no .c3d file in this folder or below it", input.display())]
    NoCaptures {
        /// The input folder.
        input: PathBuf,
    },
}

/// A folder to fill: its captures, found below it recursively, and where
/// each one's filled copy and report go (the same path below the output
/// and report folders), as a lab's Project/Subject/Session tree expects.
#[derive(Clone, Debug)]
pub struct FolderJob {
    /// The input folder.
    pub input: PathBuf,
    /// The output folder.
    pub output: PathBuf,
    /// The captures, relative to both folders.
    pub files: Vec<PathBuf>,
}

impl FolderJob {
    /// Lists the captures below `input` for filling into `output`; an
    /// output (or `report`) folder inside the input is not searched, so a
    /// second run does not fill the first one's copies. Refuses an output
    /// folder that is the input itself (the captures would be replaced) and
    /// a folder without captures.
    pub fn new(input: &Path, output: &Path, report: Option<&Path>) -> Result<Self, FolderError> {
        let same = |a: &Path, b: &Path| matches!((a.canonicalize(), b.canonicalize()), (Ok(a), Ok(b)) if a == b);
        if same(input, output) {
            return Err(FolderError::SameFolder {
                output: output.to_path_buf(),
            });
        }
        let mut exclude = vec![output];
        exclude.extend(report);
        let files = crate::capture::c3d_below(input, &exclude).map_err(|io| FolderError::List {
            input: input.to_path_buf(),
            io,
        })?;
        if files.is_empty() {
            return Err(FolderError::NoCaptures {
                input: input.to_path_buf(),
            });
        }
        Ok(FolderJob {
            input: input.to_path_buf(),
            output: output.to_path_buf(),
            files,
        })
    }

    /// Where the report of `file` (one of [`FolderJob::files`]) goes below
    /// the report folder `dir`: its path with the extension `.json`.
    pub fn report_path(dir: &Path, file: &Path) -> PathBuf {
        dir.join(file.with_extension("json"))
    }
}

/// Fills every capture of `job` on `threads` threads, calling `progress`
/// after each file (with its input path); one result per file, in the
/// job's order. The output's subfolders are created as needed; a folder
/// that cannot be is its file's error, naming it with the cause in the
/// message (not also as its source, which would print it twice).
pub fn fill_folder(
    job: &FolderJob,
    o: &FillOptions,
    with_self_test: bool,
    set: Option<&super::markerset::MarkerSet>,
    threads: usize,
    progress: &(dyn Fn(&Path) + Sync),
) -> Vec<c3d::Result<FillReport>> {
    crate::parallel::map(
        &job.files,
        threads,
        &|rel: &PathBuf| {
            let input = job.input.join(rel);
            let output = job.output.join(rel);
            let r = match output.parent().map(std::fs::create_dir_all) {
                Some(Err(e)) => Err(c3d::Error::in_section(
                    c3d::Section::File,
                    format!("cannot create its folder: {e}"),
                )
                .with_path(&output)),
                _ => fill_file(&input, &output, o, with_self_test, set),
            };
            progress(&input);
            r
        },
        &|| {},
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_folder_that_cannot_be_filled_is_named_with_its_cause_once() {
        let dir = std::env::temp_dir().join(format!("poulaine-fill-folder-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let missing = dir.join("missing");
        let os = std::fs::read_dir(&missing).unwrap_err().to_string();
        let e = FolderJob::new(&missing, &dir.join("out"), None).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!("{}: cannot list the folder: {os}", missing.display())
        );
        assert!(std::error::Error::source(&e).is_none());
        let e = FolderJob::new(&dir, &dir.join("out"), None).unwrap_err();
        assert!(
            matches!(&e, FolderError::NoCaptures { input } if *input == dir),
            "{e:?}"
        );
        let e = FolderJob::new(&dir, &dir, None).unwrap_err();
        assert!(
            e.to_string().starts_with(&format!(
                "{}: the output folder is the input folder",
                dir.display()
            )),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}
