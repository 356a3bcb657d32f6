//! Joint centres per frame.
//!
//! - Hip: the regression of Harrington et al. 2007 (J Biomech 40:595)
//!   from the ASIS and PSIS (or the sacral marker), in the pelvis frame
//!   (origin mid-ASIS, y toward the left ASIS, x anterior in the plane of
//!   the ASIS and the PSIS midpoint, z up): x = −0.24 PD − 9.9,
//!   z = −0.30 PW − 10.9, y = ±(0.33 PW + 7.3) mm, with PW the inter-ASIS
//!   distance and PD the ASIS-to-PSIS midpoint distance, both measured on
//!   the markers in each frame; or Davis et al. 1991 (Hum Mov Sci 10:575),
//!   the original Plug-in Gait hip, from the leg length L (PROCESSING):
//!   C = 0.115 L − 15.3, ASIS-to-trochanter distance 0.1288 L − 48.56,
//!   θ = 28.4°, β = 18°, x = C cos θ sin β − (distance + marker radius)
//!   cos β, y = ±(inter-ASIS / 2 − C sin θ), z = −C cos θ cos β −
//!   (distance + marker radius) sin β; or the hip joint centres already in
//!   the file (`LHJC`, `RHJC` roles).
//! - Knee and ankle: the midpoint of the lateral and medial markers when
//!   both are there; otherwise the Plug-in Gait chord: the joint centre
//!   lies half the joint width plus the marker radius medial of the
//!   lateral marker, at right angles to the segment above it (hip to
//!   knee, knee to ankle), in the plane of that segment's wand marker;
//!   when the width is missing, the joint centres the file already holds
//!   (`LKJC`, `LAJC` roles: CGM 2.x's, or Plug-in Gait's `LFEO`, `LTIO`,
//!   the femur's and tibia's origins), with a note.

use super::V3;
use super::input::GaitInput;

/// How the hip joint centre is found.
// The command line's `--hip`; `help = None`: the variants' docs are the
// library's, and `--help` lists the values on one line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum HipMethod {
    /// Harrington et al. 2007 regression.
    #[value(help = None::<&str>)]
    Harrington,
    /// Davis et al. 1991 (the original Plug-in Gait hip), from leg length.
    #[value(help = None::<&str>)]
    Davis,
    /// Hip joint centres already in the file.
    #[value(help = None::<&str>)]
    Markers,
}

/// Joint centres per frame, left and right (None where a marker is
/// missing).
#[derive(Clone, Debug)]
pub struct JointCentres {
    /// Hip joint centres.
    pub hip: [Vec<Option<V3>>; 2],
    /// Knee joint centres.
    pub knee: [Vec<Option<V3>>; 2],
    /// Ankle joint centres.
    pub ankle: [Vec<Option<V3>>; 2],
    /// The knee's flexion axis per frame, pointing left on both sides
    /// (not of unit length): from the knee joint centre to the lateral
    /// knee marker on the left, the other way on the right. It is the line
    /// of the epicondyles when a medial marker makes the centre their
    /// midpoint, the Plug-in Gait chord's axis otherwise; for the joint
    /// angles (`gait::angles`).
    pub knee_axis: [Vec<Option<V3>>; 2],
    /// The pelvis frame per frame (x anterior, y left, z up), when ASIS
    /// and PSIS or SACR are there.
    pub pelvis: Vec<Option<nalgebra::Matrix3<f64>>>,
    /// How a joint centre was found when it was not from the markers
    /// (the file's own joint centres), for the warnings.
    pub notes: Vec<String>,
}

/// Where a knee or ankle joint centre comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum JointSource {
    /// The midpoint of the lateral and medial markers.
    Medial,
    /// The Plug-in Gait chord from the lateral marker and the width.
    Chord,
    /// The joint centre the file holds (a model's output).
    File,
}

/// Why joint centres cannot be computed.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum CentreError {
    /// Markers of these roles are missing from the file (read by the set
    /// named, with the capture's labels that come closest to each).
    #[error(
        "read as {markerset}, the capture lacks markers for the roles {roles:?}{closest} (give a --markerset that names them: markersets/*.json)"
    )]
    MissingRoles {
        /// The roles.
        roles: Vec<String>,
        /// The marker set.
        markerset: String,
        /// "; its labels closest to them: LKNE: LLE, LME; …", or empty.
        closest: String,
    },
    /// A leg length is missing (Davis).
    #[error("PROCESSING has no {0}: the Davis hip joint centre needs it")]
    MissingLegLength(String),
    /// A joint's centre can be computed neither from a medial marker (the
    /// marker named) nor from the lateral one, which lacks what is named.
    #[error(
        "the {joint} joint centre needs the medial marker {medial} or, from the lateral marker, {needs}"
    )]
    MissingWidth {
        /// "left knee", "right ankle"...
        joint: String,
        /// The medial marker's role.
        medial: String,
        /// What the lateral method lacks, and where to give it.
        needs: String,
    },
}

/// The pelvis frame and origin from ASIS and PSIS (or SACR).
fn pelvis_frame(lasi: V3, rasi: V3, back: V3) -> Option<(V3, nalgebra::Matrix3<f64>)> {
    let origin = (lasi + rasi) / 2.0;
    let y = (lasi - rasi).try_normalize(1e-9)?;
    let b = origin - back;
    let x = (b - y * b.dot(&y)).try_normalize(1e-9)?;
    let z = x.cross(&y);
    Some((origin, nalgebra::Matrix3::from_columns(&[x, y, z])))
}

/// The Plug-in Gait chord: the joint centre `d` from the lateral marker
/// `lateral`, at right angles to `proximal` (the joint above), in the plane
/// of `proximal`, `lateral` and the wand `wand`, on the side away from the
/// wand.
pub fn chord(proximal: V3, lateral: V3, wand: V3, d: f64) -> Option<V3> {
    let l = (proximal - lateral).norm();
    if l <= d {
        return None;
    }
    let u = (proximal - lateral) / l;
    let w = wand - lateral;
    let v = (w - u * w.dot(&u)).try_normalize(1e-9)?;
    let cos = d / l;
    let sin = (1.0 - cos * cos).sqrt();
    // Away from the wand: the wand sits lateral of the segment's axis.
    Some(lateral + (u * cos - v * sin) * d)
}

/// Joint centres of every frame of `g`.
pub fn joint_centres(g: &GaitInput, hip: HipMethod) -> Result<JointCentres, CentreError> {
    let mut missing: Vec<String> = Vec::new();
    let need = |role: &str, missing: &mut Vec<String>| {
        if !g.has(role) {
            missing.push(role.to_string());
        }
    };
    match hip {
        HipMethod::Harrington => {
            need("LASI", &mut missing);
            need("RASI", &mut missing);
            let back = g.has("SACR") || (g.has("LPSI") && g.has("RPSI"));
            if !back {
                missing.push("LPSI+RPSI or SACR".into());
            }
        }
        HipMethod::Davis => {
            need("LASI", &mut missing);
            need("RASI", &mut missing);
            if !(g.has("SACR") || (g.has("LPSI") && g.has("RPSI"))) {
                missing.push("LPSI+RPSI or SACR".into());
            }
        }
        HipMethod::Markers => {
            need("LHJC", &mut missing);
            need("RHJC", &mut missing);
        }
    }
    if hip == HipMethod::Davis {
        for (s, side) in ["L", "R"].iter().enumerate() {
            if g.body.leg_length[s].is_none() {
                return Err(CentreError::MissingLegLength(format!("{side}LegLength")));
            }
        }
    }
    for side in ["L", "R"] {
        for r in ["KNE", "ANK"] {
            need(&format!("{side}{r}"), &mut missing);
        }
    }
    if !missing.is_empty() {
        let near: Vec<String> = missing
            .iter()
            .filter_map(|r| {
                let l = g.closest.get(r.as_str()).filter(|l| !l.is_empty())?;
                Some(format!("{r}: {}", l.join(", ")))
            })
            .collect();
        return Err(CentreError::MissingRoles {
            roles: missing,
            markerset: g.markerset.clone(),
            closest: match (&g.missing_hint, near.is_empty()) {
                (Some(h), _) => format!("; {h}"),
                (None, true) => String::new(),
                (None, false) => format!("; its labels closest to them: {}", near.join("; ")),
            },
        });
    }
    let r = g.body.marker_diameter / 2.0;
    let n = g.frames;
    let mut out = JointCentres {
        hip: [vec![None; n], vec![None; n]],
        knee: [vec![None; n], vec![None; n]],
        ankle: [vec![None; n], vec![None; n]],
        knee_axis: [vec![None; n], vec![None; n]],
        pelvis: vec![None; n],
        notes: Vec::new(),
    };
    // [side][knee, ankle].
    let mut sources = [[JointSource::Medial; 2]; 2];
    for (s, side) in ["L", "R"].iter().enumerate() {
        let lateral = |role: &str| format!("{side}{role}");
        let medial_knee = g.has(&lateral("KNM"));
        let medial_ankle = g.has(&lateral("MED"));
        let name = if s == 0 { "left" } else { "right" };
        let lower = side.to_lowercase();
        for (j, (medial, has_medial, width, wand, joint, column, centre)) in [
            (
                "KNM",
                medial_knee,
                g.body.knee_width[s],
                "THI",
                "knee",
                "knee_width",
                "KJC",
            ),
            (
                "MED",
                medial_ankle,
                g.body.ankle_width[s],
                "TIB",
                "ankle",
                "ankle_width",
                "AJC",
            ),
        ]
        .into_iter()
        .enumerate()
        {
            if has_medial {
                continue;
            }
            sources[s][j] = JointSource::Chord;
            let mut needs = Vec::new();
            if width.is_none() {
                let p = if joint == "knee" {
                    "KneeWidth"
                } else {
                    "AnkleWidth"
                };
                needs.push(format!(
                    "the joint's width: PROCESSING has no {side}{p} (give it as {column}_{lower}_mm in a --subjects sheet)"
                ));
            }
            if !g.has(&lateral(wand)) {
                needs.push(format!("the {} marker", lateral(wand)));
            }
            if !needs.is_empty() && g.has(&lateral(centre)) {
                sources[s][j] = JointSource::File;
                let label = g
                    .roles
                    .get(lateral(centre).as_str())
                    .map_or("", |r| r.0.as_str());
                out.notes.push(format!(
                    "the {name} {joint} joint centre is the file's {label} (there is no medial marker {}, and the lateral marker lacks {})",
                    lateral(medial),
                    needs.join(" and ")
                ));
            } else if !needs.is_empty() {
                return Err(CentreError::MissingWidth {
                    joint: format!("{name} {joint}"),
                    medial: lateral(medial),
                    needs: needs.join(" and "),
                });
            }
        }
    }
    for f in 0..n {
        let back = match (g.at("LPSI", f), g.at("RPSI", f)) {
            (Some(a), Some(b)) => Some((a + b) / 2.0),
            _ => g.at("SACR", f),
        };
        let frame = match (g.at("LASI", f), g.at("RASI", f), back) {
            (Some(l), Some(rr), Some(b)) => {
                pelvis_frame(l, rr, b).map(|(o, m)| (o, m, (l - rr).norm(), (o - b).norm()))
            }
            _ => None,
        };
        out.pelvis[f] = frame.map(|(_, m, _, _)| m);
        for (s, side) in ["L", "R"].iter().enumerate() {
            let role = |x: &str| format!("{side}{x}");
            let hjc = match hip {
                HipMethod::Harrington => frame.map(|(o, m, pw, pd)| {
                    let lat = if s == 0 { 1.0 } else { -1.0 };
                    o + m * V3::new(-0.24 * pd - 9.9, lat * (0.33 * pw + 7.3), -0.30 * pw - 10.9)
                }),
                HipMethod::Davis => frame.and_then(|(o, m, pw, _)| {
                    let leg = g.body.leg_length[s]?;
                    let (theta, beta) = (28.4f64.to_radians(), 18f64.to_radians());
                    let c = 0.115 * leg - 15.3;
                    let x_dis = 0.1288 * leg - 48.56 + r;
                    let lat = if s == 0 { 1.0 } else { -1.0 };
                    Some(
                        o + m * V3::new(
                            c * theta.cos() * beta.sin() - x_dis * beta.cos(),
                            lat * (pw / 2.0 - c * theta.sin()),
                            -c * theta.cos() * beta.cos() - x_dis * beta.sin(),
                        ),
                    )
                }),
                HipMethod::Markers => g.at(&role("HJC"), f),
            };
            out.hip[s][f] = hjc;
            // The knee from the hip, the ankle from the knee; roles after
            // the side letter: lateral, medial, wand, centre in the file.
            let at = |x: &str| g.at(&role(x), f);
            let joint =
                |source, proximal: Option<V3>, roles: [&str; 4], width: Option<f64>| match source {
                    JointSource::Medial => Some((at(roles[0])? + at(roles[1])?) / 2.0),
                    JointSource::Chord => {
                        chord(proximal?, at(roles[0])?, at(roles[2])?, width? / 2.0 + r)
                    }
                    JointSource::File => at(roles[3]),
                };
            let kjc = joint(
                sources[s][0],
                hjc,
                ["KNE", "KNM", "THI", "KJC"],
                g.body.knee_width[s],
            );
            out.knee[s][f] = kjc;
            out.knee_axis[s][f] = match (at("KNE"), kjc) {
                (Some(lateral), Some(k)) if s == 0 => Some(lateral - k),
                (Some(lateral), Some(k)) => Some(k - lateral),
                _ => None,
            };
            out.ankle[s][f] = joint(
                sources[s][1],
                kjc,
                ["ANK", "MED", "TIB", "AJC"],
                g.body.ankle_width[s],
            );
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_chord_is_at_right_angles_and_at_its_distance() {
        let hip = V3::new(0.0, 0.0, 0.0);
        let knee = V3::new(10.0, 0.0, -420.0);
        // Lateral marker 60 mm along the knee axis (here −y, at right
        // angles to the femur), the wand
        // lateral of the femur.
        let axis = V3::new(0.0, -1.0, 0.0);
        let kne = knee + axis * 60.0;
        let thi = hip + (knee - hip) * 0.5 + axis * 80.0;
        let k = chord(hip, kne, thi, 60.0).unwrap();
        assert!((k - knee).norm() < 1e-9, "{k}");
    }
}
