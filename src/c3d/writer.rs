//! Writing a standard Intel C3D file that ezc3d and pyc3d read back with the
//! same points, validity, labels, rate, events and parameters.
//!
//! The parameters are written as read, except those the layout of the new
//! file dictates, which are set to agree with the header: POINT:USED, SCALE,
//! RATE, DATA_START, FRAMES, LABELS (split into LABELS2, ... past 255),
//! ANALOG:USED, RATE, SCALE, OFFSET, GEN_SCALE, FORMAT, and
//! TRIAL:ACTUAL_START_FIELD / ACTUAL_END_FIELD when the frame numbers do not
//! fit the header's 16-bit words. Repeated group and parameter names are
//! written once (the first occurrence, the one this reader and the reference
//! use), so that every reader sees the same values.

use std::path::Path;

use super::C3d;
use super::data::Storage;
use super::error::{Error, Result, Section};
use super::header::{BLOCK, Header};
use super::parameter::{Parameter, Parameters};

/// Largest magnitude written to an int16 coordinate (a little below 32767).
const INT_RANGE: f32 = 32000.0;

/// Serialises `c3d` as a standard Intel C3D file with the given storage.
pub fn write_bytes(c3d: &C3d, storage: Storage) -> Result<Vec<u8>> {
    let err = |m: String| Error::in_section(Section::File, m);
    let pts = &c3d.points;
    if pts.values.len() != pts.frames * pts.count * 4
        || pts.camera_masks.len() != pts.frames * pts.count
    {
        return Err(err(format!(
            "points array holds {} values and {} masks for {} frames × {} points",
            pts.values.len(),
            pts.camera_masks.len(),
            pts.frames,
            pts.count
        )));
    }
    let point_count = u16::try_from(pts.count).map_err(|_| {
        err(format!(
            "{} points exceed the 65535 a C3D header holds",
            pts.count
        ))
    })?;
    let an = &c3d.analog;
    let channels =
        if an.channels > 0 && an.raw.len() == pts.frames * an.samples_per_frame * an.channels {
            an.channels
        } else {
            0
        };
    let spf = if channels > 0 {
        an.samples_per_frame
    } else {
        0
    };
    let analog_words = u16::try_from(channels * spf).map_err(|_| {
        err(format!(
            "{channels} analog channels × {spf} samples per frame exceed the 65535 words a C3D header holds"
        ))
    })?;

    // Point scale.
    let abs_in = c3d.scale.abs();
    let scale = match storage {
        Storage::Float => {
            -(if abs_in.is_finite() && abs_in > 0.0 {
                abs_in
            } else {
                1.0
            })
        }
        Storage::Int => {
            if c3d.storage == Storage::Int && c3d.scale > 0.0 && c3d.scale.is_finite() {
                c3d.scale
            } else {
                let mut max = 0.0f32;
                for s in pts.values.chunks_exact(4) {
                    if s[3] >= 0.0 {
                        for &v in &s[..3] {
                            if v.is_finite() {
                                max = max.max(v.abs());
                            }
                        }
                    }
                }
                if max > 0.0 { max / INT_RANGE } else { 1.0 }
            }
        }
    };
    let abs_scale = scale.abs();

    // Parameters that the layout dictates.
    let mut params: Parameters = c3d.parameters.clone();
    params.set("POINT", Parameter::int16("USED", point_count as i16));
    params.set("POINT", Parameter::float("SCALE", scale));
    params.set("POINT", Parameter::float("RATE", c3d.rate as f32));
    let frames = pts.frames;
    // An int16 (read as unsigned) saturating at 65535, as ezc3d requires;
    // TRIAL:ACTUAL_*_FIELD below carries longer counts.
    let frames_param = Parameter::int16("FRAMES", frames.min(usize::from(u16::MAX)) as u16 as i16);
    params.set("POINT", frames_param);
    let mut labels: Vec<String> = c3d.labels.clone();
    if labels.len() < pts.count {
        labels.resize(pts.count, String::new());
    }
    set_labels(&mut params, "POINT", &labels);
    if labels.is_empty() {
        params.set("POINT", Parameter::strings::<&str>("LABELS", &[]));
    }

    // Analog raw values and factors for the chosen storage.
    let mut analog_raw: Vec<f32> = Vec::new();
    if channels > 0 {
        let mut offset = an.offset.clone();
        let mut ascale = an.scale.clone();
        offset.resize(channels, 0.0);
        ascale.resize(channels, 1.0);
        analog_raw = an.raw.clone();
        let unsigned_in = c3d.storage == Storage::Int
            && c3d
                .parameters
                .get("ANALOG", "FORMAT")
                .and_then(Parameter::as_string)
                .is_some_and(|s| s.trim().eq_ignore_ascii_case("UNSIGNED"));
        let fits_i16 = |v: f32| v.fract() == 0.0 && (-32768.0..=32767.0).contains(&v);
        let offsets_fit = offset.iter().all(|&o| fits_i16(o));
        match storage {
            Storage::Float => {
                if !offsets_fit || unsigned_in {
                    // Fold the offset into the values: same scaled values,
                    // offsets that an int16 parameter can hold.
                    for (i, v) in analog_raw.iter_mut().enumerate() {
                        *v -= offset[i % channels];
                    }
                    offset.iter_mut().for_each(|o| *o = 0.0);
                }
            }
            Storage::Int => {
                let all_fit =
                    !unsigned_in && offsets_fit && analog_raw.iter().all(|&v| fits_i16(v));
                if !all_fit {
                    // Requantise each channel into int16 with offset 0.
                    let mut max = vec![0.0f64; channels];
                    for (i, &v) in analog_raw.iter().enumerate() {
                        let c = i % channels;
                        let x = (f64::from(v) - f64::from(offset[c])) * f64::from(ascale[c]);
                        if x.is_finite() {
                            max[c] = max[c].max(x.abs());
                        }
                    }
                    let new_scale: Vec<f64> = max
                        .iter()
                        .map(|&m| {
                            if m > 0.0 {
                                m / f64::from(INT_RANGE)
                            } else {
                                1.0
                            }
                        })
                        .collect();
                    for (i, v) in analog_raw.iter_mut().enumerate() {
                        let c = i % channels;
                        let x = (f64::from(*v) - f64::from(offset[c])) * f64::from(ascale[c]);
                        let q = if x.is_finite() {
                            (x / new_scale[c]).round()
                        } else {
                            0.0
                        };
                        *v = q.clamp(-32768.0, 32767.0) as f32;
                    }
                    offset.iter_mut().for_each(|o| *o = 0.0);
                    for (s, n) in ascale.iter_mut().zip(&new_scale) {
                        *s = *n as f32;
                    }
                }
            }
        }
        params.set("ANALOG", Parameter::int16("USED", channels as u16 as i16));
        // The rate the data have: samples per frame × frame rate (files
        // such as evart.c3d declare a rate their layout does not have).
        params.set(
            "ANALOG",
            Parameter::float("RATE", (c3d.rate * spf as f64) as f32),
        );
        params.set("ANALOG", Parameter::floats("SCALE", ascale));
        params.set(
            "ANALOG",
            Parameter::int16s("OFFSET", offset.iter().map(|&o| o as i16).collect()),
        );
        params.set("ANALOG", Parameter::float("GEN_SCALE", an.gen_scale));
        if params.get("ANALOG", "FORMAT").is_some() || storage == Storage::Int {
            params.set("ANALOG", Parameter::string("FORMAT", "SIGNED"));
        }
        let mut alabels = an.labels.clone();
        if alabels.len() != channels {
            alabels.resize(channels, String::new());
            for (i, l) in alabels.iter_mut().enumerate() {
                if l.is_empty() {
                    *l = format!("Channel_{:02}", i + 1);
                }
            }
            set_labels(&mut params, "ANALOG", &alabels);
        }
    } else if params.group("ANALOG").is_some() || c3d.analog.channels > 0 {
        params.set("ANALOG", Parameter::int16("USED", 0));
        if params.get("ANALOG", "RATE").is_none() {
            params.set("ANALOG", Parameter::float("RATE", 0.0));
        }
    }

    // Frame numbers: the header holds 16 bits; TRIAL holds the rest.
    let first = u64::from(c3d.first_frame.max(1));
    let last = first + frames.max(1) as u64 - 1;
    let fits_header = last <= u64::from(u16::MAX);
    let has_trial = params.get("TRIAL", "ACTUAL_START_FIELD").is_some()
        || params.get("TRIAL", "ACTUAL_END_FIELD").is_some();
    if !fits_header || has_trial {
        let split = |v: u64| {
            vec![
                (v & 0xffff) as u16 as i16,
                ((v >> 16) & 0xffff) as u16 as i16,
            ]
        };
        params.set(
            "TRIAL",
            Parameter::int16s("ACTUAL_START_FIELD", split(first)),
        );
        params.set("TRIAL", Parameter::int16s("ACTUAL_END_FIELD", split(last)));
    }

    // Serialise the parameters twice: DATA_START depends on their size,
    // which does not depend on its value.
    params.set("POINT", Parameter::int16("DATA_START", 0));
    let section = params.write_intel().map_err(err)?;
    let data_block = 2 + section.len() / BLOCK;
    let data_block_u16 = u16::try_from(data_block)
        .map_err(|_| err(format!("data block {data_block} exceeds 65535")))?;
    params.set(
        "POINT",
        Parameter::int16("DATA_START", data_block_u16 as i16),
    );
    let section = params.write_intel().map_err(err)?;

    let header = Header {
        parameter_block: 2,
        point_count,
        analog_total_per_frame: analog_words,
        first_frame: first.min(u64::from(u16::MAX)) as u16,
        last_frame: last.min(u64::from(u16::MAX)) as u16,
        max_gap: c3d.header.max_gap,
        scale,
        data_block: data_block_u16,
        analog_per_frame: spf as u16,
        frame_rate: c3d.rate as f32,
        label_range_key: 0,
        label_range_block: 0,
        event_label_key: 12345,
        events: c3d.header.events.clone(),
        event_count: c3d.header.events.len().min(18) as u16,
    };

    let stride = (pts.count * 4 + usize::from(analog_words)) * storage.word_size();
    let mut out = Vec::with_capacity(BLOCK + section.len() + frames * stride + BLOCK);
    out.extend_from_slice(&header.write_intel());
    out.extend_from_slice(&section);
    let aw = usize::from(analog_words);
    for f in 0..frames {
        for p in 0..pts.count {
            let i = (f * pts.count + p) * 4;
            let s = &pts.values[i..i + 4];
            let mask = pts.camera_masks[f * pts.count + p];
            let valid =
                s[3] >= 0.0 && !(storage == Storage::Int && s[..3].iter().any(|v| !v.is_finite()));
            let word: i16 = if valid {
                let byte = (s[3] / abs_scale).round().clamp(0.0, 255.0) as u16;
                ((u16::from(mask & 0x7f) << 8) | byte) as i16
            } else {
                -1
            };
            match storage {
                Storage::Float => {
                    for &v in &s[..3] {
                        out.extend_from_slice(&v.to_le_bytes());
                    }
                    out.extend_from_slice(&f32::from(word).to_le_bytes());
                }
                Storage::Int => {
                    for &v in &s[..3] {
                        let q = if v.is_finite() {
                            (v / scale).round().clamp(-32768.0, 32767.0)
                        } else {
                            0.0
                        };
                        out.extend_from_slice(&(q as i16).to_le_bytes());
                    }
                    out.extend_from_slice(&word.to_le_bytes());
                }
            }
        }
        for &v in &analog_raw[f * aw..(f + 1) * aw] {
            match storage {
                Storage::Float => out.extend_from_slice(&v.to_le_bytes()),
                Storage::Int => out.extend_from_slice(&(v as i16).to_le_bytes()),
            }
        }
    }
    // Pad to whole blocks, except past 65535 frames: readers that count
    // such frames from the data size (ezc3d) would count the padding too.
    if fits_header {
        out.resize(out.len().div_ceil(BLOCK) * BLOCK, 0);
    }
    Ok(out)
}

/// Sets `group:LABELS` (255 labels at most), then LABELS2, LABELS3, ... for
/// the rest, removing any previous continuation.
fn set_labels(params: &mut Parameters, group: &str, labels: &[String]) {
    for k in 2.. {
        let name = format!("LABELS{k}");
        if params.get(group, &name).is_none() {
            break;
        }
        params.remove(group, &name);
    }
    for (k, chunk) in labels.chunks(255).enumerate() {
        let name = if k == 0 {
            "LABELS".to_string()
        } else {
            format!("LABELS{}", k + 1)
        };
        params.set(group, Parameter::strings(&name, chunk));
    }
}

/// Writes `c3d` to `path` atomically (a temporary file renamed into place):
/// the file appears whole or not at all.
pub fn write_file(c3d: &C3d, path: impl AsRef<Path>, storage: Storage) -> Result<()> {
    let path = path.as_ref();
    let bytes = write_bytes(c3d, storage).map_err(|e| e.with_path(path))?;
    crate::atomic::write_atomic(path, &bytes).map_err(|e| Error::io(path, "cannot write", e))
}
