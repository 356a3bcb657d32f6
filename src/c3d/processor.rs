//! The three processor types of C3D and how each stores 16-bit integers and
//! 32-bit floats.
//!
//! Byte 4 of the parameter section says which one wrote the file:
//! 84 Intel (little-endian integers, IEEE-754 little-endian floats),
//! 85 DEC (little-endian integers, VAX F-floats), 86 SGI/MIPS (big-endian
//! integers and IEEE-754 floats). Every number of the file, header included,
//! follows that convention.

/// The processor type of a C3D file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Processor {
    /// Intel: little-endian, IEEE floats (code 84).
    Intel,
    /// DEC: little-endian, VAX F-floats (code 85).
    Dec,
    /// SGI/MIPS: big-endian, IEEE floats (code 86).
    Sgi,
}

impl Processor {
    /// The processor of parameter-section byte 4, if it is one of the three.
    pub fn from_code(code: u8) -> Option<Processor> {
        match code {
            84 => Some(Processor::Intel),
            85 => Some(Processor::Dec),
            86 => Some(Processor::Sgi),
            _ => None,
        }
    }

    /// The code written in parameter-section byte 4.
    pub fn code(self) -> u8 {
        match self {
            Processor::Intel => 84,
            Processor::Dec => 85,
            Processor::Sgi => 86,
        }
    }

    /// The lower-case name used in `inspect --json` ("intel", "dec", "sgi").
    pub fn name(self) -> &'static str {
        match self {
            Processor::Intel => "intel",
            Processor::Dec => "dec",
            Processor::Sgi => "sgi",
        }
    }

    /// A signed 16-bit integer from two bytes.
    #[inline]
    pub fn i16(self, b: [u8; 2]) -> i16 {
        match self {
            Processor::Sgi => i16::from_be_bytes(b),
            _ => i16::from_le_bytes(b),
        }
    }

    /// An unsigned 16-bit integer from two bytes.
    #[inline]
    pub fn u16(self, b: [u8; 2]) -> u16 {
        match self {
            Processor::Sgi => u16::from_be_bytes(b),
            _ => u16::from_le_bytes(b),
        }
    }

    /// A 32-bit float from four bytes.
    #[inline]
    pub fn f32(self, b: [u8; 4]) -> f32 {
        match self {
            Processor::Intel => f32::from_le_bytes(b),
            Processor::Sgi => f32::from_be_bytes(b),
            Processor::Dec => vax_f_to_f32(b),
        }
    }
}

/// Converts a VAX F-float, as stored on disk, to an IEEE-754 single.
///
/// A VAX F-float is a sign bit, an 8-bit exponent with bias 128 and a 23-bit
/// fraction with a hidden leading 1 *after* the binary point (0.1f), stored
/// as two little-endian 16-bit words with the high-order word first. Its
/// value is (0.5 + f / 2^24) · 2^(e − 128) = (1 + f / 2^23) · 2^(e − 129),
/// that is the IEEE value of the same bit fields divided by 4. Exponent 0
/// means zero (sign clear) or a "reserved operand" (sign set), returned as
/// NaN; exponent 255, which IEEE would read as inf/NaN, is an ordinary VAX
/// number. The conversion is exact for every finite VAX value (the tiniest
/// ones become IEEE subnormals, still exact).
#[inline]
pub fn vax_f_to_f32(b: [u8; 4]) -> f32 {
    // Word 0 (bytes 0-1) holds sign, exponent and the high fraction bits.
    let bits = u32::from_le_bytes([b[2], b[3], b[0], b[1]]);
    let exponent = (bits >> 23) & 0xff;
    if exponent == 0 {
        return if bits & 0x8000_0000 == 0 {
            0.0
        } else {
            f32::NAN
        };
    }
    if (3..255).contains(&exponent) {
        // Same fields read as IEEE, exponent lowered by 2: exact.
        return f32::from_bits(bits - (2 << 23));
    }
    // Exponents 1, 2 (IEEE subnormal results) and 255: compute in f64, exact.
    let sign = if bits & 0x8000_0000 != 0 { -1.0 } else { 1.0 };
    let mantissa = 1.0 + f64::from(bits & 0x007f_ffff) / f64::from(1u32 << 23);
    (sign * mantissa * 2f64.powi(exponent as i32 - 129)) as f32
}

/// Converts an IEEE single to VAX F-float bytes (for tests and for tools that
/// must write DEC files). Values too small for VAX become 0; NaN and
/// infinities, which VAX lacks, become the reserved operand or the largest
/// VAX magnitude respectively.
pub fn f32_to_vax_f(v: f32) -> [u8; 4] {
    let to_bytes = |bits: u32| {
        let le = bits.to_le_bytes();
        [le[2], le[3], le[0], le[1]]
    };
    if v.is_nan() {
        return to_bytes(0x8000_0000);
    }
    if v == 0.0 {
        return [0; 4];
    }
    let sign = if v.is_sign_negative() { 0x8000_0000 } else { 0 };
    let a = f64::from(v.abs());
    if a.is_infinite() {
        return to_bytes(sign | 0x7fff_ffff);
    }
    // a = m · 2^k with m in [1, 2); VAX exponent field e = k + 129.
    let mut k = a.log2().floor() as i32;
    let mut m = a / 2f64.powi(k);
    if m >= 2.0 {
        m /= 2.0;
        k += 1;
    } else if m < 1.0 {
        m *= 2.0;
        k -= 1;
    }
    let e = k + 129;
    if e < 1 {
        return [0; 4];
    }
    if e > 255 {
        return to_bytes(sign | 0x7fff_ffff);
    }
    let frac = ((m - 1.0) * f64::from(1u32 << 23)).round() as u32;
    let (e, frac) = if frac >= 1 << 23 {
        (e + 1, 0)
    } else {
        (e, frac)
    };
    if e > 255 {
        return to_bytes(sign | 0x7fff_ffff);
    }
    to_bytes(sign | ((e as u32) << 23) | frac)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vax_hand_computed_values() {
        // 1.0 = 0.5 · 2^1: sign 0, exponent 129 (0x81), fraction 0.
        // Fields 0x4080_0000; words stored high first, each little-endian.
        assert_eq!(vax_f_to_f32([0x80, 0x40, 0x00, 0x00]), 1.0);
        // -2.5 = -0.625 · 2^2: exponent 130, fraction .25 of 0.1f -> bits
        // 0xC120_0000 (0.625 = 0.101b, hidden first 1, then 01 -> 0x20_0000).
        assert_eq!(vax_f_to_f32([0x20, 0xC1, 0x00, 0x00]), -2.5);
        // 0.75 = 0.75 · 2^0: exponent 128, fraction 0.25 (hidden 0.1b + 0.01b)
        // -> fields 0x4040_0000.
        assert_eq!(vax_f_to_f32([0x40, 0x40, 0x00, 0x00]), 0.75);
        // 3.140625 = 0.78515625 · 2^2: 0.78515625 = 0.110010010b; after the
        // hidden bit: 1001001 in the top 7 fraction bits of 23 -> 0x49_0000.
        // Exponent 130 -> 0x4149_0000.
        assert_eq!(vax_f_to_f32([0x49, 0x41, 0x00, 0x00]), 3.140625);
        // Low word carries the low fraction bits: 1 + 2^-23 (0.1f mantissa
        // 0.5 + 2^-24, exponent 129) -> fields 0x4080_0001.
        assert_eq!(vax_f_to_f32([0x80, 0x40, 0x01, 0x00]), 1.0 + f32::EPSILON);
        // Zero, and the reserved operand (sign set, exponent 0).
        assert_eq!(vax_f_to_f32([0, 0, 0, 0]), 0.0);
        assert!(vax_f_to_f32([0x00, 0x80, 0x00, 0x00]).is_nan());
        // Exponent 255 is a normal VAX number: 0.5 · 2^127 = 2^126.
        assert_eq!(vax_f_to_f32([0x80, 0x7f, 0x00, 0x00]), 2f32.powi(126));
        // Smallest VAX magnitude: 0.5 · 2^-127 = 2^-128 (an IEEE subnormal).
        // 2^-128 = 2^21 · 2^-149, the subnormal with bit 21 set.
        assert_eq!(
            vax_f_to_f32([0x80, 0x00, 0x00, 0x00]),
            f32::from_bits(1 << 21)
        );
    }

    #[test]
    fn ieee_hand_computed_values() {
        // 1.0 = 0x3F80_0000; -2.5 = 0xC020_0000; 100.0 = 0x42C8_0000.
        assert_eq!(Processor::Intel.f32([0x00, 0x00, 0x80, 0x3F]), 1.0);
        assert_eq!(Processor::Sgi.f32([0x3F, 0x80, 0x00, 0x00]), 1.0);
        assert_eq!(Processor::Intel.f32([0x00, 0x00, 0x20, 0xC0]), -2.5);
        assert_eq!(Processor::Sgi.f32([0xC0, 0x20, 0x00, 0x00]), -2.5);
        assert_eq!(Processor::Sgi.f32([0x42, 0xC8, 0x00, 0x00]), 100.0);
        // -0.01 (the usual POINT:SCALE of float files) = 0xBC23_D70A.
        assert_eq!(Processor::Intel.f32([0x0A, 0xD7, 0x23, 0xBC]), -0.01);
        assert_eq!(Processor::Sgi.i16([0xFF, 0xFE]), -2);
        assert_eq!(Processor::Dec.i16([0xFE, 0xFF]), -2);
        assert_eq!(Processor::Sgi.u16([0x01, 0x02]), 258);
    }

    #[test]
    fn vax_round_trip() {
        for &v in &[1.0f32, -1.0, 0.1, 123.456, -9876.5, 1e-30, 1e30, 0.0] {
            assert_eq!(vax_f_to_f32(f32_to_vax_f(v)), v, "{v}");
        }
    }
}
