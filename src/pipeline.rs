//! `poulaine pipeline`: every stage on a folder of captures (by default
//! the embedded `fixtures/walks-gapped`), and `report.md`, the page a lab
//! reads: the database built (gaps filled in memory), the leave-one-out
//! validation, syntheses of the paper's subject 3 and of an
//! Australopithecus-like skeleton in a bent-hip bent-knee and an upright
//! posture, a small sweep, and every figure.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::synth::interpolate::{Hypotheses, Method, Posture};
use crate::synth::{Pace, Request, species::Species};

/// The syntheses the pipeline runs: name, species, femur, tibia, step
/// length, step width, hip and knee angles at P3.
const SYNTHESES: [(&str, &str, [f64; 6]); 3] = [
    (
        "subject3",
        "human",
        [479.0, 458.0, 477.0, 105.0, 22.2, -45.5],
    ),
    (
        "australopithecus-bent",
        "hominin",
        [280.0, 240.0, 330.0, 90.0, 30.0, -40.0],
    ),
    (
        "australopithecus-upright",
        "hominin",
        [280.0, 240.0, 330.0, 90.0, 10.0, -8.0],
    ),
];

/// Runs the pipeline on `inputs` (files or folders of C3D) into `out`,
/// calling `stage` with the name of each stage as it starts; returns the
/// report's path.
pub fn run(inputs: &[PathBuf], out: &Path, stage: &dyn Fn(&str)) -> anyhow::Result<PathBuf> {
    std::fs::create_dir_all(out)?;
    let t0 = std::time::Instant::now();
    let mut md = String::new();
    let _ = writeln!(md, "# poulaine report\n");
    let _ = writeln!(
        md,
        "Captures: {}. Every figure is in this folder; every table is Parquet under `db/` (`poulaine db export`).\n",
        inputs
            .iter()
            .map(|p| format!("`{}`", p.display()))
            .collect::<Vec<_>>()
            .join(", ")
    );

    stage("database: fill, extract, fit, commit");
    let db_path = out.join("db");
    let set = crate::markerset::MarkerSet::load("plug-in-gait").map_err(anyhow::Error::msg)?;
    let b = crate::db::build::build(
        &db_path,
        inputs,
        &set,
        &crate::fill::cascade::FillOptions::default(),
        &crate::gait::extract::ExtractOptions::default(),
        "poulaine pipeline",
        serde_json::json!({"pipeline": true}),
        crate::parallel::threads(),
        &|| {},
    )?;
    let db = crate::db::Db::at(&db_path);
    let show = crate::db::show(&db, None)?;
    let _ = writeln!(md, "## The database\n");
    let _ = writeln!(
        md,
        "{} captures read, {} gaps filled and {} left, {} walks modelled (version v{:04}).\n\n```text\n{}```\n",
        b.captures,
        b.gaps_filled,
        b.gaps_left,
        show["fit"]["walks"],
        show["version"].as_u64().unwrap_or(0),
        crate::db::render_show(&show)
    );

    stage("figures of the database");
    crate::plot::profile::draw_profile(&db, None, &out.join("profile.svg"))?;
    let walks = crate::synth::interpolate::load_walks(&db, None)?;
    if let Some(w) = walks.first() {
        crate::plot::fit::draw_fit(&db, None, &w.walk, &out.join("fit.svg"))?;
    }
    let _ = writeln!(
        md,
        "Speed profile (the paper's Figure 5) and a walk against its Coons model (Figure 7):\n\n![profile](profile.svg)\n![fit](fit.svg)\n"
    );

    stage("leave-one-out validation");
    let v = crate::validate::validate(
        &db,
        &[Method::Nearest, Method::Knn(4)],
        &crate::validate::ValidateOptions {
            leave_subject_out: false,
            angles: true,
            limit: None,
            keep_walk: false,
        },
        crate::parallel::threads(),
        &|| {},
    )?;
    std::fs::write(
        out.join("validation.json"),
        serde_json::to_string_pretty(&v)?,
    )?;
    let _ = writeln!(
        md,
        "## Validation: each walk left out of the database and synthesised back\n\n```text\n{}```\n",
        crate::validate::render(&v)
    );

    stage("syntheses");
    let prepared = crate::synth::prepare(&db)?;
    let human = Species::load("human").map_err(anyhow::Error::msg)?;
    let hominin = Species::load("hominin-template").map_err(anyhow::Error::msg)?;
    let _ = writeln!(
        md,
        "## Syntheses\n\n| walk | femur / tibia (mm) | step length / width (mm) | hip / knee at P3 (deg) | ankle error max (mm) | limits | C1 (rad/s³) | C2 (rad) | C3 (J/kg/s) | warnings |\n|---|---|---|---|---|---|---|---|---|---|"
    );
    let mut figures = String::new();
    for (name, species, [femur, tibia, step, width, hip, knee]) in SYNTHESES {
        let request = Request {
            species: if species == "human" {
                human.clone()
            } else {
                hominin.clone()
            },
            hypotheses: Hypotheses {
                femur_mm: femur,
                tibia_mm: tibia,
                step_length_mm: step,
                step_width_mm: width,
                posture: Posture::Angles {
                    hip_deg: hip,
                    knee_deg: knee,
                },
            },
            hip_width_mm: None,
            pace: Pace::FromDatabase,
            method: Method::Nearest,
            cycles: 1,
            rate: 100.0,
        };
        let dir = out.join("synth").join(name);
        let m = crate::synth::synthesise(&db, &request, &dir)?;
        let f = |k: &str| m[k].as_f64().unwrap_or(f64::NAN);
        let _ = writeln!(
            md,
            "| {name} | {femur} / {tibia} | {step} / {width} | {hip} / {knee} | {:.1e} | {} | {:.0} | {:.4} | {:.3} | {} |",
            f("ankle_error_max_mm"),
            if m["limits_respected"] == true {
                "respected"
            } else {
                "exceeded"
            },
            f("c1"),
            f("c2"),
            f("c3"),
            m["warnings"].as_array().map_or(0, Vec::len)
        );
        let _ = writeln!(
            figures,
            "### {name}\n\n![angles](synth/{name}/angles.svg)\n![norms](synth/{name}/norms.svg)\n"
        );
    }
    let _ = writeln!(
        md,
        "\nJoint angles (Figure 10) and against the normative ranges (Figure 11):\n\n{figures}"
    );

    stage("sweep");
    let base = Request {
        species: human,
        hypotheses: Hypotheses {
            femur_mm: 479.0,
            tibia_mm: 458.0,
            step_length_mm: 600.0,
            step_width_mm: 80.0,
            posture: Posture::Angles {
                hip_deg: 22.2,
                knee_deg: -45.5,
            },
        },
        hip_width_mm: None,
        pace: Pace::FromDatabase,
        method: Method::Nearest,
        cycles: 1,
        rate: 100.0,
    };
    let (lengths, widths) = (vec![600.0, 800.0, 1000.0, 1200.0], vec![60.0, 110.0, 160.0]);
    let rows = crate::synth::sweep::sweep(
        &prepared,
        &base,
        &lengths,
        &widths,
        crate::parallel::threads(),
        &|| {},
    );
    crate::synth::sweep::write_sweep(&out.join("sweep"), &rows, &lengths, &widths)
        .map_err(anyhow::Error::msg)?;
    let _ = writeln!(
        md,
        "## Sweep (subject 3's skeleton and posture)\n\n{} hypotheses, {} reachable; `sweep/sweep.parquet`.\n\n![C3](sweep/sweep_c3.svg)\n![C1](sweep/sweep_c1.svg)\n",
        rows.len(),
        rows.iter().filter(|r| r.reachable).count()
    );
    let _ = writeln!(
        md,
        "---\nMade by poulaine {} in {:.1} s.",
        env!("CARGO_PKG_VERSION"),
        t0.elapsed().as_secs_f64()
    );
    let report = out.join("report.md");
    crate::atomic::write_atomic(&report, md.as_bytes())?;
    Ok(report)
}
