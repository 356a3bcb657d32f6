//! `poulaine inspect`: what a C3D file holds, as a readable summary or one
//! JSON object for lab scripts.

use std::path::PathBuf;

use poulaine::{c3d, inspect};

use super::common::{emit, emitln};

/// The arguments of `inspect`.
#[derive(clap::Args)]
pub struct Args {
    /// The C3D file.
    file: PathBuf,
    /// Print one JSON object instead of the readable summary.
    #[arg(long)]
    json: bool,
}

/// Reads the file and prints its summary; a file that cannot be read is
/// the error.
pub fn run(args: Args) -> anyhow::Result<()> {
    let Args { file, json } = args;
    let c = c3d::read_file(&file)?;
    let s = inspect::summarise(&c);
    if json {
        emitln!("{}", serde_json::to_string(&s)?);
    } else {
        emit!("{}", inspect::render_text(&file.display().to_string(), &s));
    }
    Ok(())
}
