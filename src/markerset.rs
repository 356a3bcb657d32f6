//! Marker sets as data (`markersets/*.json`): which labels are physical
//! markers and which segment each belongs to. Plug-in Gait lower body is
//! built in (the file is embedded at compile time).

use std::collections::BTreeMap;
use std::path::Path;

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
}

/// The built-in Plug-in Gait lower-body set (with the CGM 2.x extras).
pub const PLUG_IN_GAIT: &str = include_str!("../markersets/plug-in-gait.json");
/// The built-in set for lowercase, underscore labels (`l_asis`), as in
/// the corpus's Qualisys-style `Capture0002.c3d`.
pub const QUALISYS: &str = include_str!("../markersets/qualisys-lower-body.json");

impl MarkerSet {
    /// The built-in Plug-in Gait lower-body set.
    pub fn plug_in_gait() -> MarkerSet {
        // The embedded file is checked by a unit test.
        serde_json::from_str(PLUG_IN_GAIT).unwrap_or_else(|_| MarkerSet {
            name: "empty".into(),
            segments: BTreeMap::new(),
            roles: BTreeMap::new(),
        })
    }

    /// `plug-in-gait` or `qualisys-lower-body` (built in), or a JSON file of
    /// the same shape.
    pub fn load(name_or_file: &str) -> Result<MarkerSet, String> {
        if name_or_file.eq_ignore_ascii_case("plug-in-gait")
            || name_or_file.eq_ignore_ascii_case("pig")
        {
            return Ok(MarkerSet::plug_in_gait());
        }
        if name_or_file.eq_ignore_ascii_case("qualisys-lower-body") {
            return serde_json::from_str(QUALISYS)
                .map_err(|e| format!("built-in qualisys-lower-body: {e}"));
        }
        let path = Path::new(name_or_file);
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("{}: cannot read the marker set: {e}", path.display()))?;
        serde_json::from_str(&text)
            .map_err(|e| format!("{}: not a marker set ({e})", path.display()))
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
    }
}
