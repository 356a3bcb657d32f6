//! Reading a whole C3D file: header, parameter section, data section, and the
//! reconciliation of the three where real files disagree with themselves.
//!
//! The data layout (where the data starts, how many points, how many analog
//! words per frame, integer or float, how many frames) is declared twice, in
//! the header and in the parameters, and real files get one or the other
//! wrong. Each quantity has candidates in order of trust (parameters first,
//! as the C3D spec says, then the header); the reader takes the most trusted
//! combination whose frames fill the data section to its last block, else
//! the most trusted one that fits in the file, and warns about every
//! candidate it overrode. Nothing is read from an unchecked offset.

use super::C3d;
use super::data::{self, Analog, Layout, Storage};
use super::error::{Error, Result, Section, Warning};
use super::events::read_events;
use super::header::{BLOCK, Header};
use super::parameter::{Parameter, Parameters};
use super::processor::Processor;

/// A value with where it came from, for the warnings.
#[derive(Debug, Clone, Copy)]
struct Candidate<T> {
    value: T,
    source: &'static str,
}

fn push<T: PartialEq + Copy>(v: &mut Vec<Candidate<T>>, value: T, source: &'static str) {
    if !v.iter().any(|c| c.value == value) {
        v.push(Candidate { value, source });
    }
}

/// Labels of `GROUP:LABELS`, `LABELS2`, `LABELS3`, ... concatenated.
fn labels(params: &Parameters, group: &str) -> Vec<String> {
    let mut out = params
        .get(group, "LABELS")
        .map(Parameter::as_strings)
        .unwrap_or_default();
    for k in 2.. {
        match params.get(group, &format!("LABELS{k}")) {
            Some(p) => out.extend(p.as_strings()),
            None => break,
        }
    }
    out
}

/// Reads a C3D file from its bytes.
pub fn read_bytes(bytes: &[u8]) -> Result<C3d> {
    let mut warnings = Vec::new();
    super::header::check_size(bytes)?;
    let parameter_block = bytes[0];
    if parameter_block == 0 {
        return Err(Error::at(
            Section::Header,
            0,
            "parameter block pointer is 0 (blocks are numbered from 1)",
        ));
    }
    let param_start = (usize::from(parameter_block) - 1) * BLOCK;
    if param_start + 4 > bytes.len() {
        return Err(Error::at(
            Section::Header,
            0,
            format!(
                "the parameter section starts at block {parameter_block} (byte {param_start}), beyond the end of the {}-byte file",
                bytes.len()
            ),
        ));
    }
    let processor = match Processor::from_code(bytes[param_start + 3]) {
        Some(p) => p,
        None => {
            warnings.push(Warning::new(
                Section::Parameters,
                Some(param_start as u64 + 3),
                format!(
                    "unknown processor type {} (84 Intel, 85 DEC, 86 SGI); read as Intel",
                    bytes[param_start + 3]
                ),
            ));
            Processor::Intel
        }
    };
    let header = Header::parse(bytes, processor)?;
    let header_data_byte = usize::from(header.data_block)
        .checked_sub(1)
        .map(|b| b * BLOCK);
    let limit = match header_data_byte {
        Some(d) if d > param_start => d,
        _ => bytes.len(),
    };
    let params = Parameters::parse(bytes, param_start, limit, processor, &mut warnings);
    if params.groups.is_empty() {
        warnings.push(Warning::new(
            Section::Parameters,
            Some(param_start as u64),
            "the parameter section has no group: the layout, rate and scale come from the header; there are no labels or units",
        ));
    }
    resolve(bytes, header, params, processor, warnings)
}

fn missing(warnings: &mut Vec<Warning>, what: &str, using: String) {
    warnings.push(Warning::new(
        Section::Parameters,
        None,
        format!("{what} is missing; using {using}"),
    ));
}

fn resolve(
    bytes: &[u8],
    header: Header,
    params: Parameters,
    processor: Processor,
    mut warnings: Vec<Warning>,
) -> Result<C3d> {
    let has_params = !params.groups.is_empty();
    let num = |g: &str, n: &str| params.get(g, n).and_then(Parameter::as_f64);
    let count = |g: &str, n: &str| params.get(g, n).and_then(Parameter::as_count);

    // Scale and storage.
    let scale = match num("POINT", "SCALE") {
        Some(s) if s.is_finite() => {
            let s = s as f32;
            if s != header.scale {
                warnings.push(Warning::new(
                    Section::Header,
                    Some(12),
                    format!(
                        "header scale {} differs from POINT:SCALE {s}; POINT:SCALE is used",
                        header.scale
                    ),
                ));
            }
            s
        }
        _ => {
            if has_params {
                missing(
                    &mut warnings,
                    "POINT:SCALE",
                    format!("the header scale {}", header.scale),
                );
            }
            header.scale
        }
    };
    let mut storages = Vec::new();
    let sign_storage = |s: f32| {
        if s < 0.0 {
            Storage::Float
        } else {
            Storage::Int
        }
    };
    push(
        &mut storages,
        sign_storage(scale),
        "the sign of POINT:SCALE",
    );
    push(
        &mut storages,
        sign_storage(header.scale),
        "the sign of the header scale",
    );
    if scale == 0.0 || !scale.is_finite() {
        push(&mut storages, Storage::Float, "a zero scale");
    }

    // Rate.
    let rate = match num("POINT", "RATE") {
        Some(r) => {
            if r as f32 != header.frame_rate {
                warnings.push(Warning::new(
                    Section::Header,
                    Some(20),
                    format!(
                        "header frame rate {} differs from POINT:RATE {r}; POINT:RATE is used",
                        header.frame_rate
                    ),
                ));
            }
            r
        }
        None => {
            if has_params {
                missing(
                    &mut warnings,
                    "POINT:RATE",
                    format!("the header frame rate {}", header.frame_rate),
                );
            }
            f64::from(header.frame_rate)
        }
    };
    if !(rate.is_finite() && rate > 0.0) {
        warnings.push(Warning::new(
            Section::Header,
            Some(20),
            format!("the frame rate {rate} is not a positive number; times cannot be computed"),
        ));
    }

    // Data start.
    let mut starts = Vec::new();
    match count("POINT", "DATA_START") {
        Some(b) if b >= 2 => push(&mut starts, b as usize, "POINT:DATA_START"),
        Some(b) => warnings.push(Warning::new(
            Section::Parameters,
            None,
            format!("POINT:DATA_START is {b}, not a data block; the header pointer is used"),
        )),
        None => {}
    }
    if header.data_block >= 2 {
        push(&mut starts, usize::from(header.data_block), "the header");
    }
    if starts.is_empty() {
        return Err(Error::at(
            Section::Header,
            16,
            format!(
                "no usable data block: header word 9 is {} and POINT:DATA_START is absent",
                header.data_block
            ),
        ));
    }

    // Points.
    let mut point_counts = Vec::new();
    match count("POINT", "USED") {
        Some(n) => push(&mut point_counts, n as usize, "POINT:USED"),
        None if has_params => missing(
            &mut warnings,
            "POINT:USED",
            format!("the header point count {}", header.point_count),
        ),
        None => {}
    }
    push(
        &mut point_counts,
        usize::from(header.point_count),
        "the header",
    );

    // Analog: channels, samples per frame, words per frame.
    let analog_used = count("ANALOG", "USED").map(|n| n as usize);
    let channels = analog_used.unwrap_or_else(|| {
        usize::from(
            header
                .analog_total_per_frame
                .checked_div(header.analog_per_frame)
                .unwrap_or(0),
        )
    });
    let analog_rate_param = num("ANALOG", "RATE");
    let mut spf: Vec<Candidate<usize>> = Vec::new();
    if let Some(ar) = analog_rate_param
        && rate > 0.0
        && ar.is_finite()
        && ar >= 0.0
    {
        let ratio = ar / rate;
        if ratio.fract() != 0.0 {
            warnings.push(Warning::new(
                    Section::Parameters,
                    None,
                    format!(
                        "ANALOG:RATE / POINT:RATE = {ar} / {rate} = {ratio:.4} is not a whole number of analog samples per frame (the header says {}); the layout is decided by the data",
                        header.analog_per_frame
                    ),
                ));
        }
        if ratio < 65536.0 {
            push(&mut spf, ratio.round() as usize, "ANALOG:RATE / POINT:RATE");
            push(&mut spf, ratio.floor() as usize, "ANALOG:RATE / POINT:RATE");
        }
    }
    push(&mut spf, usize::from(header.analog_per_frame), "the header");
    let mut words: Vec<Candidate<usize>> = Vec::new();
    for c in &spf {
        push(&mut words, channels * c.value, c.source);
    }
    push(
        &mut words,
        usize::from(header.analog_total_per_frame),
        "the header's analog total",
    );

    // Frames.
    let mut frame_counts = Vec::new();
    let trial = |n: &str| {
        params.get("TRIAL", n).and_then(|p| {
            let v = p.as_f64s();
            (v.len() >= 2)
                .then(|| (v[0] as i64 as u16 as u64) + ((v[1] as i64 as u16 as u64) << 16))
        })
    };
    let trial_start = trial("ACTUAL_START_FIELD");
    let trial_end = trial("ACTUAL_END_FIELD");
    if let (Some(s), Some(e)) = (trial_start, trial_end)
        && e >= s
        && e - s < u64::from(u32::MAX)
    {
        push(
            &mut frame_counts,
            (e - s + 1) as usize,
            "TRIAL:ACTUAL_START/END_FIELD",
        );
    }
    if let Some(f) = count("POINT", "FRAMES")
        && f > 0
        && f < u64::from(u32::MAX)
    {
        push(&mut frame_counts, f as usize, "POINT:FRAMES");
    }
    let header_frames = if header.last_frame >= header.first_frame {
        usize::from(header.last_frame - header.first_frame) + 1
    } else {
        0
    };
    if header_frames > 0 {
        push(&mut frame_counts, header_frames, "the header");
    }
    // Some writers (BTS) store a non-standard POINT:FRAME: trusted last.
    if let Some(f) = count("POINT", "FRAME")
        && f > 0
        && f < u64::from(u32::MAX)
    {
        push(&mut frame_counts, f as usize, "POINT:FRAME");
    }
    let first_frame = match trial_start {
        Some(s) if s > 0 && s <= u64::from(u32::MAX) => s as u32,
        _ => u32::from(header.first_frame),
    };

    // Try the combinations in order of trust.
    let analog_unsigned = params
        .get("ANALOG", "FORMAT")
        .and_then(Parameter::as_string)
        .is_some_and(|s| s.trim().eq_ignore_ascii_case("UNSIGNED"));
    // Every layout (storage, data start, points, analog words) in order of
    // trust, each with the most trusted frame count that fits in the file.
    struct Choice {
        storage: usize,
        start: usize,
        points: usize,
        words: usize,
        frames: Option<usize>,
        frame_count: usize,
    }
    let len = bytes.len() as u64;
    let mut layouts = Vec::new();
    for si in 0..storages.len() {
        for di in 0..starts.len() {
            for pi in 0..point_counts.len() {
                for wi in 0..words.len() {
                    layouts.push((si + di + pi + wi, si, di, pi, wi));
                }
            }
        }
    }
    layouts.sort_by_key(|l| l.0);
    let fitting: Vec<Choice> = layouts
        .iter()
        .filter_map(|&(_, si, di, pi, wi)| {
            let storage = storages[si].value;
            let start = (starts[di].value as u64 - 1) * BLOCK as u64;
            let stride =
                ((point_counts[pi].value * 4 + words[wi].value) * storage.word_size()) as u64;
            let avail = len.checked_sub(start)?;
            // A frame count whose data end in the file's last block beats
            // one that leaves whole blocks unread.
            let last_block = len.div_ceil(BLOCK as u64);
            let need = |f: &Candidate<usize>| (f.value as u64).checked_mul(stride);
            let declared = frame_counts
                .iter()
                .enumerate()
                .find(|(_, f)| {
                    need(f).is_some_and(|n| {
                        n <= avail && (start + n).div_ceil(BLOCK as u64) == last_block
                    })
                })
                .or_else(|| {
                    frame_counts
                        .iter()
                        .enumerate()
                        .find(|(_, f)| need(f).is_some_and(|n| n <= avail))
                });
            // The header's 16-bit count saturates at 65535 and nothing else
            // declares the frames: the data size says how many there are.
            let saturated = header.last_frame == u16::MAX
                && frame_counts.iter().all(|f| match f.source {
                    "TRIAL:ACTUAL_START/END_FIELD" => false,
                    "POINT:FRAMES" => f.value >= usize::from(u16::MAX),
                    _ => true,
                });
            let declared = if saturated && stride > 0 && avail / stride > header_frames as u64 {
                None
            } else {
                declared
            };
            let (frames, frame_count) = match declared {
                Some((fi, f)) => (Some(fi), f.value),
                // From the data size: only when the header count saturates
                // or nothing declares the frames.
                None if stride > 0 && (saturated || frame_counts.is_empty()) => {
                    // Zero bytes that pad the last block are not frames.
                    let tail = bytes
                        .iter()
                        .rev()
                        .take(BLOCK)
                        .take_while(|&&b| b == 0)
                        .count() as u64;
                    let tail = if tail < BLOCK as u64 { tail } else { 0 };
                    (
                        None,
                        usize::try_from((avail - tail).div_ceil(stride).min(avail / stride))
                            .ok()?,
                    )
                }
                None => return None,
            };
            Some(Choice {
                storage: si,
                start: di,
                points: pi,
                words: wi,
                frames,
                frame_count,
            })
        })
        .collect();
    let layout_of = |c: &Choice, frames: usize| Layout {
        start: (starts[c.start].value - 1) * BLOCK,
        frames,
        points: point_counts[c.points].value,
        analog_words: words[c.words].value,
        storage: storages[c.storage].value,
        processor,
        scale,
        analog_unsigned,
    };
    let chosen = match fitting.len() {
        0 => {
            let storage = storages[0].value;
            let start = (starts[0].value - 1) * BLOCK;
            let np = point_counts[0].value;
            let aw = words[0].value;
            let frames = frame_counts.first().map_or(0, |f| f.value);
            let stride = (np * 4 + aw) * storage.word_size();
            return Err(Error::at(
                Section::Data,
                start as u64,
                format!(
                    "data section truncated: {frames} frames of {np} points and {aw} analog words ({} storage, {stride} bytes a frame) need {} bytes from byte {start}, but the file has {}",
                    storage.name(),
                    frames as u64 * stride as u64,
                    len.saturating_sub(start as u64)
                ),
            ));
        }
        1 => &fitting[0],
        _ => {
            // The declarations disagree and several layouts fit: the one
            // whose trajectories are continuous is the real one. The most
            // trusted layout is kept unless another is clearly smoother.
            let scores: Vec<Option<f64>> = fitting
                .iter()
                .take(16)
                .map(|c| continuity(bytes, &layout_of(c, c.frame_count.min(64))))
                .collect();
            let best = scores
                .iter()
                .enumerate()
                .filter_map(|(i, s)| s.map(|s| (i, s)))
                .min_by(|a, b| a.1.total_cmp(&b.1));
            match (scores[0], best) {
                (Some(first), Some((i, b))) if b < 0.5 * first => &fitting[i],
                (None, Some((i, _))) => &fitting[i],
                _ => &fitting[0],
            }
        }
    };
    let frames = chosen.frame_count;
    let overridden = |what: &str, cands: &[Candidate<usize>], i: usize, w: &mut Vec<Warning>| {
        if i > 0 {
            w.push(Warning::new(
                Section::Data,
                None,
                format!(
                    "{what}: {} says {} but the data are laid out with {} (from {}); using {}",
                    cands[0].source,
                    cands[0].value,
                    cands[i].value,
                    cands[i].source,
                    cands[i].value
                ),
            ));
        }
    };
    let storage = storages[chosen.storage].value;
    if chosen.storage > 0 {
        warnings.push(Warning::new(
            Section::Data,
            None,
            format!(
                "{} storage from {} fits the data section; {} said {}",
                storage.name(),
                storages[chosen.storage].source,
                storages[0].source,
                storages[0].value.name()
            ),
        ));
    }
    overridden("data start block", &starts, chosen.start, &mut warnings);
    overridden(
        "points per frame",
        &point_counts,
        chosen.points,
        &mut warnings,
    );
    overridden(
        "analog words per frame",
        &words,
        chosen.words,
        &mut warnings,
    );
    match chosen.frames {
        Some(fi) => overridden("frames", &frame_counts, fi, &mut warnings),
        None => warnings.push(Warning::new(
            Section::Data,
            None,
            format!("frame count taken from the data size: {frames}"),
        )),
    }
    // Report disagreements that the data size settled in favour of the
    // most trusted value.
    for (what, cands, i) in [
        ("points per frame", &point_counts, chosen.points),
        ("data start block", &starts, chosen.start),
    ] {
        if i == 0 && cands.len() > 1 {
            warnings.push(Warning::new(
                Section::Data,
                None,
                format!(
                    "{what}: {} says {} and {} says {}; the data are laid out with {}",
                    cands[0].source,
                    cands[0].value,
                    cands[1].source,
                    cands[1].value,
                    cands[0].value
                ),
            ));
        }
    }
    let point_count = point_counts[chosen.points].value;
    let analog_words = words[chosen.words].value;
    let layout = layout_of(chosen, frames);
    let (points, analog_raw) = data::decode(bytes, &layout);

    // Analog channels.
    let analog = build_analog(
        &params,
        analog_raw,
        analog_words,
        channels,
        analog_used.is_some(),
        analog_rate_param,
        rate,
        analog_unsigned,
        has_params,
        &mut warnings,
    );

    let labels = labels(&params, "POINT");
    if has_params && labels.len() < point_count {
        warnings.push(Warning::new(
            Section::Parameters,
            None,
            format!(
                "POINT:LABELS holds {} labels for {point_count} points; the others are unnamed",
                labels.len()
            ),
        ));
    }
    let units = params.get("POINT", "UNITS").and_then(Parameter::as_string);
    if units.is_none() && has_params {
        warnings.push(Warning::new(
            Section::Parameters,
            None,
            "POINT:UNITS is missing; units unknown",
        ));
    }
    let events = read_events(&params, &mut warnings);
    Ok(C3d {
        processor,
        storage,
        scale,
        rate,
        first_frame,
        units,
        labels,
        points,
        analog,
        events,
        header,
        parameters: params,
        warnings,
    })
}

#[allow(clippy::too_many_arguments)]
fn build_analog(
    params: &Parameters,
    raw: Vec<f32>,
    words: usize,
    channels: usize,
    used_given: bool,
    rate_param: Option<f64>,
    point_rate: f64,
    unsigned: bool,
    has_params: bool,
    warnings: &mut Vec<Warning>,
) -> Analog {
    if words == 0 {
        return Analog {
            labels: labels(params, "ANALOG"),
            gen_scale: 1.0,
            ..Analog::default()
        };
    }
    if channels == 0 || !words.is_multiple_of(channels) {
        warnings.push(Warning::new(
            Section::Data,
            None,
            format!(
                "{words} analog words per frame cannot be split into {channels} channels; analog data skipped"
            ),
        ));
        return Analog {
            gen_scale: 1.0,
            ..Analog::default()
        };
    }
    if !used_given && has_params {
        missing(
            warnings,
            "ANALOG:USED",
            format!("{channels} channels from the header"),
        );
    }
    let spf = words / channels;
    let rate = match rate_param {
        Some(r) => r,
        None => {
            let r = point_rate * spf as f64;
            if has_params {
                missing(
                    warnings,
                    "ANALOG:RATE",
                    format!("{r} Hz (frame rate × {spf})"),
                );
            }
            r
        }
    };
    let per_channel = |name: &str, default: f32, w: &mut Vec<Warning>| -> Vec<f32> {
        let mut v: Vec<f32> = match params.get("ANALOG", name) {
            Some(p) => {
                if unsigned && name == "OFFSET" {
                    if let super::parameter::ParameterData::Int16(ints) = &p.data {
                        ints.iter().map(|&i| f32::from(i as u16)).collect()
                    } else {
                        p.as_f64s().into_iter().map(|x| x as f32).collect()
                    }
                } else {
                    p.as_f64s().into_iter().map(|x| x as f32).collect()
                }
            }
            None => Vec::new(),
        };
        if v.len() < channels {
            w.push(Warning::new(
                Section::Parameters,
                None,
                format!(
                    "ANALOG:{name} has {} values for {channels} channels; the others are {default}",
                    v.len()
                ),
            ));
            v.resize(channels, default);
        }
        v.truncate(channels);
        v
    };
    let mut offset = per_channel("OFFSET", 0.0, warnings);
    // A negative int16 offset on a channel whose raw values are all
    // non-negative ADC counts is an unsigned zero (32768 stored as -32768,
    // as in c3d.org's 16bitanalog.c3d): a signed one would put every value
    // outside the 16-bit range.
    if !unsigned {
        let mut fixed = Vec::new();
        for (c, o) in offset.iter_mut().enumerate() {
            if *o < 0.0
                && *o >= -32768.0
                && o.fract() == 0.0
                && raw.iter().skip(c).step_by(channels).all(|&v| v >= 0.0)
            {
                *o += 65536.0;
                fixed.push(c + 1);
            }
        }
        if !fixed.is_empty() {
            warnings.push(Warning::new(
                Section::Parameters,
                None,
                format!("ANALOG:OFFSET is negative on channels {fixed:?} whose samples are all non-negative counts; read as unsigned"),
            ));
        }
    }
    let scale = per_channel("SCALE", 1.0, warnings);
    let gen_scale = match params
        .get("ANALOG", "GEN_SCALE")
        .and_then(Parameter::as_f64)
    {
        Some(g) => g as f32,
        None => {
            warnings.push(Warning::new(
                Section::Parameters,
                None,
                "ANALOG:GEN_SCALE is missing; using 1",
            ));
            1.0
        }
    };
    Analog {
        channels,
        samples_per_frame: spf,
        rate,
        raw,
        offset,
        scale,
        gen_scale,
        labels: labels(params, "ANALOG"),
    }
}

/// How continuous the point trajectories of a candidate layout are: the mean
/// distance between consecutive valid samples of a point, relative to the
/// mean coordinate magnitude. A wrong layout reads misaligned words, whose
/// "trajectories" jump by about their own size. `None` without any pair of
/// consecutive valid samples.
fn continuity(bytes: &[u8], layout: &Layout) -> Option<f64> {
    let (points, _) = data::decode(bytes, layout);
    let (mut jump, mut size, mut pairs) = (0.0f64, 0.0f64, 0usize);
    for f in 1..points.frames {
        for p in 0..points.count {
            let a = points.sample(f - 1, p);
            let b = points.sample(f, p);
            if a[3] < 0.0 || b[3] < 0.0 {
                continue;
            }
            let d: f64 = (0..3)
                .map(|k| f64::from(b[k] - a[k]).powi(2))
                .sum::<f64>()
                .sqrt();
            let m: f64 = (0..3).map(|k| f64::from(b[k]).powi(2)).sum::<f64>().sqrt();
            if d.is_finite() && m.is_finite() {
                jump += d;
                size += m;
                pairs += 1;
            }
        }
    }
    (pairs > 0).then(|| jump / (size + 1e-9 * pairs as f64))
}
