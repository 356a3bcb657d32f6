//! `poulaine synth`: one walk synthesised for a skeleton and locomotor
//! hypotheses, from the database by inverse kinematics.

use std::path::PathBuf;

use super::args::WalkArgs;
use super::common::{emitln, finite};

/// The arguments of `synth`: the synthesis request and the step asked for.
#[derive(clap::Args)]
pub struct Args {
    /// The database, skeleton, posture, pace, method and species.
    #[command(flatten)]
    walk: WalkArgs,
    /// Step length, mm.
    #[arg(long, value_parser = finite)]
    step_length: f64,
    /// Step width, mm.
    #[arg(long, value_parser = finite)]
    step_width: f64,
    /// Cycles to synthesise.
    #[arg(long, default_value_t = 1)]
    cycles: usize,
    /// Output folder.
    #[arg(short = 'o', long = "out")]
    output: PathBuf,
}

/// Synthesises the walk into `-o`, prints its warnings on stderr and one
/// line of its metrics on stdout.
pub fn run(args: Args) -> anyhow::Result<()> {
    let Args {
        walk,
        step_length,
        step_width,
        cycles,
        output,
    } = args;
    let request = walk.request(step_length, step_width, cycles)?;
    let store = poulaine::db::Db::at(&walk.db);
    let s = poulaine::synth::synthesise(&store, &request, &output)?;
    poulaine::plot::angles::draw_synthesis(&output, &s.walk, &request.species)?;
    poulaine::plot::walk::draw_synthesis_walk(&output, &s.model, &s.walk, s.speed_mm_s)?;
    let m = &s.report;
    for w in &m.warnings {
        eprintln!("warning: {w}");
    }
    emitln!(
        "{} frames ({} a cycle at {:.1} Hz) into {}: ankle error max {:.2e} mm, limits respected: {}, C1 {:.3e} rad/s3, C2 {:.4} rad, C3 {:.2} J/kg/s (Willems {:.2}), solved in {:.1} ms",
        m.frames,
        m.frames_per_cycle,
        m.rate_hz,
        output.display(),
        m.ankle_error_max_mm,
        m.limits_respected,
        m.c1,
        m.c2,
        m.c3,
        m.c3_willems,
        m.solve_ms
    );
    Ok(())
}
