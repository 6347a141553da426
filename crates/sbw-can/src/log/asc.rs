//! Vector ASC text logs (CANalyzer / CANoe): write and parse classic CAN.
//!
//! ```text
//! date Wed Dec 23 23:40:00.000 2026
//! base hex  timestamps absolute
//! internal events logged
//! // version 9.0.0
//! Begin Triggerblock Wed Dec 23 23:40:00.000 2026
//!    0.000000 Start of measurement
//!    0.001000 1  211             Rx   d 8 00 11 22 33 44 55 66 77
//!    0.001250 1  12345678x       Tx   r 8
//!    0.002000 1  ErrorFrame
//! End TriggerBlock
//! ```
//!
//! An event line is a timestamp in seconds, the channel (1-based, as
//! Vector numbers them), the id in the header's base (`x` suffix:
//! extended), `Rx` / `Tx`, then `d DLC bytes…` for a data frame or
//! `r [DLC]` for a remote frame. What CANalyzer appends after the data
//! (`Length = … BitCount = … ID = …`) is ignored. With `timestamps
//! relative` in the header each timestamp counts from the previous event,
//! otherwise from the start of the measurement; either way the reader
//! returns the time since the start, to the nanosecond, parsed as decimal
//! text (no float rounding).
//!
//! Refused with an error naming the line, as [`candump`](super::candump)
//! refuses them: CAN FD events (`CANFD …`), a DLC above 8, a data frame
//! with fewer bytes than its DLC, a line that is not ASC at all (a candump
//! or binary file with the wrong extension). Other events (bus
//! statistics, chip states, J1939, comments, markers) are not frames:
//! they are skipped and counted ([`AscReader::skipped`]), never hidden.
//!
//! python-can's `ASCReader` / `ASCWriter` are the reference the tests
//! check this module against.
//!
//! ```
//! use std::time::Duration;
//! use sbw_can::log::asc::{AscReader, AscWriter};
//! use sbw_can::log::candump::Direction;
//! use sbw_can::CanFrame;
//!
//! let f = CanFrame::standard(0x211, &[0, 0x11, 0x22]).unwrap();
//! let mut w = AscWriter::new(Vec::new(), 1, None).unwrap();
//! w.write(Duration::from_micros(1500), &f, Some(Direction::Rx)).unwrap();
//! let text = w.finish().unwrap();
//! let mut r = AscReader::new(&text[..]);
//! let (line, e) = r.next().unwrap().unwrap();
//! assert_eq!((line, e.time, e.frame()), (7, Duration::from_micros(1500), Some(&f)));
//! assert_eq!(e.iface, "1");
//! assert!(r.next().is_none());
//!
//! let err = AscReader::new(&b"(1.0) can0 123#00\n"[..]).next().unwrap().unwrap_err();
//! assert_eq!(err.line, 1);
//! ```

use core::fmt;
use std::io::{self, BufRead, Write};
use std::time::{Duration, SystemTime};

use embedded_can::{ExtendedId, Frame as _, Id, StandardId};

use crate::log::calendar::{Civil, MONTHS, WEEKDAYS};
use crate::log::candump::{Direction, Entry, Payload, CAN_ERR_BUSERROR};
use crate::CanFrame;

/// Why an ASC line could not be read.
#[derive(Debug)]
pub enum ErrorKind {
    /// Reading the input failed (including text that is not UTF-8).
    Io(io::Error),
    /// A line that is neither a header line nor an event with a timestamp.
    NotAsc(String),
    /// `base` names something other than `hex` or `dec`.
    Base(String),
    /// The timestamp is not decimal seconds.
    Timestamp(String),
    /// A frame line without a direction `Rx` / `Tx`.
    Direction(String),
    /// The id is not a number in the file's base, or out of range.
    Id(String),
    /// The frame type is neither `d` (data) nor `r` (remote).
    FrameType(String),
    /// The DLC is missing or not a number.
    Dlc(String),
    /// A DLC above 8.
    DlcRange(u32),
    /// Fewer data bytes than the DLC, or one that is not a byte.
    Data(String),
    /// A `CANFD` event.
    CanFd,
}

impl fmt::Display for ErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ErrorKind::Io(e) => write!(f, "read error: {e}"),
            ErrorKind::NotAsc(l) => write!(
                f,
                "not a Vector ASC line (neither a header nor `timestamp event`): `{l}`"
            ),
            ErrorKind::Base(b) => write!(f, "`base {b}`: the base must be `hex` or `dec`"),
            ErrorKind::Timestamp(t) => write!(f, "timestamp `{t}` is not decimal seconds"),
            ErrorKind::Direction(s) => write!(f, "frame `{s}` has no direction `Rx` or `Tx`"),
            ErrorKind::Id(s) => write!(f, "CAN id `{s}` is not a valid id in the file's base"),
            ErrorKind::FrameType(s) => {
                write!(f, "frame type `{s}` must be `d` (data) or `r` (remote)")
            }
            ErrorKind::Dlc(s) => write!(f, "DLC `{s}` is not a number"),
            ErrorKind::DlcRange(d) => {
                write!(f, "DLC {d} above 8: classic CAN frames here have DLC 0..8")
            }
            ErrorKind::Data(s) => write!(f, "data `{s}`: fewer bytes than the DLC, or not bytes"),
            ErrorKind::CanFd => {
                f.write_str("CAN FD event (`CANFD`) not supported: classic CAN only")
            }
        }
    }
}

/// A line that could not be read, with its 1-based number.
#[derive(Debug)]
pub struct AscError {
    /// 1-based line number.
    pub line: usize,
    /// What was wrong.
    pub kind: ErrorKind,
}

impl fmt::Display for AscError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {}: {}", self.line, self.kind)
    }
}

impl std::error::Error for AscError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match &self.kind {
            ErrorKind::Io(e) => Some(e),
            _ => None,
        }
    }
}

/// `Wed Dec 23 23:40:00.000 2026`: the date form python-can writes and
/// CANoe reads (milliseconds, 24-hour clock, English names).
fn format_date(unix_ms: u64) -> String {
    let c = Civil::from_unix_ms(unix_ms);
    format!(
        "{} {} {:02} {:02}:{:02}:{:02}.{:03} {}",
        WEEKDAYS[usize::from(c.weekday) % 7],
        MONTHS[usize::from(c.month.clamp(1, 12) - 1)],
        c.day,
        c.hour,
        c.minute,
        c.second,
        c.millisecond,
        c.year
    )
}

/// Writes an ASC log to any [`Write`]: the header at creation, one line
/// per frame, `End TriggerBlock` at [`finish`](Self::finish). Timestamps
/// are the time since the start of the measurement, to the microsecond
/// (truncated, as candump's).
pub struct AscWriter<W: Write> {
    out: W,
    channel: u8,
    buf: String,
}

impl<W: Write> AscWriter<W> {
    /// A writer labelling every frame with the 1-based Vector `channel`;
    /// `start` is the wall-clock time of timestamp 0 for the date header
    /// (`None`: the Unix epoch, for a run in simulated time).
    pub fn new(mut out: W, channel: u8, start: Option<SystemTime>) -> io::Result<Self> {
        if channel == 0 {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                "ASC channels are numbered from 1",
            ));
        }
        let ms = start
            .and_then(|s| s.duration_since(SystemTime::UNIX_EPOCH).ok())
            .map_or(0, |d| d.as_millis() as u64);
        let date = format_date(ms);
        write!(
            out,
            "date {date}\nbase hex  timestamps absolute\ninternal events logged\n\
             // version 9.0.0 (sbw {})\nBegin Triggerblock {date}\n   0.000000 Start of measurement\n",
            env!("CARGO_PKG_VERSION")
        )?;
        Ok(AscWriter {
            out,
            channel,
            buf: String::with_capacity(80),
        })
    }

    fn timestamp(&mut self, time: Duration) {
        use fmt::Write as _;
        let _ = write!(
            self.buf,
            "{:>4}.{:06} ",
            time.as_secs(),
            time.subsec_micros()
        );
    }

    /// Write one frame at `time` since the start.
    pub fn write(
        &mut self,
        time: Duration,
        frame: &CanFrame,
        direction: Option<Direction>,
    ) -> io::Result<()> {
        use fmt::Write as _;
        self.buf.clear();
        self.timestamp(time);
        let id = match frame.id() {
            Id::Standard(id) => format!("{:X}", id.as_raw()),
            Id::Extended(id) => format!("{:X}x", id.as_raw()),
        };
        let dir = match direction {
            Some(Direction::Tx) => "Tx",
            // ASC has no "unknown": a frame of unknown direction was seen
            // on the bus.
            Some(Direction::Rx) | None => "Rx",
        };
        let _ = write!(self.buf, "{}  {id:<15} {dir:<4} ", self.channel);
        if frame.is_remote_frame() {
            let _ = write!(self.buf, "r {:x}", frame.dlc());
        } else {
            let _ = write!(self.buf, "d {:x}", frame.dlc());
            for b in frame.data() {
                let _ = write!(self.buf, " {b:02X}");
            }
        }
        self.buf.push('\n');
        self.out.write_all(self.buf.as_bytes())
    }

    /// Write an error frame at `time`.
    pub fn write_error_frame(&mut self, time: Duration) -> io::Result<()> {
        use fmt::Write as _;
        self.buf.clear();
        self.timestamp(time);
        let _ = writeln!(self.buf, "{}  ErrorFrame", self.channel);
        self.out.write_all(self.buf.as_bytes())
    }

    /// Flush the inner writer: the lines written so far reach it (a log
    /// cut off after a flush reads back up to it; only `End TriggerBlock`
    /// is missing, which the reader does not require).
    pub fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }

    /// Write `End TriggerBlock`, flush and return the inner writer.
    pub fn finish(mut self) -> io::Result<W> {
        self.out.write_all(b"End TriggerBlock\n")?;
        self.out.flush()?;
        Ok(self.out)
    }
}

/// Decimal seconds to a [`Duration`], exactly (up to 9 fraction digits).
fn parse_seconds(tok: &str) -> Option<Duration> {
    let (secs, frac) = tok.split_once('.').unwrap_or((tok, ""));
    if secs.is_empty()
        || !secs.bytes().all(|b| b.is_ascii_digit())
        || frac.len() > 9
        || !frac.bytes().all(|b| b.is_ascii_digit())
    {
        return None;
    }
    let s: u64 = secs.parse().ok()?;
    let nanos = if frac.is_empty() {
        0
    } else {
        frac.parse::<u32>().ok()? * 10u32.pow(9 - frac.len() as u32)
    };
    Some(Duration::new(s, nanos))
}

/// What one line is.
enum Line {
    /// Header, comment, blank, trigger block or start marker.
    Meta,
    /// An event that is not a frame.
    OtherEvent,
    /// A frame or error frame at a time (as written in the file).
    Frame(Duration, String, Payload, Direction),
}

/// Reads the classic CAN frames of an ASC log, one [`Entry`] per frame
/// line with its 1-based line number; `iface` is the channel number.
pub struct AscReader<R: BufRead> {
    input: R,
    buf: String,
    line: usize,
    radix: u32,
    relative: bool,
    last: Duration,
    skipped: u64,
    first_skipped: Option<usize>,
}

impl<R: BufRead> AscReader<R> {
    /// A reader of `input` (base hex and absolute timestamps until the
    /// header says otherwise).
    pub fn new(input: R) -> Self {
        AscReader {
            input,
            buf: String::with_capacity(128),
            line: 0,
            radix: 16,
            relative: false,
            last: Duration::ZERO,
            skipped: 0,
            first_skipped: None,
        }
    }

    /// Event lines that were not frames (statistics, chip states, J1939,
    /// markers), skipped so far.
    #[must_use]
    pub fn skipped(&self) -> u64 {
        self.skipped
    }

    /// The line number of the first skipped event.
    #[must_use]
    pub fn first_skipped(&self) -> Option<usize> {
        self.first_skipped
    }

    fn classify(&mut self, text: &str) -> Result<Line, ErrorKind> {
        let text = text.trim();
        let lower = text.to_ascii_lowercase();
        if text.is_empty()
            || text.starts_with("//")
            || lower.starts_with("date ")
            || lower.starts_with("begin triggerblock")
            || lower.starts_with("end triggerblock")
            || lower.ends_with("internal events logged")
        {
            return Ok(Line::Meta);
        }
        let mut tokens = text.split_whitespace();
        let first = tokens.next().unwrap_or_default();
        if first.eq_ignore_ascii_case("base") {
            let base = tokens.next().unwrap_or_default();
            self.radix = match base.to_ascii_lowercase().as_str() {
                "hex" => 16,
                "dec" => 10,
                _ => return Err(ErrorKind::Base(base.to_string())),
            };
            if tokens
                .next()
                .is_some_and(|t| t.eq_ignore_ascii_case("timestamps"))
            {
                self.relative = tokens
                    .next()
                    .is_some_and(|t| t.eq_ignore_ascii_case("relative"));
            }
            return Ok(Line::Meta);
        }
        if !first.starts_with(|c: char| c.is_ascii_digit()) {
            return Err(ErrorKind::NotAsc(text.chars().take(60).collect()));
        }
        let time = parse_seconds(first).ok_or_else(|| ErrorKind::Timestamp(first.to_string()))?;
        let rest: Vec<&str> = tokens.collect();
        let Some(&channel) = rest.first() else {
            return Ok(Line::OtherEvent);
        };
        if channel.eq_ignore_ascii_case("CANFD") {
            return Err(ErrorKind::CanFd);
        }
        if rest.len() >= 3
            && rest[0].eq_ignore_ascii_case("start")
            && rest[1].eq_ignore_ascii_case("of")
        {
            return Ok(Line::Meta);
        }
        if !channel.bytes().all(|b| b.is_ascii_digit()) || rest.len() < 2 {
            return Ok(Line::OtherEvent);
        }
        if rest[1].eq_ignore_ascii_case("ErrorFrame") {
            // Vector's error frame is a bus error: SocketCAN's class
            // CAN_ERR_BUSERROR, as python-can maps it.
            let payload = Payload::ErrorFrame {
                class: CAN_ERR_BUSERROR,
                data: [0; 8],
                len: 0,
            };
            return Ok(Line::Frame(
                time,
                channel.to_string(),
                payload,
                Direction::Rx,
            ));
        }
        // `1 Statistic: …`, `1 Status: …`, `1 J1939TP …`: not frames.
        let id_tok = rest[1];
        let dir_tok = rest.get(2).copied().unwrap_or_default();
        let direction = match dir_tok {
            "Rx" | "rx" | "RX" => Direction::Rx,
            "Tx" | "tx" | "TX" | "TxRq" => Direction::Tx,
            _ => {
                let plausible_id = id_tok
                    .trim_end_matches(['x', 'X'])
                    .chars()
                    .all(|c| c.is_digit(self.radix));
                if plausible_id && !id_tok.is_empty() {
                    return Err(ErrorKind::Direction(rest[1..].join(" ")));
                }
                return Ok(Line::OtherEvent);
            }
        };
        let (digits, extended) = match id_tok.strip_suffix(['x', 'X']) {
            Some(d) => (d, true),
            None => (id_tok, false),
        };
        let raw = u32::from_str_radix(digits, self.radix)
            .ok()
            .filter(|_| !digits.is_empty() && !digits.starts_with('+'))
            .ok_or_else(|| ErrorKind::Id(id_tok.to_string()))?;
        let id = if extended {
            ExtendedId::new(raw).map(Id::Extended)
        } else {
            u16::try_from(raw)
                .ok()
                .and_then(StandardId::new)
                .map(Id::Standard)
        }
        .ok_or_else(|| ErrorKind::Id(id_tok.to_string()))?;
        let ftype = rest.get(3).copied().unwrap_or_default();
        let dlc_of = |t: Option<&&str>| -> Result<usize, ErrorKind> {
            let t = t.copied().unwrap_or_default();
            let d = u32::from_str_radix(t, 16).map_err(|_| ErrorKind::Dlc(t.to_string()))?;
            if d > 8 {
                return Err(ErrorKind::DlcRange(d));
            }
            Ok(d as usize)
        };
        let frame = match ftype {
            "d" | "D" => {
                let dlc = dlc_of(rest.get(4))?;
                let mut data = [0u8; 8];
                let bytes = &rest[5.min(rest.len())..];
                if bytes.len() < dlc {
                    return Err(ErrorKind::Data(bytes.join(" ")));
                }
                for (dst, tok) in data.iter_mut().zip(&bytes[..dlc]) {
                    *dst = u8::from_str_radix(tok, self.radix)
                        .ok()
                        .filter(|_| !tok.starts_with('+'))
                        .ok_or_else(|| ErrorKind::Data(bytes[..dlc].join(" ")))?;
                }
                // dlc <= 8: `new` cannot refuse it.
                CanFrame::new(id, &data[..dlc]).ok_or(ErrorKind::DlcRange(dlc as u32))?
            }
            "r" | "R" => {
                // `r` alone (before ASC 8.5) means DLC 0.
                let dlc = match rest.get(4) {
                    Some(t) if t.len() == 1 => dlc_of(Some(t))?,
                    _ => 0,
                };
                CanFrame::new_remote(id, dlc).ok_or(ErrorKind::DlcRange(dlc as u32))?
            }
            other => return Err(ErrorKind::FrameType(other.to_string())),
        };
        Ok(Line::Frame(
            time,
            channel.to_string(),
            Payload::Frame(frame),
            direction,
        ))
    }
}

impl<R: BufRead> Iterator for AscReader<R> {
    type Item = Result<(usize, Entry), AscError>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            self.buf.clear();
            self.line += 1;
            let err = |line, kind| Some(Err(AscError { line, kind }));
            match self.input.read_line(&mut self.buf) {
                Ok(0) => return None,
                Ok(_) => {}
                Err(e) => return err(self.line, ErrorKind::Io(e)),
            }
            let text = std::mem::take(&mut self.buf);
            let parsed = self.classify(&text);
            self.buf = text;
            match parsed {
                Ok(Line::Meta) => continue,
                Ok(Line::OtherEvent) => {
                    self.skipped += 1;
                    self.first_skipped.get_or_insert(self.line);
                    continue;
                }
                Ok(Line::Frame(t, iface, payload, direction)) => {
                    let time = if self.relative { self.last + t } else { t };
                    self.last = time;
                    return Some(Ok((
                        self.line,
                        Entry {
                            time,
                            iface,
                            payload,
                            direction: Some(direction),
                        },
                    )));
                }
                Err(kind) => return err(self.line, kind),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> Result<Vec<Entry>, AscError> {
        AscReader::new(text.as_bytes())
            .map(|r| r.map(|(_, e)| e))
            .collect()
    }

    #[test]
    fn reads_canalyzer_lines() {
        let text = "date Mon Sep 12 10:00:00.000 am 2022\nbase hex  timestamps absolute\n\
            no internal events logged\nBegin Triggerblock Mon Sep 12 10:00:00.000 am 2022\n\
               0.000000 Start of measurement\n\
               0.001000 1  211             Rx   d 8 00 11 22 33 44 55 66 77  Length = 232000 BitCount = 120 ID = 529\n\
               0.002000 2  1ABCDEFx        Tx   r 4\n\
               0.003000 1  Statistic: D 0 R 0 XD 0 XR 0 E 0 O 0 B 0.00%\n\
               0.004000 1  ErrorFrame\n\
               0.005000 1  7FF             Rx   d 0\nEnd TriggerBlock\n";
        let mut r = AscReader::new(text.as_bytes());
        let e: Vec<_> = r.by_ref().map(|x| x.unwrap()).collect();
        assert_eq!(e.len(), 4);
        assert_eq!(e[0].0, 6);
        let f = e[0].1.frame().unwrap();
        assert_eq!((f.raw_id(), f.data().len(), f.data()[7]), (0x211, 8, 0x77));
        let f = e[1].1.frame().unwrap();
        assert!(f.is_extended() && f.is_remote_frame() && f.dlc() == 4);
        assert_eq!(e[1].1.direction, Some(Direction::Tx));
        assert_eq!(e[1].1.iface, "2");
        assert!(e[2].1.frame().is_none());
        assert_eq!(e[3].1.time, Duration::from_millis(5));
        assert_eq!((r.skipped(), r.first_skipped()), (1, Some(8)));
    }

    #[test]
    fn decimal_base_and_relative_timestamps() {
        let text =
            "base dec  timestamps relative\n 0.5 1  529 Rx d 2 255 16\n 0.25 1 100x Rx d 0\n";
        let e = read(text).unwrap();
        assert_eq!(e[0].frame().unwrap().data(), &[255, 16]);
        assert_eq!(e[0].frame().unwrap().raw_id(), 529);
        assert_eq!(e[1].time, Duration::from_millis(750));
    }

    #[test]
    fn errors_name_the_line() {
        let cases = [
            (
                "0.1 1 123 Rx d 9 00 00 00 00 00 00 00 00 00\n",
                "DLC 9 above 8",
            ),
            ("0.1 1 123 Rx d 3 00 11\n", "fewer bytes than the DLC"),
            (
                "0.1 CANFD 1 Rx 123 0 0 8 8 00 00 00 00 00 00 00 00\n",
                "CAN FD",
            ),
            ("0.1 1 800 Rx d 0\n", "CAN id `800`"),
            ("0.1 1 123 Rx q 0\n", "frame type `q`"),
            ("0.1 1 123 d 0\n", "no direction"),
            ("(1.0) can0 123#00\n", "not a Vector ASC line"),
            ("base oct\n", "`base oct`"),
            ("1e3 1 123 Rx d 0\n", "timestamp `1e3`"),
        ];
        for (text, want) in cases {
            let e = read(&format!("// x\n{text}")).unwrap_err();
            assert_eq!(e.line, 2, "{text}");
            assert!(e.to_string().contains(want), "{text}: {e}");
        }
        let bin = [b'L', b'O', b'G', b'G', 0x90, 0xFF, 0xFE, b'\n'];
        let e = AscReader::new(&bin[..]).next().unwrap().unwrap_err();
        assert!(matches!(e.kind, ErrorKind::Io(_)), "{e}");
    }

    #[test]
    fn writer_output_reads_back() {
        let frames = [
            CanFrame::standard(0x201, &[1, 2]).unwrap(),
            CanFrame::new_remote(Id::Extended(ExtendedId::new(0x1234_5678).unwrap()), 8).unwrap(),
            CanFrame::standard(0x000, &[]).unwrap(),
        ];
        let mut w = AscWriter::new(Vec::new(), 3, None).unwrap();
        for (i, f) in frames.iter().enumerate() {
            w.write(
                Duration::from_micros(1_000_001 * i as u64),
                f,
                Some(Direction::Tx),
            )
            .unwrap();
        }
        w.write_error_frame(Duration::from_secs(9)).unwrap();
        let text = String::from_utf8(w.finish().unwrap()).unwrap();
        assert!(
            text.starts_with("date Thu Jan 01 00:00:00.000 1970\n"),
            "{text}"
        );
        let back = read(&text).unwrap();
        assert_eq!(back.len(), 4);
        for (i, (f, e)) in frames.iter().zip(&back).enumerate() {
            assert_eq!(e.frame(), Some(f));
            assert_eq!(e.time, Duration::from_micros(1_000_001 * i as u64));
            assert_eq!((e.iface.as_str(), e.direction), ("3", Some(Direction::Tx)));
        }
        assert!(back[3].frame().is_none());
    }
}
