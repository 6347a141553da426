//! The `candump -L` log format of Linux can-utils: write and parse.
//!
//! One frame per line, as `candump -L` prints and `canplayer` reads:
//!
//! ```text
//! (1700000000.123456) can0 211#0011223344556677
//! (1700000000.123789) can0 12345678#R8
//! (1700000000.124000) can0 069#00000000 T
//! ```
//!
//! * `(seconds.fraction)`: the timestamp (candump prints 6 fraction
//!   digits; 1 to 9 are read, to the nanosecond);
//! * the interface name;
//! * the frame in can-utils' compact syntax: a 3-hex-digit standard id or
//!   an 8-hex-digit extended id, `#`, then the payload as 0 to 8 hex byte
//!   pairs (optionally separated by `.`), or `R` with an optional length
//!   digit for a remote frame;
//! * optionally ` R` or ` T`: received or transmitted, as candump prints
//!   with `-x` (other tools ignore the extra field; `canplayer` does).
//!
//! Blank lines and lines starting with `#` are skipped. An 8-digit id with
//! the error flag `0x20000000` is a SocketCAN error frame and is returned
//! as [`Payload::ErrorFrame`] so a reader can count bus errors. CAN FD
//! (`##`), CAN XL (`###`) and the `_` raw-DLC suffix are refused with an
//! error that says so: this crate speaks classic CAN (the SENSO-Wheel, the
//! ODrive and the torque sensor all do), and a frame it cannot represent
//! must not be truncated silently. Every error carries its 1-based line
//! number.
//!
//! ```
//! use std::time::Duration;
//! use sbw_can::log::candump::{format_line, parse_line, Direction};
//! use sbw_can::CanFrame;
//!
//! let f = CanFrame::standard(0x211, &[0, 0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77]).unwrap();
//! let t = Duration::new(1_700_000_000, 123_456_000);
//! let line = format_line(t, "can0", &f, None);
//! assert_eq!(line, "(1700000000.123456) can0 211#0011223344556677");
//! let e = parse_line(&line).unwrap().unwrap();
//! assert_eq!((e.time, e.iface.as_str(), e.frame()), (t, "can0", Some(&f)));
//!
//! let err = sbw_can::log::candump::parse_str("(1.0) can0 123##1AB\n").unwrap_err();
//! assert_eq!(err.to_string(), "line 1: CAN FD frame (`##`) not supported: classic CAN only");
//! # let _ = Direction::Rx;
//! ```

use core::fmt;
use std::io::{self, BufRead, Write};
use std::time::Duration;

use embedded_can::{ExtendedId, Frame as _, Id, StandardId};

use crate::CanFrame;

/// The SocketCAN error-frame flag in an 8-digit id.
pub const CAN_ERR_FLAG: u32 = 0x2000_0000;

/// The SocketCAN error class "bus error" (`linux/can/error.h`): what a
/// Vector ASC / BLF error frame, which has no class, becomes.
pub const CAN_ERR_BUSERROR: u32 = 0x80;

/// Received or transmitted by the logging host.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Direction {
    /// Received (`R`).
    Rx,
    /// Transmitted (`T`).
    Tx,
}

impl Direction {
    /// The candump letter.
    #[must_use]
    pub const fn letter(self) -> char {
        match self {
            Direction::Rx => 'R',
            Direction::Tx => 'T',
        }
    }
}

/// What a line carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Payload {
    /// A classic data or remote frame.
    Frame(CanFrame),
    /// A SocketCAN error frame: the error class (id without the flag) and
    /// its data bytes (see `linux/can/error.h`).
    ErrorFrame {
        /// The error class bits.
        class: u32,
        /// The data bytes (length `len`, zero beyond).
        data: [u8; 8],
        /// Number of data bytes.
        len: u8,
    },
}

/// One parsed line.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Entry {
    /// The timestamp (since the Unix epoch for a live capture; whatever
    /// origin the writer used otherwise).
    pub time: Duration,
    /// The interface name.
    pub iface: String,
    /// The frame.
    pub payload: Payload,
    /// ` R` / ` T`, if present.
    pub direction: Option<Direction>,
}

impl Entry {
    /// The data or remote frame (`None` for an error frame).
    #[must_use]
    pub fn frame(&self) -> Option<&CanFrame> {
        match &self.payload {
            Payload::Frame(f) => Some(f),
            Payload::ErrorFrame { .. } => None,
        }
    }
}

/// Why a line could not be read.
#[derive(Debug)]
pub enum ErrorKind {
    /// Reading the input failed.
    Io(io::Error),
    /// The line does not start with `(seconds.fraction)`.
    Timestamp(String),
    /// The interface name is missing.
    MissingInterface,
    /// The frame is missing.
    MissingFrame,
    /// The frame has no `#` between id and payload.
    NoSeparator(String),
    /// The id is not 3 or 8 hex digits.
    IdLength(String),
    /// The id is not hexadecimal.
    IdNotHex(String),
    /// A 3-digit id above 0x7FF.
    StandardIdRange(u32),
    /// An 8-digit id above 0x1FFFFFFF that is not an error frame (the
    /// remote or extended flag bits written into the id).
    ExtendedIdRange(u32),
    /// `##`: CAN FD.
    CanFd,
    /// `###`: CAN XL.
    CanXl,
    /// `_x` after 8 bytes: a raw DLC of 9..15, which a classic frame here
    /// cannot carry.
    RawDlc,
    /// The payload is not hex byte pairs.
    Data(String),
    /// More than 8 data bytes.
    TooLong(usize),
    /// `R` followed by something other than one digit 0..8.
    RemoteLength(String),
    /// A field after the frame other than `R` or `T`.
    Trailing(String),
}

/// A line that could not be read, with its 1-based number.
#[derive(Debug)]
pub struct CandumpError {
    /// 1-based line number.
    pub line: usize,
    /// What was wrong.
    pub kind: ErrorKind,
}

impl fmt::Display for ErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ErrorKind::Io(e) => write!(f, "read error: {e}"),
            ErrorKind::Timestamp(t) => write!(
                f,
                "expected a timestamp `(seconds.fraction)` at the start, found `{t}`"
            ),
            ErrorKind::MissingInterface => f.write_str("missing interface name after the timestamp"),
            ErrorKind::MissingFrame => f.write_str("missing frame after the interface name"),
            ErrorKind::NoSeparator(s) => write!(f, "frame `{s}` has no `#` between id and data"),
            ErrorKind::IdLength(s) => write!(
                f,
                "CAN id `{s}` must be 3 hex digits (standard) or 8 (extended)"
            ),
            ErrorKind::IdNotHex(s) => write!(f, "CAN id `{s}` is not hexadecimal"),
            ErrorKind::StandardIdRange(id) => {
                write!(f, "standard CAN id 0x{id:03X} above 0x7FF (use 8 digits for extended ids)")
            }
            ErrorKind::ExtendedIdRange(id) => {
                write!(f, "extended CAN id 0x{id:08X} above 0x1FFFFFFF")
            }
            ErrorKind::CanFd => f.write_str("CAN FD frame (`##`) not supported: classic CAN only"),
            ErrorKind::CanXl => f.write_str("CAN XL frame (`###`) not supported: classic CAN only"),
            ErrorKind::RawDlc => f.write_str(
                "raw DLC suffix `_x` (DLC 9..15) not supported: classic CAN frames here have DLC 0..8",
            ),
            ErrorKind::Data(s) => write!(f, "data `{s}` is not hex byte pairs"),
            ErrorKind::TooLong(n) => write!(f, "{n} data bytes: a classic CAN frame carries at most 8"),
            ErrorKind::RemoteLength(s) => {
                write!(f, "remote frame length `{s}` must be one digit 0..8")
            }
            ErrorKind::Trailing(s) => write!(
                f,
                "unexpected `{s}` after the frame (only a direction `R` or `T` may follow)"
            ),
        }
    }
}

impl fmt::Display for CandumpError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {}: {}", self.line, self.kind)
    }
}

impl std::error::Error for CandumpError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match &self.kind {
            ErrorKind::Io(e) => Some(e),
            _ => None,
        }
    }
}

/// Write `frame` in compact can-utils syntax (`211#0011…`, `12345678#R8`;
/// a remote frame of length 0 is `R` alone, as can-utils prints it).
pub fn write_frame(out: &mut impl fmt::Write, frame: &CanFrame) -> fmt::Result {
    match frame.id() {
        Id::Standard(id) => write!(out, "{:03X}#", id.as_raw())?,
        Id::Extended(id) => write!(out, "{:08X}#", id.as_raw())?,
    }
    if frame.is_remote_frame() {
        out.write_char('R')?;
        if frame.dlc() > 0 {
            write!(out, "{}", frame.dlc())?;
        }
        return Ok(());
    }
    for b in frame.data() {
        write!(out, "{b:02X}")?;
    }
    Ok(())
}

/// Write one line (without the newline) into `out`.
pub fn write_line(
    out: &mut impl fmt::Write,
    time: Duration,
    iface: &str,
    frame: &CanFrame,
    direction: Option<Direction>,
) -> fmt::Result {
    write!(
        out,
        "({}.{:06}) {iface} ",
        time.as_secs(),
        time.subsec_micros()
    )?;
    write_frame(out, frame)?;
    if let Some(d) = direction {
        write!(out, " {}", d.letter())?;
    }
    Ok(())
}

/// One line as a `String` (without the newline). Microsecond resolution,
/// as candump prints: the nanoseconds below are truncated.
#[must_use]
pub fn format_line(
    time: Duration,
    iface: &str,
    frame: &CanFrame,
    direction: Option<Direction>,
) -> String {
    let mut s = String::with_capacity(48);
    // Writing into a String cannot fail.
    let _ = write_line(&mut s, time, iface, frame, direction);
    s
}

/// Writes a candump log to any [`Write`].
pub struct CandumpWriter<W: Write> {
    out: W,
    iface: String,
    buf: String,
}

impl<W: Write> CandumpWriter<W> {
    /// A writer labelling every line with interface `iface` (non-empty,
    /// no whitespace, or the lines would not parse back).
    pub fn new(out: W, iface: &str) -> io::Result<Self> {
        if iface.is_empty() || iface.chars().any(char::is_whitespace) || iface.starts_with('(') {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("candump interface name `{iface}` must be non-empty without whitespace"),
            ));
        }
        Ok(CandumpWriter {
            out,
            iface: iface.to_string(),
            buf: String::with_capacity(64),
        })
    }

    /// Write one frame.
    pub fn write(
        &mut self,
        time: Duration,
        frame: &CanFrame,
        direction: Option<Direction>,
    ) -> io::Result<()> {
        self.buf.clear();
        let _ = write_line(&mut self.buf, time, &self.iface, frame, direction);
        self.buf.push('\n');
        self.out.write_all(self.buf.as_bytes())
    }

    /// Write an error frame of error class `class` (the id without
    /// [`CAN_ERR_FLAG`]) and its data bytes (at most 8 are written).
    pub fn write_error_frame(&mut self, time: Duration, class: u32, data: &[u8]) -> io::Result<()> {
        use fmt::Write as _;
        self.buf.clear();
        let _ = write!(
            self.buf,
            "({}.{:06}) {} {:08X}#",
            time.as_secs(),
            time.subsec_micros(),
            self.iface,
            (class & 0x1FFF_FFFF) | CAN_ERR_FLAG
        );
        for b in data.iter().take(8) {
            let _ = write!(self.buf, "{b:02X}");
        }
        self.buf.push('\n');
        self.out.write_all(self.buf.as_bytes())
    }

    /// Flush the inner writer: the lines written so far reach it.
    pub fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }

    /// Flush and return the inner writer.
    pub fn finish(mut self) -> io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}

fn hex_u32(s: &str) -> Option<u32> {
    if s.is_empty() || !s.bytes().all(|b| b.is_ascii_hexdigit()) {
        return None;
    }
    u32::from_str_radix(s, 16).ok()
}

fn parse_timestamp(tok: &str) -> Result<Duration, ErrorKind> {
    let bad = || ErrorKind::Timestamp(tok.to_string());
    let inner = tok
        .strip_prefix('(')
        .and_then(|t| t.strip_suffix(')'))
        .ok_or_else(bad)?;
    let (secs, frac) = inner.split_once('.').ok_or_else(bad)?;
    if secs.is_empty()
        || !secs.bytes().all(|b| b.is_ascii_digit())
        || frac.is_empty()
        || frac.len() > 9
        || !frac.bytes().all(|b| b.is_ascii_digit())
    {
        return Err(bad());
    }
    let secs: u64 = secs.parse().map_err(|_| bad())?;
    let digits: u32 = frac.parse().map_err(|_| bad())?;
    // `frac.len() <= 9`, so the scale is at most 1e8 and the product < 1e9.
    let nanos = digits * 10u32.pow(9 - frac.len() as u32);
    Ok(Duration::new(secs, nanos))
}

fn parse_data(s: &str) -> Result<([u8; 8], usize), ErrorKind> {
    if s.contains('_') {
        return Err(ErrorKind::RawDlc);
    }
    let mut data = [0u8; 8];
    let mut n = 0;
    let hex: Vec<u8> = s.bytes().filter(|&b| b != b'.').collect();
    if !hex.len().is_multiple_of(2) || !hex.iter().all(u8::is_ascii_hexdigit) {
        return Err(ErrorKind::Data(s.to_string()));
    }
    if hex.len() / 2 > 8 {
        return Err(ErrorKind::TooLong(hex.len() / 2));
    }
    for pair in hex.chunks(2) {
        let text = std::str::from_utf8(pair).map_err(|_| ErrorKind::Data(s.to_string()))?;
        data[n] = u8::from_str_radix(text, 16).map_err(|_| ErrorKind::Data(s.to_string()))?;
        n += 1;
    }
    Ok((data, n))
}

/// Parse the compact frame syntax (`211#0011…`).
pub fn parse_frame(tok: &str) -> Result<Payload, ErrorKind> {
    let (id_text, rest) = tok
        .split_once('#')
        .ok_or_else(|| ErrorKind::NoSeparator(tok.to_string()))?;
    if rest.starts_with("##") {
        return Err(ErrorKind::CanXl);
    }
    if rest.starts_with('#') {
        return Err(ErrorKind::CanFd);
    }
    let raw = hex_u32(id_text).ok_or_else(|| ErrorKind::IdNotHex(id_text.to_string()));
    let id: Id = match id_text.len() {
        3 => {
            let raw = raw?;
            Id::Standard(
                StandardId::new(raw as u16)
                    .filter(|_| raw <= 0x7FF)
                    .ok_or(ErrorKind::StandardIdRange(raw))?,
            )
        }
        8 => {
            let raw = raw?;
            if raw & CAN_ERR_FLAG != 0 && raw & !0x3FFF_FFFF == 0 {
                let (data, len) = parse_data(rest)?;
                return Ok(Payload::ErrorFrame {
                    class: raw & !CAN_ERR_FLAG,
                    data,
                    len: len as u8,
                });
            }
            Id::Extended(ExtendedId::new(raw).ok_or(ErrorKind::ExtendedIdRange(raw))?)
        }
        _ => return Err(ErrorKind::IdLength(id_text.to_string())),
    };
    if let Some(len) = rest.strip_prefix('R').or_else(|| rest.strip_prefix('r')) {
        let dlc = match len {
            "" => 0,
            d if d.len() == 1 && d.as_bytes()[0].is_ascii_digit() && d.as_bytes()[0] <= b'8' => {
                usize::from(d.as_bytes()[0] - b'0')
            }
            d if d.contains('_') => return Err(ErrorKind::RawDlc),
            d => return Err(ErrorKind::RemoteLength(d.to_string())),
        };
        // dlc <= 8: new_remote cannot refuse it.
        return CanFrame::new_remote(id, dlc)
            .map(Payload::Frame)
            .ok_or_else(|| ErrorKind::RemoteLength(len.to_string()));
    }
    let (data, len) = parse_data(rest)?;
    CanFrame::new(id, &data[..len])
        .map(Payload::Frame)
        .ok_or(ErrorKind::TooLong(len))
}

/// Parse one line (`Ok(None)` for a blank or `#` comment line). The error
/// has no line number; [`CandumpReader`] and [`parse_str`] add it.
pub fn parse_line(line: &str) -> Result<Option<Entry>, ErrorKind> {
    let text = line.trim();
    if text.is_empty() || text.starts_with('#') {
        return Ok(None);
    }
    let mut tokens = text.split_whitespace();
    let time = parse_timestamp(tokens.next().unwrap_or_default())?;
    let iface = tokens.next().ok_or(ErrorKind::MissingInterface)?;
    let payload = parse_frame(tokens.next().ok_or(ErrorKind::MissingFrame)?)?;
    let direction = match tokens.next() {
        None => None,
        Some("R") => Some(Direction::Rx),
        Some("T") => Some(Direction::Tx),
        Some(other) => return Err(ErrorKind::Trailing(other.to_string())),
    };
    if let Some(other) = tokens.next() {
        return Err(ErrorKind::Trailing(other.to_string()));
    }
    Ok(Some(Entry {
        time,
        iface: iface.to_string(),
        payload,
        direction,
    }))
}

/// Reads a candump log line by line, yielding entries with their line
/// numbers or the first error.
pub struct CandumpReader<R: BufRead> {
    input: R,
    line: usize,
    buf: String,
}

impl<R: BufRead> CandumpReader<R> {
    /// A reader over `input`.
    pub fn new(input: R) -> Self {
        CandumpReader {
            input,
            line: 0,
            buf: String::new(),
        }
    }

    /// The number of the last line read (1-based; 0 before the first).
    #[must_use]
    pub fn line(&self) -> usize {
        self.line
    }
}

impl<R: BufRead> Iterator for CandumpReader<R> {
    /// The entry and its 1-based line number.
    type Item = Result<(usize, Entry), CandumpError>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            self.buf.clear();
            self.line += 1;
            match self.input.read_line(&mut self.buf) {
                Ok(0) => return None,
                Ok(_) => {}
                Err(e) => {
                    return Some(Err(CandumpError {
                        line: self.line,
                        kind: ErrorKind::Io(e),
                    }))
                }
            }
            match parse_line(&self.buf) {
                Ok(None) => continue,
                Ok(Some(e)) => return Some(Ok((self.line, e))),
                Err(kind) => {
                    return Some(Err(CandumpError {
                        line: self.line,
                        kind,
                    }))
                }
            }
        }
    }
}

/// Parse a whole log held in memory.
pub fn parse_str(text: &str) -> Result<Vec<Entry>, CandumpError> {
    CandumpReader::new(text.as_bytes())
        .map(|r| r.map(|(_, e)| e))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kind(line: &str) -> ErrorKind {
        parse_line(line).unwrap_err()
    }

    #[test]
    fn parses_the_documented_forms() {
        let e = parse_line("(1700000000.5) vcan0 12345678#R8 T")
            .unwrap()
            .unwrap();
        assert_eq!(e.time, Duration::new(1_700_000_000, 500_000_000));
        let f = e.frame().unwrap();
        assert!(f.is_extended() && f.is_remote_frame());
        assert_eq!((f.raw_id(), f.dlc()), (0x1234_5678, 8));
        assert_eq!(e.direction, Some(Direction::Tx));

        let e = parse_line("(0.000000001) can0 7FF#11.22.aa")
            .unwrap()
            .unwrap();
        assert_eq!(e.time, Duration::from_nanos(1));
        assert_eq!(e.frame().unwrap().data(), &[0x11, 0x22, 0xAA]);

        let e = parse_line("(1.0) can0 123#").unwrap().unwrap();
        assert!(e.frame().unwrap().data().is_empty());
        let e = parse_line("(1.0) can0 123#R").unwrap().unwrap();
        assert_eq!(e.frame().unwrap().dlc(), 0);
        assert_eq!(
            format_line(e.time, "can0", e.frame().unwrap(), None),
            "(1.000000) can0 123#R"
        );

        // An 8-digit id below 0x800 is still an extended frame.
        let e = parse_line("(1.0) can0 00000123#01").unwrap().unwrap();
        assert!(e.frame().unwrap().is_extended());

        let e = parse_line("(1.0) can0 20000004#0004000000000000")
            .unwrap()
            .unwrap();
        assert_eq!(
            e.payload,
            Payload::ErrorFrame {
                class: 4,
                data: [0, 4, 0, 0, 0, 0, 0, 0],
                len: 8
            }
        );
        assert!(parse_line("   ").unwrap().is_none());
        assert!(parse_line("# comment").unwrap().is_none());
    }

    #[test]
    fn refuses_what_it_cannot_represent() {
        assert!(matches!(kind("(1.0) can0 123##0112233"), ErrorKind::CanFd));
        assert!(matches!(kind("(1.0) can0 123###0112233"), ErrorKind::CanXl));
        assert!(matches!(
            kind("(1.0) can0 123#1122334455667788_9"),
            ErrorKind::RawDlc
        ));
        assert!(matches!(
            kind("(1.0) can0 800#00"),
            ErrorKind::StandardIdRange(0x800)
        ));
        assert!(matches!(
            kind("(1.0) can0 C0000000#00"),
            ErrorKind::ExtendedIdRange(_)
        ));
        assert!(matches!(kind("(1.0) can0 1234#00"), ErrorKind::IdLength(_)));
        assert!(matches!(kind("(1.0) can0 12G#00"), ErrorKind::IdNotHex(_)));
        assert!(matches!(kind("(1.0) can0 123#001"), ErrorKind::Data(_)));
        assert!(matches!(kind("(1.0) can0 123#0x"), ErrorKind::Data(_)));
        assert!(matches!(
            kind("(1.0) can0 123#001122334455667788"),
            ErrorKind::TooLong(9)
        ));
        assert!(matches!(
            kind("(1.0) can0 123#R9"),
            ErrorKind::RemoteLength(_)
        ));
        assert!(matches!(kind("(1.0) can0 123"), ErrorKind::NoSeparator(_)));
        assert!(matches!(kind("(1.0) can0"), ErrorKind::MissingFrame));
        assert!(matches!(kind("(1.0)"), ErrorKind::MissingInterface));
        assert!(matches!(kind("1.0 can0 123#00"), ErrorKind::Timestamp(_)));
        assert!(matches!(kind("(1) can0 123#00"), ErrorKind::Timestamp(_)));
        assert!(matches!(
            kind("(1.0000000001) can0 123#00"),
            ErrorKind::Timestamp(_)
        ));
        assert!(matches!(
            kind("(-1.0) can0 123#00"),
            ErrorKind::Timestamp(_)
        ));
        assert!(matches!(
            kind("(1.0) can0 123#00 X"),
            ErrorKind::Trailing(_)
        ));
        assert!(matches!(
            kind("(1.0) can0 123#00 R extra"),
            ErrorKind::Trailing(_)
        ));
    }

    #[test]
    fn errors_carry_line_numbers() {
        let text = "(1.0) can0 123#00\n\n(2.0) can0 123#0\n";
        let e = parse_str(text).unwrap_err();
        assert_eq!(e.line, 3);
        assert_eq!(e.to_string(), "line 3: data `0` is not hex byte pairs");
    }

    #[test]
    fn writer_refuses_interface_names_that_would_not_parse() {
        assert!(CandumpWriter::new(Vec::new(), "").is_err());
        assert!(CandumpWriter::new(Vec::new(), "can 0").is_err());
        let mut w = CandumpWriter::new(Vec::new(), "vcan0").unwrap();
        let f = CanFrame::standard(0x201, &[1, 2]).unwrap();
        w.write(Duration::from_micros(1_500_001), &f, Some(Direction::Rx))
            .unwrap();
        let out = String::from_utf8(w.finish().unwrap()).unwrap();
        assert_eq!(out, "(1.500001) vcan0 201#0102 R\n");
    }
}
