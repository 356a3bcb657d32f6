//! `poulaine extract`: from captures to the `cycles` and `poulaines`
//! tables (schemas in `schemas/tables/`).

use std::path::Path;

use super::centres::{HipMethod, joint_centres};
use super::cycles::{Cycle, Skipped};
use super::events::detect_events;
use super::frame::{Vertical, find_vertical};
use super::gait_input;
use super::input::{LIMB_ROLES, PELVIS_ROLES};
use crate::markerset::MarkerSet;
use crate::tables::Table;
use crate::tables::rows::{CycleRow, PoulaineRow};

/// Where the foot events come from.
// The command line's `--events file|auto` (`Default`: the option left out);
// `help = None`: the variants' docs are the library's, and `--help` lists
// the values on one line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum EventSource {
    /// The file's, or detected when it has none.
    #[value(skip)]
    Default,
    /// The file's only.
    #[value(help = None::<&str>)]
    File,
    /// Detected from the kinematics.
    #[value(help = None::<&str>)]
    Auto,
}

/// How `extract` works. The default: Harrington hips, the vertical found,
/// the file's events (detected when it has none), no subject sheet, each
/// cycle's own direction of travel.
#[derive(Clone, Debug)]
pub struct ExtractOptions {
    /// Hip joint centres.
    pub hip: HipMethod,
    /// Forced vertical (None: found from the data).
    pub vertical: Option<Vertical>,
    /// Events.
    pub events: EventSource,
    /// Anthropometry measured by the lab, per subject.
    pub subjects: Option<super::subjects::SubjectSheet>,
    /// Forced direction of travel (a lab direction; None: each cycle's own).
    pub direction: Option<super::V3>,
    /// A treadmill walk: the belt's motion, added back to every marker
    /// ([`super::treadmill`]). None: an overground walk, unless
    /// `detect_treadmill` finds it is not.
    pub treadmill: Option<super::treadmill::Belt>,
    /// Without `treadmill`, take a capture whose pelvis does not travel
    /// while the feet cycle for a treadmill walk, with a note
    /// ([`super::treadmill::looks_like_treadmill`]); false
    /// (`--treadmill none`) forces overground.
    pub detect_treadmill: bool,
    /// Most a cycle's heading may turn, degrees
    /// ([`super::cycles::MAX_TURN_DEG`] by default; `--max-turn`): a
    /// turning cycle is skipped, not stored as a straight walk.
    pub max_turn_deg: f64,
}

impl Default for ExtractOptions {
    fn default() -> ExtractOptions {
        ExtractOptions {
            hip: HipMethod::Harrington,
            vertical: None,
            events: EventSource::Default,
            subjects: None,
            direction: None,
            treadmill: None,
            detect_treadmill: true,
            max_turn_deg: super::cycles::MAX_TURN_DEG,
        }
    }
}

/// Why a capture cannot be extracted.
#[derive(Debug, thiserror::Error)]
pub enum ExtractError {
    /// The file cannot be read.
    #[error(transparent)]
    C3d(#[from] crate::c3d::Error),
    /// Something the analysis needs is missing.
    #[error("{path}: {message}")]
    Capture {
        /// The file.
        path: String,
        /// What is missing.
        message: String,
    },
}

/// Rows of `trials`, `cycles` and `poulaines`, and the warnings (skipped
/// cycles).
#[derive(Clone, Debug, Default)]
pub struct ExtractTables {
    trials: crate::tables::trials::TrialRows,
    cycles: Vec<CycleRow>,
    poulaines: Vec<PoulaineRow>,
    /// Warnings, one line each.
    pub warnings: Vec<String>,
    /// The captures that gave no cycle: trial id, path and why, with what
    /// would fix it ([`why_no_walk`]). Not among the warnings: each caller says
    /// it as it must (extract on stderr, db build in the manifest too).
    pub no_walks: Vec<(String, String, String)>,
    /// Each capture's trial id and the marker set its labels were read by.
    pub markersets: Vec<(String, String)>,
}

/// What [`analyse`] found in a capture.
#[derive(Clone, Debug)]
pub struct Analysis {
    /// The complete gait cycles.
    pub cycles: Vec<Cycle>,
    /// The cycles skipped, and why.
    pub skipped: Vec<Skipped>,
    /// Where the events came from: "file", "auto", or "file+auto" (the
    /// file's completed by detected ones).
    pub events_source: &'static str,
    /// The events the cycles were cut at (the file's, detected ones, or
    /// both).
    pub events: Vec<super::input::FootEvent>,
    /// How joint centres were found when not from the markers alone.
    pub notes: Vec<String>,
}

/// What a capture lacks for its gait cycles to be found.
#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    /// A joint centre cannot be placed (the roles it needs are missing).
    #[error(transparent)]
    Centres(#[from] super::centres::CentreError),
    /// No vertical can be read from the data.
    #[error("cannot find the vertical (no ASIS and ankle markers measured together)")]
    NoVertical,
    /// Events are asked from the file, and it has none.
    #[error("the file has no Foot Strike / Foot Off events (try --events auto)")]
    NoEvents,
}

/// The cycles of a decoded capture `g` (joint centres, vertical, events,
/// cycles), those skipped, and where the events came from; the error says
/// what the capture lacks.
pub fn analyse(g: &super::GaitInput, o: &ExtractOptions) -> Result<Analysis, AnalysisError> {
    let jc = joint_centres(g, o.hip)?;
    let vertical = o
        .vertical
        .or_else(|| find_vertical(g))
        .ok_or(AnalysisError::NoVertical)?;
    let (events, source) = match (o.events, g.events.is_empty()) {
        (EventSource::Auto, _) | (EventSource::Default, true) => {
            (detect_events(g, vertical.up()), "auto")
        }
        (EventSource::File, true) => {
            return Err(AnalysisError::NoEvents);
        }
        (EventSource::File, false) => (g.events.clone(), "file"),
        (EventSource::Default, false) => {
            let all =
                super::events::complete_events(&g.events, detect_events(g, vertical.up()), g.rate);
            let source = if all.iter().any(|e| e.detected) {
                "file+auto"
            } else {
                "file"
            };
            (all, source)
        }
    };
    let (cycles, skipped) = super::cycles::extract_straight_cycles(
        &jc,
        &events,
        vertical,
        g.rate,
        o.direction,
        o.max_turn_deg,
    );
    Ok(Analysis {
        cycles,
        skipped,
        events_source: source,
        events,
        notes: jc.notes,
    })
}

/// Why capture `g` gave no cycle, and what would fix it, in the order a
/// lab meets the causes: a standing (static) trial; events that bound no
/// cycle (fewer than two foot strikes of each foot); cycles all skipped
/// (their `skipped` reasons).
pub fn why_no_walk(
    g: &super::GaitInput,
    vertical: Option<Vertical>,
    events: &[super::input::FootEvent],
    source: &str,
    skipped: &[String],
) -> String {
    if let Some(v) = vertical
        && let Some((pelvis, feet)) = super::treadmill::horizontal_motion(g, v.up())
        && pelvis < super::treadmill::TREADMILL_PELVIS_RANGE_MM
        && feet < super::treadmill::TREADMILL_FOOT_SWEEP_MM
    {
        return format!(
            "a static trial (the pelvis moves {pelvis:.0} mm and the ankles {feet:.0} mm over the capture): nothing to extract, which is right for a calibration trial"
        );
    }
    let strikes = |side: usize| events.iter().filter(|e| e.side == side && e.strike).count();
    let (l, r) = (strikes(0), strikes(1));
    if l < 2 && r < 2 {
        let detect = if g.roles.keys().any(|r| r.ends_with("HEE"))
            && g.roles.keys().any(|r| r.ends_with("TOE"))
        {
            if source == "file" {
                "; --events auto (or the default, --events file left out) detects them from the heel and toe markers"
            } else {
                ""
            }
        } else {
            "; detecting them needs heel and toe markers (roles LHEE, LTOE, RHEE, RTOE: name them in --markerset)"
        };
        return format!(
            "the events bound no full cycle: {l} foot strikes of the left foot and {r} of the right ({source}), and a cycle runs from one strike of a foot to its next{detect}"
        );
    }
    match skipped {
        [] => "no complete gait cycle in the capture".into(),
        [one] => format!("its one cycle was skipped: {one}"),
        [first, rest @ ..] => format!(
            "all {} cycles were skipped, the first because {first}",
            rest.len() + 1
        ),
    }
}

/// [`extract_capture`], a capture that can be read but not analysed (no
/// pelvis, no knee or ankle landmarks, a joint width missing, no vertical)
/// accounted for as one that gives no walk, with the reason, instead of
/// an error: a build over a lab's folder stores what it can and names the
/// rest ([`ExtractTables::no_walks`]).
pub fn extract_capture_accounted(
    path: &Path,
    c: &crate::c3d::C3d,
    sha: String,
    set: &MarkerSet,
    o: &ExtractOptions,
    out: &mut ExtractTables,
) -> Result<(), ExtractError> {
    match extract_capture(path, c, sha.clone(), set, o, out) {
        Err(ExtractError::Capture { message, .. }) => {
            let g = gait_input(c, set);
            let id = crate::capture::trial_id(&sha);
            let vertical = o.vertical.or_else(|| find_vertical(&g));
            out.trials.push(
                path,
                c,
                sha,
                vertical.map(|v| v.name()),
                crate::capture::marker_count(c),
            );
            out.markersets.push((id.clone(), g.markerset.clone()));
            out.no_walks.push((id, path.display().to_string(), message));
            Ok(())
        }
        r => r,
    }
}

/// Extracts the capture at `path` into `out`.
pub fn extract_file(
    path: &Path,
    set: &MarkerSet,
    o: &ExtractOptions,
    out: &mut ExtractTables,
) -> Result<(), ExtractError> {
    let (c, sha) = crate::capture::read_capture(path)?;
    extract_capture(path, &c, sha, set, o, out)
}

/// Extracts capture `c`, read from `path` (whose bytes hash to `sha`, the
/// trial's identity: a capture filled in memory keeps its source's), into
/// `out`.
pub fn extract_capture(
    path: &Path,
    c: &crate::c3d::C3d,
    sha: String,
    set: &MarkerSet,
    o: &ExtractOptions,
    out: &mut ExtractTables,
) -> Result<(), ExtractError> {
    let id = crate::capture::trial_id(&sha);
    let subject = c.subject();
    let mut g = gait_input(c, set);
    if let Some(sheet) = &o.subjects {
        let name = subject.clone().unwrap_or_default();
        if !sheet.apply(&name, &mut g.body) {
            out.warnings.push(format!(
                "{}: subject {name:?} is not in the subject sheet; PROCESSING values used",
                path.display()
            ));
        }
    }
    // The vertical used is the one recorded; a forced one that the data
    // contradict (the pelvis markers sit above the ankles along another
    // axis) is used as asked, with a warning.
    let found = find_vertical(&g);
    let vertical = o.vertical.or(found);
    if let (Some(forced), Some(data)) = (o.vertical, found)
        && forced != data
    {
        out.warnings.push(format!(
            "{}: --vertical {} was given, but the pelvis markers sit above the ankles along {}: the data say the vertical is {}; {} was used as asked, and every height, width and step from it is likely wrong",
            path.display(),
            forced.name(),
            data.name(),
            data.name(),
            forced.name()
        ));
    }
    let treadmill = match (o.treadmill, o.detect_treadmill, vertical) {
        (Some(belt), _, _) => Some(belt),
        (None, true, Some(v)) => super::treadmill::looks_like_treadmill(&g, v.up()).map(|(pelvis, feet)| {
            out.warnings.push(format!(
                "{}: a treadmill walk (the pelvis stays within {pelvis:.0} mm while the ankles sweep {feet:.0} mm): the belt is measured from the feet as --treadmill auto would; --treadmill none forces overground",
                path.display()
            ));
            super::treadmill::Belt::Auto
        }),
        _ => None,
    };
    if let Some(belt) = treadmill {
        let capture_error = |message: String| ExtractError::Capture {
            path: path.display().to_string(),
            message,
        };
        let vertical = vertical.ok_or_else(|| {
            capture_error(
                "cannot find the vertical (no ASIS and ankle markers measured together)".into(),
            )
        })?;
        let (velocity, measured) =
            super::treadmill::belt_velocity(&g, vertical.up(), belt, o.direction)
                .map_err(capture_error)?;
        super::treadmill::to_ground_frame(&mut g, velocity);
        let speed = velocity.norm() / 1000.0;
        match (belt, measured) {
            (super::treadmill::Belt::Auto, _) => out.warnings.push(format!(
                "{}: treadmill belt measured from the feet at {speed:.3} m/s",
                path.display()
            )),
            (super::treadmill::Belt::Speed(_), Some(m)) if (m.norm() / 1000.0 - speed).abs() > 0.1 * speed => {
                out.warnings.push(format!(
                    "{}: the belt speed given is {speed:.3} m/s, but the feet move at {:.3} m/s in stance",
                    path.display(),
                    m.norm() / 1000.0
                ))
            }
            _ => {}
        }
    }
    let Analysis {
        cycles,
        skipped,
        events_source: source,
        events,
        notes,
    } = analyse(&g, o).map_err(|e| ExtractError::Capture {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    for n in notes {
        out.warnings.push(format!("{}: {n}", path.display()));
    }
    out.markersets.push((id.clone(), g.markerset.clone()));
    let markers = crate::capture::marker_count(c);
    out.trials
        .push(path, c, sha, vertical.map(|v| v.name()), markers);
    let ff = c.first_frame as usize;
    let mut skipped_reasons = Vec::new();
    for s in skipped {
        let mut reason = s.reason.clone();
        if let Some((first, last)) = s.missing {
            // Name the markers with gaps there, and their frames.
            let side = super::SIDES[s.side];
            let mut gaps = Vec::new();
            let mut at_origin = Vec::new();
            for role in g.roles.keys() {
                // The markers the joint centres are made from.
                let pelvis = PELVIS_ROLES.contains(role);
                let limb = role.starts_with(side)
                    && LIMB_ROLES.iter().chain(&["HJC"]).any(|r| role.ends_with(r));
                if !(pelvis || limb) {
                    continue;
                }
                let (label, series) = &g.roles[role];
                if (first..=last)
                    .all(|f| series[f].is_some_and(|p| p == nalgebra::Vector3::zeros()))
                {
                    at_origin.push(label.as_str());
                }
                let hidden: Vec<usize> = (first..=last).filter(|&f| series[f].is_none()).collect();
                if let (Some(a), Some(b)) = (hidden.first(), hidden.last()) {
                    gaps.push(format!(
                        "{label} ({} frames in {}-{})",
                        hidden.len(),
                        a + ff,
                        b + ff
                    ));
                }
            }
            reason = if !gaps.is_empty() {
                format!(
                    "{reason}: {}; fill the gaps first (poulaine fill)",
                    gaps.join(", ")
                )
            } else if !at_origin.is_empty() {
                format!(
                    "{reason}: {} measured but at exactly (0, 0, 0) over the whole cycle (as some exporters write a missing marker)",
                    at_origin.join(", ")
                )
            } else {
                format!(
                    "{reason}: every marker they are made from is measured there, but the pelvis or limb markers are degenerate (coincident or collinear)"
                )
            };
        }
        out.warnings.push(format!(
            "{}: {} cycle at frames {}-{} skipped: {reason}",
            path.display(),
            super::SIDES[s.side],
            s.first + ff,
            s.next + ff - 1,
        ));
        skipped_reasons.push(reason);
    }
    if cycles.is_empty() {
        let why = why_no_walk(&g, vertical, &events, source, &skipped_reasons);
        out.no_walks
            .push((id.clone(), path.display().to_string(), why));
    }
    let ff = ff as i64;
    // Per side and frame: was a marker its joint centres are made from
    // filled? Computed once, not per poulaine sample.
    let filled: [Vec<bool>; 2] = std::array::from_fn(|side| {
        let sd = super::SIDES[side];
        let roles: Vec<String> = PELVIS_ROLES
            .iter()
            .map(|r| r.to_string())
            .chain(LIMB_ROLES.iter().map(|r| format!("{sd}{r}")))
            .collect();
        let series: Vec<&Vec<bool>> = roles
            .iter()
            .filter_map(|r| g.filled.get(r.as_str()))
            .collect();
        (0..g.frames).map(|f| series.iter().any(|v| v[f])).collect()
    });
    for cy in cycles {
        let side = super::SIDES[cy.side];
        let point = |k: usize| {
            let v = cy.poulaine[cy.points[k] - cy.first];
            [v.x, v.y, v.z]
        };
        let frame = |k: usize| cy.points[k] as i64 + ff;
        let (p1, p2, p3, p4) = (point(0), point(1), point(2), point(3));
        out.cycles.push(CycleRow {
            trial: id.clone(),
            subject: subject.clone(),
            side: side.to_string(),
            cycle: cy.index as i64,
            first_frame: cy.first as i64 + ff,
            last_frame: cy.next as i64 - 1 + ff,
            duration_s: cy.duration_s,
            p1_frame: frame(0),
            p1_x_mm: p1[0],
            p1_y_mm: p1[1],
            p1_z_mm: p1[2],
            p2_frame: frame(1),
            p2_x_mm: p2[0],
            p2_y_mm: p2[1],
            p2_z_mm: p2[2],
            p3_frame: frame(2),
            p3_x_mm: p3[0],
            p3_y_mm: p3[1],
            p3_z_mm: p3[2],
            p4_frame: frame(3),
            p4_x_mm: p4[0],
            p4_y_mm: p4[1],
            p4_z_mm: p4[2],
            step_length_mm: cy.step_length,
            step_width_mm: cy.step_width,
            step_width_clinical_mm: cy.step_width_clinical,
            posture_mm: cy.posture,
            hip_angle_p3_deg: cy.hip_p3_deg,
            knee_angle_p3_deg: cy.knee_p3_deg,
            femur_mm: cy.femur,
            tibia_mm: cy.tibia,
            speed_m_s: cy.speed_m_s,
            cadence_steps_min: cy.cadence,
            foot_off_frame: cy.foot_off as i64 + ff,
            events: events_said(source, cy.detected),
        });
        let n = cy.poulaine.len();
        for (i, v) in cy.poulaine.iter().enumerate() {
            let mut row = PoulaineRow {
                trial: id.clone(),
                side: side.to_string(),
                cycle: cy.index as i64,
                sample: i as i64,
                t_norm: i as f64 / n as f64,
                t_s: i as f64 / g.rate,
                x_mm: v.x,
                y_mm: v.y,
                z_mm: v.z,
                filled: filled[cy.side][cy.first + i],
                ..PoulaineRow::default()
            };
            row.set_angles_deg(
                cy.angles
                    .as_ref()
                    .and_then(|a| a.get(i))
                    .map(|a| a.map(f64::to_degrees)),
            );
            out.poulaines.push(row);
        }
    }
    Ok(())
}

/// The `events` cell of a cycle: "file" or "auto" when all its events
/// (its strike, foot off and next strike) came from one source, else
/// which were detected, e.g. "file, foot off detected".
fn events_said(source: &str, detected: [bool; 3]) -> String {
    match detected {
        [false, false, false] if source != "auto" => "file".into(),
        [true, true, true] => "auto".into(),
        d => {
            let names = ["strike", "foot off", "next strike"];
            let which: Vec<&str> = (0..3).filter(|&i| d[i]).map(|i| names[i]).collect();
            format!("file, {} detected", which.join(" and "))
        }
    }
}

impl ExtractTables {
    /// How many captures each marker set read, for the log: "Plug-in Gait
    /// lower body ×9, OpenSim-style lower body ×1".
    pub fn markersets_used(&self) -> String {
        let mut n: std::collections::BTreeMap<&str, usize> = std::collections::BTreeMap::new();
        for (_, s) in &self.markersets {
            *n.entry(s.as_str()).or_default() += 1;
        }
        n.iter()
            .map(|(s, k)| format!("{s} ×{k}"))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Appends `o`'s rows.
    pub fn append(&mut self, o: ExtractTables) {
        self.trials.append(o.trials);
        self.cycles.extend(o.cycles);
        self.poulaines.extend(o.poulaines);
        self.warnings.extend(o.warnings);
        self.no_walks.extend(o.no_walks);
        self.markersets.extend(o.markersets);
    }

    /// Cycles found.
    pub fn cycle_count(&self) -> usize {
        self.cycles.len()
    }

    /// The `trials`, `cycles` and `poulaines` tables.
    pub fn tables(self) -> [Table; 3] {
        [
            self.trials.table(),
            CycleRow::encode(self.cycles),
            PoulaineRow::encode(self.poulaines),
        ]
    }

    /// The rows as the modelling stage takes them, with why the captures
    /// without walks gave none and the marker set each was read by.
    pub fn into_extracted(self) -> crate::tables::extracted::Extracted {
        crate::tables::extracted::Extracted {
            trials: self.trials.0,
            cycles: self.cycles,
            poulaines: self.poulaines,
            no_walks: self
                .no_walks
                .into_iter()
                .map(|(t, _, why)| (t, why))
                .collect(),
            markersets: self.markersets.into_iter().collect(),
        }
    }
}
