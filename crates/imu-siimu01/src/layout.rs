//! The frame layout: one table, read by the decoder and the encoder alike.
//!
//! This is **this project's** layout, not BAE's (the SiIMU01 reference manual is not public). To use a true
//! layout, change [`LAYOUT`] and the scale constants here; the const checks below reject a table whose fields
//! overlap, leave holes, or do not end with the CRC.

use core::fmt;

/// The wire type of a field. All multi-byte fields are little-endian.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FieldType {
    /// Unsigned 8 bits.
    U8,
    /// Unsigned 16 bits, little-endian.
    U16,
    /// Two's complement 16 bits, little-endian.
    I16,
    /// Unsigned 32 bits, little-endian.
    U32,
    /// Two's complement 32 bits, little-endian.
    I32,
}

impl FieldType {
    /// Size on the wire, bytes.
    pub const fn size(self) -> usize {
        match self {
            FieldType::U8 => 1,
            FieldType::U16 | FieldType::I16 => 2,
            FieldType::U32 | FieldType::I32 => 4,
        }
    }

    /// The smallest raw value the type holds.
    pub const fn min(self) -> i64 {
        match self {
            FieldType::U8 | FieldType::U16 | FieldType::U32 => 0,
            FieldType::I16 => i16::MIN as i64,
            FieldType::I32 => i32::MIN as i64,
        }
    }

    /// The largest raw value the type holds.
    pub const fn max(self) -> i64 {
        match self {
            FieldType::U8 => u8::MAX as i64,
            FieldType::U16 => u16::MAX as i64,
            FieldType::I16 => i16::MAX as i64,
            FieldType::U32 => u32::MAX as i64,
            FieldType::I32 => i32::MAX as i64,
        }
    }

    const fn name(self) -> &'static str {
        match self {
            FieldType::U8 => "u8",
            FieldType::U16 => "u16",
            FieldType::I16 => "i16",
            FieldType::U32 => "u32",
            FieldType::I32 => "i32",
        }
    }
}

/// One field of the frame: where it sits, its wire type and the value of one raw unit (LSB).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Field {
    /// Short name (as in the documentation table).
    pub name: &'static str,
    /// Offset of the first byte from the start of the frame.
    pub offset: usize,
    /// Wire type.
    pub ty: FieldType,
    /// Value of one raw unit in `unit` (1 for counts, flags and constants).
    pub scale: f64,
    /// Unit of `raw * scale`.
    pub unit: &'static str,
}

/// Gyro LSB: 2^-33 rad (1.16e-10 rad). The i32 range is +-0.25 rad per frame, i.e. +-1432 deg/s over
/// 10 ms, above the rated +-600 (x, y) and +-1000 (z) deg/s.
pub const DTHETA_LSB_RAD: f64 = 1.0 / 8_589_934_592.0;
/// Accelerometer LSB: 2^-28 m/s (3.73e-9 m/s). The i32 range is +-8 m/s per frame, i.e. +-81.5 g over 10 ms,
/// above the rated +-50 g.
pub const DV_LSB_MPS: f64 = 1.0 / 268_435_456.0;
/// Temperature LSB: 1/256 degC. The i16 range is +-128 degC (operating range -40 to +75 degC).
pub const TEMPERATURE_LSB_C: f64 = 1.0 / 256.0;

/// The first two bytes of every frame, in wire order.
pub const SYNC_BYTES: [u8; 2] = [0xA5, 0x5A];
/// The layout version this crate reads and writes.
pub const VERSION: u8 = 1;

const fn f(name: &'static str, offset: usize, ty: FieldType, scale: f64, unit: &'static str) -> Field {
    Field { name, offset, ty, scale, unit }
}

/// The frame layout. Every other item in this crate that knows where a byte sits reads this table.
pub const LAYOUT: [Field; 14] = [
    f("sync", 0, FieldType::U16, 1.0, "0x5AA5 (bytes A5 5A)"),
    f("version", 2, FieldType::U8, 1.0, "1"),
    f("length", 3, FieldType::U8, 1.0, "bytes (40)"),
    f("counter", 4, FieldType::U16, 1.0, "frames, wraps at 65536"),
    f("status", 6, FieldType::U16, 1.0, "bit flags"),
    f("dtheta_x", 8, FieldType::I32, DTHETA_LSB_RAD, "rad"),
    f("dtheta_y", 12, FieldType::I32, DTHETA_LSB_RAD, "rad"),
    f("dtheta_z", 16, FieldType::I32, DTHETA_LSB_RAD, "rad"),
    f("dv_x", 20, FieldType::I32, DV_LSB_MPS, "m/s"),
    f("dv_y", 24, FieldType::I32, DV_LSB_MPS, "m/s"),
    f("dv_z", 28, FieldType::I32, DV_LSB_MPS, "m/s"),
    f("temperature", 32, FieldType::I16, TEMPERATURE_LSB_C, "degC"),
    f("reserved", 34, FieldType::U16, 1.0, "0"),
    f("crc", 36, FieldType::U32, 1.0, "CRC-32 of bytes 0..36"),
];

/// Index of each field in [`LAYOUT`].
pub(crate) mod idx {
    pub const SYNC: usize = 0;
    pub const VERSION: usize = 1;
    pub const LENGTH: usize = 2;
    pub const COUNTER: usize = 3;
    pub const STATUS: usize = 4;
    pub const DTHETA: [usize; 3] = [5, 6, 7];
    pub const DV: [usize; 3] = [8, 9, 10];
    pub const TEMPERATURE: usize = 11;
    pub const RESERVED: usize = 12;
    pub const CRC: usize = 13;
}

/// Frame length, bytes: the end of the last field.
pub const FRAME_LEN: usize = LAYOUT[LAYOUT.len() - 1].offset + LAYOUT[LAYOUT.len() - 1].ty.size();
/// The bytes the decoder checks before it buffers a frame: sync, version and declared length.
pub const HEADER_LEN: usize = LAYOUT[idx::LENGTH].offset + 1;
/// Offset of the CRC; the CRC covers every byte before it.
pub const CRC_OFFSET: usize = LAYOUT[idx::CRC].offset;

const fn layout_is_sound() -> bool {
    let mut end = 0;
    let mut i = 0;
    while i < LAYOUT.len() {
        if LAYOUT[i].offset != end {
            return false;
        }
        end += LAYOUT[i].ty.size();
        i += 1;
    }
    // Header fields first (the decoder checks them before buffering), CRC last, and lengths that fit a u8.
    idx::SYNC == 0
        && LAYOUT[idx::SYNC].offset == 0
        && matches!(LAYOUT[idx::SYNC].ty, FieldType::U16)
        && matches!(LAYOUT[idx::VERSION].ty, FieldType::U8)
        && matches!(LAYOUT[idx::LENGTH].ty, FieldType::U8)
        && matches!(LAYOUT[idx::CRC].ty, FieldType::U32)
        && idx::CRC == LAYOUT.len() - 1
        && end <= 255
}
const _: () = assert!(layout_is_sound(), "LAYOUT must be contiguous, start with sync/version/length, end in the CRC");
const _: () = assert!(
    u16::from_le_bytes(SYNC_BYTES) as usize != 0 && idx::RESERVED < idx::CRC && idx::COUNTER < idx::STATUS,
    "field indices"
);

/// A frame's bytes.
pub type FrameBytes = [u8; FRAME_LEN];

/// The raw value of a field (sign-extended for signed types).
#[inline(always)]
pub(crate) fn read(b: &FrameBytes, field: &Field) -> i64 {
    let o = field.offset;
    match field.ty {
        FieldType::U8 => b[o] as i64,
        FieldType::U16 => u16::from_le_bytes([b[o], b[o + 1]]) as i64,
        FieldType::I16 => i16::from_le_bytes([b[o], b[o + 1]]) as i64,
        FieldType::U32 => u32::from_le_bytes([b[o], b[o + 1], b[o + 2], b[o + 3]]) as i64,
        FieldType::I32 => i32::from_le_bytes([b[o], b[o + 1], b[o + 2], b[o + 3]]) as i64,
    }
}

/// Write a raw value (the caller keeps it within the type's range; the bytes are the low bytes of `v`).
#[inline(always)]
pub(crate) fn write(b: &mut FrameBytes, field: &Field, v: i64) {
    let o = field.offset;
    let le = v.to_le_bytes();
    let n = field.ty.size();
    b[o..o + n].copy_from_slice(&le[..n]);
}

/// Render [`LAYOUT`] as the Markdown table shown in the crate documentation (a test keeps the two equal).
pub fn write_markdown_table(w: &mut impl fmt::Write) -> fmt::Result {
    writeln!(w, "| field | offset | type | scale (value of 1 LSB) | unit |")?;
    writeln!(w, "|---|---|---|---|---|")?;
    for fl in LAYOUT.iter() {
        let scale = if fl.scale == DTHETA_LSB_RAD {
            "2^-33"
        } else if fl.scale == DV_LSB_MPS {
            "2^-28"
        } else if fl.scale == TEMPERATURE_LSB_C {
            "2^-8"
        } else {
            "1"
        };
        writeln!(w, "| {} | {} | {} | {} | {} |", fl.name, fl.offset, fl.ty.name(), scale, fl.unit)?;
    }
    Ok(())
}
