//! Interpolation of a poulaine from a database built from the fixtures,
//! and its timing by the database's speed profile.

mod common;

use common::{poulaine, root, tmp};
use poulaine::db::{Db, read_table};
use poulaine::synth::interpolate::{Hypotheses, Method, Posture, interpolate, load_walks};

fn database() -> std::path::PathBuf {
    let db = tmp("synth-db");
    let o = poulaine(&[
        "db",
        "build",
        db.to_str().unwrap(),
        root().join("fixtures/walks").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    db
}

#[test]
fn a_stored_walks_own_hypotheses_give_back_its_model_and_timing_follows_the_profile() {
    let db = Db::at(&database());
    let walks = load_walks(&db, None).unwrap();
    assert!(walks.len() >= 70, "{} walks", walks.len());
    let mut checked = 0;
    for w in walks.iter().filter(|w| w.step_length_mm.is_some()).take(12) {
        // The walk's own skeleton and parameters: each axis's nearest walk
        // is itself (distance 0), the rescaling factors 1.
        let femur = w.leg_mm * 0.52;
        let h = Hypotheses {
            femur_mm: femur,
            tibia_mm: w.leg_mm - femur,
            step_length_mm: w.step_length_mm.unwrap(),
            step_width_mm: w.step_width_mm,
            posture: Posture::Distance(w.posture_mm),
        };
        let r = interpolate(&walks, &h, Method::Nearest).unwrap();
        for axis in 0..3 {
            assert_eq!(r.sources[axis][0].0, w.walk, "axis {axis}");
        }
        for k in 0..4 {
            for a in 0..3 {
                assert!((r.model.points[k][a] - w.model.points[k][a]).abs() < 1e-9);
                assert!((r.model.tangents[k][a] - w.model.tangents[k][a]).abs() < 1e-9);
            }
        }
        assert!(r.warnings.is_empty(), "{:?}", r.warnings);
        checked += 1;
    }
    assert!(checked >= 10);
    // A longer skeleton scales every walk; knn blends k walks per axis
    // with weights summing to 1; a step far outside the range is a
    // warning saying how far.
    let h = Hypotheses {
        femur_mm: 479.0,
        tibia_mm: 458.0,
        step_length_mm: 3000.0,
        step_width_mm: 105.0,
        posture: Posture::Angles {
            hip_deg: 22.2,
            knee_deg: -45.5,
        },
    };
    let r = interpolate(&walks, &h, Method::Knn(4)).unwrap();
    for axis in 0..3 {
        assert_eq!(r.sources[axis].len(), 4);
        let total: f64 = r.sources[axis].iter().map(|s| s.1).sum();
        assert!((total - 1.0).abs() < 1e-12);
    }
    assert!(
        r.warnings
            .iter()
            .any(|w| w.contains("step length") && w.contains("outside")),
        "{:?}",
        r.warnings
    );
    // P3's depth is the posture's: femur cos h + tibia cos(h + k).
    let depth = poulaine::synth::interpolate::p3_depth_mm(479.0, 458.0, 22.2, -45.5);
    assert!((-r.model.points[2][2] - depth).abs() < 1e-9);
    assert!(r.duration_s > 0.5 && r.duration_s < 2.0, "{}", r.duration_s);
    // Timing by the database's profile: the cycle starts at P1, and the
    // distance travelled along the loop by t* is ∫₀^t* v* (chords summed
    // over 2000 frames for the arc; the integral by the trapezoidal rule).
    let m = db.manifest(db.current().unwrap()).unwrap();
    let sp = read_table(&db, &m, "speed_profile").unwrap();
    let c = sp.lists("coefficients").unwrap()[0].clone();
    assert_eq!(c.len(), 21);
    let frames = 2000;
    let p = poulaine::synth::timing::timed_loop(&r.model, &c, frames);
    let d = |a: &[f64; 3], b: &[f64; 3]| (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt();
    assert!(d(&p[0], &r.model.points[0]) < 1e-9);
    let mut arc = vec![0.0];
    for i in 0..frames {
        let last = arc[i];
        arc.push(last + d(&p[i], &p[(i + 1) % frames]));
    }
    let v = |t: f64| poulaine::curve::chebyshev::eval(&c, t).max(0.0);
    let mut integral = vec![0.0];
    for i in 0..frames {
        let (t0, t1) = (i as f64 / frames as f64, (i + 1) as f64 / frames as f64);
        let last = integral[i];
        integral.push(last + (v(t0) + v(t1)) / 2.0 / frames as f64);
    }
    let worst = (0..=frames)
        .map(|i| (arc[i] / arc[frames] - integral[i] / integral[frames]).abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.005, "{worst}");
    // No database walk: a clear error.
    assert!(interpolate(&[], &h, Method::Nearest).is_err());
    let bad = Hypotheses {
        femur_mm: f64::NAN,
        ..h
    };
    assert!(interpolate(&walks, &bad, Method::Nearest).is_err());
}
