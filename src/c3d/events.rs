//! Events of the EVENT parameter group (Foot Strike / Foot Off, Left / Right,
//! ...), read into seconds.
//!
//! EVENT:TIMES is a 2 × n float array: row 1 minutes, row 2 seconds; the
//! time is 60 × minutes + seconds. EVENT:USED says how many of the entries
//! are in use; LABELS and CONTEXTS name them.

use super::error::{Section, Warning};
use super::parameter::{Parameter, Parameters};

/// One event of the EVENT group.
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// EVENT:LABELS entry, e.g. "Foot Strike".
    pub label: String,
    /// EVENT:CONTEXTS entry, e.g. "Left"; empty when absent.
    pub context: String,
    /// Time in seconds from the capture's time origin (C3D frame n is at
    /// (n − 1) / rate).
    pub time: f64,
}

/// Reads the events of the EVENT group, in file order, the first
/// EVENT:USED of them.
pub fn read_events(params: &Parameters, warnings: &mut Vec<Warning>) -> Vec<Event> {
    let labels = params
        .get("EVENT", "LABELS")
        .map(Parameter::as_strings)
        .unwrap_or_default();
    let contexts = params
        .get("EVENT", "CONTEXTS")
        .map(Parameter::as_strings)
        .unwrap_or_default();
    let times_param = params.get("EVENT", "TIMES");
    let used = params.get("EVENT", "USED").and_then(Parameter::as_count);
    let times: Vec<f64> = match times_param {
        None => Vec::new(),
        Some(p) => {
            let v = p.as_f64s();
            if p.dimensions.first() == Some(&2) || (p.dimensions.is_empty() && v.len() == 2) {
                v.chunks_exact(2).map(|c| 60.0 * c[0] + c[1]).collect()
            } else {
                warnings.push(Warning::new(
                    Section::Events,
                    None,
                    format!(
                        "EVENT:TIMES has dimensions {:?}, not 2 × n (minutes, seconds); its values are read as seconds",
                        p.dimensions
                    ),
                ));
                v
            }
        }
    };
    let available = labels.len().min(times.len());
    let n = match used {
        Some(u) => {
            let u = usize::try_from(u).unwrap_or(usize::MAX);
            if u > available {
                warnings.push(Warning::new(
                    Section::Events,
                    None,
                    format!(
                        "EVENT:USED is {u} but the group holds {} labels and {} times; {available} events read",
                        labels.len(),
                        times.len()
                    ),
                ));
            }
            u.min(available)
        }
        None => {
            if available > 0 {
                warnings.push(Warning::new(
                    Section::Events,
                    None,
                    format!("EVENT:USED is missing; {available} events read from LABELS and TIMES"),
                ));
            }
            available
        }
    };
    (0..n)
        .map(|i| Event {
            label: labels[i].clone(),
            context: contexts.get(i).cloned().unwrap_or_default(),
            time: times[i],
        })
        .collect()
}
