//! Marker sets as data (`markersets/*.json`): which labels are physical
//! markers and which segment each belongs to. Plug-in Gait lower body
//! (and its full-body extension), Helen Hayes, ISB/CAST, OpenSim's and a
//! Qualisys-style lower body are built in (the files are embedded at
//! compile time).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

/// A marker set: segments of marker labels (no subject prefix), and the
/// labels each anatomical role (Plug-in Gait names: LASI, RKNE, ...) may
/// carry in a lab's files.
#[derive(Clone, Debug, Deserialize)]
pub struct MarkerSet {
    /// Display name.
    pub name: String,
    /// Segment name → its markers.
    pub segments: BTreeMap<String, Vec<String>>,
    /// Role → the labels that carry it, first match wins (case-insensitive).
    #[serde(default)]
    pub roles: BTreeMap<String, Vec<String>>,
    /// A built-in set this one adds to (`"extends": "plug-in-gait"`): its
    /// segments and roles come first, this set's replace those of the same
    /// name and add the others. Merged on loading (the name is kept).
    #[serde(default)]
    pub extends: Option<String>,
}

/// Why a marker set cannot be loaded: each variant names the file (or the
/// built-in set).
///
/// The cause (an I/O or JSON error) is part of the message and not a
/// [`std::error::Error::source`]: callers print the error alone (`{e}`,
/// after `--markerset: `) as well as through a chain, and either way the
/// cause shows once.
#[derive(Debug, thiserror::Error)]
pub enum MarkerSetError {
    /// A built-in set does not parse: a defect of the build, which the
    /// unit tests catch.
    #[error("built-in {name}: {json}")]
    BuiltIn {
        /// The set's name in [`BUILT_IN`].
        name: &'static str,
        /// Where and why parsing stopped.
        json: serde_json::Error,
    },
    /// The file could not be read.
    #[error("{}: cannot read the marker set: {io}", file.display())]
    Read {
        /// The file.
        file: PathBuf,
        /// The read's error.
        io: std::io::Error,
    },
    /// The file is not JSON of a marker set's shape (the JSON error gives
    /// the line and column).
    #[error("{}: not a marker set ({json})", file.display())]
    Parse {
        /// The file.
        file: PathBuf,
        /// Where and why parsing stopped.
        json: serde_json::Error,
    },
    /// The set extends a set that is not built in.
    #[error("{}: \"extends\": \"{base}\" is not a built-in marker set ({})", file.display(), built_in_names())]
    UnknownBase {
        /// The file (or the built-in set's name).
        file: PathBuf,
        /// The name it gave.
        base: String,
    },
}

/// The built-in sets' names, for an error.
fn built_in_names() -> String {
    BUILT_IN
        .iter()
        .map(|(n, _)| *n)
        .collect::<Vec<_>>()
        .join(", ")
}

/// The built-in Plug-in Gait lower-body set (with the CGM 2.x extras).
pub const PLUG_IN_GAIT: &str = include_str!("../markersets/plug-in-gait.json");
/// The built-in set for lowercase, underscore labels (`l_asis`), as in
/// the corpus's Qualisys-style `Capture0002.c3d`.
pub const QUALISYS: &str = include_str!("../markersets/qualisys-lower-body.json");

/// The built-in sets, by the name `--markerset` takes, in the order
/// [`MarkerSet::choose`] prefers them on a tie.
pub const BUILT_IN: [(&str, &str); 6] = [
    ("plug-in-gait", PLUG_IN_GAIT),
    (
        "plug-in-gait-full-body",
        include_str!("../markersets/plug-in-gait-full-body.json"),
    ),
    (
        "helen-hayes",
        include_str!("../markersets/helen-hayes.json"),
    ),
    ("isb-cast", include_str!("../markersets/isb-cast.json")),
    ("opensim", include_str!("../markersets/opensim.json")),
    ("qualisys-lower-body", QUALISYS),
];

/// The roles a capture needs for its poulaines (the hip, knee and ankle
/// joint centres of both legs), besides a back pelvis marker (LPSI and
/// RPSI, or SACR).
pub const REQUIRED_ROLES: [&str; 6] = ["LASI", "RASI", "LKNE", "LANK", "RKNE", "RANK"];

/// Roles that make a capture's analysis better when present (events from
/// the heel and toe, joint centres from medial landmarks).
pub const USEFUL_ROLES: [&str; 8] = [
    "LHEE", "RHEE", "LTOE", "RTOE", "LKNM", "RKNM", "LMED", "RMED",
];

/// The name of the set that is chosen per capture from its labels.
pub const AUTO: &str = "auto";

impl MarkerSet {
    /// The built-in Plug-in Gait lower-body set.
    pub fn plug_in_gait() -> MarkerSet {
        // The embedded file is checked by a unit test.
        serde_json::from_str(PLUG_IN_GAIT).unwrap_or_else(|_| MarkerSet {
            name: "empty".into(),
            segments: BTreeMap::new(),
            roles: BTreeMap::new(),
            extends: None,
        })
    }

    /// `auto` (the set chosen per capture, [`MarkerSet::for_labels`]), a
    /// built-in set by name ([`BUILT_IN`]; `pig` for Plug-in Gait), or a
    /// JSON file of the same shape. The error names the file.
    pub fn load(name_or_file: &str) -> Result<MarkerSet, MarkerSetError> {
        if name_or_file.eq_ignore_ascii_case(AUTO) {
            return Ok(MarkerSet {
                name: AUTO.into(),
                segments: BTreeMap::new(),
                roles: BTreeMap::new(),
                extends: None,
            });
        }
        if name_or_file.eq_ignore_ascii_case("pig") {
            return Ok(MarkerSet::plug_in_gait());
        }
        if let Some(&(name, _)) = BUILT_IN
            .iter()
            .find(|(n, _)| n.eq_ignore_ascii_case(name_or_file))
        {
            return MarkerSet::built_in(name);
        }
        let file = Path::new(name_or_file);
        let text = std::fs::read_to_string(file).map_err(|io| MarkerSetError::Read {
            file: file.to_path_buf(),
            io,
        })?;
        let set: MarkerSet = serde_json::from_str(&text).map_err(|json| MarkerSetError::Parse {
            file: file.to_path_buf(),
            json,
        })?;
        set.resolved(file)
    }

    /// The built-in set `name` (one of [`BUILT_IN`]), its base merged in.
    fn built_in(name: &'static str) -> Result<MarkerSet, MarkerSetError> {
        let text = BUILT_IN
            .iter()
            .find(|(n, _)| *n == name)
            .map_or("", |(_, t)| *t);
        let set: MarkerSet =
            serde_json::from_str(text).map_err(|json| MarkerSetError::BuiltIn { name, json })?;
        set.resolved(Path::new(name))
    }

    /// This set with the built-in set it extends merged under it (`from`:
    /// where it was read, for the error). A built-in base never extends
    /// another (a unit test checks it), so this does not recurse.
    fn resolved(mut self, from: &Path) -> Result<MarkerSet, MarkerSetError> {
        let Some(base_name) = self.extends.clone() else {
            return Ok(self);
        };
        let unknown = || MarkerSetError::UnknownBase {
            file: from.to_path_buf(),
            base: base_name.clone(),
        };
        let &(name, text) = BUILT_IN
            .iter()
            .find(|(n, _)| n.eq_ignore_ascii_case(&base_name))
            .ok_or_else(unknown)?;
        let base: MarkerSet =
            serde_json::from_str(text).map_err(|json| MarkerSetError::BuiltIn { name, json })?;
        if base.extends.is_some() {
            return Err(unknown());
        }
        let mut segments = base.segments;
        segments.append(&mut self.segments);
        let mut roles = base.roles;
        roles.append(&mut self.roles);
        Ok(MarkerSet {
            segments,
            roles,
            ..self
        })
    }

    /// Whether this is the `auto` set (chosen per capture).
    pub fn is_auto(&self) -> bool {
        self.name == AUTO
    }

    /// The set to read a capture with labels `labels` (no prefix) by:
    /// this one, or for `auto`, the built-in set [`MarkerSet::choose`]
    /// picks for them.
    pub fn for_labels(&self, labels: &[String]) -> std::borrow::Cow<'_, MarkerSet> {
        if self.is_auto() {
            std::borrow::Cow::Owned(MarkerSet::choose(labels))
        } else {
            std::borrow::Cow::Borrowed(self)
        }
    }

    /// The built-in set that best fits a capture's `labels`: the most of
    /// [`REQUIRED_ROLES`] and a back pelvis marker found, then the most of
    /// [`USEFUL_ROLES`], then the first of [`BUILT_IN`]; and then, in its
    /// place, a set that extends it and places more of the labels in its
    /// segments (a full-body capture gets the full-body set, whose lower
    /// body is the lower-body set's). A few hundred label comparisons:
    /// microseconds a capture.
    pub fn choose(labels: &[String]) -> MarkerSet {
        // The built-in sets, parsed once per process.
        static SETS: std::sync::OnceLock<Vec<(&'static str, MarkerSet)>> =
            std::sync::OnceLock::new();
        let sets = SETS.get_or_init(|| {
            BUILT_IN
                .iter()
                .filter_map(|(name, _)| MarkerSet::built_in(name).ok().map(|s| (*name, s)))
                .collect()
        });
        let mut best: Option<((usize, usize), &'static str, &MarkerSet)> = None;
        for (name, set) in sets {
            let has = |r: &str| set.find_role(r, labels).is_some();
            let back = (has("LPSI") && has("RPSI")) || has("SACR");
            let score = (
                REQUIRED_ROLES.iter().filter(|r| has(r)).count() + usize::from(back),
                USEFUL_ROLES.iter().filter(|r| has(r)).count(),
            );
            if best.as_ref().is_none_or(|(b, _, _)| score > *b) {
                best = Some((score, name, set));
            }
        }
        let Some((_, name, set)) = best else {
            return MarkerSet::plug_in_gait();
        };
        let placed = |s: &MarkerSet| labels.iter().filter(|l| s.segment_of(l).is_some()).count();
        sets.iter()
            .filter(|(_, e)| {
                e.extends
                    .as_deref()
                    .is_some_and(|b| b.eq_ignore_ascii_case(name))
            })
            .map(|(_, e)| e)
            .filter(|e| placed(e) > placed(set))
            .max_by_key(|e| placed(e))
            .unwrap_or(set)
            .clone()
    }

    /// The labels among `labels` that come closest to `role`'s (for an
    /// error that says which label the user may have meant): those of
    /// the role's side that share the most letters in order with the
    /// role's name or one of its labels, at most `n`.
    pub fn closest_labels(&self, role: &str, labels: &[String], n: usize) -> Vec<String> {
        let names: Vec<String> = self
            .roles
            .get(role)
            .cloned()
            .unwrap_or_else(|| vec![role.to_string()]);
        let lcs = |a: &str, b: &str| {
            let (a, b): (Vec<char>, Vec<char>) = (
                a.to_ascii_uppercase().chars().collect(),
                b.to_ascii_uppercase().chars().collect(),
            );
            let mut t = vec![vec![0usize; b.len() + 1]; a.len() + 1];
            for i in 0..a.len() {
                for j in 0..b.len() {
                    t[i + 1][j + 1] = if a[i] == b[j] {
                        t[i][j] + 1
                    } else {
                        t[i][j + 1].max(t[i + 1][j])
                    };
                }
            }
            t[a.len()][b.len()]
        };
        let side = role.chars().next().unwrap_or(' ');
        let mut scored: Vec<(usize, &String)> = labels
            .iter()
            .filter(|l| l.to_ascii_uppercase().starts_with(side) || !matches!(side, 'L' | 'R'))
            .map(|l| (names.iter().map(|n| lcs(n, l)).max().unwrap_or(0), l))
            .filter(|(k, _)| *k >= 2)
            .collect();
        scored.sort_by(|a, b| b.0.cmp(&a.0).then_with(|| a.1.cmp(b.1)));
        scored.into_iter().take(n).map(|(_, l)| l.clone()).collect()
    }

    /// The index of the marker carrying `role` among `labels` (no prefix),
    /// if any: the first of the set's labels for the role that is there, or
    /// the role's own name when the set does not map it.
    pub fn find_role(&self, role: &str, labels: &[String]) -> Option<usize> {
        let find = |name: &str| labels.iter().position(|l| l.eq_ignore_ascii_case(name));
        match self.roles.get(role) {
            // The set names the role's labels: those only.
            Some(aliases) => aliases.iter().find_map(|a| find(a)),
            // A role the set does not map keeps its Plug-in Gait name.
            None => find(role),
        }
    }

    /// The segment of `label`, if the set has it.
    pub fn segment_of(&self, label: &str) -> Option<&str> {
        self.segments
            .iter()
            .find(|(_, markers)| markers.iter().any(|m| m.eq_ignore_ascii_case(label)))
            .map(|(s, _)| s.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_built_in_set_parses_and_places_markers() {
        let s: MarkerSet = serde_json::from_str(PLUG_IN_GAIT).unwrap();
        assert_eq!(s.segment_of("LASI"), Some("pelvis"));
        assert_eq!(s.segment_of("rtoe"), Some("right_foot"));
        assert_eq!(s.segment_of("PELO"), None);
        let q = MarkerSet::load("qualisys-lower-body").unwrap();
        let labels: Vec<String> = ["sacrum", "l_asis", "r_ankle"].map(String::from).to_vec();
        assert_eq!(q.find_role("LASI", &labels), Some(1));
        assert_eq!(q.find_role("SACR", &labels), Some(0));
        assert_eq!(q.find_role("LANK", &labels), None);
        for (name, _) in BUILT_IN {
            MarkerSet::load(name).unwrap();
        }
    }

    #[test]
    fn a_file_that_does_not_load_is_named_with_its_cause_once() {
        let dir = std::env::temp_dir().join(format!("poulaine-markerset-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let missing = dir.join("missing.json");
        let e = MarkerSet::load(missing.to_str().unwrap()).unwrap_err();
        let os = std::fs::read(&missing).unwrap_err().to_string();
        assert_eq!(
            e.to_string(),
            format!("{}: cannot read the marker set: {os}", missing.display())
        );
        assert!(std::error::Error::source(&e).is_none());
        let bad = dir.join("bad.json");
        std::fs::write(&bad, "{\"name\": \"x\"}").unwrap();
        let e = MarkerSet::load(bad.to_str().unwrap()).unwrap_err();
        assert!(
            matches!(&e, MarkerSetError::Parse { file, .. } if *file == bad),
            "{e:?}"
        );
        assert_eq!(
            e.to_string(),
            format!(
                "{}: not a marker set (missing field `segments` at line 1 column 13)",
                bad.display()
            )
        );
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_set_that_extends_another_takes_its_segments_and_roles_and_adds_its_own() {
        let lower = MarkerSet::load("plug-in-gait").unwrap();
        let full = MarkerSet::load("plug-in-gait-full-body").unwrap();
        assert_eq!(full.name, "Plug-in Gait full body");
        for (segment, markers) in &lower.segments {
            assert_eq!(full.segments.get(segment), Some(markers), "{segment}");
        }
        assert_eq!(full.roles, lower.roles);
        assert_eq!(full.segment_of("LELB"), Some("left_upper_arm"));
        assert_eq!(full.segment_of("c7"), Some("thorax"));
        assert_eq!(lower.segment_of("LELB"), None);
        // No built-in base extends another (so loading never recurses).
        for (name, _) in BUILT_IN {
            let s: MarkerSet =
                serde_json::from_str(BUILT_IN.iter().find(|(n, _)| *n == name).unwrap().1).unwrap();
            if let Some(base) = &s.extends {
                let b = BUILT_IN.iter().find(|(n, _)| n == base).unwrap();
                let b: MarkerSet = serde_json::from_str(b.1).unwrap();
                assert!(b.extends.is_none(), "{name} extends {base}, which extends");
            }
        }
        // A lab's file extends a built-in set; an unknown base is named.
        let dir = std::env::temp_dir().join(format!("poulaine-extends-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let lab = dir.join("lab.json");
        std::fs::write(
            &lab,
            r#"{"name": "lab", "extends": "plug-in-gait", "segments": {"pelvis": ["LASI", "RASI", "SACR", "LPSI", "RPSI", "PEL4"]}}"#,
        )
        .unwrap();
        let l = MarkerSet::load(lab.to_str().unwrap()).unwrap();
        assert_eq!(l.segment_of("PEL4"), Some("pelvis"));
        assert_eq!(l.segment_of("LKNE"), Some("left_thigh"));
        std::fs::write(
            &lab,
            r#"{"name": "lab", "extends": "pig-xl", "segments": {}}"#,
        )
        .unwrap();
        let e = MarkerSet::load(lab.to_str().unwrap())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("lab.json") && e.contains("\"pig-xl\" is not a built-in"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn auto_takes_the_full_body_set_only_where_it_places_more_of_the_labels() {
        let labels = |l: &[&str]| l.iter().map(|s| s.to_string()).collect::<Vec<String>>();
        let lower = labels(&[
            "LASI", "RASI", "LPSI", "RPSI", "LKNE", "RKNE", "LANK", "RANK", "LHEE", "RHEE",
        ]);
        assert_eq!(MarkerSet::choose(&lower).name, "Plug-in Gait lower body");
        let mut full = lower.clone();
        full.extend(labels(&["C7", "LELB", "RWRA", "LFHD", "PELO", "LHUO"]));
        assert_eq!(MarkerSet::choose(&full).name, "Plug-in Gait full body");
        // Upper-body labels alone do not make a lower-body set's capture
        // another set's: the roles decide first.
        let other = labels(&["l_asis", "r_asis", "sacrum", "l_knee", "C7"]);
        assert_ne!(MarkerSet::choose(&other).name, "Plug-in Gait full body");
    }
}
