//! Marker sets as data (`markersets/*.json`): which labels are physical
//! markers and which segment each belongs to. Plug-in Gait lower body is
//! built in (the file is embedded at compile time).

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;

/// A marker set: segments of marker labels (no subject prefix).
#[derive(Clone, Debug, Deserialize)]
pub struct MarkerSet {
    /// Display name.
    pub name: String,
    /// Segment name → its markers.
    pub segments: BTreeMap<String, Vec<String>>,
}

/// The built-in Plug-in Gait lower-body set (with the CGM 2.x extras).
pub const PLUG_IN_GAIT: &str = include_str!("../../markersets/plug-in-gait.json");

impl MarkerSet {
    /// The built-in Plug-in Gait lower-body set.
    pub fn plug_in_gait() -> MarkerSet {
        // The embedded file is checked by a unit test.
        serde_json::from_str(PLUG_IN_GAIT).unwrap_or_else(|_| MarkerSet {
            name: "empty".into(),
            segments: BTreeMap::new(),
        })
    }

    /// `plug-in-gait` (built in) or a JSON file of the same shape.
    pub fn load(name_or_file: &str) -> Result<MarkerSet, String> {
        if name_or_file.eq_ignore_ascii_case("plug-in-gait")
            || name_or_file.eq_ignore_ascii_case("pig")
        {
            return Ok(MarkerSet::plug_in_gait());
        }
        let path = Path::new(name_or_file);
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("{}: cannot read the marker set: {e}", path.display()))?;
        serde_json::from_str(&text)
            .map_err(|e| format!("{}: not a marker set ({e})", path.display()))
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
    }
}
