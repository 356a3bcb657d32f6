//! Synthesis of a walk for a new skeleton (DESIGN.md, "synth"): the
//! 11-DOF chain and its inverse kinematics with null-space secondary
//! tasks (`ik/`). Interpolation from the database, timing by the speed
//! profile and the metrics follow (issue 7).

pub mod centres;
pub mod ik;
pub mod interpolate;
pub mod metrics;
pub mod norms;
pub mod output;
pub mod prior;
pub mod report;
pub mod species;
pub mod sweep;
pub mod timing;
pub mod walk;

use std::path::Path;

use interpolate::{Hypotheses, Method};

/// How the cycle's duration is set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Pace {
    /// Steps per minute (a cycle is two steps).
    Cadence(f64),
    /// Walking speed, m/s (a cycle covers two step lengths).
    Speed(f64),
    /// The interpolated walks' own duration.
    FromDatabase,
}

/// A synthesis request: the skeleton, the hypotheses, the pace.
#[derive(Clone, Debug)]
pub struct Request {
    /// Limits, rest posture, weights, mass, normative ranges.
    pub species: species::Species,
    /// The hypotheses (skeleton lengths included).
    pub hypotheses: Hypotheses,
    /// Distance between the hip joint centres, mm (None: 19 % of femur +
    /// tibia, an adult's proportion).
    pub hip_width_mm: Option<f64>,
    /// The pace.
    pub pace: Pace,
    /// Interpolation method.
    pub method: Method,
    /// How the poulaine is timed.
    pub timing: timing::Timing,
    /// Where f3's rest posture comes from.
    pub prior: prior::Prior,
    /// Cycles to write.
    pub cycles: usize,
    /// Frame rate, Hz.
    pub rate: f64,
}

impl Request {
    /// Whether the request is one a walk can answer, before any work: the
    /// hypotheses ([`Hypotheses::check`]), a positive finite pace and hip
    /// width, 1 to 100 cycles. A sweep checks its grid's corners so,
    /// refusing as `synth` does instead of writing rows of failures.
    pub fn check(&self) -> Result<(), SynthError> {
        self.hypotheses.check()?;
        match self.pace {
            Pace::Cadence(c) if !(c.is_finite() && c > 0.0) => {
                return Err(SynthError::Request(format!(
                    "the cadence must be a positive number of steps per minute, not {c:?}"
                )));
            }
            Pace::Speed(v) if !(v.is_finite() && v > 0.0) => {
                return Err(SynthError::Request(format!(
                    "the speed must be a positive number of m/s, not {v:?}"
                )));
            }
            _ => {}
        }
        if let Some(w) = self.hip_width_mm
            && !(w.is_finite() && w > 0.0 && w <= 2000.0)
        {
            return Err(SynthError::Request(format!(
                "the hip width must be a positive number of mm up to 2,000, not {w:?}"
            )));
        }
        if !(1..=100).contains(&self.cycles) {
            return Err(SynthError::Request(format!(
                "the cycles must be 1 to 100, not {}",
                self.cycles
            )));
        }
        Ok(())
    }

    /// The paper's subject 3 (Table 1: femur 479 mm, tibia 458 mm, hip
    /// and knee 22.2° and −45.5° at P3) with `species`, a step of
    /// `step_length_mm` × `step_width_mm`: one cycle at 100 Hz, the
    /// database's pace, the nearest walk per axis. The pipeline's sweep and
    /// `bench sweep` vary its step.
    pub fn paper_subject3(
        species: species::Species,
        step_length_mm: f64,
        step_width_mm: f64,
    ) -> Request {
        Request {
            species,
            hypotheses: Hypotheses {
                femur_mm: 479.0,
                tibia_mm: 458.0,
                step_length_mm,
                step_width_mm,
                posture: interpolate::Posture::Angles {
                    hip_deg: 22.2,
                    knee_deg: -45.5,
                },
            },
            hip_width_mm: None,
            pace: Pace::FromDatabase,
            method: Method::Nearest,
            timing: timing::Timing::Paper,
            prior: prior::Prior::Rest,
            cycles: 1,
            rate: 100.0,
        }
    }
}

/// Why a synthesis failed.
#[derive(Debug, thiserror::Error)]
pub enum SynthError {
    /// Reading the database.
    #[error(transparent)]
    Db(#[from] crate::db::DbError),
    /// Interpolating.
    #[error(transparent)]
    Interpolate(#[from] interpolate::InterpolateError),
    /// Writing the outputs.
    #[error(transparent)]
    Output(#[from] output::OutputError),
    /// A request that cannot be met.
    #[error("{0}")]
    Request(String),
}

/// What every synthesis from one database version shares: its walks and
/// its speed profile, read once.
#[derive(Clone, Debug)]
pub struct Prepared {
    /// The walks to interpolate from.
    pub walks: Vec<interpolate::StoredWalk>,
    /// The whole-cycle speed profile's Chebyshev coefficients.
    pub coefficients: Vec<f64>,
    /// The walks' measured joint angles over their cycles, for the
    /// posture prior (walks without them are not here; empty when
    /// prepared without them, [`prepare_with`]).
    pub angle_curves: std::collections::HashMap<String, prior::AngleCurve>,
    /// The version read.
    pub version: u32,
    /// The database's folder, for the record.
    pub database: String,
}

/// Reads what syntheses from `db`'s current version need, the walks'
/// joint angles for the posture prior included.
pub fn prepare(db: &crate::db::Db) -> Result<Prepared, SynthError> {
    prepare_with(db, true)
}

/// [`prepare`], reading the walks' joint angles (the `poulaines` table,
/// the database's largest) only when `angles`: syntheses with the
/// constant rest posture have no use for them.
pub fn prepare_with(db: &crate::db::Db, angles: bool) -> Result<Prepared, SynthError> {
    let walks = interpolate::load_walks(db, None)?;
    let m = db.manifest(db.current()?)?;
    let profiles: Vec<crate::tables::rows::SpeedProfileRow> = crate::db::read_rows(db, &m)?;
    let coefficients = profiles
        .into_iter()
        .find(|p| p.profile == "cycle")
        .ok_or_else(|| SynthError::Request("the database has no speed profile (no walks)".into()))?
        .coefficients;
    let angle_curves = if angles {
        prior::load_angle_curves(db, Some(m.version), &walks)?
    } else {
        std::collections::HashMap::new()
    };
    Ok(Prepared {
        walks,
        angle_curves,
        coefficients,
        version: m.version,
        database: db.root.display().to_string(),
    })
}

/// A synthesised walk and its criteria.
#[derive(Clone, Debug)]
pub struct Synthesis {
    /// The chain it was solved on.
    pub model: ik::Model,
    /// The walk.
    pub walk: walk::Walk,
    /// What it measured and stood on (`metrics.json`).
    pub report: report::Report,
    /// Walking speed, mm/s.
    pub speed_mm_s: f64,
    /// The smallest distance of any DOF to its limits over the walk, deg
    /// (negative: beyond a limit).
    pub limit_margin_deg: f64,
    /// Whether the ankle paths are within the legs' reach and followed.
    pub reachable: bool,
}

/// Synthesises the walk of `request` from the database `db` and writes
/// its outputs into `out` (tables, `motion.c3d`, `motion.mot`,
/// `metrics.json`; the figures are the caller's, from the walk returned).
pub fn synthesise(
    db: &crate::db::Db,
    request: &Request,
    out: &Path,
) -> Result<Synthesis, SynthError> {
    let p = prepare_with(db, request.prior == prior::Prior::Database)?;
    let s = synthesise_prepared(&p, request)?;
    output::write_all(out, &s.model, &s.walk, s.speed_mm_s, &s.report)?;
    Ok(s)
}

/// Synthesises the walk of `request` from `p` (no file written).
pub fn synthesise_prepared(p: &Prepared, request: &Request) -> Result<Synthesis, SynthError> {
    synthesise_from(p, request, None)
}

/// As [`synthesise_prepared`], the inverse kinematics starting from the
/// pose `start` instead of the rest posture: a sweep continues each
/// hypothesis from its neighbour's first frame, so the warm-up starts
/// near the steady state it converges to anyway.
pub fn synthesise_from(
    p: &Prepared,
    request: &Request,
    start: Option<&ik::Q>,
) -> Result<Synthesis, SynthError> {
    request.check()?;
    if let Method::Knn(k) = request.method
        && k > p.walks.len()
    {
        return Err(SynthError::Request(format!(
            "--k {k} asks for more neighbours than the database has walks ({})",
            p.walks.len()
        )));
    }
    let h = &request.hypotheses;
    let interp = interpolate::interpolate(&p.walks, h, request.method)?;
    let coefficients = &p.coefficients;
    // The paper's step length is the foot's travel over one cycle (§2.2,
    // "la distance au sol effectuée par un pied en un cycle"), as the
    // database stores it: the stride itself, not half of it.
    let stride_mm = h.step_length_mm;
    let duration = match request.pace {
        Pace::Cadence(c) => 120.0 / c,
        Pace::Speed(v) => stride_mm / 1000.0 / v,
        Pace::FromDatabase => interp.duration_s,
    };
    if !(duration.is_finite() && (0.2..=10.0).contains(&duration)) {
        return Err(SynthError::Request(format!(
            "a cycle of {} s is not a walk (0.2 to 10 s)",
            if (1e-3..1e4).contains(&duration) {
                format!("{duration:.2}")
            } else {
                format!("{duration:.3e}")
            }
        )));
    }
    let frames = ((duration * request.rate).round() as usize).max(20);
    let rate = frames as f64 / duration;
    let hip_width = request
        .hip_width_mm
        .unwrap_or(0.19 * (h.femur_mm + h.tibia_mm));
    let model = request.species.model(h.femur_mm, h.tibia_mm, hip_width);
    let cycles = request.cycles.max(1);
    let plan = match request.timing {
        timing::Timing::Paper => timing::TimingPlan::Cycle(coefficients.clone()),
        timing::Timing::Segments => {
            let pool: Vec<&interpolate::StoredWalk> = p.walks.iter().collect();
            timing::TimingPlan::Segments(
                timing::predict_segment_timing(&pool, h, stride_mm / 1000.0 / duration, &interp.model)
                    .ok_or_else(|| {
                        SynthError::Request(
                            "no walk of the database has a speed and a step length to time the synthesis by (--timing paper uses the mean profile)".into(),
                        )
                    })?,
            )
        }
    };
    let targets = walk::ankle_targets(&interp.model, &plan, frames, cycles);
    let o = ik::solve::SolveOptions {
        alpha: request.species.alpha,
        ..ik::solve::SolveOptions::default()
    };
    let mut warnings = interp.warnings.clone();
    let path = match request.prior {
        prior::Prior::Database => {
            let pool: Vec<&interpolate::StoredWalk> = p.walks.iter().collect();
            let curve = prior::predict_prior(&pool, &p.angle_curves, h, &interp, request.method);
            if curve.is_none() {
                warnings.push(
                    "--prior database: no walk the synthesis draws on has its joint angles stored (a database built before they were, or captures without a lateral knee marker); the species' constant rest posture was used".into(),
                );
            }
            curve.map(|c| prior::rest_path(&c, &model, frames))
        }
        prior::Prior::Rest => None,
    };
    // The prior's own weight for f3 (the species file's alpha_prior).
    let o = match (&path, request.species.alpha_prior) {
        (Some(_), Some(a)) => ik::solve::SolveOptions {
            alpha: [o.alpha[0], o.alpha[1], a],
            ..o
        },
        _ => o,
    };
    let w = walk::solve_walk(&model, &targets, frames, rate, &o, start, path.as_deref());
    let error_max = w.reports.iter().map(|r| r.error_mm).fold(0.0, f64::max);
    // Reach: a target farther from its hip than the leg is long.
    let leg = h.femur_mm + h.tibia_mm;
    let mut d = ik::Data::default();
    let far = targets
        .iter()
        .zip(&w.angles)
        .map(|(t, q)| {
            ik::forward_kinematics(&model, &mut d, q);
            (0..2)
                .map(|s| {
                    let hip = d.hips[s];
                    let v = nalgebra::Vector3::new(t[3 * s], t[3 * s + 1], t[3 * s + 2]) - hip;
                    v.norm() - leg
                })
                .fold(f64::NEG_INFINITY, f64::max)
        })
        .fold(f64::NEG_INFINITY, f64::max);
    if far > 0.0 {
        warnings.push(format!(
            "the ankle paths reach {far:.1} mm beyond the leg's length: this skeleton cannot follow them"
        ));
    }
    if error_max > 0.01 {
        warnings.push(format!(
            "the ankles miss their targets by up to {error_max:.3} mm"
        ));
    }
    let limits = w.angles.iter().all(|q| ik::tasks::within_limits(&model, q));
    let cycle = &w.angles[..=frames];
    let mt = metrics::metrics(&model, cycle, rate);
    let norms = request.species.against_norms(cycle);
    let strike = walk::foot_strike_frame(&w);
    let curves = request
        .species
        .normative_curves
        .as_ref()
        .map(|c| (c, c.check_walk(cycle, strike)));
    let outside: Vec<&str> = norms
        .iter()
        .filter(|n| !n.3)
        .map(|n| n.0.as_str())
        .collect();
    if !outside.is_empty() {
        warnings.push(format!(
            "outside the normative ranges of {}: {}",
            request.species.name,
            outside.join(", ")
        ));
    }
    let posture = match h.posture {
        interpolate::Posture::Angles { hip_deg, knee_deg } => {
            report::PostureReport::Angles { hip_deg, knee_deg }
        }
        interpolate::Posture::Distance(distance_mm) => {
            report::PostureReport::Distance { distance_mm }
        }
    };
    let [x, y, z] = interp.sources.clone();
    let report = report::Report {
        c1: mt.c1,
        c1_rms_per_dof: mt.c1_rms_per_dof.iter().cloned().collect(),
        c2: mt.c2,
        c3: mt.c3,
        c3_willems: mt.c3_willems,
        ankle_error_max_mm: error_max,
        limits_respected: limits,
        frames: w.angles.len(),
        frames_per_cycle: frames,
        cycles,
        rate_hz: rate,
        cycle_s: duration,
        solve_ms: w.solve_ms,
        warm_up_cycles: w.warm_up_cycles,
        warnings,
        species: request.species.name.clone(),
        normative_curves: curves.as_ref().map(|(c, checks)| report::CurvesReport {
            source: c.source.clone(),
            band_sd: c.band_sd,
            foot_strike_frame: strike,
            dof: checks
                .iter()
                .map(|k| {
                    (
                        k.dof.clone(),
                        report::CurveReport {
                            inside_fraction: k.inside_fraction,
                            rms_outside_deg: k.rms_outside_deg,
                            max_outside_deg: k.max_outside_deg,
                        },
                    )
                })
                .collect(),
        }),
        normative: report::RangesReport {
            source: request.species.normative_source.clone(),
            dof: norms
                .iter()
                .map(|(n, got, band, inside)| {
                    (
                        n.clone(),
                        report::RangeReport {
                            range_deg: *got,
                            normative_deg: *band,
                            inside: *inside,
                        },
                    )
                })
                .collect(),
        },
        hypotheses: report::HypothesesReport {
            femur_mm: h.femur_mm,
            tibia_mm: h.tibia_mm,
            hip_width_mm: hip_width,
            step_length_mm: h.step_length_mm,
            step_width_mm: h.step_width_mm,
            posture,
        },
        sources: report::SourcesReport { x, y, z },
        method: request.method.name(),
        timing: request.timing.name().to_string(),
        prior: if path.is_some() {
            prior::Prior::Database
        } else {
            prior::Prior::Rest
        }
        .name()
        .to_string(),
        database: p.database.clone(),
        database_version: p.version,
        criteria: report::CRITERIA,
    };
    let limit_margin_deg = w
        .angles
        .iter()
        .flat_map(|q| (0..ik::DOF).map(move |k| (q[k] - model.lower[k]).min(model.upper[k] - q[k])))
        .fold(f64::INFINITY, f64::min)
        .to_degrees();
    Ok(Synthesis {
        speed_mm_s: stride_mm / duration,
        limit_margin_deg,
        reachable: far <= 0.0 && error_max <= 0.01,
        report,
        walk: w,
        model,
    })
}
