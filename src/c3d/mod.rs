//! Our own C3D reader and writer.
//!
//! The module mirrors the format (as ezc3d does): [`header`] is the 512-byte
//! header block, [`parameter`] the parameter section, [`data`] the 3D point
//! and analog data, [`events`] the EVENT group; [`reader`] reconciles them
//! into a [`C3d`], [`writer`] writes one back as a standard Intel file.
//!
//! Reading is strict about bytes (every length and offset is checked against
//! the file size before use; errors name the section and the byte offset)
//! and tolerant about meaning (a missing or malformed non-essential
//! parameter gives a [`Warning`] and the points are still read).

pub mod data;
pub mod error;
pub mod events;
pub mod header;
pub mod parameter;
pub mod processor;
pub mod reader;
pub mod writer;

use std::path::Path;

pub use data::{Analog, Points, Storage};
pub use error::{Error, Result, Section, Warning};
pub use events::Event;
pub use header::Header;
pub use parameter::{Group, Parameter, ParameterData, Parameters};
pub use processor::Processor;
pub use reader::read_bytes;
pub use writer::{write_bytes, write_file};

/// A C3D capture: the header and parameters as stored, and the data decoded
/// into flat arrays, with the layout as the reader resolved it.
#[derive(Debug, Clone, PartialEq)]
pub struct C3d {
    /// Processor type of the file read.
    pub processor: Processor,
    /// Integer or float storage, as the data section was decoded.
    pub storage: Storage,
    /// POINT:SCALE as used (the header scale when the parameter is missing).
    pub scale: f32,
    /// 3D frame rate in Hz (POINT:RATE, else the header).
    pub rate: f64,
    /// Number of the first frame (1-based, header word 4 or
    /// TRIAL:ACTUAL_START_FIELD for long captures).
    pub first_frame: u32,
    /// POINT:UNITS, trailing blanks removed; `None` when missing.
    pub units: Option<String>,
    /// POINT:LABELS then LABELS2, LABELS3, ... as stored (raw, possibly with
    /// a Vicon subject prefix; may be longer than the point count).
    pub labels: Vec<String>,
    /// The 3D points.
    pub points: Points,
    /// The analog channels.
    pub analog: Analog,
    /// The events of the EVENT group, in seconds.
    pub events: Vec<Event>,
    /// The header block as stored.
    pub header: Header,
    /// Every group and parameter as stored.
    pub parameters: Parameters,
    /// What the reader found imperfect and how it recovered.
    pub warnings: Vec<Warning>,
}

impl C3d {
    /// The raw label of point `i` ("" when the file names fewer labels).
    pub fn label(&self, i: usize) -> &str {
        self.labels.get(i).map_or("", String::as_str)
    }

    /// The first subject of SUBJECTS:NAMES, if it names one.
    pub fn subject(&self) -> Option<String> {
        self.parameters
            .get("SUBJECTS", "NAMES")
            .and_then(|p| p.as_strings().first().cloned())
            .filter(|s| !s.is_empty())
    }

    /// Millimetres per unit of POINT:UNITS ("m" 1000, "cm" 10, else 1).
    pub fn mm_per_unit(&self) -> f64 {
        match self.units.as_deref().map(|u| u.trim().to_ascii_lowercase()) {
            Some(u) if u == "m" => 1000.0,
            Some(u) if u == "cm" => 10.0,
            _ => 1.0,
        }
    }

    /// The label of point `i` without a Vicon subject prefix
    /// (`Subject:LASI` → `LASI`) and surrounding blanks.
    pub fn normalised_label(&self, i: usize) -> &str {
        normalise_label(self.label(i))
    }

    /// Index of the first point whose normalised label equals `name`
    /// (case-insensitive).
    pub fn point_index(&self, name: &str) -> Option<usize> {
        (0..self.points.count).find(|&i| self.normalised_label(i).eq_ignore_ascii_case(name))
    }

    /// Data index (0-based) of the event at `time` seconds:
    /// round(t · rate) − (first_frame − 1), as in DESIGN.md.
    pub fn frame_of_time(&self, time: f64) -> i64 {
        (time * self.rate).round() as i64 - (i64::from(self.first_frame) - 1)
    }

    /// A new capture of `points` at `rate` Hz in `units`, with no analog
    /// data and only the parameters that describe the points; the writer
    /// adds the layout parameters. For generators of test captures.
    pub fn new(rate: f64, units: &str, labels: Vec<String>, points: Points) -> C3d {
        let mut parameters = Parameters::default();
        parameters.set("POINT", Parameter::string("UNITS", units));
        let descriptions: Vec<&str> = labels.iter().map(|_| "").collect();
        parameters.set("POINT", Parameter::strings("DESCRIPTIONS", &descriptions));
        parameters.set("ANALOG", Parameter::int16("USED", 0));
        C3d {
            processor: Processor::Intel,
            storage: Storage::Float,
            scale: -0.1,
            rate,
            first_frame: 1,
            units: Some(units.to_string()),
            labels,
            points,
            analog: Analog {
                gen_scale: 1.0,
                ..Analog::default()
            },
            events: Vec::new(),
            header: Header {
                parameter_block: 2,
                point_count: 0,
                analog_total_per_frame: 0,
                first_frame: 1,
                last_frame: 1,
                max_gap: 0,
                scale: -0.1,
                data_block: 0,
                analog_per_frame: 0,
                frame_rate: rate as f32,
                label_range_key: 0,
                label_range_block: 0,
                event_label_key: 12345,
                events: Vec::new(),
                event_count: 0,
            },
            parameters,
            warnings: Vec::new(),
        }
    }

    /// Replaces the EVENT group with `events` (labels, contexts, times as
    /// 2 × n minutes and seconds, USED), for writers of new captures.
    pub fn set_events(&mut self, events: &[Event]) {
        let p = &mut self.parameters;
        p.remove("EVENT", "USED");
        p.set("EVENT", Parameter::int16("USED", events.len() as i16));
        let labels: Vec<&str> = events.iter().map(|e| e.label.as_str()).collect();
        let contexts: Vec<&str> = events.iter().map(|e| e.context.as_str()).collect();
        p.set("EVENT", Parameter::strings("LABELS", &labels));
        p.set("EVENT", Parameter::strings("CONTEXTS", &contexts));
        let mut times = Vec::with_capacity(2 * events.len());
        for e in events {
            let minutes = (e.time / 60.0).floor();
            times.push(minutes as f32);
            times.push((e.time - 60.0 * minutes) as f32);
        }
        p.set(
            "EVENT",
            Parameter::new("TIMES", vec![2, events.len()], ParameterData::Float(times)),
        );
        self.events = events.to_vec();
    }
}

/// A label without its Vicon subject prefix (text up to the last ':') and
/// surrounding blanks.
pub fn normalise_label(raw: &str) -> &str {
    match raw.rfind(':') {
        Some(i) => raw[i + 1..].trim(),
        None => raw.trim(),
    }
}

/// Reads the C3D file at `path`; errors name the file.
pub fn read_file(path: impl AsRef<Path>) -> Result<C3d> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, "cannot read", e))?;
    read_bytes(&bytes).map_err(|e| e.with_path(path))
}
