//! The joint angles extract stores beside each poulaine sample
//! (`poulaines.parquet`'s `*_deg` columns, `src/gait/angles.rs`) against
//! the synthetic walkers' truth: the generator's own joint angles, which
//! it posed the skeleton with before placing the markers. Read back by
//! pyarrow, and the truth's Plug-in Gait Cardan sequence of the pelvis
//! turned into the chain's by the script's own rotations, so that neither
//! the reader nor the conventions are the code under test's.

use crate::common;

use common::{ok, poulaine, python, s, tmp};

/// Per cycle: RMS and mean of (stored − truth) per angle, degrees.
const COMPARE: &str = r#"
import json, sys
import numpy as np
import pyarrow.parquet as pq
out, truth_dir = sys.argv[1], sys.argv[2]
p = pq.read_table(out + '/poulaines.parquet').to_pandas()
c = pq.read_table(out + '/cycles.parquet').to_pandas()
t = pq.read_table(out + '/trials.parquet').to_pandas()
names = ['pelvis_tilt', 'pelvis_obliquity', 'pelvis_rotation',
         'hip_flexion_l', 'hip_adduction_l', 'hip_rotation_l', 'knee_angle_l',
         'hip_flexion_r', 'hip_adduction_r', 'hip_rotation_r', 'knee_angle_r']
def rx(x): return np.array([[1, 0, 0], [0, np.cos(x), -np.sin(x)], [0, np.sin(x), np.cos(x)]])
def ry(x): return np.array([[np.cos(x), 0, np.sin(x)], [0, 1, 0], [-np.sin(x), 0, np.cos(x)]])
def rz(x): return np.array([[np.cos(x), -np.sin(x), 0], [np.sin(x), np.cos(x), 0], [0, 0, 1]])
rows = []
for _, cy in c.iterrows():
    path = t[t.trial == cy.trial].path.iloc[0]
    name = path.replace('\\', '/').split('/')[-1][:-4]
    a = json.load(open(truth_dir + '/' + name + '.json'))['frames']['angles_deg']
    s = p[(p.trial == cy.trial) & (p.side == cy.side) & (p.cycle == cy.cycle)]
    got = s[[n + '_deg' for n in names]].to_numpy()
    want = []
    for f in (cy.first_frame + s['sample'].to_numpy() - 1):
        tl, ob, ro = (np.radians(a[k][f]) for k in ('pelvis_tilt', 'pelvis_obliquity', 'pelvis_rotation'))
        # Plug-in Gait's pelvis R_y(tilt) R_x(obliquity) R_z(rotation),
        # read as the chain's R_z(rotation) R_x(obliquity) R_y(tilt).
        r = ry(tl) @ rx(ob) @ rz(ro)
        w = [np.degrees(np.arctan2(-r[2, 0], r[2, 2])), np.degrees(np.arcsin(r[2, 1])),
             np.degrees(np.arctan2(-r[0, 1], r[1, 1]))]
        for leg in ('left', 'right'):
            w += [a['hip_flexion'][leg][f], a['hip_adduction'][leg][f],
                  a['hip_rotation'][leg][f], -a['knee_flexion'][leg][f]]
        want.append(w)
    e = got - np.array(want)
    rows.append({'walk': name + '-' + cy.side + str(cy.cycle),
                 'rms': np.sqrt((e ** 2).mean(0)).tolist(), 'mean': e.mean(0).tolist()})
print(json.dumps(rows))
"#;

#[test]
fn stored_joint_angles_match_the_walkers_truth() {
    // Walkers of another seed, in a y-up lab at an odd heading, with and
    // without the medial markers (the knee axis from the epicondyles or
    // from the chord), overground and on a treadmill.
    for (tag, extra, treadmill) in [
        ("plain", vec!["--vertical", "y", "--heading", "37"], false),
        ("medial", vec!["--medial", "--heading", "-120"], false),
        ("treadmill", vec!["--treadmill"], true),
    ] {
        let dir = tmp(&format!("angles-{tag}"));
        let (caps, out) = (dir.join("caps"), dir.join("out"));
        let mut args = vec![
            "fixtures",
            "--out",
            s(&caps),
            "--subjects",
            "2",
            "--walks",
            "1",
            "--seed",
            "41",
        ];
        args.extend(extra.iter());
        ok(&poulaine(&args));
        let mut args = vec!["extract", s(&caps), "-o", s(&out)];
        if treadmill {
            args.extend(["--treadmill", "auto"]);
        }
        ok(&poulaine(&args));
        let o = python(COMPARE, &[s(&out), s(&caps.join("truth"))]);
        let text = ok(&o);
        let rows: serde_json::Value = serde_json::from_str(text.trim()).unwrap();
        let rows = rows.as_array().unwrap();
        assert!(rows.len() >= 4, "{tag}: {} cycles", rows.len());
        for r in rows {
            let walk = r["walk"].as_str().unwrap();
            for k in 0..11 {
                let (rms, mean) = (
                    r["rms"][k].as_f64().unwrap(),
                    r["mean"][k].as_f64().unwrap(),
                );
                // The markers carry 0.5 mm of noise: a hip rotation's
                // lever (the knee axis) makes it the noisiest, about 0.9°.
                assert!(rms < 1.5, "{tag} {walk}: angle {k} off by {rms:.2}° RMS");
                assert!(
                    mean.abs() < 0.5,
                    "{tag} {walk}: angle {k} biased by {mean:.2}°"
                );
            }
        }
    }
}
