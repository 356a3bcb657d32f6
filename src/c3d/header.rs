//! The 512-byte header block of a C3D file, word for word.
//!
//! Word n (1-based, 16 bits) sits at byte 2(n − 1). Integers and floats follow
//! the file's processor type, which is known only from the parameter section;
//! byte 1 (the parameter block) and byte 2 (the 0x50 key) are single bytes.

use super::error::{Error, Result, Section};
use super::processor::Processor;

/// Size of a C3D block, the file's unit of layout.
pub const BLOCK: usize = 512;

/// Number of event slots in the header event block.
pub const HEADER_EVENT_SLOTS: usize = 18;

/// An event of the header event block (words 151–234).
#[derive(Debug, Clone, PartialEq)]
pub struct HeaderEvent {
    /// Up to four characters, trailing blanks and NULs removed.
    pub label: String,
    /// Time in seconds.
    pub time: f32,
    /// Display flag (0 = on, 1 = off in the spec).
    pub display: u8,
}

/// The header block, as stored (no value here is reconciled with the
/// parameters; the reader does that and warns).
#[derive(Debug, Clone, PartialEq)]
pub struct Header {
    /// Word 1, low byte: first block of the parameter section (1-based).
    pub parameter_block: u8,
    /// Word 2: number of 3D points per frame.
    pub point_count: u16,
    /// Word 3: analog samples per 3D frame, all channels together.
    pub analog_total_per_frame: u16,
    /// Word 4: number of the first frame (1-based).
    pub first_frame: u16,
    /// Word 5: number of the last frame.
    pub last_frame: u16,
    /// Word 6: maximum interpolation gap, in frames.
    pub max_gap: u16,
    /// Words 7–8: POINT scale factor (negative for float storage).
    pub scale: f32,
    /// Word 9: first block of the data section (1-based).
    pub data_block: u16,
    /// Word 10: analog samples per channel per 3D frame.
    pub analog_per_frame: u16,
    /// Words 11–12: 3D frame rate in Hz.
    pub frame_rate: f32,
    /// Word 148 is 12345 when a label and range section exists.
    pub label_range_key: u16,
    /// Word 149: first block of the label and range section.
    pub label_range_block: u16,
    /// Word 150 is 12345 when event labels have 4 characters.
    pub event_label_key: u16,
    /// Header events with a non-empty label or a non-zero time, in slot order
    /// (at most the count of word 151, at most 18).
    pub events: Vec<HeaderEvent>,
    /// Word 151 as stored: number of header events.
    pub event_count: u16,
}

impl Header {
    /// Parses the header block. `bytes` is the whole file.
    pub fn parse(bytes: &[u8], processor: Processor) -> Result<Header> {
        check_size(bytes)?;
        if bytes[1] != 0x50 {
            return Err(Error::at(
                Section::Header,
                1,
                format!(
                    "not a C3D file: byte 2 is 0x{:02X}, the C3D key is 0x50",
                    bytes[1]
                ),
            ));
        }
        let w = |n: usize| processor.u16([bytes[2 * (n - 1)], bytes[2 * (n - 1) + 1]]);
        let f = |n: usize| {
            let o = 2 * (n - 1);
            processor.f32([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]])
        };
        let event_count = w(151);
        let mut events = Vec::new();
        for i in 0..(event_count as usize).min(HEADER_EVENT_SLOTS) {
            let t = {
                let o = 304 + 4 * i;
                processor.f32([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]])
            };
            let display = bytes[376 + i];
            let label = trim_label(&bytes[396 + 4 * i..400 + 4 * i]);
            if !label.is_empty() {
                events.push(HeaderEvent {
                    label,
                    time: t,
                    display,
                });
            }
        }
        Ok(Header {
            parameter_block: bytes[0],
            point_count: w(2),
            analog_total_per_frame: w(3),
            first_frame: w(4),
            last_frame: w(5),
            max_gap: w(6),
            scale: f(7),
            data_block: w(9),
            analog_per_frame: w(10),
            frame_rate: f(11),
            label_range_key: w(148),
            label_range_block: w(149),
            event_label_key: w(150),
            events,
            event_count,
        })
    }

    /// Writes the header block for an Intel file.
    pub fn write_intel(&self) -> [u8; BLOCK] {
        let mut b = [0u8; BLOCK];
        let mut put = |n: usize, v: u16| {
            b[2 * (n - 1)..2 * n].copy_from_slice(&v.to_le_bytes());
        };
        put(2, self.point_count);
        put(3, self.analog_total_per_frame);
        put(4, self.first_frame);
        put(5, self.last_frame);
        put(6, self.max_gap);
        put(9, self.data_block);
        put(10, self.analog_per_frame);
        put(148, self.label_range_key);
        put(149, self.label_range_block);
        put(150, 12345);
        let n = self.events.len().min(HEADER_EVENT_SLOTS);
        put(151, n as u16);
        b[0] = self.parameter_block;
        b[1] = 0x50;
        b[12..16].copy_from_slice(&self.scale.to_le_bytes());
        b[20..24].copy_from_slice(&self.frame_rate.to_le_bytes());
        for (i, e) in self.events.iter().take(HEADER_EVENT_SLOTS).enumerate() {
            b[304 + 4 * i..308 + 4 * i].copy_from_slice(&e.time.to_le_bytes());
            b[376 + i] = e.display;
            let mut label = [b' '; 4];
            for (d, s) in label.iter_mut().zip(e.label.bytes()) {
                *d = s;
            }
            b[396 + 4 * i..400 + 4 * i].copy_from_slice(&label);
        }
        b
    }
}

/// Fails unless `bytes` can hold a header block: an empty file and a file
/// shorter than 512 bytes are errors saying so.
pub fn check_size(bytes: &[u8]) -> Result<()> {
    if bytes.is_empty() {
        return Err(Error::at(Section::File, 0, "empty file (0 bytes)"));
    }
    if bytes.len() < BLOCK {
        return Err(Error::at(
            Section::Header,
            0,
            format!(
                "file is {} bytes, shorter than the 512-byte C3D header",
                bytes.len()
            ),
        ));
    }
    Ok(())
}

/// Bytes as text with trailing blanks and NULs removed (C3D pads with both).
pub fn trim_label(bytes: &[u8]) -> String {
    let end = bytes
        .iter()
        .rposition(|&c| c != b' ' && c != 0)
        .map_or(0, |i| i + 1);
    String::from_utf8_lossy(&bytes[..end]).into_owned()
}
