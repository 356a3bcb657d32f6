//! What the commands share: writing to stdout, the value parsers of their
//! options, finding the captures among the inputs, and reporting the
//! captures that failed.

use std::path::{Path, PathBuf};

/// Writes to stdout; a closed pipe (`poulaine inspect F | head`) ends the
/// program quietly instead of panicking as `print!` does.
pub fn emit_str(text: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("poulaine: cannot write to stdout: {e}");
        std::process::exit(2);
    }
}

/// `print!` through [`emit_str`]: every command's stdout goes this way, so
/// a closed pipe ends any of them quietly.
macro_rules! emit {
    ($($arg:tt)*) => { $crate::cli::common::emit_str(&format!($($arg)*)) };
}
pub(crate) use emit;

/// `println!` through [`emit_str`] (see [`emit!`]).
macro_rules! emitln {
    ($($arg:tt)*) => { $crate::cli::common::emit_str(&format!("{}\n", format!($($arg)*))) };
}
pub(crate) use emitln;

/// A finite number (clap's `f64` takes `nan` and `inf`, which no option
/// means).
pub fn finite(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(format!("{text:?} is not a finite number")),
        Err(_) => Err(format!("{text:?} is not a number")),
    }
}

/// A finite number within `range`, `what` naming its unit in the error.
pub fn within(text: &str, range: std::ops::RangeInclusive<f64>, what: &str) -> Result<f64, String> {
    let v = finite(text)?;
    if range.contains(&v) {
        Ok(v)
    } else {
        Err(format!(
            "{v:?} is outside {} to {} {what}",
            range.start(),
            range.end()
        ))
    }
}

/// A turn's largest angle, degrees.
pub fn turn_degrees(text: &str) -> Result<f64, String> {
    within(text, 0.0..=180.0, "degrees")
}

/// Measurement noise, mm.
pub fn noise_mm(text: &str) -> Result<f64, String> {
    within(text, 0.0..=100.0, "mm")
}

/// A capture's frame rate, Hz.
pub fn rate_hz(text: &str) -> Result<f64, String> {
    within(text, 1.0..=10_000.0, "Hz")
}

/// The longest gap filled, s (0: none).
pub fn gap_seconds(text: &str) -> Result<f64, String> {
    within(text, 0.0..=3_600.0, "s")
}

/// A benchmark's minimum time per file, s.
pub fn bench_seconds(text: &str) -> Result<f64, String> {
    let v = within(text, 0.0..=3_600.0, "s")?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err("0 s: give a positive time".into())
    }
}

/// Whether `a` and `b` name the same file (existing or not: the
/// folders are compared resolved, so `./x.c3d` and `dir/../x.c3d` match).
pub fn same_file(a: &Path, b: &Path) -> bool {
    let resolve = |p: &Path| {
        p.canonicalize().ok().or_else(|| {
            let parent = match p.parent() {
                Some(d) if !d.as_os_str().is_empty() => d,
                _ => Path::new("."),
            };
            Some(parent.canonicalize().ok()?.join(p.file_name()?))
        })
    };
    match (resolve(a), resolve(b)) {
        (Some(x), Some(y)) => x == y,
        _ => a == b,
    }
}

/// The marker set `--markerset` names (built in, `auto` or a JSON file),
/// its error prefixed with the option.
pub fn load_markerset(name: &str) -> anyhow::Result<poulaine::markerset::MarkerSet> {
    poulaine::markerset::MarkerSet::load(name).map_err(|e| anyhow::anyhow!("--markerset: {e}"))
}

/// The fill methods `--methods` names (every one without it), in the order
/// given; an unknown name is an error naming the known ones.
pub fn parse_methods(methods: Option<Vec<String>>) -> anyhow::Result<Vec<poulaine::fill::Method>> {
    match methods {
        None => Ok(poulaine::fill::Method::ALL.to_vec()),
        Some(names) => names
            .iter()
            .map(|n| {
                poulaine::fill::Method::parse(n).ok_or_else(|| {
                    anyhow::anyhow!("--methods: unknown method {n:?} (spline, rigid, pattern, pca)")
                })
            })
            .collect(),
    }
}

/// The C3D files among `inputs` (folders searched recursively); none at all
/// is an error, since every command taking captures would do nothing.
pub fn c3d_inputs(inputs: &[PathBuf]) -> anyhow::Result<Vec<PathBuf>> {
    let files = poulaine::capture::expand(inputs, &[])
        .map_err(|e| anyhow::anyhow!("cannot list the inputs: {e}"))?;
    anyhow::ensure!(!files.is_empty(), "no .c3d file in the inputs");
    Ok(files)
}

/// The captures that could be read among `parts` (one per file of
/// `files`, in order) and why each other one could not; with failures and
/// without `keep_going`, the error naming every one of them.
pub fn split_failures<T, E: std::fmt::Display>(
    parts: Vec<Result<T, E>>,
    files: &[PathBuf],
    keep_going: bool,
    verb: &'static str,
) -> anyhow::Result<(Vec<T>, Vec<String>)> {
    let mut good = Vec::new();
    let mut failed = Vec::new();
    for part in parts {
        match part {
            Ok(t) => good.push(t),
            Err(e) => failed.push(e.to_string()),
        }
    }
    if !failed.is_empty() && (!keep_going || good.is_empty()) {
        let list: Vec<&str> = failed.iter().map(String::as_str).collect();
        let words = poulaine::capture::RunWords {
            verb,
            kept: "written",
            keeps: "writes",
        };
        anyhow::bail!(
            "{}",
            poulaine::capture::failed_captures_message(&list, files.len(), words, keep_going)
        );
    }
    for why in &failed {
        eprintln!("poulaine: {why}");
    }
    Ok((good, failed))
}

/// After a `--keep-going` run whose other captures' output is `place`:
/// the error saying how many of `files` could not be `verb`.
pub fn kept_going(failed: usize, files: &[PathBuf], verb: &str, place: &str) -> anyhow::Result<()> {
    anyhow::ensure!(
        failed == 0,
        "{}",
        poulaine::capture::kept_going_message(failed, files.len(), verb, place)
    );
    Ok(())
}
