//! What gait analysis needs from a capture, decoded once: the markers of
//! each role per frame (None where missing), the anthropometry from
//! PROCESSING, the events, the lab's vertical.

use std::collections::BTreeMap;

use super::V3;
use crate::c3d::C3d;
use crate::markerset::MarkerSet;

/// The roles gait analysis uses, per side where sided.
pub const ROLES: [&str; 27] = [
    "LASI", "RASI", "LPSI", "RPSI", "SACR", "LTHI", "RTHI", "LKNE", "RKNE", "LKNM", "RKNM", "LTIB",
    "RTIB", "LANK", "RANK", "LMED", "RMED", "LHEE", "RHEE", "LTOE", "RTOE", "LHJC", "RHJC", "LKJC",
    "RKJC", "LAJC", "RAJC",
];

/// The pelvis roles the hip joint centres are made from.
pub const PELVIS_ROLES: [&str; 5] = ["LASI", "RASI", "LPSI", "RPSI", "SACR"];

/// The roles (after the side letter) the knee and ankle joint centres are
/// made from.
pub const LIMB_ROLES: [&str; 6] = ["THI", "KNE", "KNM", "TIB", "ANK", "MED"];

/// Anthropometry of the subject (mm), from PROCESSING.
#[derive(Clone, Debug, Default)]
pub struct Anthropometry {
    /// Knee widths, left and right.
    pub knee_width: [Option<f64>; 2],
    /// Ankle widths.
    pub ankle_width: [Option<f64>; 2],
    /// Leg lengths.
    pub leg_length: [Option<f64>; 2],
    /// Marker diameter (14 mm when the file does not say).
    pub marker_diameter: f64,
}

/// A foot event read from the file.
#[derive(Clone, Debug, PartialEq)]
pub struct FootEvent {
    /// 0 left, 1 right.
    pub side: usize,
    /// True for a foot strike, false for a foot off.
    pub strike: bool,
    /// Data frame (0-based).
    pub frame: usize,
    /// Detected from the kinematics ([`super::events::detect_events`]),
    /// not read from the file.
    pub detected: bool,
}

/// Gait analysis input.
#[derive(Clone, Debug)]
pub struct GaitInput {
    /// Frames.
    pub frames: usize,
    /// Frame rate, Hz.
    pub rate: f64,
    /// C3D number of the first frame.
    pub first_frame: u32,
    /// Role → label found and positions per frame (mm, lab frame).
    pub roles: BTreeMap<&'static str, (String, Vec<Option<V3>>)>,
    /// Anthropometry.
    pub body: Anthropometry,
    /// Foot events of the file, by frame.
    pub events: Vec<FootEvent>,
    /// Which samples were filled (residual 0 is how `poulaine fill` marks
    /// them), per role and frame.
    pub filled: BTreeMap<&'static str, Vec<bool>>,
    /// The marker set the roles were read by (the one chosen for this
    /// capture's labels when `auto`).
    pub markerset: String,
    /// For each role of [`crate::markerset::REQUIRED_ROLES`] (and the back
    /// pelvis markers) the set does not find, the capture's labels that
    /// come closest to it, for the error that says so.
    pub closest: BTreeMap<&'static str, Vec<String>>,
    /// What the capture has instead of the missing roles, when it is a
    /// kind of marker set poulaine cannot read (clusters only).
    pub missing_hint: Option<String>,
}

impl GaitInput {
    /// Position of `role` at frame `f`.
    pub fn at(&self, role: &str, f: usize) -> Option<V3> {
        self.roles.get(role).and_then(|(_, v)| v[f])
    }

    /// Whether the file has `role`.
    pub fn has(&self, role: &str) -> bool {
        self.roles.contains_key(role)
    }
}

/// Decodes what gait analysis needs from `c3d`, with roles from `set`.
pub fn gait_input(c3d: &C3d, set: &MarkerSet) -> GaitInput {
    let labels: Vec<String> = (0..c3d.points.count)
        .map(|i| c3d.normalised_label(i).to_string())
        .collect();
    let set = set.for_labels(&labels);
    let scale = c3d.mm_per_unit();
    let frames = c3d.points.frames;
    let mut roles = BTreeMap::new();
    let mut filled = BTreeMap::new();
    for role in ROLES {
        let Some(i) = set.find_role(role, &labels) else {
            continue;
        };
        let mut series = Vec::with_capacity(frames);
        let mut was_filled = Vec::with_capacity(frames);
        for f in 0..frames {
            let s = c3d.points.sample(f, i);
            let p = V3::new(f64::from(s[0]), f64::from(s[1]), f64::from(s[2])) * scale;
            let ok = s[3] >= 0.0 && p.iter().all(|x| x.is_finite());
            series.push(ok.then_some(p));
            was_filled.push(ok && s[3] == 0.0);
        }
        roles.insert(role, (labels[i].clone(), series));
        filled.insert(role, was_filled);
    }
    let get = |name: &str| {
        c3d.parameters
            .get("PROCESSING", name)
            .and_then(|p| p.as_f64())
            .filter(|v| v.is_finite() && *v > 0.0)
    };
    let body = Anthropometry {
        knee_width: [get("LKneeWidth"), get("RKneeWidth")],
        ankle_width: [get("LAnkleWidth"), get("RAnkleWidth")],
        leg_length: [get("LLegLength"), get("RLegLength")],
        marker_diameter: get("MarkerDiameter").unwrap_or(14.0),
    };
    let mut events: Vec<FootEvent> = c3d
        .events
        .iter()
        .filter_map(|e| {
            // The names labs' systems give them: Vicon's (Foot Strike,
            // Foot Off), and the clinical and older ones.
            let side = match e.context.trim().to_ascii_lowercase().as_str() {
                "left" | "l" => 0,
                "right" | "r" => 1,
                _ => return None,
            };
            let strike = match e.label.trim().to_ascii_lowercase().as_str() {
                "foot strike" | "heel strike" | "initial contact" | "foot contact" => true,
                "foot off" | "toe off" => false,
                _ => return None,
            };
            let frame = c3d.frame_of_time(e.time);
            (frame >= 0 && (frame as usize) < frames).then_some(FootEvent {
                side,
                strike,
                frame: frame as usize,
                detected: false,
            })
        })
        .collect();
    events.sort_by_key(|e| (e.frame, e.side));
    GaitInput {
        frames,
        rate: c3d.rate,
        first_frame: c3d.first_frame,
        roles,
        body,
        events,
        filled,
        markerset: set.name.clone(),
        closest: crate::markerset::REQUIRED_ROLES
            .iter()
            .chain(&["LPSI", "RPSI", "SACR"])
            .filter(|r| set.find_role(r, &labels).is_none())
            .map(|r| (*r, set.closest_labels(r, &labels, 3)))
            .collect(),
        // Thigh and shank clusters without landmarks: the knee and ankle
        // centres would need a static calibration trial (CAST).
        missing_hint: {
            let cluster = |seg: &str| {
                labels.iter().any(|l| {
                    let u = l.to_ascii_uppercase();
                    u.len() == 4 && u[1..].starts_with(seg) && u.as_bytes()[3].is_ascii_digit()
                })
            };
            let landmark = ["LKNE", "LANK", "RKNE", "RANK"]
                .iter()
                .any(|r| set.find_role(r, &labels).is_some());
            (!landmark && cluster("TH") && cluster("TB")).then(|| {
                "it has thigh and shank clusters (TH1-3, TB1-3) but no knee or ankle landmark: their centres would come from a static calibration trial, which poulaine does not read".to_string()
            })
        },
    }
}
