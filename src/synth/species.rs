//! A species file (`species/*.json`): the secondary tasks' weights, the
//! joint limits, the rest posture, the body mass and the normative angle
//! ranges, as data. `human` is built in; any other is a file to edit
//! (`species/hominin-template.json`).

use std::collections::BTreeMap;

use serde::Deserialize;

use super::ik::{DOF, DOF_NAMES, Model, Q};

/// A species file.
#[derive(Clone, Debug, Deserialize)]
pub struct Species {
    /// Name.
    pub name: String,
    /// What it is and where its values come from.
    pub description: String,
    /// Body mass, kg (segment masses are its de Leva fractions).
    pub body_mass_kg: f64,
    /// Weights of f1 (joint limits), f2 (rotational kinetic energy, J),
    /// f3 (distance to rest, rad²).
    pub alpha: [f64; 3],
    /// Joint limits per DOF, degrees [lower, upper].
    pub limits_deg: BTreeMap<String, [f64; 2]>,
    /// Rest posture per DOF, degrees.
    pub rest_deg: BTreeMap<String, f64>,
    /// Normative ranges over the cycle per DOF, degrees [min, max].
    pub normative_ranges_deg: BTreeMap<String, [f64; 2]>,
    /// Where the normative ranges come from.
    pub normative_source: String,
    /// Time-varying normative bands over the cycle (optional).
    #[serde(default)]
    pub normative_curves: Option<super::norms::NormativeCurves>,
}

/// The built-in human file.
const HUMAN: &str = include_str!("../../species/human.json");

/// The built-in hominin template.
const HOMININ: &str = include_str!("../../species/hominin-template.json");

impl Species {
    /// `human` or `hominin-template` (built in) or the JSON file at
    /// `name`, checked: every DOF
    /// present, lower < upper, the rest posture within the limits, weights
    /// and mass positive numbers.
    pub fn load(name: &str) -> Result<Species, String> {
        let (text, source) = if name == "human" {
            (HUMAN.to_string(), "built-in human".to_string())
        } else if name == "hominin-template" {
            (HOMININ.to_string(), "built-in hominin-template".to_string())
        } else {
            (
                std::fs::read_to_string(name).map_err(|e| format!("{name}: cannot read: {e}"))?,
                name.to_string(),
            )
        };
        let s: Species = serde_json::from_str(&text)
            .map_err(|e| format!("{source}: not a species file: {e}"))?;
        s.check().map_err(|e| format!("{source}: {e}"))?;
        Ok(s)
    }

    fn check(&self) -> Result<(), String> {
        if !(self.body_mass_kg.is_finite() && self.body_mass_kg > 0.0) {
            return Err("body_mass_kg must be a positive number".into());
        }
        if self.alpha.iter().any(|a| !a.is_finite() || *a < 0.0) {
            return Err("alpha must be three non-negative numbers".into());
        }
        for n in DOF_NAMES {
            let [l, u] = *self
                .limits_deg
                .get(n)
                .ok_or_else(|| format!("limits_deg has no {n}"))?;
            if l.partial_cmp(&u) != Some(std::cmp::Ordering::Less) {
                return Err(format!("limits_deg.{n}: lower {l} is not below upper {u}"));
            }
            let r = *self
                .rest_deg
                .get(n)
                .ok_or_else(|| format!("rest_deg has no {n}"))?;
            if !(l..=u).contains(&r) {
                return Err(format!(
                    "rest_deg.{n} = {r} is outside its limits [{l}, {u}]"
                ));
            }
            let [a, b] = *self
                .normative_ranges_deg
                .get(n)
                .ok_or_else(|| format!("normative_ranges_deg has no {n}"))?;
            if a.partial_cmp(&b) != Some(std::cmp::Ordering::Less) {
                return Err(format!("normative_ranges_deg.{n}: {a} is not below {b}"));
            }
        }
        if let Some(c) = &self.normative_curves {
            c.check()?;
        }
        Ok(())
    }

    fn per_dof(&self, f: impl Fn(&str) -> f64) -> Q {
        let mut q = Q::zeros();
        for (i, n) in DOF_NAMES.iter().enumerate() {
            q[i] = f(n).to_radians();
        }
        q
    }

    /// The chain of this species for a skeleton of `femur_mm`, `tibia_mm`
    /// and `hip_width_mm`: its limits, rest posture and mass, de Leva's
    /// inertias.
    pub fn model(&self, femur_mm: f64, tibia_mm: f64, hip_width_mm: f64) -> Model {
        let mut m = Model::human(femur_mm, tibia_mm, hip_width_mm, self.body_mass_kg);
        m.lower = self.per_dof(|n| self.limits_deg[n][0]);
        m.upper = self.per_dof(|n| self.limits_deg[n][1]);
        m.rest = self.per_dof(|n| self.rest_deg[n]);
        m
    }

    /// Per DOF: the observed range of `angles` (degrees), the normative
    /// range, and whether the first lies within the second.
    pub fn against_norms(&self, angles: &[Q]) -> Vec<(String, [f64; 2], [f64; 2], bool)> {
        (0..DOF)
            .map(|k| {
                let n = DOF_NAMES[k];
                let lo = angles
                    .iter()
                    .map(|q| q[k].to_degrees())
                    .fold(f64::INFINITY, f64::min);
                let hi = angles
                    .iter()
                    .map(|q| q[k].to_degrees())
                    .fold(f64::NEG_INFINITY, f64::max);
                let band = self.normative_ranges_deg[n];
                (
                    n.to_string(),
                    [lo, hi],
                    band,
                    lo >= band[0] && hi <= band[1],
                )
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_human_file_and_the_template_load_and_bad_files_are_refused() {
        let h = Species::load("human").unwrap();
        let m = h.model(450.0, 430.0, 170.0);
        assert!(
            (m.upper[6] - 0.0).abs() < 1e-12 && (m.lower[6] + 140f64.to_radians()).abs() < 1e-12
        );
        let root = env!("CARGO_MANIFEST_DIR");
        let t = Species::load(&format!("{root}/species/hominin-template.json")).unwrap();
        assert!(t.rest_deg["knee_angle_l"] < h.rest_deg["knee_angle_l"]);
        let dir = std::env::temp_dir().join(format!("poulaine-species-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let bad = dir.join("bad.json");
        let text = HUMAN.replace("\"knee_angle_r\": -5", "\"knee_angle_r\": 10");
        std::fs::write(&bad, text).unwrap();
        let e = Species::load(bad.to_str().unwrap()).unwrap_err();
        assert!(
            e.contains("rest_deg.knee_angle_r") && e.contains("outside"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).ok();
        assert!(
            Species::load("/nonexistent/x.json")
                .unwrap_err()
                .contains("cannot read")
        );
    }
}
