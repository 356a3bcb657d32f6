//! `poulaine convert`: a C3D file read and written back as standard Intel
//! C3D, for software that reads no other processor's files.

use std::path::PathBuf;

use poulaine::c3d::{self, Storage};

/// The arguments of `convert`.
#[derive(clap::Args)]
pub struct Args {
    /// The C3D file to read.
    input: PathBuf,
    /// Where to write (appears whole or not at all).
    output: PathBuf,
    /// Storage of the output file (default: that of the input).
    #[arg(long, value_enum)]
    storage: Option<Storage>,
}

/// Reads `input`, prints its warnings on stderr and writes `output` in the
/// storage asked for, the input's by default.
pub fn run(args: Args) -> anyhow::Result<()> {
    let Args {
        input,
        output,
        storage,
    } = args;
    let c = c3d::read_file(&input)?;
    for w in &c.warnings {
        eprintln!("warning: {}: {w}", input.display());
    }
    let storage = storage.unwrap_or(c.storage);
    c3d::write_file(&c, &output, storage)?;
    Ok(())
}
