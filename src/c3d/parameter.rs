//! The parameter section: groups and their parameters, as the format stores
//! them (type, dimensions, locked flag, description), with typed,
//! case-insensitive access.
//!
//! Layout: a 4-byte section header (byte 3 = number of blocks, byte 4 =
//! processor type), then records. A record is `name length` (i8, negative
//! when locked), `group id` (i8, negative for a group, the owning group's id
//! for a parameter), the name, a 16-bit offset from that word to the next
//! record (0 on the last one), then for a group its description, for a
//! parameter its type (−1 char, 1 byte, 2 int16, 4 float), dimension count,
//! dimensions, data and description.
//!
//! The reader follows the offsets, which real files get right more often
//! than the record sizes, and never reads past the section's limit: a
//! record that claims more than it holds is kept as far as it is whole and
//! reported.

use super::error::{Section, Warning};
use super::header::{BLOCK, trim_label};
use super::processor::Processor;

/// The values of a parameter, in file order (first dimension fastest).
#[derive(Debug, Clone, PartialEq)]
pub enum ParameterData {
    /// Type −1: characters; the first dimension is the string length.
    Char(Vec<u8>),
    /// Type 1: bytes.
    Byte(Vec<u8>),
    /// Type 2: signed 16-bit integers.
    Int16(Vec<i16>),
    /// Type 4: 32-bit floats.
    Float(Vec<f32>),
}

impl ParameterData {
    /// The type code of the format (−1, 1, 2, 4).
    pub fn type_code(&self) -> i8 {
        match self {
            ParameterData::Char(_) => -1,
            ParameterData::Byte(_) => 1,
            ParameterData::Int16(_) => 2,
            ParameterData::Float(_) => 4,
        }
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        match self {
            ParameterData::Char(v) | ParameterData::Byte(v) => v.len(),
            ParameterData::Int16(v) => v.len(),
            ParameterData::Float(v) => v.len(),
        }
    }

    /// True when there are no elements.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// One parameter of a group.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// Name as stored (C3D names are compared case-insensitively).
    pub name: String,
    /// Description as stored.
    pub description: String,
    /// The locked flag (negative name length).
    pub locked: bool,
    /// Dimensions, first fastest; empty for a scalar.
    pub dimensions: Vec<usize>,
    /// The values.
    pub data: ParameterData,
}

impl Parameter {
    /// A new unlocked parameter; `dimensions` must match the data length
    /// (for characters, the first dimension is the string length).
    pub fn new(name: &str, dimensions: Vec<usize>, data: ParameterData) -> Parameter {
        Parameter {
            name: name.to_string(),
            description: String::new(),
            locked: false,
            dimensions,
            data,
        }
    }

    /// A one-dimensional array of 16-bit integers.
    pub fn int16s(name: &str, values: Vec<i16>) -> Parameter {
        Parameter::new(name, vec![values.len()], ParameterData::Int16(values))
    }

    /// A scalar 16-bit integer.
    pub fn int16(name: &str, value: i16) -> Parameter {
        Parameter::new(name, vec![], ParameterData::Int16(vec![value]))
    }

    /// A one-dimensional array of floats.
    pub fn floats(name: &str, values: Vec<f32>) -> Parameter {
        Parameter::new(name, vec![values.len()], ParameterData::Float(values))
    }

    /// A scalar float.
    pub fn float(name: &str, value: f32) -> Parameter {
        Parameter::new(name, vec![], ParameterData::Float(vec![value]))
    }

    /// An array of strings, padded with blanks to the longest one.
    pub fn strings<S: AsRef<str>>(name: &str, values: &[S]) -> Parameter {
        let width = values
            .iter()
            .map(|s| s.as_ref().len())
            .max()
            .unwrap_or(0)
            .max(1);
        let mut bytes = Vec::with_capacity(width * values.len());
        for s in values {
            let s = s.as_ref().as_bytes();
            bytes.extend_from_slice(s);
            bytes.resize(bytes.len() + width - s.len(), b' ');
        }
        Parameter::new(name, vec![width, values.len()], ParameterData::Char(bytes))
    }

    /// A single string.
    pub fn string(name: &str, value: &str) -> Parameter {
        Parameter::new(
            name,
            vec![value.len()],
            ParameterData::Char(value.as_bytes().to_vec()),
        )
    }

    /// The values as strings, trailing blanks and NULs removed. A character
    /// parameter of dimensions [n, a, b, ...] holds a·b·... strings of n
    /// characters; a 0- or 1-dimensional one holds one string. Other types
    /// give no string.
    pub fn as_strings(&self) -> Vec<String> {
        let ParameterData::Char(bytes) = &self.data else {
            return Vec::new();
        };
        if self.dimensions.len() <= 1 {
            return vec![trim_label(bytes)];
        }
        let width = self.dimensions[0];
        if width == 0 {
            let count: usize = self.dimensions[1..].iter().product();
            return vec![String::new(); count];
        }
        bytes.chunks(width).map(trim_label).collect()
    }

    /// The first string, if this is a character parameter.
    pub fn as_string(&self) -> Option<String> {
        self.as_strings().into_iter().next()
    }

    /// The values as numbers (bytes unsigned, int16 signed); characters give
    /// nothing.
    pub fn as_f64s(&self) -> Vec<f64> {
        match &self.data {
            ParameterData::Char(_) => Vec::new(),
            ParameterData::Byte(v) => v.iter().map(|&b| f64::from(b)).collect(),
            ParameterData::Int16(v) => v.iter().map(|&b| f64::from(b)).collect(),
            ParameterData::Float(v) => v.iter().map(|&b| f64::from(b)).collect(),
        }
    }

    /// The first value as a number.
    pub fn as_f64(&self) -> Option<f64> {
        self.as_f64s().into_iter().next()
    }

    /// The first value as a count or block number: int16 read as unsigned
    /// (writers store 32768..65535 in the signed word), floats that are
    /// non-negative whole numbers, bytes. None for characters, negative or
    /// fractional floats.
    pub fn as_count(&self) -> Option<u64> {
        match &self.data {
            ParameterData::Char(_) => None,
            ParameterData::Byte(v) => v.first().map(|&b| u64::from(b)),
            ParameterData::Int16(v) => v.first().map(|&b| u64::from(b as u16)),
            ParameterData::Float(v) => v.first().and_then(|&f| {
                (f.is_finite() && f >= 0.0 && f.fract() == 0.0 && f < 1e15).then_some(f as u64)
            }),
        }
    }
}

/// A group of parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    /// Group id as stored (positive; records store it negated).
    pub id: u8,
    /// Name as stored.
    pub name: String,
    /// Description as stored.
    pub description: String,
    /// The locked flag.
    pub locked: bool,
    /// Parameters in file order (repeated names kept; lookups take the first).
    pub parameters: Vec<Parameter>,
}

impl Group {
    /// A new empty group.
    pub fn new(id: u8, name: &str) -> Group {
        Group {
            id,
            name: name.to_string(),
            description: String::new(),
            locked: false,
            parameters: Vec::new(),
        }
    }

    /// The first parameter named `name` (case-insensitive).
    pub fn get(&self, name: &str) -> Option<&Parameter> {
        self.parameters
            .iter()
            .find(|p| p.name.eq_ignore_ascii_case(name))
    }
}

/// The whole parameter section.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Parameters {
    /// Groups in file order (repeated names kept; lookups search in order).
    pub groups: Vec<Group>,
}

impl Parameters {
    /// The first parameter `group:name` (case-insensitive), searching every
    /// group of that name in file order.
    pub fn get(&self, group: &str, name: &str) -> Option<&Parameter> {
        self.groups
            .iter()
            .filter(|g| g.name.eq_ignore_ascii_case(group))
            .find_map(|g| g.get(name))
    }

    /// A parameter by its `GROUP:NAME` path, e.g. `PROCESSING:LLegLength`.
    pub fn get_path(&self, path: &str) -> Option<&Parameter> {
        let (g, n) = path.split_once(':')?;
        self.get(g.trim(), n.trim())
    }

    /// The first group named `name`.
    pub fn group(&self, name: &str) -> Option<&Group> {
        self.groups
            .iter()
            .find(|g| g.name.eq_ignore_ascii_case(name))
    }

    /// Sets `group:parameter`, replacing the first existing one of that name
    /// (keeping its description and lock) or appending it; creates the group
    /// when needed.
    pub fn set(&mut self, group: &str, mut parameter: Parameter) {
        let gi = match self
            .groups
            .iter()
            .position(|g| g.name.eq_ignore_ascii_case(group))
        {
            Some(i) => i,
            None => {
                let id = self.groups.iter().map(|g| g.id).max().unwrap_or(0) + 1;
                self.groups
                    .push(Group::new(id, &group.to_ascii_uppercase()));
                self.groups.len() - 1
            }
        };
        let g = &mut self.groups[gi];
        match g
            .parameters
            .iter_mut()
            .find(|p| p.name.eq_ignore_ascii_case(&parameter.name))
        {
            Some(p) => {
                if parameter.description.is_empty() {
                    parameter.description = std::mem::take(&mut p.description);
                }
                parameter.locked |= p.locked;
                parameter.name = std::mem::take(&mut p.name);
                *p = parameter;
            }
            None => g.parameters.push(parameter),
        }
    }

    /// Removes every parameter `group:name`.
    pub fn remove(&mut self, group: &str, name: &str) {
        for g in self
            .groups
            .iter_mut()
            .filter(|g| g.name.eq_ignore_ascii_case(group))
        {
            g.parameters.retain(|p| !p.name.eq_ignore_ascii_case(name));
        }
    }

    /// Parses the records of the section that starts at byte `start`,
    /// reading no byte at or beyond `limit`. Problems are pushed to
    /// `warnings`; parsing stops at the terminator or at the first record
    /// that does not fit.
    pub fn parse(
        bytes: &[u8],
        start: usize,
        limit: usize,
        processor: Processor,
        warnings: &mut Vec<Warning>,
    ) -> Parameters {
        let limit = limit.min(bytes.len());
        let declared_end = start + BLOCK * usize::from(bytes.get(start + 2).copied().unwrap_or(0));
        let mut groups: Vec<Group> = Vec::new();
        let mut orphans: Vec<(u8, Parameter, usize)> = Vec::new();
        let mut pos = start + 4;
        let warn = |w: &mut Vec<Warning>, at: usize, m: String| {
            w.push(Warning::new(Section::Parameters, Some(at as u64), m));
        };
        let mut terminated = false;
        loop {
            if pos + 2 > limit {
                break;
            }
            let name_len = bytes[pos] as i8;
            let gid = bytes[pos + 1] as i8;
            if name_len == 0 || gid == 0 {
                terminated = true;
                break;
            }
            let locked = name_len < 0;
            let nlen = usize::from(name_len.unsigned_abs());
            let off_pos = pos + 2 + nlen;
            if off_pos + 2 > limit {
                warn(
                    warnings,
                    pos,
                    format!(
                        "record runs past the end of the parameter section (byte {limit}); the section is read up to here"
                    ),
                );
                break;
            }
            let name = String::from_utf8_lossy(&bytes[pos + 2..off_pos]).into_owned();
            // The record as a user knows it: GROUP:NAME when the group is
            // already known, for the warnings.
            let shown = if gid > 0 {
                match groups.iter().find(|g| g.id == gid as u8) {
                    Some(g) => format!("{}:{name}", g.name),
                    None => format!("{name} (group id {gid})"),
                }
            } else {
                format!("group {name}")
            };
            let offset = usize::from(processor.u16([bytes[off_pos], bytes[off_pos + 1]]));
            let next = if offset == 0 {
                None
            } else {
                Some(off_pos + offset)
            };
            let (end, next) = match next {
                Some(n) if n > limit || n < off_pos + 2 => {
                    // Some writers get the offset wrong (byte order, a
                    // missing description byte) while the record itself is
                    // whole: fall back on the record's own size.
                    match natural_end(bytes, off_pos + 2, gid < 0, limit) {
                        Some(e) => {
                            warn(
                                warnings,
                                pos,
                                format!(
                                    "record {shown}: its offset points to byte {n}, outside the parameter section (bytes {} to {limit}); its contents end at byte {e}, where reading goes on",
                                    off_pos + 2
                                ),
                            );
                            (e, Some(e))
                        }
                        None => {
                            warn(
                                warnings,
                                pos,
                                format!(
                                    "record {shown} claims to end at byte {n}, outside the parameter section (bytes {} to {limit}{}); it is dropped and the section is read up to here",
                                    off_pos + 2,
                                    if limit < bytes.len() {
                                        ", where the data section starts"
                                    } else {
                                        ", the end of the file"
                                    }
                                ),
                            );
                            break;
                        }
                    }
                }
                Some(n) => (n, Some(n)),
                None => (limit, None),
            };
            let body = &bytes[off_pos + 2..end];
            if gid < 0 {
                let id = gid.unsigned_abs();
                let description = read_description(body, 0, &shown, pos, warnings, next.is_some());
                if let Some(g) = groups.iter_mut().find(|g| g.id == id) {
                    warn(
                        warnings,
                        pos,
                        format!(
                            "group id {id} defined twice ({} and {name}); the second definition is ignored",
                            g.name
                        ),
                    );
                } else {
                    groups.push(Group {
                        id,
                        name,
                        description,
                        locked,
                        parameters: Vec::new(),
                    });
                }
            } else if let Some(p) =
                parse_parameter(body, &name, &shown, locked, pos, processor, warnings)
            {
                orphans.push((gid as u8, p, pos));
            }
            match next {
                Some(n) => pos = n,
                None => {
                    terminated = true;
                    break;
                }
            }
        }
        if !terminated && pos + 2 > limit && pos < limit {
            warn(
                warnings,
                pos,
                "parameter section ends without a terminating record".to_string(),
            );
        }
        if pos > declared_end && declared_end > start {
            warnings.push(Warning::new(
                Section::Parameters,
                Some(start as u64 + 2),
                format!(
                    "the parameter section header declares {} blocks (to byte {declared_end}) but its records run to byte {pos}; all records were read",
                    bytes.get(start + 2).copied().unwrap_or(0)
                ),
            ));
        }
        for (gid, p, at) in orphans {
            match groups.iter_mut().find(|g| g.id == gid) {
                Some(g) => g.parameters.push(p),
                None => warn(
                    warnings,
                    at,
                    format!(
                        "parameter {:?} belongs to group id {gid}, which does not exist; dropped",
                        p.name
                    ),
                ),
            }
        }
        for g in &groups {
            let mut seen: Vec<&str> = Vec::new();
            let mut repeats = Vec::new();
            for p in &g.parameters {
                if seen.iter().any(|s| s.eq_ignore_ascii_case(&p.name)) {
                    if !repeats
                        .iter()
                        .any(|r: &String| r.eq_ignore_ascii_case(&p.name))
                    {
                        repeats.push(p.name.clone());
                    }
                } else {
                    seen.push(&p.name);
                }
            }
            if !repeats.is_empty() {
                warnings.push(Warning::new(
                    Section::Parameters,
                    None,
                    format!(
                        "group {} repeats parameter names ({}); the first occurrence of each is used",
                        g.name,
                        repeats.join(", ")
                    ),
                ));
            }
        }
        let names: Vec<&str> = groups.iter().map(|g| g.name.as_str()).collect();
        for (i, n) in names.iter().enumerate() {
            if names[..i].iter().any(|m| m.eq_ignore_ascii_case(n)) {
                warnings.push(Warning::new(
                    Section::Parameters,
                    None,
                    format!("group name {n} appears more than once; lookups search them in order"),
                ));
            }
        }
        Parameters { groups }
    }

    /// Serialises the section for an Intel file, starting with its 4-byte
    /// header, padded to whole blocks. Groups get ids 1, 2, ... in order;
    /// repeated group names are merged and repeated parameter names keep
    /// their first occurrence, so that every reader sees the same values.
    pub fn write_intel(&self) -> std::result::Result<Vec<u8>, String> {
        let mut merged: Vec<Group> = Vec::new();
        for g in &self.groups {
            let gi = match merged
                .iter()
                .position(|m| m.name.eq_ignore_ascii_case(&g.name))
            {
                Some(i) => i,
                None => {
                    let mut ng = g.clone();
                    ng.parameters.clear();
                    ng.id = u8::try_from(merged.len() + 1)
                        .ok()
                        .filter(|&i| i <= 127)
                        .ok_or("more than 127 parameter groups")?;
                    merged.push(ng);
                    merged.len() - 1
                }
            };
            for p in &g.parameters {
                if merged[gi].get(&p.name).is_none() {
                    merged[gi].parameters.push(p.clone());
                }
            }
        }
        let mut out = vec![1u8, 0x50, 0, Processor::Intel.code()];
        let mut records: Vec<Vec<u8>> = Vec::new();
        for g in &merged {
            records.push(record(
                &g.name,
                g.locked,
                -(g.id as i8),
                &[],
                &g.description,
            )?);
            for p in &g.parameters {
                let mut body = vec![p.data.type_code() as u8, 0];
                let dims = &p.dimensions;
                if dims.len() > 255 {
                    return Err(format!(
                        "{}:{} has more than 255 dimensions",
                        g.name, p.name
                    ));
                }
                body[1] = dims.len() as u8;
                for &d in dims {
                    body.push(u8::try_from(d).map_err(|_| {
                        format!("{}:{}: dimension {d} exceeds 255", g.name, p.name)
                    })?);
                }
                let expect: usize = dims.iter().product();
                if expect != p.data.len() {
                    return Err(format!(
                        "{}:{}: dimensions {:?} hold {expect} values but the parameter has {}",
                        g.name,
                        p.name,
                        dims,
                        p.data.len()
                    ));
                }
                match &p.data {
                    ParameterData::Char(v) | ParameterData::Byte(v) => body.extend_from_slice(v),
                    ParameterData::Int16(v) => v
                        .iter()
                        .for_each(|x| body.extend_from_slice(&x.to_le_bytes())),
                    ParameterData::Float(v) => v
                        .iter()
                        .for_each(|x| body.extend_from_slice(&x.to_le_bytes())),
                }
                records.push(record(
                    &p.name,
                    p.locked,
                    g.id as i8,
                    &body,
                    &p.description,
                )?);
            }
        }
        let n = records.len();
        for (i, mut r) in records.into_iter().enumerate() {
            if i + 1 == n {
                // The last record points nowhere.
                let nlen = usize::from((r[0] as i8).unsigned_abs());
                r[2 + nlen] = 0;
                r[3 + nlen] = 0;
            }
            out.extend_from_slice(&r);
        }
        // A zero terminator record, then padding.
        out.extend_from_slice(&[0, 0]);
        let blocks = out.len().div_ceil(BLOCK);
        out[2] = u8::try_from(blocks).map_err(|_| {
            format!(
                "the parameter section needs {blocks} blocks, more than the 255 the format allows"
            )
        })?;
        out.resize(blocks * BLOCK, 0);
        Ok(out)
    }
}

/// Where a record's contents end by their own sizes (type, dimensions, data,
/// description), when that lies within `limit`. `body` is the byte after
/// the offset word.
fn natural_end(bytes: &[u8], body: usize, group: bool, limit: usize) -> Option<usize> {
    let at = |i: usize| (i < limit).then(|| bytes[i]);
    let desc_at = if group {
        body
    } else {
        let type_code = at(body)? as i8;
        let size = match type_code {
            -1 | 1 => 1usize,
            2 => 2,
            4 => 4,
            _ => return None,
        };
        let ndims = usize::from(at(body + 1)?);
        let mut count = 1usize;
        for k in 0..ndims {
            count = count.checked_mul(usize::from(at(body + 2 + k)?))?;
        }
        body.checked_add(2 + ndims)?
            .checked_add(count.checked_mul(size)?)?
    };
    let end = desc_at.checked_add(1 + usize::from(at(desc_at)?))?;
    (end <= limit).then_some(end)
}

/// One record: name length, id, name, offset, body, description.
fn record(
    name: &str,
    locked: bool,
    id: i8,
    body: &[u8],
    description: &str,
) -> std::result::Result<Vec<u8>, String> {
    let nb = name.as_bytes();
    if nb.is_empty() || nb.len() > 127 {
        return Err(format!(
            "parameter or group name {name:?} must have 1 to 127 characters"
        ));
    }
    let desc = &description.as_bytes()[..description.len().min(255)];
    let mut r = Vec::with_capacity(6 + nb.len() + body.len() + desc.len());
    let nlen = nb.len() as i8;
    r.push(if locked { -nlen } else { nlen } as u8);
    r.push(id as u8);
    r.extend_from_slice(nb);
    let offset = 2 + body.len() + 1 + desc.len();
    let offset = u16::try_from(offset)
        .ok()
        .filter(|&o| o <= i16::MAX as u16)
        .ok_or_else(|| {
            format!("parameter {name:?} is too large for one record ({offset} bytes)")
        })?;
    r.extend_from_slice(&offset.to_le_bytes());
    r.extend_from_slice(body);
    r.push(desc.len() as u8);
    r.extend_from_slice(desc);
    Ok(r)
}

/// The description at `at` in a record body: a length byte and that many
/// characters, clipped to what the record holds.
fn read_description(
    body: &[u8],
    at: usize,
    name: &str,
    record: usize,
    warnings: &mut Vec<Warning>,
    bounded: bool,
) -> String {
    let Some(&len) = body.get(at) else {
        if bounded {
            warnings.push(Warning::new(
                Section::Parameters,
                Some(record as u64),
                format!("record {name} has no description-length byte (its offset ends the record early)"),
            ));
        }
        return String::new();
    };
    let len = usize::from(len);
    let avail = body.len().saturating_sub(at + 1);
    if len > avail && bounded {
        warnings.push(Warning::new(
            Section::Parameters,
            Some(record as u64),
            format!(
                "record {name} declares a {len}-character description but holds {avail}; kept what it holds"
            ),
        ));
    }
    trim_label(&body[at + 1..at + 1 + len.min(avail)])
}

/// Parses a parameter record body (after the offset word).
fn parse_parameter(
    body: &[u8],
    name: &str,
    shown: &str,
    locked: bool,
    record: usize,
    processor: Processor,
    warnings: &mut Vec<Warning>,
) -> Option<Parameter> {
    let warn = |w: &mut Vec<Warning>, m: String| {
        w.push(Warning::new(Section::Parameters, Some(record as u64), m));
    };
    if body.len() < 2 {
        warn(
            warnings,
            format!("parameter {shown}: record too short for its type and dimensions; dropped"),
        );
        return None;
    }
    let type_code = body[0] as i8;
    let size = match type_code {
        -1 | 1 => 1,
        2 => 2,
        4 => 4,
        t => {
            warn(
                warnings,
                format!("parameter {shown}: unknown type {t}; dropped"),
            );
            return None;
        }
    };
    let ndims = usize::from(body[1]);
    if body.len() < 2 + ndims {
        warn(
            warnings,
            format!("parameter {shown}: its {ndims} dimensions run past the record; dropped"),
        );
        return None;
    }
    let dimensions: Vec<usize> = body[2..2 + ndims].iter().map(|&d| usize::from(d)).collect();
    // At most 255^255 in theory: count with saturation, then check the bytes.
    let count = dimensions
        .iter()
        .try_fold(1usize, |a, &d| a.checked_mul(d))
        .unwrap_or(usize::MAX);
    let data_start = 2 + ndims;
    let nbytes = count.saturating_mul(size);
    if nbytes > body.len() - data_start {
        warn(
            warnings,
            format!(
                "parameter {shown}: dimensions {dimensions:?} need {nbytes} bytes of data but the record holds {}; dropped",
                body.len() - data_start
            ),
        );
        return None;
    }
    let raw = &body[data_start..data_start + nbytes];
    let data = match type_code {
        -1 => ParameterData::Char(raw.to_vec()),
        1 => ParameterData::Byte(raw.to_vec()),
        2 => ParameterData::Int16(
            raw.chunks_exact(2)
                .map(|c| processor.i16([c[0], c[1]]))
                .collect(),
        ),
        _ => ParameterData::Float(
            raw.chunks_exact(4)
                .map(|c| processor.f32([c[0], c[1], c[2], c[3]]))
                .collect(),
        ),
    };
    let description = read_description(body, data_start + nbytes, shown, record, warnings, true);
    Some(Parameter {
        name: name.to_string(),
        description,
        locked,
        dimensions,
        data,
    })
}
