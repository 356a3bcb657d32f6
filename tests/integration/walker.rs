//! The synthetic walker and the walk database in `fixtures/`: the
//! committed files are the generator's bytes, the walker obeys the physics
//! it claims, the C3D files read the same in ezc3d, and the truth files
//! match their schema (checked by the `jsonschema` package).

use crate::common;

use common::{poulaine, root, tmp};

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{close, read_with};
use poulaine::c3d::{self, C3d};
use serde_json::Value;

/// The two committed folders and the extra arguments that make them.
const FOLDERS: [(&str, &[&str]); 2] = [("walks", &[]), ("walks-gapped", &["--gaps"])];

/// Every file below `dir`, relative, sorted.
fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push(p.strip_prefix(dir).unwrap().to_path_buf());
            }
        }
    }
    out.sort();
    out
}

/// (C3D path, truth) of every committed trial of `folder`.
fn committed(folder: &str) -> Vec<(PathBuf, Value)> {
    let dir = root().join("fixtures").join(folder);
    let mut v: Vec<(PathBuf, Value)> = files(&dir.join("truth"))
        .into_iter()
        .map(|f| {
            let truth: Value =
                serde_json::from_str(&std::fs::read_to_string(dir.join("truth").join(&f)).unwrap())
                    .unwrap();
            let c3d = dir.join(truth["trial"]["file"].as_str().unwrap());
            (c3d, truth)
        })
        .collect();
    v.sort_by(|a, b| a.0.cmp(&b.0));
    assert_eq!(
        v.len(),
        20,
        "fixtures/{folder} should hold 10 subjects × 2 walks"
    );
    v
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

fn u(v: &Value) -> usize {
    v.as_u64().unwrap() as usize
}

fn xyz(v: &Value) -> [f64; 3] {
    [f(&v[0]), f(&v[1]), f(&v[2])]
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Position of marker `label` (no prefix) at `frame`, or None if invalid.
fn marker(c: &C3d, label: &str, frame: usize) -> Option<[f64; 3]> {
    let m = (0..c.points.count)
        .find(|&i| c.normalised_label(i) == label)
        .unwrap_or_else(|| panic!("no marker {label}"));
    let s = c.points.sample(frame, m);
    (s[3] >= 0.0).then(|| [f64::from(s[0]), f64::from(s[1]), f64::from(s[2])])
}

#[test]
fn committed_walks_are_the_generators_output() {
    for (folder, extra) in FOLDERS {
        let out = tmp(folder);
        let mut args = vec!["fixtures", "--out", out.to_str().unwrap()];
        args.extend(extra);
        let o = poulaine(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let committed = root().join("fixtures").join(folder);
        if std::env::var_os("POULAINE_UPDATE_FIXTURES").is_some() {
            std::fs::remove_dir_all(&committed).ok();
            for f in files(&out) {
                std::fs::create_dir_all(committed.join(&f).parent().unwrap()).unwrap();
                std::fs::copy(out.join(&f), committed.join(&f)).unwrap();
            }
        }
        let fresh = files(&out);
        assert_eq!(fresh.len(), 40, "20 C3D files and 20 truth files");
        assert_eq!(
            fresh,
            files(&committed),
            "fixtures/{folder} lists other files than the generator writes \
             (regenerate: POULAINE_UPDATE_FIXTURES=1 cargo test --test walker)"
        );
        for f in &fresh {
            assert!(
                std::fs::read(out.join(f)).unwrap() == std::fs::read(committed.join(f)).unwrap(),
                "fixtures/{folder}/{} differs from the generator's output \
                 (regenerate: POULAINE_UPDATE_FIXTURES=1 cargo test --test walker)",
                f.display()
            );
        }
        std::fs::remove_dir_all(&out).ok();
    }
}

#[test]
fn truth_files_match_their_schema() {
    let mut paths = vec![root().join("schemas/fixture-truth.schema.json")];
    for (folder, _) in FOLDERS {
        let dir = root().join("fixtures").join(folder).join("truth");
        paths.extend(files(&dir).into_iter().map(|f| dir.join(f)));
    }
    let python = std::env::var("POULAINE_PYTHON").unwrap_or_else(|_| "python3".to_string());
    let o = Command::new(python)
        .arg(root().join("tests/interop/validate_json.py"))
        .args(&paths)
        .output()
        .expect("python3 (pip install -r tests/python-requirements.txt)");
    assert!(
        o.status.success(),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("40 files, 0 invalid"));
}

#[test]
fn the_database_spans_the_papers_ranges() {
    let trials = committed("walks");
    let walk = |k: &str| -> Vec<f64> { trials.iter().map(|(_, t)| f(&t["walk"][k])).collect() };
    let range = |v: &[f64]| {
        (
            v.iter().copied().fold(f64::INFINITY, f64::min),
            v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        )
    };
    let (s0, s1) = range(&walk("step_length_mm"));
    assert!(s0 <= 460.0 && s1 >= 1490.0, "step length {s0}..{s1}");
    let (w0, w1) = range(&walk("step_width_mm"));
    assert!(w0 <= 55.0 && w1 >= 195.0, "step width {w0}..{w1}");
    // The paper's subject 3 (Table 1): femur 479, tibia 458, step 477,
    // width 105, hip 22.2°, knee 45.5° (flexion) inside every range.
    let (k0, k1) = range(&walk("knee_midstance_deg"));
    let (h0, h1) = range(&walk("hip_midstance_deg"));
    assert!(k0 < 20.0 && k1 > 45.5, "knee {k0}..{k1}");
    assert!(h0 < 22.2 && h1 > 40.0, "hip {h0}..{h1}");
    let subject =
        |k: &str| -> Vec<f64> { trials.iter().map(|(_, t)| f(&t["subject"][k])).collect() };
    let (f0, f1) = range(&subject("femur_mm"));
    let (t0, t1) = range(&subject("tibia_mm"));
    assert!(f0 < 479.0 && f1 > 479.0, "femur {f0}..{f1}");
    assert!(t0 < 458.0 && t1 > 458.0, "tibia {t0}..{t1}");
    assert!(s0 < 477.0 && w0 < 105.0 && w1 > 105.0);
    // Ten subjects of different sizes, two different walks each.
    let mut heights = subject("height_mm");
    heights.sort_by(f64::total_cmp);
    heights.dedup();
    assert_eq!(heights.len(), 10);
    for pair in trials.chunks(2) {
        let (a, b) = (&pair[0].1["walk"], &pair[1].1["walk"]);
        assert_eq!(pair[0].1["subject"]["name"], pair[1].1["subject"]["name"]);
        for k in ["step_length_mm", "step_width_mm", "knee_midstance_deg"] {
            assert!((f(&a[k]) - f(&b[k])).abs() > 1.0, "{k}");
        }
    }
    // The walks reach the requested posture: knee at P3 within 3° of it.
    for (_, t) in &trials {
        for c in t["cycles"].as_array().unwrap() {
            let want = f(&t["walk"]["knee_midstance_deg"]);
            let got = f(&c["knee_flexion_p3_deg"]);
            assert!(
                (got - want).abs() < 3.0,
                "{}: knee at P3 {got} for {want}",
                t["trial"]["name"]
            );
        }
    }
}

#[test]
fn stance_foot_does_not_slide() {
    for (c, t) in common::noise_free_walks(poulaine::fixtures::capture::Vertical::Z, None) {
        let name = t["trial"]["name"].as_str().unwrap().to_string();
        let heel_off = f(&t["walk"]["foot_roll"]["heel_off"]);
        let rate = c.rate;
        let mut checked = 0;
        for cycle in t["cycles"].as_array().unwrap() {
            let side = &cycle["side"].as_str().unwrap()[..1];
            let a = u(&cycle["foot_strike_frame"]);
            let len = (u(&cycle["next_foot_strike_frame"]) - a) as f64;
            // Foot flat: from 10 % of the cycle to just before heel off.
            let from = a + (0.10 * len).ceil() as usize;
            let to = a + ((heel_off - 0.02) * len).floor() as usize;
            assert!(to > from + 5, "{name}: foot-flat window too short");
            // Markers on the foot (ANK is on the shank, which turns above
            // the planted foot) and the ankle joint centre itself.
            let ajc = t["frames"]["ankle_joint_centre"]
                [cycle["side"].as_str().unwrap().to_lowercase()]
            .as_array()
            .unwrap();
            assert!(
                dist(xyz(&ajc[from]), xyz(&ajc[to])) < 0.015,
                "{name}: ankle joint centre moves in foot flat"
            );
            for m in ["HEE", "TOE"] {
                let label = format!("{side}{m}");
                for fr in from..to {
                    let p = marker(&c, &label, fr).unwrap();
                    let q = marker(&c, &label, fr + 1).unwrap();
                    let speed = dist(p, q) * rate;
                    assert!(
                        speed < 0.5,
                        "{name} {label} frame {fr}: {speed} mm/s in foot flat"
                    );
                    checked += 1;
                }
            }
            // And the foot really moves in swing (the test can fail).
            let swing = u(&cycle["p1_frame"]);
            let p = marker(&c, &format!("{side}ANK"), swing).unwrap();
            let q = marker(&c, &format!("{side}ANK"), swing + 1).unwrap();
            assert!(dist(p, q) * rate > 500.0, "{name}: swing ankle too slow");
        }
        assert!(checked > 100, "{name}");
    }
}

#[test]
fn segment_distances_are_constant_up_to_the_noise() {
    let pairs: &[(&str, &str)] = &[
        ("LASI", "RASI"),
        ("LASI", "LPSI"),
        ("LASI", "RPSI"),
        ("RASI", "LPSI"),
        ("RASI", "RPSI"),
        ("LPSI", "RPSI"),
        ("LTHI", "LKNE"),
        ("RTHI", "RKNE"),
        ("LTIB", "LANK"),
        ("RTIB", "RANK"),
        ("LHEE", "LTOE"),
        ("RHEE", "RTOE"),
    ];
    let sd = |c: &C3d, a: &str, b: &str| {
        let d: Vec<f64> = (0..c.points.frames)
            .filter_map(|fr| Some(dist(marker(c, a, fr)?, marker(c, b, fr)?)))
            .collect();
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / d.len() as f64).sqrt()
    };
    for (c, t) in common::noise_free_walks(poulaine::fixtures::capture::Vertical::Z, None) {
        for (a, b) in pairs {
            let s = sd(&c, a, b);
            assert!(
                s < 1e-3,
                "{} {a}-{b}: sd {s} mm without noise",
                t["trial"]["name"]
            );
        }
    }
    // With 0.5 mm of noise on each coordinate, a distance varies by about
    // 0.5 √2 = 0.71 mm; a segment that deformed would show far more.
    for (path, t) in committed("walks") {
        let c = c3d::read_file(&path).unwrap();
        for (a, b) in pairs {
            let s = sd(&c, a, b);
            assert!(
                s > 0.4 && s < 1.0,
                "{} {a}-{b}: sd {s} mm",
                t["trial"]["name"]
            );
        }
        // A pair on two segments is not constant (the test can fail).
        assert!(sd(&c, "LKNE", "LANK") > 0.0 && sd(&c, "LASI", "LKNE") > 5.0);
    }
}

/// The Harrington 2007 hip joint centres from the four pelvis markers,
/// written here from the paper's equations and the Plug-in Gait pelvis
/// frame, independently of `src/fixtures`.
fn harrington(lasi: [f64; 3], rasi: [f64; 3], lpsi: [f64; 3], rpsi: [f64; 3]) -> [[f64; 3]; 2] {
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let mid = |a: [f64; 3], b: [f64; 3]| {
        [
            (a[0] + b[0]) / 2.0,
            (a[1] + b[1]) / 2.0,
            (a[2] + b[2]) / 2.0,
        ]
    };
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let norm = |a: [f64; 3]| {
        let n = dot(a, a).sqrt();
        [a[0] / n, a[1] / n, a[2] / n]
    };
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let origin = mid(lasi, rasi);
    let y = norm(sub(lasi, rasi)); // left
    let back = sub(origin, mid(lpsi, rpsi));
    let k = dot(back, y);
    let x = norm([back[0] - k * y[0], back[1] - k * y[1], back[2] - k * y[2]]); // anterior
    let z = cross(x, y); // up
    let pw = dist(lasi, rasi);
    let pd = dist(origin, mid(lpsi, rpsi));
    let at = |lateral: f64| {
        let (a, b, c) = (
            -0.24 * pd - 9.9,
            lateral * (0.33 * pw + 7.3),
            -0.30 * pw - 10.9,
        );
        [0, 1, 2].map(|i| origin[i] + a * x[i] + b * y[i] + c * z[i])
    };
    [at(1.0), at(-1.0)]
}

#[test]
fn markers_follow_harrington_and_plug_in_gait() {
    for (c, t) in common::noise_free_walks(poulaine::fixtures::capture::Vertical::Z, None) {
        let name = t["trial"]["name"].as_str().unwrap().to_string();
        let s = &t["subject"];
        let r = f(&s["marker_diameter_mm"]) / 2.0;
        let fr = &t["frames"];
        for frame in (0..c.points.frames).step_by(7) {
            let m = |l: &str| marker(&c, l, frame).unwrap();
            let hjc = harrington(m("LASI"), m("RASI"), m("LPSI"), m("RPSI"));
            for (i, side) in ["left", "right"].iter().enumerate() {
                let truth_hjc = xyz(&fr["hip_joint_centre"][side][frame]);
                let e = dist(hjc[i], truth_hjc);
                assert!(e < 0.05, "{name} {side} HJC off by {e} mm at {frame}");
                let l = if i == 0 { "L" } else { "R" };
                let kjc = xyz(&fr["knee_joint_centre"][side][frame]);
                let ajc = xyz(&fr["ankle_joint_centre"][side][frame]);
                // Lateral markers at half the width plus the marker radius.
                let dk = dist(m(&format!("{l}KNE")), kjc);
                let da = dist(m(&format!("{l}ANK")), ajc);
                assert!(
                    (dk - (f(&s["knee_width_mm"]) / 2.0 + r)).abs() < 0.03,
                    "{name} KNE {dk}"
                );
                assert!(
                    (da - (f(&s["ankle_width_mm"]) / 2.0 + r)).abs() < 0.03,
                    "{name} ANK {da}"
                );
                // ... at right angles to the femur and tibia.
                let cos = |a: [f64; 3], o: [f64; 3], b: [f64; 3]| {
                    let u = [a[0] - o[0], a[1] - o[1], a[2] - o[2]];
                    let v = [b[0] - o[0], b[1] - o[1], b[2] - o[2]];
                    (u[0] * v[0] + u[1] * v[1] + u[2] * v[2])
                        / ((u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt()
                            * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
                };
                assert!(cos(truth_hjc, kjc, m(&format!("{l}KNE"))).abs() < 1e-3);
                assert!(cos(kjc, ajc, m(&format!("{l}ANK"))).abs() < 1e-3);
                // Rigid femur and tibia.
                assert!((dist(truth_hjc, kjc) - f(&s["femur_mm"])).abs() < 0.03);
                assert!((dist(kjc, ajc) - f(&s["tibia_mm"])).abs() < 0.03);
            }
        }
    }
}

/// Linear interpolation of `v` (one value per frame of the cycle
/// a..b) at percent `p` of the cycle.
fn at_percent(v: &[Value], a: usize, b: usize, p: f64) -> f64 {
    let x = a as f64 + p / 100.0 * (b - a) as f64;
    let i = x.floor() as usize;
    let w = x - i as f64;
    let y0 = f(&v[i]);
    let y1 = f(&v[(i + 1).min(v.len() - 1)]);
    y0 + w * (y1 - y0)
}

#[test]
fn joint_angles_are_inside_normative_bands() {
    // Features of the normative adult sagittal curves (Perry & Burnfield,
    // Gait Analysis, 2nd ed. 2010; Kadaba et al. 1990, J Orthop Res
    // 8:383), with bands about ±2 SD wide. For bent walks the stance knee
    // and hip are shifted by the requested posture.
    let mut checked = 0;
    for (_, t) in committed("walks") {
        let name = t["trial"]["name"].as_str().unwrap().to_string();
        let knee_mid = f(&t["walk"]["knee_midstance_deg"]);
        let hip_mid = f(&t["walk"]["hip_midstance_deg"]);
        let shift = knee_mid - 15.0;
        let relative = f(&t["walk"]["step_length_mm"])
            / (f(&t["subject"]["femur_mm"]) + f(&t["subject"]["tibia_mm"]));
        let a = &t["frames"]["angles_deg"];
        for c in t["cycles"].as_array().unwrap() {
            let side = c["side"].as_str().unwrap().to_lowercase();
            let (s, e) = (u(&c["foot_strike_frame"]), u(&c["next_foot_strike_frame"]));
            let series = |k: &str| a[k][&side].as_array().unwrap().clone();
            let (knee, hip, ankle) = (
                series("knee_flexion"),
                series("hip_flexion"),
                series("ankle_dorsiflexion"),
            );
            let curve = |v: &[Value]| {
                (0..=100)
                    .map(|p| at_percent(v, s, e, p as f64))
                    .collect::<Vec<f64>>()
            };
            let (knee, hip, ankle) = (curve(&knee), curve(&hip), curve(&ankle));
            let argmax = |v: &[f64], r: std::ops::Range<usize>| {
                r.max_by(|&i, &j| v[i].total_cmp(&v[j])).unwrap()
            };
            let min = |v: &[f64], r: std::ops::Range<usize>| {
                r.map(|i| v[i]).fold(f64::INFINITY, f64::min)
            };
            let max = |v: &[f64], r: std::ops::Range<usize>| {
                r.map(|i| v[i]).fold(f64::NEG_INFINITY, f64::max)
            };
            let ctx = format!("{name} {side} cycle at {s}");
            // Knee: loading-response peak 15–22° (+ shift) near 13 %,
            // swing peak 60–65° (up to 68° asked for bent walks) near 72 %.
            let lr = argmax(&knee, 3..30);
            assert!((5..=22).contains(&lr), "{ctx}: knee stance peak at {lr} %");
            assert!(
                (12.0 + shift..=25.0 + shift).contains(&knee[lr]),
                "{ctx}: knee stance peak {} (shift {shift})",
                knee[lr]
            );
            let sw = argmax(&knee, 55..95);
            assert!((66..=79).contains(&sw), "{ctx}: knee swing peak at {sw} %");
            assert!(
                (57.0..=72.0).contains(&knee[sw]),
                "{ctx}: knee swing peak {}",
                knee[sw]
            );
            assert!(min(&knee, 0..101) > -2.0, "{ctx}: knee hyperextends");
            assert!(
                min(&knee, 85..101) < 20.0 + shift,
                "{ctx}: knee not extended before strike"
            );
            // Hip: flexed at foot strike, extending through stance, flexing
            // in swing; the range of a normal walk, shifted by posture.
            let hshift = hip_mid - 15.0;
            assert!(
                (15.0 + hshift..=48.0 + hshift).contains(&hip[0]),
                "{ctx}: hip at strike {}",
                hip[0]
            );
            // Short steps extend the hip less.
            let short = 10.0 * (1.2 - relative).max(0.0);
            let h_ext = min(&hip, 35..65);
            assert!(
                (-25.0 + hshift..=5.0 + hshift + short).contains(&h_ext),
                "{ctx}: hip extension {h_ext}"
            );
            assert!(
                max(&hip, 75..100) > hip[0] - 5.0,
                "{ctx}: hip does not flex in swing"
            );
            // Ankle: near neutral at strike, dorsiflexing in stance,
            // plantarflexed around foot off, back to neutral in swing.
            assert!(
                (-12.0..=12.0 + 0.5 * shift).contains(&ankle[0]),
                "{ctx}: ankle at strike {}",
                ankle[0]
            );
            assert!(
                (3.0..=28.0 + 0.5 * shift).contains(&max(&ankle, 10..50)),
                "{ctx}: stance dorsiflexion"
            );
            // Push-off: plantarflexion around foot off on strides of normal
            // length; short slow steps push off little (Perry & Burnfield).
            let push = min(&ankle, 50..75);
            let most = if relative > 1.2 { -5.0 } else { 12.0 };
            assert!(
                (-40.0..=most).contains(&push),
                "{ctx}: push-off {push} (relative step {relative})"
            );
            assert!(
                (-10.0..=15.0).contains(&ankle[85]),
                "{ctx}: ankle in late swing {}",
                ankle[85]
            );
            checked += 1;
        }
        // Pelvis: a few degrees of obliquity and rotation, tilt 0–35°.
        for (k, lo, hi) in [
            ("pelvis_obliquity", -8.0, 8.0),
            ("pelvis_rotation", -8.0, 8.0),
            ("pelvis_tilt", -5.0, 35.0),
        ] {
            for v in a[k].as_array().unwrap() {
                assert!((lo..=hi).contains(&f(v)), "{name} {k} {v}");
            }
        }
    }
    assert_eq!(checked, 80);
}

#[test]
fn events_fall_at_their_kinematic_moments() {
    // Zeni et al. 2008: foot strike at the maximum of the heel's lead over
    // the sacrum (mid-PSIS) along the direction of travel, foot off at the
    // minimum of the toe's. Computed from the markers, not from the truth.
    let mut worst = [0.0f64; 2];
    for (path, t) in committed("walks") {
        let c = c3d::read_file(&path).unwrap();
        let n = c.points.frames;
        let sacrum = |fr: usize| {
            let a = marker(&c, "LPSI", fr).unwrap();
            let b = marker(&c, "RPSI", fr).unwrap();
            [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0]
        };
        let (s0, s1) = (sacrum(0), sacrum(n - 1));
        let l = ((s1[0] - s0[0]).powi(2) + (s1[1] - s0[1]).powi(2)).sqrt();
        let dir = [(s1[0] - s0[0]) / l, (s1[1] - s0[1]) / l];
        let lead = |m: &str, fr: usize| {
            let p = marker(&c, m, fr).unwrap();
            let s = sacrum(fr);
            (p[0] - s[0]) * dir[0] + (p[1] - s[1]) * dir[1]
        };
        for e in t["events"].as_array().unwrap() {
            let fr = u(&e["frame"]);
            let side = &e["context"].as_str().unwrap()[..1];
            if fr < 8 || fr + 8 >= n {
                continue;
            }
            let (m, sign) = if e["label"] == "Foot Strike" {
                (format!("{side}HEE"), 1.0)
            } else {
                (format!("{side}TOE"), -1.0)
            };
            let best = (fr - 8..=fr + 8)
                .max_by(|&a, &b| (sign * lead(&m, a)).total_cmp(&(sign * lead(&m, b))))
                .unwrap();
            let off = best as f64 - fr as f64;
            let strike = e["label"] == "Foot Strike";
            worst[usize::from(!strike)] = worst[usize::from(!strike)].max(off.abs());
            // Zeni's events are turning points relative to the pelvis: in
            // slow and bent walks the heel's lead peaks a few frames before
            // the strike, and the toe's trail after the forefoot has left
            // the floor (measured here: up to 4 and 8 frames).
            let (lo, hi) = if strike { (-5.0, 3.0) } else { (-3.0, 8.0) };
            assert!(
                (lo..=hi).contains(&off),
                "{}: {} {} at {fr}, Zeni finds {best}",
                t["trial"]["name"],
                e["label"],
                e["context"]
            );
            // Written at the frame nearest the true instant.
            let exact = f(&e["exact_time_s"]) * c.rate;
            assert!((exact - fr as f64).abs() <= 0.5 + 1e-9);
            assert!((f(&e["time_s"]) - fr as f64 / c.rate).abs() < 1e-9);
        }
        // At a foot strike the heel is at its lowest of the stance (within
        // the marker's height above the sole and the noise).
        for cy in t["cycles"].as_array().unwrap() {
            let side = &cy["side"].as_str().unwrap()[..1];
            let a = u(&cy["foot_strike_frame"]);
            let z = |fr: usize| marker(&c, &format!("{side}HEE"), fr).unwrap()[2];
            let low = (a..u(&cy["foot_off_frame"]))
                .map(z)
                .fold(f64::INFINITY, f64::min);
            let before = z(a.saturating_sub(10));
            assert!(
                z(a) - low < 15.0 && before - low > 5.0,
                "{}: heel at strike",
                t["trial"]["name"]
            );
        }
    }
    eprintln!("largest Zeni offsets (strike, off): {worst:?} frames");
}

#[test]
fn characteristic_points_follow_their_definitions() {
    for (_, t) in committed("walks") {
        for c in t["cycles"].as_array().unwrap() {
            let side = c["side"].as_str().unwrap().to_lowercase();
            let p = t["frames"]["poulaine"][&side].as_array().unwrap();
            let (a, b, off) = (
                u(&c["foot_strike_frame"]),
                u(&c["next_foot_strike_frame"]),
                u(&c["foot_off_frame"]),
            );
            let coord = |i: usize, k: usize| f(&p[i][k]);
            let by = |k: usize, sign: f64| {
                (a..b)
                    .max_by(|&i, &j| (sign * coord(i, k)).total_cmp(&(sign * coord(j, k))))
                    .unwrap()
            };
            assert_eq!(u(&c["p1_frame"]), by(2, 1.0));
            assert_eq!(u(&c["p2_frame"]), by(0, 1.0));
            assert_eq!(u(&c["p4_frame"]), by(0, -1.0));
            let p3 = (a..off)
                .min_by(|&i, &j| coord(i, 0).abs().total_cmp(&coord(j, 0).abs()))
                .unwrap();
            assert_eq!(u(&c["p3_frame"]), p3);
            // Around the cycle from P1: P2, P3, P4.
            let rel = |k: &str| (u(&c[k]) + (b - a) - u(&c["p1_frame"])) % (b - a);
            assert!(
                rel("p2_frame") < rel("p3_frame") && rel("p3_frame") < rel("p4_frame"),
                "{c}"
            );
            // P1 in swing, P3 in stance.
            assert!(u(&c["p1_frame"]) > off);
            // The poulaine is the ankle relative to the mid-hip point.
            let hip = &t["frames"]["hip_joint_centre"];
            let i = u(&c["p3_frame"]);
            let mid = [0, 1, 2].map(|k| (f(&hip["left"][i][k]) + f(&hip["right"][i][k])) / 2.0);
            let ankle = xyz(&t["frames"]["ankle_joint_centre"][&side][i]);
            let d = dist(ankle, mid);
            assert!((d - f(&c["posture_distance_mm"])).abs() < 0.05);
        }
    }
}

#[test]
fn headings_and_the_vertical_axis_are_respected() {
    let heading_of = |c: &C3d, vertical: usize| {
        let pelvis = |fr: usize| {
            let ms = ["LASI", "RASI", "LPSI", "RPSI"].map(|m| marker(c, m, fr).unwrap());
            [0, 1, 2].map(|k| ms.iter().map(|p| p[k]).sum::<f64>() / 4.0)
        };
        let (a, b) = (pelvis(0), pelvis(c.points.frames - 1));
        let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        assert!(
            d[vertical].abs() < 30.0,
            "the pelvis climbs along the vertical"
        );
        // The vertical: pelvis markers far above the ankles along it.
        let up = marker(c, "LASI", 0).unwrap()[vertical] - marker(c, "LANK", 0).unwrap()[vertical];
        assert!(
            up > 500.0,
            "pelvis {up} mm above the ankle along axis {vertical}"
        );
        if vertical == 2 {
            d[1].atan2(d[0]).to_degrees()
        } else {
            (-d[2]).atan2(d[0]).to_degrees()
        }
    };
    for (path, t) in committed("walks") {
        let c = c3d::read_file(&path).unwrap();
        let want = f(&t["trial"]["heading_deg"]);
        let got = heading_of(&c, 2);
        let diff = ((got - want + 540.0) % 360.0) - 180.0;
        assert!(
            diff.abs() < 1.0,
            "{}: heading {got}, wanted {want}",
            t["trial"]["name"]
        );
    }
    let out = tmp("heading");
    let o = poulaine(&[
        "fixtures",
        "--out",
        out.to_str().unwrap(),
        "--subjects",
        "1",
        "--walks",
        "1",
        "--heading",
        "-30",
        "--vertical",
        "y",
        "--no-prefix",
        "--medial",
        "--rate",
        "120",
        "--storage",
        "int",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let c = c3d::read_file(out.join("S01_W1.c3d")).unwrap();
    assert_eq!(c.rate, 120.0);
    assert_eq!(c.storage, c3d::Storage::Int);
    assert_eq!(c.label(0), "LASI");
    assert!(marker(&c, "LKNM", 0).is_some() && marker(&c, "RMED", 0).is_some());
    let got = heading_of(&c, 1);
    assert!((got + 30.0).abs() < 1.0, "heading {got}");
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn gaps_hide_exactly_the_samples_the_truth_lists() {
    let clean = committed("walks");
    let gapped = committed("walks-gapped");
    let (mut short, mut long, mut edge) = (0, 0, 0);
    for ((cp, ct), (gp, gt)) in clean.iter().zip(&gapped) {
        let name = gt["trial"]["name"].as_str().unwrap().to_string();
        assert_eq!(ct["trial"]["name"], gt["trial"]["name"]);
        assert!(ct["gaps"].as_array().unwrap().is_empty());
        let c = c3d::read_file(cp).unwrap();
        let g = c3d::read_file(gp).unwrap();
        let n = g.points.frames;
        let mut hidden = vec![false; n * g.points.count];
        let mut trial_edge = false;
        for gap in gt["gaps"].as_array().unwrap() {
            let m = (0..g.points.count)
                .find(|&i| g.normalised_label(i) == gap["marker"].as_str().unwrap())
                .unwrap();
            let (a, b) = (u(&gap["first_frame"]), u(&gap["last_frame"]));
            let len = b - a + 1;
            short += usize::from(len <= 10);
            long += usize::from(len >= 50);
            if a == 0 || b == n - 1 {
                trial_edge = true;
            }
            for (k, fr) in (a..=b).enumerate() {
                hidden[fr * g.points.count + m] = true;
                // The truth is where the clean capture measured, within the noise.
                let truth = xyz(&gap["positions"][k]);
                let seen = marker(&c, gap["marker"].as_str().unwrap(), fr).unwrap();
                assert!(
                    dist(truth, seen) < 3.5,
                    "{name} {}: truth {truth:?} seen {seen:?}",
                    gap["marker"]
                );
            }
        }
        edge += usize::from(trial_edge);
        for fr in 0..n {
            for m in 0..g.points.count {
                let (a, b) = (c.points.sample(fr, m), g.points.sample(fr, m));
                if hidden[fr * g.points.count + m] {
                    assert!(b[3] < 0.0, "{name}: hidden sample valid");
                } else {
                    assert_eq!(
                        a, b,
                        "{name}: a measured sample differs from the clean capture"
                    );
                }
            }
        }
    }
    assert!(
        short > 40 && long >= 3 && edge >= 20,
        "short {short}, long {long}, trials with edge gaps {edge}"
    );
}

#[test]
fn ezc3d_reads_every_fixture_as_we_do() {
    let mut paths = Vec::new();
    for (folder, _) in FOLDERS {
        paths.extend(committed(folder).into_iter().map(|(p, _)| p));
    }
    let theirs = read_with("ezc3d", &paths);
    assert_eq!(theirs.len(), 40);
    for (path, e) in paths.iter().zip(&theirs) {
        let c = c3d::read_file(path).unwrap();
        let name = path.display();
        assert_eq!(u(&e["frames"]), c.points.frames, "{name}");
        assert_eq!(u(&e["points"]), c.points.count, "{name}");
        assert_eq!(f(&e["rate"]), c.rate, "{name}");
        for m in 0..c.points.count {
            assert_eq!(e["labels"][m].as_str().unwrap(), c.label(m), "{name}");
            let valid: Vec<usize> = (0..c.points.frames)
                .filter(|&fr| c.points.is_valid(fr, m))
                .collect();
            assert_eq!(u(&e["valid"][m]), valid.len(), "{name} {}", c.label(m));
            for k in 0..3 {
                let ours: f64 = valid
                    .iter()
                    .map(|&fr| f64::from(c.points.sample(fr, m)[k]))
                    .sum();
                assert!(
                    close(ours, f(&e["sum"][m][k])),
                    "{name} {} axis {k}: {ours} vs {}",
                    c.label(m),
                    e["sum"][m][k]
                );
            }
        }
        let ev = e["events"].as_array().unwrap();
        assert_eq!(ev.len(), c.events.len());
        for (a, b) in ev.iter().zip(&c.events) {
            assert_eq!(a["label"].as_str().unwrap(), b.label);
            assert_eq!(a["context"].as_str().unwrap(), b.context);
            assert!((f(&a["time"]) - b.time).abs() < 1e-5);
        }
        assert_eq!(
            f(&e["processing"]["LKNEEWIDTH"][0]) as f32,
            c.parameters
                .get("PROCESSING", "LKneeWidth")
                .unwrap()
                .as_f64()
                .unwrap() as f32
        );
    }
}

#[test]
fn inspect_shows_events_and_processing() {
    let (path, t) = committed("walks").swap_remove(0);
    let o = poulaine(&["inspect", path.to_str().unwrap()]);
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    for needle in [
        "Foot Strike",
        "Foot Off",
        "Left",
        "Right",
        "LKNEEWIDTH",
        "MARKERDIAMETER",
        "INTERASISDISTANCE",
        "S01:LASI",
    ] {
        assert!(text.contains(needle), "inspect lacks {needle}:\n{text}");
    }
    let knee = f(&t["subject"]["knee_width_mm"]);
    assert!(
        text.contains(
            &format!("{}", knee as f32 as f64)
                .chars()
                .take(5)
                .collect::<String>()
        ),
        "{text}"
    );
    let o = poulaine(&["inspect", "--json", path.to_str().unwrap()]);
    let j: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        j["events"].as_array().unwrap().len(),
        t["events"].as_array().unwrap().len()
    );
}

#[test]
fn other_skeletons_and_bad_arguments() {
    let out = tmp("kinds");
    for (kind, femur, tibia) in [("australopithecus", 280.0, 240.0), ("child", 0.0, 0.0)] {
        let o = poulaine(&[
            "fixtures",
            "--out",
            out.to_str().unwrap(),
            "--subjects",
            "3",
            "--walks",
            "2",
            "--skeleton",
            kind,
        ]);
        assert!(
            o.status.success(),
            "{kind}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        for i in 1..=3 {
            let t: Value = serde_json::from_str(
                &std::fs::read_to_string(out.join(format!("truth/S0{i}_W2.json"))).unwrap(),
            )
            .unwrap();
            let (fm, tb) = (f(&t["subject"]["femur_mm"]), f(&t["subject"]["tibia_mm"]));
            if femur > 0.0 {
                assert!(
                    (fm - femur).abs() < 20.0 && (tb - tibia).abs() < 20.0,
                    "{kind}: {fm} {tb}"
                );
            } else {
                assert!(fm < 360.0 && fm > 230.0, "{kind}: femur {fm}");
            }
            assert_eq!(t["subject"]["kind"], kind);
        }
        std::fs::remove_dir_all(&out).ok();
    }
    for bad in [
        &["--rate", "0"][..],
        &["--noise=-1"],
        &["--subjects", "0"],
        &["--cycles", "0"],
    ] {
        let mut args = vec!["fixtures", "--out", out.to_str().unwrap()];
        args.extend(bad);
        let o = poulaine(&args);
        assert_eq!(o.status.code(), Some(2), "{bad:?}");
        // The message names the option (clap's or ours).
        let option = bad[0].split('=').next().unwrap();
        assert!(
            String::from_utf8_lossy(&o.stderr).contains(option),
            "{bad:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(!out.exists(), "{bad:?} wrote something");
    }
}
