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
    /// f3's weight when its rest posture is the database's posture prior
    /// (`--prior database`, `synth::prior`) instead of `alpha`'s third:
    /// a posture measured on people walking deserves more trust than one
    /// standing rest posture (leaving subjects out, 20 brings the synthetic
    /// walkers' seven DOF from 2.6° at 1 to 1.4°). None: `alpha`'s third.
    #[serde(default)]
    pub alpha_prior: Option<f64>,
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

/// Why a species file cannot be used: each variant names the file (its
/// path, or `built-in human` for an embedded one).
///
/// The cause (an I/O or JSON error) is part of the message and not a
/// [`std::error::Error::source`]: callers print the error alone (`{e}`,
/// after `--species: `) as well as through a chain, and either way the
/// cause shows once.
#[derive(Debug, thiserror::Error)]
pub enum SpeciesError {
    /// The file could not be read.
    #[error("{file}: cannot read: {io}")]
    Read {
        /// The file.
        file: String,
        /// The read's error.
        io: std::io::Error,
    },
    /// The file is not JSON of a species file's shape (the JSON error
    /// gives the line and column).
    #[error("{file}: not a species file: {json}")]
    Parse {
        /// The file.
        file: String,
        /// Where and why parsing stopped.
        json: serde_json::Error,
    },
    /// A field is missing or holds a value the synthesis cannot use.
    #[error("{file}: {error}")]
    Field {
        /// The file.
        file: String,
        /// Which field, and what is wrong with it.
        error: FieldError,
    },
}

/// A field of a species file that is missing or out of range, named by
/// its path in the file (`rest_deg.knee_angle_r`,
/// `normative_curves.band_sd`), so that the user knows what to edit.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum FieldError {
    /// A table of the file lacks an entry.
    #[error("{field} has no {key}")]
    Missing {
        /// The table (`limits_deg`).
        field: String,
        /// The entry it lacks (a DOF or curve name).
        key: String,
    },
    /// A value is out of its range, or values out of order.
    #[error("{field}: {problem}")]
    Invalid {
        /// The field (`limits_deg.knee_angle_l`).
        field: String,
        /// What is wrong, and the values.
        problem: String,
    },
}

impl FieldError {
    /// [`FieldError::Missing`]: `field` has no `key`.
    pub(crate) fn missing(field: &str, key: &str) -> FieldError {
        FieldError::Missing {
            field: field.into(),
            key: key.into(),
        }
    }

    /// [`FieldError::Invalid`]: `field` is wrong as `problem` says.
    pub(crate) fn invalid(field: impl Into<String>, problem: impl Into<String>) -> FieldError {
        FieldError::Invalid {
            field: field.into(),
            problem: problem.into(),
        }
    }
}

/// The built-in human file.
const HUMAN: &str = include_str!("../../species/human.json");

/// The built-in hominin template.
const HOMININ: &str = include_str!("../../species/hominin-template.json");

impl Species {
    /// `human` or `hominin-template` (built in) or the JSON file at
    /// `name`, checked: every DOF
    /// present, lower < upper, the rest posture within the limits, weights
    /// and mass positive numbers. The error names the file and the field.
    pub fn load(name: &str) -> Result<Species, SpeciesError> {
        let (text, file) = if name == "human" {
            (HUMAN.to_string(), "built-in human".to_string())
        } else if name == "hominin-template" {
            (HOMININ.to_string(), "built-in hominin-template".to_string())
        } else {
            (
                std::fs::read_to_string(name).map_err(|io| SpeciesError::Read {
                    file: name.to_string(),
                    io,
                })?,
                name.to_string(),
            )
        };
        let s: Species = match serde_json::from_str(&text) {
            Ok(s) => s,
            Err(json) => return Err(SpeciesError::Parse { file, json }),
        };
        match s.check() {
            Ok(()) => Ok(s),
            Err(error) => Err(SpeciesError::Field { file, error }),
        }
    }

    fn check(&self) -> Result<(), FieldError> {
        if !(self.body_mass_kg.is_finite() && self.body_mass_kg > 0.0) {
            return Err(FieldError::invalid(
                "body_mass_kg",
                "must be a positive number",
            ));
        }
        if self.alpha.iter().any(|a| !a.is_finite() || *a < 0.0) {
            return Err(FieldError::invalid(
                "alpha",
                "must be three non-negative numbers",
            ));
        }
        if self.alpha_prior.is_some_and(|a| !a.is_finite() || a < 0.0) {
            return Err(FieldError::invalid(
                "alpha_prior",
                "must be a non-negative number",
            ));
        }
        for n in DOF_NAMES {
            let [l, u] = *self
                .limits_deg
                .get(n)
                .ok_or_else(|| FieldError::missing("limits_deg", n))?;
            if l.partial_cmp(&u) != Some(std::cmp::Ordering::Less) {
                return Err(FieldError::invalid(
                    format!("limits_deg.{n}"),
                    format!("lower {l} is not below upper {u}"),
                ));
            }
            let r = *self
                .rest_deg
                .get(n)
                .ok_or_else(|| FieldError::missing("rest_deg", n))?;
            if !(l..=u).contains(&r) {
                return Err(FieldError::invalid(
                    format!("rest_deg.{n}"),
                    format!("{r} is outside its limits [{l}, {u}]"),
                ));
            }
            let [a, b] = *self
                .normative_ranges_deg
                .get(n)
                .ok_or_else(|| FieldError::missing("normative_ranges_deg", n))?;
            if a.partial_cmp(&b) != Some(std::cmp::Ordering::Less) {
                return Err(FieldError::invalid(
                    format!("normative_ranges_deg.{n}"),
                    format!("{a} is not below {b}"),
                ));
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
            matches!(&e, SpeciesError::Field { file, error: FieldError::Invalid { field, .. } }
                if file == bad.to_str().unwrap() && field == "rest_deg.knee_angle_r"),
            "{e:?}"
        );
        assert_eq!(
            e.to_string(),
            format!(
                "{}: rest_deg.knee_angle_r: 10 is outside its limits [-140, 0]",
                bad.display()
            )
        );
        // A file that is not JSON: serde's line and column, once.
        std::fs::write(&bad, "{\"name\": ").unwrap();
        let e = Species::load(bad.to_str().unwrap()).unwrap_err();
        let text = e.to_string();
        assert!(
            text.starts_with(&format!("{}: not a species file: ", bad.display()))
                && text.matches("line 1 column").count() == 1,
            "{text}"
        );
        assert!(std::error::Error::source(&e).is_none());
        std::fs::remove_dir_all(&dir).ok();
        let e = Species::load("/nonexistent/x.json").unwrap_err();
        assert!(
            matches!(&e, SpeciesError::Read { io, .. } if io.kind() == std::io::ErrorKind::NotFound)
        );
        assert!(
            e.to_string()
                .starts_with("/nonexistent/x.json: cannot read: "),
            "{e}"
        );
    }

    #[test]
    fn a_missing_or_bad_normative_curve_names_its_field() {
        let mut h = Species::load("human").unwrap();
        let Some(c) = h.normative_curves.as_mut() else {
            panic!("the human file has normative curves");
        };
        c.sd_deg.remove("knee_angle");
        assert_eq!(
            h.check(),
            Err(FieldError::missing("normative_curves.sd_deg", "knee_angle"))
        );
        let mut h = Species::load("human").unwrap();
        h.body_mass_kg = -1.0;
        assert_eq!(
            h.check().unwrap_err().to_string(),
            "body_mass_kg: must be a positive number"
        );
    }
}
