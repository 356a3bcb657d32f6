//! `poulaine inspect`: what a C3D file holds, as a readable summary or one
//! JSON object whose keys lab scripts depend on.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::c3d::C3d;

/// The summary of one capture (the `inspect --json` object).
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Number of 3D frames.
    pub frames: usize,
    /// Number of the first frame (1-based).
    pub first_frame: u32,
    /// 3D frame rate in Hz.
    pub rate: f64,
    /// POINT:UNITS, or null.
    pub units: Option<String>,
    /// POINT:SCALE as used.
    pub scale: f32,
    /// "intel", "dec" or "sgi".
    pub processor: &'static str,
    /// "int" or "float".
    pub storage: &'static str,
    /// Raw labels, in file order (LABELS, LABELS2, ...).
    pub labels: Vec<String>,
    /// The EVENT group's events.
    pub events: Vec<EventSummary>,
    /// One entry per point.
    pub markers: Vec<MarkerSummary>,
    /// Analog channels and rate.
    pub analog: AnalogSummary,
    /// Subject names (SUBJECTS:NAMES), when present.
    pub subjects: Vec<String>,
    /// PROCESSING parameters with numeric values (leg length, widths, ...),
    /// names upper-cased, first occurrence of a repeated name.
    pub processing: BTreeMap<String, Vec<f64>>,
    /// What the reader recovered from.
    pub warnings: Vec<String>,
}

/// One event.
#[derive(Debug, Clone, Serialize)]
pub struct EventSummary {
    /// e.g. "Foot Strike".
    pub label: String,
    /// e.g. "Left".
    pub context: String,
    /// Seconds.
    pub time: f64,
}

/// One point's statistics.
#[derive(Debug, Clone, Serialize)]
pub struct MarkerSummary {
    /// Raw label.
    pub label: String,
    /// Number of valid samples.
    pub valid: usize,
    /// x, y, z summed over valid samples with finite coordinates, in file
    /// units (float64 sums).
    pub sum: [f64; 3],
}

/// Analog channel count and rate.
#[derive(Debug, Clone, Serialize)]
pub struct AnalogSummary {
    /// Number of channels.
    pub channels: usize,
    /// Samples per second.
    pub rate: f64,
}

/// Per-point valid counts and coordinate sums.
pub fn marker_statistics(c3d: &C3d) -> Vec<MarkerSummary> {
    let p = &c3d.points;
    let mut out: Vec<MarkerSummary> = (0..p.count)
        .map(|i| MarkerSummary {
            label: c3d.label(i).to_string(),
            valid: 0,
            sum: [0.0; 3],
        })
        .collect();
    if p.count == 0 {
        return out;
    }
    for frame in p.values.chunks_exact(p.count * 4) {
        for (m, s) in out.iter_mut().zip(frame.chunks_exact(4)) {
            if s[3] >= 0.0 {
                m.valid += 1;
                if s[0].is_finite() && s[1].is_finite() && s[2].is_finite() {
                    m.sum[0] += f64::from(s[0]);
                    m.sum[1] += f64::from(s[1]);
                    m.sum[2] += f64::from(s[2]);
                }
            }
        }
    }
    out
}

/// Builds the summary of a capture.
pub fn summarise(c3d: &C3d) -> Summary {
    let processing = c3d
        .parameters
        .groups
        .iter()
        .filter(|g| g.name.eq_ignore_ascii_case("PROCESSING"))
        .flat_map(|g| g.parameters.iter())
        .filter_map(|p| {
            let v = p.as_f64s();
            (!v.is_empty()).then(|| (p.name.clone(), v))
        })
        .fold(BTreeMap::<String, Vec<f64>>::new(), |mut acc, (n, v)| {
            // Names are case-insensitive; the first occurrence is used.
            acc.entry(n.to_ascii_uppercase()).or_insert(v);
            acc
        });
    Summary {
        frames: c3d.points.frames,
        first_frame: c3d.first_frame,
        rate: c3d.rate,
        units: c3d.units.clone(),
        scale: c3d.scale,
        processor: c3d.processor.name(),
        storage: c3d.storage.name(),
        labels: c3d.labels.clone(),
        events: c3d
            .events
            .iter()
            .map(|e| EventSummary {
                label: e.label.clone(),
                context: e.context.clone(),
                time: e.time,
            })
            .collect(),
        markers: marker_statistics(c3d),
        analog: AnalogSummary {
            channels: c3d.analog.channels,
            rate: c3d.analog.rate,
        },
        subjects: c3d
            .parameters
            .get("SUBJECTS", "NAMES")
            .map(|p| p.as_strings())
            .unwrap_or_default(),
        processing,
        warnings: c3d.warnings.iter().map(ToString::to_string).collect(),
    }
}

/// The readable form of a summary.
pub fn render_text(path: &str, s: &Summary) -> String {
    use std::fmt::Write;
    let mut o = String::new();
    let _ = writeln!(o, "{path}");
    let _ = writeln!(
        o,
        "  {} frames from frame {} at {} Hz ({:.3} s), {} points, units {}",
        s.frames,
        s.first_frame,
        s.rate,
        if s.rate > 0.0 {
            s.frames as f64 / s.rate
        } else {
            0.0
        },
        s.markers.len(),
        s.units.as_deref().unwrap_or("unknown")
    );
    let _ = writeln!(
        o,
        "  processor {}, {} storage, scale {}",
        s.processor, s.storage, s.scale
    );
    let _ = writeln!(
        o,
        "  analog: {} channels at {} Hz",
        s.analog.channels, s.analog.rate
    );
    if !s.subjects.is_empty() {
        let _ = writeln!(o, "  subjects: {}", s.subjects.join(", "));
    }
    if !s.processing.is_empty() {
        let _ = writeln!(o, "  processing:");
        for (n, v) in &s.processing {
            let vals: Vec<String> = v.iter().map(|x| format!("{x}")).collect();
            let _ = writeln!(o, "    {n:<24} {}", vals.join(" "));
        }
    }
    if !s.events.is_empty() {
        let _ = writeln!(o, "  events ({}):", s.events.len());
        let mut ev: Vec<&EventSummary> = s.events.iter().collect();
        ev.sort_by(|a, b| a.time.total_cmp(&b.time));
        for e in ev {
            let _ = writeln!(o, "    {:>9.3} s  {:<12} {}", e.time, e.label, e.context);
        }
    }
    let _ = writeln!(o, "  markers:");
    let _ = writeln!(o, "    {:<28} {:>7} {:>7}", "label", "valid", "%");
    for m in &s.markers {
        let pct = if s.frames > 0 {
            100.0 * m.valid as f64 / s.frames as f64
        } else {
            0.0
        };
        let _ = writeln!(o, "    {:<28} {:>7} {:>6.1}%", m.label, m.valid, pct);
    }
    if !s.warnings.is_empty() {
        let _ = writeln!(o, "  warnings ({}):", s.warnings.len());
        for w in &s.warnings {
            let _ = writeln!(o, "    {w}");
        }
    }
    o
}
