//! The data section: 3D points and analog samples, decoded straight into flat
//! arrays.
//!
//! A frame is `points × (x, y, z, residual word)` followed by
//! `analog samples per frame × channels` analog words, every word an int16
//! (integer storage) or a float (float storage), in the file's processor
//! convention.
//!
//! The residual word, per the C3D spec: in integer files a signed 16-bit
//! word, invalid when negative, otherwise residual = low byte × |scale| and
//! camera mask = bits 8..14. In float files the same 16-bit value held in a
//! float: invalid when the sign bit is set, when NaN, or when it is a whole
//! number in 32768..=65535 (the unsigned pattern of a negative word, which
//! several systems write as 65535.0). See `shared/data/c3d/README.md`.

use super::processor::Processor;

/// How the data section stores numbers (the sign of POINT:SCALE).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Storage {
    /// Signed 16-bit integers scaled by POINT:SCALE (> 0).
    Int,
    /// 32-bit floats (POINT:SCALE < 0; |scale| still scales residuals).
    Float,
}

impl Storage {
    /// Bytes per word.
    pub fn word_size(self) -> usize {
        match self {
            Storage::Int => 2,
            Storage::Float => 4,
        }
    }

    /// "int" or "float", as in `inspect --json`.
    pub fn name(self) -> &'static str {
        match self {
            Storage::Int => "int",
            Storage::Float => "float",
        }
    }
}

/// `--storage float|int` on the command line, by its [`Storage::name`]:
/// written by hand to list float first, the storage `fixtures` writes by
/// default, and without a help line per value.
impl clap::ValueEnum for Storage {
    fn value_variants<'a>() -> &'a [Self] {
        &[Storage::Float, Storage::Int]
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(self.name()))
    }
}

/// Residual stored for an invalid sample.
pub const INVALID_RESIDUAL: f32 = -1.0;

/// The 3D points of every frame, one flat array.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Points {
    /// Points per frame.
    pub count: usize,
    /// Number of frames.
    pub frames: usize,
    /// `frames × count × 4` values: x, y, z in POINT:UNITS (integer data
    /// already multiplied by the scale), then the residual in the same units,
    /// negative ([`INVALID_RESIDUAL`]) for an invalid sample. Coordinates of
    /// invalid samples are kept as stored.
    pub values: Vec<f32>,
    /// `frames × count` camera masks (bit i: camera i + 1 saw the point).
    pub camera_masks: Vec<u8>,
}

impl Points {
    /// Index of the first value of `point` in `frame`.
    #[inline]
    pub fn index(&self, frame: usize, point: usize) -> usize {
        (frame * self.count + point) * 4
    }

    /// x, y, z and residual of `point` in `frame`.
    #[inline]
    pub fn sample(&self, frame: usize, point: usize) -> [f32; 4] {
        let i = self.index(frame, point);
        [
            self.values[i],
            self.values[i + 1],
            self.values[i + 2],
            self.values[i + 3],
        ]
    }

    /// True when the sample is valid (residual ≥ 0).
    #[inline]
    pub fn is_valid(&self, frame: usize, point: usize) -> bool {
        self.values[self.index(frame, point) + 3] >= 0.0
    }
}

/// The analog channels of every frame, as stored (no scaling applied: the
/// factors are kept beside them and applied by [`Analog::value`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Analog {
    /// Number of channels (ANALOG:USED).
    pub channels: usize,
    /// Samples per channel per 3D frame.
    pub samples_per_frame: usize,
    /// Samples per second per channel.
    pub rate: f64,
    /// `frames × samples_per_frame × channels` raw values (int16 or uint16
    /// per ANALOG:FORMAT, or float), as f32.
    pub raw: Vec<f32>,
    /// ANALOG:OFFSET per channel (read unsigned when the format is unsigned).
    pub offset: Vec<f32>,
    /// ANALOG:SCALE per channel.
    pub scale: Vec<f32>,
    /// ANALOG:GEN_SCALE.
    pub gen_scale: f32,
    /// Labels (ANALOG:LABELS, LABELS2, ...), trailing blanks removed.
    pub labels: Vec<String>,
}

impl Analog {
    /// Number of analog samples per channel in all.
    pub fn samples(&self) -> usize {
        self.raw.len().checked_div(self.channels).unwrap_or(0)
    }

    /// The scaled value of `channel` at analog sample `sample`:
    /// (raw − OFFSET) × SCALE × GEN_SCALE, as the C3D spec defines it for
    /// integer and float storage alike.
    #[inline]
    pub fn value(&self, sample: usize, channel: usize) -> f64 {
        let raw = f64::from(self.raw[sample * self.channels + channel]);
        (raw - f64::from(self.offset[channel]))
            * f64::from(self.scale[channel])
            * f64::from(self.gen_scale)
    }

    /// Every scaled sample of one channel.
    pub fn channel(&self, channel: usize) -> Vec<f64> {
        (0..self.samples())
            .map(|s| self.value(s, channel))
            .collect()
    }
}

/// What [`decode`] needs to know about the layout.
#[derive(Debug, Clone, Copy)]
pub struct Layout {
    /// Byte offset of the first frame.
    pub start: usize,
    /// Frames to decode.
    pub frames: usize,
    /// Points per frame.
    pub points: usize,
    /// Analog words per frame (all channels).
    pub analog_words: usize,
    /// Storage.
    pub storage: Storage,
    /// Processor.
    pub processor: Processor,
    /// POINT:SCALE.
    pub scale: f32,
    /// Analog words are unsigned 16-bit (ANALOG:FORMAT UNSIGNED).
    pub analog_unsigned: bool,
}

impl Layout {
    /// Bytes per frame.
    pub fn stride(&self) -> usize {
        (self.points * 4 + self.analog_words) * self.storage.word_size()
    }
}

/// Decodes the data section. The caller has checked that
/// `layout.start + frames × stride` lies within `bytes`.
pub fn decode(bytes: &[u8], layout: &Layout) -> (Points, Vec<f32>) {
    let n = layout.frames * layout.points;
    let mut points = Points {
        count: layout.points,
        frames: layout.frames,
        values: vec![0.0; n * 4],
        camera_masks: vec![0; n],
    };
    let mut analog = vec![0.0f32; layout.frames * layout.analog_words];
    let stride = layout.stride();
    if stride == 0 || layout.frames == 0 {
        return (points, analog);
    }
    let data = &bytes[layout.start..layout.start + layout.frames * stride];
    match (layout.processor, layout.storage) {
        (Processor::Intel, Storage::Float) => {
            decode_float(data, layout, &mut points, &mut analog, f32::from_le_bytes)
        }
        (Processor::Sgi, Storage::Float) => {
            decode_float(data, layout, &mut points, &mut analog, f32::from_be_bytes)
        }
        (Processor::Dec, Storage::Float) => decode_float(
            data,
            layout,
            &mut points,
            &mut analog,
            super::processor::vax_f_to_f32,
        ),
        (Processor::Sgi, Storage::Int) => {
            decode_int(data, layout, &mut points, &mut analog, i16::from_be_bytes)
        }
        (_, Storage::Int) => decode_int(data, layout, &mut points, &mut analog, i16::from_le_bytes),
    }
    (points, analog)
}

/// Residual and camera mask of a float residual word; `None` when invalid.
#[inline]
pub fn float_residual(word: f32, abs_scale: f32) -> Option<(f32, u8)> {
    if word.is_sign_negative() || word.is_nan() {
        return None;
    }
    if word.fract() == 0.0 {
        if word <= 32767.0 {
            let w = word as u16;
            return Some((
                f32::from((w & 0xff) as u8) * abs_scale,
                ((w >> 8) & 0x7f) as u8,
            ));
        }
        if word <= 65535.0 {
            return None;
        }
    }
    // Not a 16-bit value: valid, kept as stored, no camera information.
    Some((word, 0))
}

/// Residual and camera mask of an integer residual word; `None` when invalid.
#[inline]
pub fn int_residual(word: i16, abs_scale: f32) -> Option<(f32, u8)> {
    if word < 0 {
        return None;
    }
    let w = word as u16;
    Some((
        f32::from((w & 0xff) as u8) * abs_scale,
        ((w >> 8) & 0x7f) as u8,
    ))
}

fn decode_float(
    data: &[u8],
    layout: &Layout,
    points: &mut Points,
    analog: &mut [f32],
    conv: impl Fn([u8; 4]) -> f32,
) {
    let stride = layout.stride();
    let abs_scale = layout.scale.abs();
    let np = layout.points;
    let aw = layout.analog_words;
    for (f, frame) in data.chunks_exact(stride).enumerate() {
        let (pbytes, abytes) = frame.split_at(np * 16);
        let out = &mut points.values[f * np * 4..(f + 1) * np * 4];
        let masks = &mut points.camera_masks[f * np..(f + 1) * np];
        for ((src, dst), mask) in pbytes
            .chunks_exact(16)
            .zip(out.chunks_exact_mut(4))
            .zip(masks.iter_mut())
        {
            let w = |i: usize| conv([src[i], src[i + 1], src[i + 2], src[i + 3]]);
            dst[0] = w(0);
            dst[1] = w(4);
            dst[2] = w(8);
            match float_residual(w(12), abs_scale) {
                Some((r, m)) => {
                    dst[3] = r;
                    *mask = m;
                }
                None => dst[3] = INVALID_RESIDUAL,
            }
        }
        let aout = &mut analog[f * aw..(f + 1) * aw];
        for (src, dst) in abytes.chunks_exact(4).zip(aout.iter_mut()) {
            *dst = conv([src[0], src[1], src[2], src[3]]);
        }
    }
}

fn decode_int(
    data: &[u8],
    layout: &Layout,
    points: &mut Points,
    analog: &mut [f32],
    conv: impl Fn([u8; 2]) -> i16,
) {
    let stride = layout.stride();
    let scale = layout.scale;
    let abs_scale = scale.abs();
    let np = layout.points;
    let aw = layout.analog_words;
    for (f, frame) in data.chunks_exact(stride).enumerate() {
        let (pbytes, abytes) = frame.split_at(np * 8);
        let out = &mut points.values[f * np * 4..(f + 1) * np * 4];
        let masks = &mut points.camera_masks[f * np..(f + 1) * np];
        for ((src, dst), mask) in pbytes
            .chunks_exact(8)
            .zip(out.chunks_exact_mut(4))
            .zip(masks.iter_mut())
        {
            let w = |i: usize| conv([src[i], src[i + 1]]);
            dst[0] = f32::from(w(0)) * scale;
            dst[1] = f32::from(w(2)) * scale;
            dst[2] = f32::from(w(4)) * scale;
            match int_residual(w(6), abs_scale) {
                Some((r, m)) => {
                    dst[3] = r;
                    *mask = m;
                }
                None => dst[3] = INVALID_RESIDUAL,
            }
        }
        let aout = &mut analog[f * aw..(f + 1) * aw];
        if layout.analog_unsigned {
            for (src, dst) in abytes.chunks_exact(2).zip(aout.iter_mut()) {
                *dst = f32::from(conv([src[0], src[1]]) as u16);
            }
        } else {
            for (src, dst) in abytes.chunks_exact(2).zip(aout.iter_mut()) {
                *dst = f32::from(conv([src[0], src[1]]));
            }
        }
    }
}
