//! A small reader of Vector DBC files: messages (`BO_`) and their signals
//! (`SG_`), enough to decode the frames of a bus log into physical values.
//!
//! Read: the message id (bit 31 set: a 29-bit id), name and length; each
//! signal's start bit, length (1..=64), byte order (`@1` Intel /
//! little-endian, `@0` Motorola / big-endian, DBC's "sawtooth" bit
//! numbering with the start bit at the most significant bit), sign
//! (`+`/`-`), factor, offset, minimum, maximum and unit; `SIG_VALTYPE_`
//! (1: IEEE float32, 2: float64), as the ODrive CANSimple DBC uses for its
//! floats. Everything else (`VERSION`, `NS_`, `BU_`, comments `CM_`, value
//! tables `VAL_`, attributes `BA_…`) is skipped: it does not change a
//! decoded value.
//!
//! Refused with an error naming the file and the line ([`DbcError`]):
//! multiplexed signals (`M`, `m3`, `SG_MUL_VAL_`: the value depends on a
//! multiplexer this reader does not follow), a signal outside its message's
//! bytes, a float that is not 32 or 64 bits, a `SG_` outside a `BO_`, two
//! messages with one id, and any `BO_`/`SG_` line that does not parse. A
//! DBC this reader cannot decode completely is not decoded partly.
//!
//! sbw's own three DBC files (`crates/sbw-can/dbc/`, one per protocol; the
//! codecs follow them) are embedded ([`builtin`]).
//!
//! Why not a crate: `can-dbc` (nom-based) parses far more than this and
//! still leaves the bit extraction to the user; the decode is the part that
//! must be right, and it is checked here against cantools
//! (`tests/python/test_mdf4.py`) and against the Rust codecs (the tests
//! below decode every codec's frames with the DBC).
//!
//! ```
//! use sbw_can::dbc::Dbc;
//! let dbc = Dbc::parse(
//!     "wheel.dbc",
//!     "BO_ 529 Feedback: 8 WHEEL\n SG_ Position : 0|32@1- (0.009,0) [0|0] \"deg\" HOST\n",
//! )
//! .unwrap();
//! let m = dbc.message(0x211, false).unwrap();
//! let v = m.decode(&[0xE8, 0x03, 0, 0, 0, 0, 0, 0]).unwrap();
//! assert_eq!(v[0].0, "Position");
//! assert!((v[0].1 - 9.0).abs() < 1e-12);
//! assert_eq!(m.signals[0].unit, "deg");
//! ```

use core::fmt;
use std::collections::BTreeMap;
use std::path::Path;

/// The byte order of a signal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ByteOrder {
    /// `@1`: little-endian, the start bit is the least significant bit.
    Intel,
    /// `@0`: big-endian, the start bit is the most significant bit (DBC's
    /// sawtooth numbering: bit 7 of byte 0 is bit 7, bit 0 of byte 1 is 8).
    Motorola,
}

/// How the raw bits are a number.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ValueType {
    /// `+`: unsigned integer.
    Unsigned,
    /// `-`: two's-complement integer.
    Signed,
    /// `SIG_VALTYPE_ … : 1`: IEEE 754 float32 (32 bits).
    Float32,
    /// `SIG_VALTYPE_ … : 2`: IEEE 754 float64 (64 bits).
    Float64,
}

/// One `SG_` line.
#[derive(Clone, Debug, PartialEq)]
pub struct Signal {
    /// Its name.
    pub name: String,
    /// Start bit (Intel: the LSB; Motorola: the MSB).
    pub start: u16,
    /// Length in bits (1..=64).
    pub length: u16,
    /// Byte order.
    pub order: ByteOrder,
    /// Number type.
    pub value_type: ValueType,
    /// `phys = factor · raw + offset`.
    pub factor: f64,
    /// See `factor`.
    pub offset: f64,
    /// The DBC's minimum (not enforced: a decoded value is what was sent).
    pub min: f64,
    /// The DBC's maximum.
    pub max: f64,
    /// The unit (may be empty).
    pub unit: String,
    /// Its line in the file (1-based).
    pub line: usize,
}

impl Signal {
    /// The bit positions (byte · 8 + bit in byte) from the MSB to the LSB,
    /// or `None` when one falls outside `bytes` bytes.
    fn bits(&self, bytes: usize) -> Option<Vec<usize>> {
        let n = usize::from(self.length);
        let s = usize::from(self.start);
        let mut out = Vec::with_capacity(n);
        match self.order {
            ByteOrder::Intel => {
                for i in (0..n).rev() {
                    out.push(s + i);
                }
            }
            ByteOrder::Motorola => {
                let mut pos = s;
                for k in 0..n {
                    out.push(pos);
                    if k + 1 == n {
                        break;
                    }
                    pos = if pos % 8 == 0 { pos + 15 } else { pos - 1 };
                }
            }
        }
        out.iter().all(|&p| p < 8 * bytes).then_some(out)
    }

    /// The raw bits of the signal in `data` (`None`: outside `data`).
    #[must_use]
    pub fn raw(&self, data: &[u8]) -> Option<u64> {
        let bits = self.bits(data.len())?;
        Some(
            bits.iter()
                .fold(0u64, |v, &p| v << 1 | u64::from(data[p / 8] >> (p % 8) & 1)),
        )
    }

    /// The physical value (`factor · raw + offset`, raw by its type) in
    /// `data` (`None`: the signal is outside `data`).
    #[must_use]
    pub fn decode(&self, data: &[u8]) -> Option<f64> {
        let raw = self.raw(data)?;
        let n = u32::from(self.length);
        let x = match self.value_type {
            ValueType::Unsigned => raw as f64,
            ValueType::Signed => {
                let shift = 64 - n;
                ((raw << shift) as i64 >> shift) as f64
            }
            ValueType::Float32 => f64::from(f32::from_bits(raw as u32)),
            ValueType::Float64 => f64::from_bits(raw),
        };
        Some(self.factor * x + self.offset)
    }
}

/// One `BO_` message.
#[derive(Clone, Debug, PartialEq)]
pub struct Message {
    /// The CAN id (without DBC's extended flag).
    pub id: u32,
    /// A 29-bit id (DBC: bit 31 of the `BO_` id set).
    pub extended: bool,
    /// Its name.
    pub name: String,
    /// Its length in bytes.
    pub size: u8,
    /// Its signals, in the file's order.
    pub signals: Vec<Signal>,
    /// Its line in the file.
    pub line: usize,
}

/// Why a frame was not decoded with a message.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum DecodeError {
    /// The frame's length is not the message's.
    Length {
        /// The message's length.
        want: u8,
        /// The frame's.
        got: usize,
    },
}

impl fmt::Display for DecodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DecodeError::Length { want, got } => {
                write!(f, "{got} data bytes, the DBC message has {want}")
            }
        }
    }
}

impl Message {
    /// Every signal's physical value, in the file's order; the frame must
    /// have the message's length exactly (a DLC mismatch is a wrong DBC or
    /// a wrong frame, never decoded as zeros or half a value).
    pub fn decode(&self, data: &[u8]) -> Result<Vec<(&str, f64)>, DecodeError> {
        if data.len() != usize::from(self.size) {
            return Err(DecodeError::Length {
                want: self.size,
                got: data.len(),
            });
        }
        // Signals were checked to lie inside `size` bytes when parsed.
        Ok(self
            .signals
            .iter()
            .map(|s| (s.name.as_str(), s.decode(data).unwrap_or(f64::NAN)))
            .collect())
    }

    /// The signal `name`.
    #[must_use]
    pub fn signal(&self, name: &str) -> Option<&Signal> {
        self.signals.iter().find(|s| s.name == name)
    }

    /// `0x211`, `0x18FF0001` (extended: 8 digits).
    #[must_use]
    pub fn id_text(&self) -> String {
        if self.extended {
            format!("0x{:08X}", self.id)
        } else {
            format!("0x{:03X}", self.id)
        }
    }
}

/// A DBC file: its name (for messages) and messages.
#[derive(Clone, Debug, PartialEq)]
pub struct Dbc {
    /// The file name, as errors and messages name it.
    pub name: String,
    /// The messages, in the file's order.
    pub messages: Vec<Message>,
}

/// A DBC that cannot be read: the file, the line (0: the file as a whole)
/// and what is wrong.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DbcError {
    /// The file.
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for DbcError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            write!(f, "{}: {}", self.file, self.message)
        } else {
            write!(f, "{}:{}: {}", self.file, self.line, self.message)
        }
    }
}

impl std::error::Error for DbcError {}

/// sbw's SENSO-Wheel DBC (`dbc/sensowheel.dbc`).
pub const SENSOWHEEL_DBC: &str = include_str!("../dbc/sensowheel.dbc");
/// sbw's torque-sensor DBC (`dbc/torque_sensor.dbc`).
pub const TORQUE_SENSOR_DBC: &str = include_str!("../dbc/torque_sensor.dbc");
/// ODrive's CANSimple DBC, the vendor file (`dbc/odrive-cansimple.dbc`,
/// node 0).
pub const ODRIVE_DBC: &str = include_str!("../dbc/odrive-cansimple.dbc");

/// One of sbw's embedded DBC files by name: `sensowheel.dbc`,
/// `torque_sensor.dbc`, `odrive-cansimple.dbc`.
#[must_use]
pub fn builtin(name: &str) -> Option<Dbc> {
    let text = match name {
        "sensowheel.dbc" => SENSOWHEEL_DBC,
        "torque_sensor.dbc" => TORQUE_SENSOR_DBC,
        "odrive-cansimple.dbc" => ODRIVE_DBC,
        _ => return None,
    };
    // The embedded files are parsed by this module's tests.
    Dbc::parse(name, text).ok()
}

fn number(s: &str) -> Option<f64> {
    s.trim().parse::<f64>().ok().filter(|x| x.is_finite())
}

/// `"…"` at the start of `s`: its content and the rest.
fn quoted(s: &str) -> Option<(&str, &str)> {
    let s = s.trim_start().strip_prefix('"')?;
    let end = s.find('"')?;
    Some((&s[..end], &s[end + 1..]))
}

impl Dbc {
    /// Read a DBC file (its file name names it in errors).
    pub fn read(path: &Path) -> Result<Dbc, DbcError> {
        let name = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| DbcError {
            file: name.clone(),
            line: 0,
            message: format!("cannot read: {e}"),
        })?;
        // DBC files are often Windows-1252; the parts read here are ASCII,
        // a unit like `°` is kept as well as it can be.
        let text = String::from_utf8(bytes)
            .unwrap_or_else(|e| e.into_bytes().iter().map(|&b| char::from(b)).collect());
        Dbc::parse(&name, &text)
    }

    /// Parse DBC text; `name` names it in errors.
    pub fn parse(name: &str, text: &str) -> Result<Dbc, DbcError> {
        let err = |line: usize, message: String| DbcError {
            file: name.to_string(),
            line,
            message,
        };
        let mut messages: Vec<Message> = Vec::new();
        let mut in_string = false;
        let mut skipping = false;
        let mut in_ns = false;
        let mut valtypes: Vec<(usize, u32, String, u8)> = Vec::new();
        for (i, raw) in text.lines().enumerate() {
            let ln = i + 1;
            let line = raw.trim();
            if in_string {
                // Inside a multi-line comment string: skip to its end.
                in_string = line.matches('"').count() % 2 == 0;
                continue;
            }
            if in_ns {
                // The indented keyword list of `NS_ :`.
                if line.is_empty() || raw.starts_with([' ', '\t']) {
                    continue;
                }
                in_ns = false;
            }
            let keyword = line.split_whitespace().next().unwrap_or_default();
            match keyword {
                "NS_" => in_ns = true,
                "BO_" => {
                    let rest = &line[3..];
                    let (head, tail) = rest.split_once(':').ok_or_else(|| {
                        err(
                            ln,
                            "BO_ line without `:` (BO_ <id> <name>: <size> <sender>)".into(),
                        )
                    })?;
                    let mut h = head.split_whitespace();
                    let (Some(id), Some(mname), None) = (h.next(), h.next(), h.next()) else {
                        return Err(err(ln, "BO_ line: expected `BO_ <id> <name>:`".into()));
                    };
                    let id: u32 = id
                        .parse()
                        .map_err(|_| err(ln, format!("BO_ id `{id}` is not a number")))?;
                    let size: u8 = tail
                        .split_whitespace()
                        .next()
                        .and_then(|s| s.parse().ok())
                        .filter(|&s| s <= 8)
                        .ok_or_else(|| {
                            err(
                                ln,
                                format!(
                                    "message {mname}: the length is not 0..=8 bytes (CAN FD \
                                     messages are not decoded)"
                                ),
                            )
                        })?;
                    let extended = id & 0x8000_0000 != 0;
                    let id = id & 0x1FFF_FFFF;
                    if !extended && id > 0x7FF {
                        return Err(err(
                            ln,
                            format!("message {mname}: id 0x{id:X} is not an 11-bit id"),
                        ));
                    }
                    // Vector's holder of signals that belong to no message.
                    skipping = mname == "VECTOR__INDEPENDENT_SIG_MSG";
                    if skipping {
                        continue;
                    }
                    if let Some(m) = messages
                        .iter()
                        .find(|m| m.id == id && m.extended == extended)
                    {
                        return Err(err(
                            ln,
                            format!(
                                "message {mname}: id {} is message {} (line {}) already",
                                m.id_text(),
                                m.name,
                                m.line
                            ),
                        ));
                    }
                    messages.push(Message {
                        id,
                        extended,
                        name: mname.to_string(),
                        size,
                        signals: Vec::new(),
                        line: ln,
                    });
                }
                "SG_" if skipping => {}
                "SG_" => {
                    let Some(m) = messages.last_mut() else {
                        return Err(err(ln, "SG_ before any BO_ message".into()));
                    };
                    let (head, tail) = line[3..]
                        .split_once(':')
                        .ok_or_else(|| err(ln, "SG_ line without `:`".into()))?;
                    let mut h = head.split_whitespace();
                    let sname = h.next().unwrap_or_default().to_string();
                    if let Some(mux) = h.next() {
                        return Err(err(
                            ln,
                            format!(
                                "signal {sname} of {}: multiplexed (`{mux}`): multiplexed \
                                 signals are not decoded",
                                m.name
                            ),
                        ));
                    }
                    let bad = |what: &str| {
                        err(
                            ln,
                            format!(
                                "signal {sname} of {}: {what} (expected `SG_ <name> : \
                                 <start>|<length>@<0|1><+|-> (<factor>,<offset>) [<min>|<max>] \
                                 \"<unit>\" <receivers>`)",
                                m.name
                            ),
                        )
                    };
                    let tail = tail.trim_start();
                    let (layout, rest) = tail.split_once(' ').ok_or_else(|| bad("no layout"))?;
                    let (bits, ord) = layout.split_once('@').ok_or_else(|| bad("no `@`"))?;
                    let (start, length) = bits.split_once('|').ok_or_else(|| bad("no `|`"))?;
                    let start: u16 = start.parse().map_err(|_| bad("start bit"))?;
                    let length: u16 = length
                        .parse()
                        .ok()
                        .filter(|l| (1..=64).contains(l))
                        .ok_or_else(|| bad("length not 1..=64"))?;
                    let mut oc = ord.chars();
                    let order = match oc.next() {
                        Some('1') => ByteOrder::Intel,
                        Some('0') => ByteOrder::Motorola,
                        _ => return Err(bad("byte order not 0 or 1")),
                    };
                    let value_type = match (oc.next(), oc.next()) {
                        (Some('+'), None) => ValueType::Unsigned,
                        (Some('-'), None) => ValueType::Signed,
                        _ => return Err(bad("sign not + or -")),
                    };
                    let rest = rest.trim_start();
                    let (fo, rest) = rest
                        .strip_prefix('(')
                        .and_then(|r| r.split_once(')'))
                        .ok_or_else(|| bad("no (factor,offset)"))?;
                    let (factor, offset) = fo
                        .split_once(',')
                        .and_then(|(a, b)| Some((number(a)?, number(b)?)))
                        .ok_or_else(|| bad("factor or offset not a number"))?;
                    let (mm, rest) = rest
                        .trim_start()
                        .strip_prefix('[')
                        .and_then(|r| r.split_once(']'))
                        .ok_or_else(|| bad("no [min|max]"))?;
                    let (min, max) = mm
                        .split_once('|')
                        .and_then(|(a, b)| Some((number(a)?, number(b)?)))
                        .ok_or_else(|| bad("min or max not a number"))?;
                    let (unit, _receivers) = quoted(rest).ok_or_else(|| bad("no \"unit\""))?;
                    let s = Signal {
                        name: sname.clone(),
                        start,
                        length,
                        order,
                        value_type,
                        factor,
                        offset,
                        min,
                        max,
                        unit: unit.to_string(),
                        line: ln,
                    };
                    if s.bits(usize::from(m.size)).is_none() {
                        return Err(err(
                            ln,
                            format!(
                                "signal {sname} of {}: bits {start}|{length}@{} lie outside the \
                                 message's {} bytes",
                                m.name,
                                if order == ByteOrder::Intel { 1 } else { 0 },
                                m.size
                            ),
                        ));
                    }
                    m.signals.push(s);
                }
                "SG_MUL_VAL_" => {
                    return Err(err(
                        ln,
                        "SG_MUL_VAL_: extended multiplexing is not decoded".into(),
                    ))
                }
                "SIG_VALTYPE_" => {
                    // SIG_VALTYPE_ <id> <signal> : <1|2>;
                    let body = line["SIG_VALTYPE_".len()..].trim().trim_end_matches(';');
                    let (head, ty) = body
                        .split_once(':')
                        .ok_or_else(|| err(ln, "SIG_VALTYPE_ without `:`".into()))?;
                    let mut h = head.split_whitespace();
                    let (Some(id), Some(sig)) = (h.next(), h.next()) else {
                        return Err(err(
                            ln,
                            "SIG_VALTYPE_: expected `<id> <signal> : <type>`".into(),
                        ));
                    };
                    let id: u32 = id
                        .parse()
                        .map_err(|_| err(ln, format!("SIG_VALTYPE_ id `{id}` is not a number")))?;
                    let ty: u8 = ty
                        .trim()
                        .parse()
                        .ok()
                        .filter(|t| *t <= 2)
                        .ok_or_else(|| err(ln, "SIG_VALTYPE_ type is not 0, 1 or 2".into()))?;
                    valtypes.push((ln, id, sig.to_string(), ty));
                }
                _ => {
                    // Skipped; a string left open continues on later lines.
                    in_string = line.matches('"').count() % 2 == 1;
                }
            }
        }
        let mut by_id: BTreeMap<(u32, bool), usize> = BTreeMap::new();
        for (i, m) in messages.iter().enumerate() {
            by_id.insert((m.id, m.extended), i);
        }
        for (ln, id, sig, ty) in valtypes {
            let key = (id & 0x1FFF_FFFF, id & 0x8000_0000 != 0);
            let s = by_id
                .get(&key)
                .and_then(|&i| messages[i].signals.iter_mut().find(|s| s.name == sig))
                .ok_or_else(|| err(ln, format!("SIG_VALTYPE_: no signal {sig} in message {id}")))?;
            s.value_type = match (ty, s.length) {
                (0, _) => s.value_type,
                (1, 32) => ValueType::Float32,
                (2, 64) => ValueType::Float64,
                (t, l) => {
                    return Err(err(
                        ln,
                        format!(
                        "SIG_VALTYPE_ {t} of {sig}: a float{} needs {} bits, the signal has {l}",
                        if t == 1 { 32 } else { 64 },
                        if t == 1 { 32 } else { 64 }
                    ),
                    ))
                }
            };
        }
        Ok(Dbc {
            name: name.to_string(),
            messages,
        })
    }

    /// The message of a frame's id.
    #[must_use]
    pub fn message(&self, id: u32, extended: bool) -> Option<&Message> {
        self.messages
            .iter()
            .find(|m| m.id == id && m.extended == extended)
    }

    /// The message named `name`.
    #[must_use]
    pub fn message_named(&self, name: &str) -> Option<&Message> {
        self.messages.iter().find(|m| m.name == name)
    }

    /// The DBC with every standard id moved by `by` (ODrive CANSimple: the
    /// vendor DBC is node 0, node N's ids are `N << 5` higher).
    #[must_use]
    pub fn with_id_offset(mut self, by: u32) -> Dbc {
        for m in &mut self.messages {
            m.id += by;
        }
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::odrive::{self, NodeId};
    use crate::codec::sensowheel::{self, Command, Feedback, Status};
    use crate::codec::torque_sensor::{TorqueSample, TorqueSensorConfig, TorqueSensorSender};

    fn one(sg: &str, data: &[u8]) -> f64 {
        let text = format!("BO_ 100 M: {} X\n SG_ S : {sg} \"\" X\n", data.len());
        let d = Dbc::parse("t.dbc", &text).unwrap();
        d.messages[0].decode(data).unwrap()[0].1
    }

    #[test]
    fn intel_and_motorola_bit_layouts() {
        let d = [0x12, 0x34, 0x56, 0x78, 0x9A, 0xBC, 0xDE, 0xF0];
        // Intel: 16 bits from bit 8 = 0x5634.
        assert_eq!(one("8|16@1+ (1,0) [0|0]", &d), f64::from(0x5634u16));
        // Intel, not byte-aligned: 12 bits from bit 4 = 0x341.
        assert_eq!(one("4|12@1+ (1,0) [0|0]", &d), f64::from(0x341u16));
        // Motorola: MSB at bit 7 of byte 0, 16 bits = 0x1234.
        assert_eq!(one("7|16@0+ (1,0) [0|0]", &d), f64::from(0x1234u16));
        // Motorola, MSB at bit 3 of byte 1, 12 bits: 0x4 then 0x56 = 0x456.
        assert_eq!(one("11|12@0+ (1,0) [0|0]", &d), f64::from(0x456u16));
        // Motorola, 64 bits.
        assert_eq!(
            Dbc::parse(
                "t.dbc",
                "BO_ 1 M: 8 X\n SG_ S : 7|64@0+ (1,0) [0|0] \"\" X\n"
            )
            .unwrap()
            .messages[0]
                .signals[0]
                .raw(&d),
            Some(0x1234_5678_9ABC_DEF0)
        );
        // Single bits.
        assert_eq!(one("1|1@1+ (1,0) [0|0]", &d), 1.0);
        assert_eq!(one("0|1@1+ (1,0) [0|0]", &d), 0.0);
    }

    #[test]
    fn signed_factor_offset_float() {
        // -2 as 16-bit two's complement, Intel; factor 0.5, offset 10.
        assert_eq!(one("0|16@1- (0.5,10) [0|0]", &[0xFE, 0xFF]), 9.0);
        // The same bits unsigned.
        assert_eq!(one("0|16@1+ (1,0) [0|0]", &[0xFE, 0xFF]), 65534.0);
        // Motorola signed 12 bits: 0x800 = -2048.
        assert_eq!(one("7|12@0- (1,0) [0|0]", &[0x80, 0x00]), -2048.0);
        let text = "BO_ 9 E: 8 X\n SG_ P : 0|32@1+ (1,0) [0|0] \"\" X\n\nSIG_VALTYPE_ 9 P : 1;\n";
        let d = Dbc::parse("f.dbc", text).unwrap();
        let mut data = [0u8; 8];
        data[..4].copy_from_slice(&1.25f32.to_le_bytes());
        assert_eq!(d.messages[0].decode(&data).unwrap()[0].1, 1.25);
    }

    #[test]
    fn refusals_name_the_file_and_line() {
        let e = Dbc::parse(
            "m.dbc",
            "VERSION \"\"\nBO_ 1 M: 8 X\n SG_ S M : 0|8@1+ (1,0) [0|0] \"\" X\n",
        )
        .unwrap_err();
        assert_eq!(e.line, 3);
        assert!(
            e.to_string()
                .starts_with("m.dbc:3: signal S of M: multiplexed"),
            "{e}"
        );
        let e = Dbc::parse(
            "m.dbc",
            "BO_ 1 M: 2 X\n SG_ S : 8|16@1+ (1,0) [0|0] \"\" X\n",
        )
        .unwrap_err();
        assert!(
            e.to_string().contains("outside the message's 2 bytes"),
            "{e}"
        );
        let e = Dbc::parse("m.dbc", " SG_ S : 0|8@1+ (1,0) [0|0] \"\" X\n").unwrap_err();
        assert!(e.to_string().contains("m.dbc:1: SG_ before any BO_"), "{e}");
        let e = Dbc::parse(
            "m.dbc",
            "BO_ 1 M: 8 X\n SG_ S : 0|8@2+ (1,0) [0|0] \"\" X\n",
        )
        .unwrap_err();
        assert!(e.to_string().contains("byte order"), "{e}");
        let e = Dbc::parse("m.dbc", "BO_ 1 A: 8 X\nBO_ 1 B: 8 X\n").unwrap_err();
        assert!(
            e.to_string().contains("m.dbc:2: message B: id 0x001"),
            "{e}"
        );
        let e = Dbc::parse("m.dbc", "BO_ 1 A: 8 X\nSG_MUL_VAL_ 1 S M 0-0;\n").unwrap_err();
        assert!(e.to_string().contains("m.dbc:2"), "{e}");
        // A wrong length is an error, not zeros.
        let d = Dbc::parse(
            "m.dbc",
            "BO_ 1 A: 8 X\n SG_ S : 0|8@1+ (1,0) [0|0] \"\" X\n",
        )
        .unwrap();
        assert_eq!(
            d.messages[0].decode(&[1, 2]),
            Err(DecodeError::Length { want: 8, got: 2 })
        );
    }

    #[test]
    fn builtin_dbcs_parse() {
        for name in [
            "sensowheel.dbc",
            "torque_sensor.dbc",
            "odrive-cansimple.dbc",
        ] {
            let text = match name {
                "sensowheel.dbc" => SENSOWHEEL_DBC,
                "torque_sensor.dbc" => TORQUE_SENSOR_DBC,
                _ => ODRIVE_DBC,
            };
            Dbc::parse(name, text).unwrap();
            assert!(builtin(name).is_some());
        }
        assert!(builtin("x.dbc").is_none());
    }

    #[test]
    fn damaged_dbc_text_never_panics() {
        // Every character of the embedded files replaced by ones that
        // matter to the grammar: an error or a parse, never a panic, and a
        // parse decodes any 8 bytes without panicking.
        for text in [SENSOWHEEL_DBC, TORQUE_SENSOR_DBC] {
            let chars: Vec<char> = text.chars().collect();
            for i in 0..chars.len() {
                for c in ['|', '@', '-', '9', ' ', '"', ':', '\n', 'é'] {
                    let mut m = chars.clone();
                    m[i] = c;
                    let t: String = m.into_iter().collect();
                    if let Ok(d) = Dbc::parse("x.dbc", &t) {
                        for msg in &d.messages {
                            let _ = msg.decode(&vec![0xA5; usize::from(msg.size)]);
                        }
                    }
                }
            }
        }
    }

    fn value(dbc: &Dbc, f: &crate::CanFrame, signal: &str) -> f64 {
        let m = dbc.message(f.raw_id(), f.is_extended()).unwrap();
        m.signal(signal).unwrap().decode(f.data()).unwrap()
    }

    /// A second realisation: the DBC decode of codec-encoded frames equals
    /// what the codecs encoded (in the DBC's units).
    #[test]
    fn dbc_decode_equals_the_codecs() {
        let sw = builtin("sensowheel.dbc").unwrap();
        let mut k = 0u32;
        for x in [-1.0f64, -0.4321, 0.0, 0.123, 0.9] {
            k += 1;
            let fb = Feedback {
                position: x * 3.0,
                rate: x * 20.0,
                torque: x * 5.0,
            };
            let f = fb.encode().unwrap();
            let back = Feedback::decode_frame(&f).unwrap();
            let pos_deg = value(&sw, &f, "Position");
            assert!((pos_deg.to_radians() - back.position).abs() < 1e-12, "{k}");
            assert!((value(&sw, &f, "Torque") - back.torque).abs() < 1e-12);
            let rate_rpm = value(&sw, &f, "Rate");
            assert!((rate_rpm * core::f64::consts::TAU / 60.0 - back.rate).abs() < 1e-9);
            let c = Command {
                torque: x * 7.0,
                ..Command::ZERO
            }
            .encode()
            .unwrap();
            let back = Command::decode_frame(&c).unwrap();
            assert!((value(&sw, &c, "Torque") - back.torque).abs() < 1e-12);
        }
        let st =
            crate::CanFrame::standard(sensowheel::STATUS_ID, &[4 | 0x10, 0, 0x80, 0, 0, 0, 0, 0])
                .unwrap();
        let back = Status::decode_frame(&st).unwrap();
        assert_eq!(value(&sw, &st, "State"), f64::from(back.state.raw()));
        assert_eq!(value(&sw, &st, "Error_CanWatchdog"), 1.0);
        let ts = builtin("torque_sensor.dbc").unwrap();
        let cfg = TorqueSensorConfig::DEFAULT;
        let mut tx = TorqueSensorSender::new(cfg).unwrap();
        for m in [-3.5f64, -0.001, 0.0, 0.25, 12.345] {
            let f = tx
                .encode(&TorqueSample {
                    m_tb: m,
                    fault: false,
                    saturated: false,
                })
                .unwrap();
            assert!((value(&ts, &f, "M_tb") - (m * 1000.0).round() / 1000.0).abs() < 1e-12);
        }
        let od = builtin("odrive-cansimple.dbc")
            .unwrap()
            .with_id_offset(3 << 5);
        let node = NodeId::new(3).unwrap();
        let f = odrive::SetInputTorque { torque: -1.5 }
            .encode(node)
            .unwrap();
        assert_eq!(value(&od, &f, "Input_Torque"), -1.5);
        let f = odrive::EncoderEstimates {
            position: 2.75,
            velocity: -0.5,
        }
        .encode(node)
        .unwrap();
        // The vendor DBC has no units: CANSimple sends turns and turns/s,
        // the codec gives rad and rad/s.
        let tau = core::f64::consts::TAU;
        let back = odrive::EncoderEstimates::decode_frame(node, &f).unwrap();
        assert!((value(&od, &f, "Pos_Estimate") * tau - back.position).abs() < 1e-12);
        assert!((value(&od, &f, "Vel_Estimate") * tau - back.velocity).abs() < 1e-12);
    }
}
