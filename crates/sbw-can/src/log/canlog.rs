//! A raw-frame log in any of the bus-log formats, chosen by the file
//! extension: `candump -L` text (`.log`), Vector ASC (`.asc`) or Vector
//! BLF (`.blf`).
//!
//! [`CanLogWriter`] is what the logging thread writes frames to;
//! [`CanLogReader`] is what `sbw replay` reads them from. Both take times
//! on the loop's clock and a wall-clock origin the same way in every
//! format: candump lines carry `origin + t`; ASC carries `t` with the
//! origin in its date header; BLF carries the origin (to the millisecond)
//! in its header and `t` (plus the sub-millisecond rest of the origin) in
//! each object. Errors name the file and the line (text formats) or the
//! byte offset (BLF).
//!
//! ```
//! use std::time::Duration;
//! use sbw_can::log::canlog::{CanLogFormat, CanLogReader, CanLogWriter};
//! use sbw_can::log::candump::Direction;
//! use sbw_can::CanFrame;
//!
//! let dir = std::env::temp_dir().join(format!("sbw-canlog-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir).unwrap();
//! let f = CanFrame::standard(0x211, &[1, 2, 3]).unwrap();
//! for ext in ["log", "asc", "blf"] {
//!     let path = dir.join(format!("bus.{ext}"));
//!     let mut w = CanLogWriter::create(&path, "can0", None).unwrap();
//!     w.write(Duration::from_millis(5), &f, Some(Direction::Tx)).unwrap();
//!     w.finish().unwrap();
//!     let entries: Vec<_> = CanLogReader::open(&path).unwrap().map(|r| r.unwrap().1).collect();
//!     assert_eq!(entries.len(), 1);
//!     assert_eq!((entries[0].time, entries[0].frame()), (Duration::from_millis(5), Some(&f)));
//! }
//! assert_eq!(CanLogFormat::from_path("x.trc".as_ref()), None);
//! # std::fs::remove_dir_all(&dir).unwrap();
//! ```

use core::fmt;
use std::fs::File;
use std::io::{self, BufReader, BufWriter};
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

use crate::log::asc::{AscError, AscReader, AscWriter};
use crate::log::blf::{BlfError, BlfReader, BlfWriter, Offset};
use crate::log::candump::{CandumpError, CandumpReader, CandumpWriter, Direction, Entry, Payload};
use crate::CanFrame;

/// The bus-log formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CanLogFormat {
    /// `candump -L` text, `.log`.
    Candump,
    /// Vector ASC text, `.asc`.
    Asc,
    /// Vector BLF binary, `.blf`.
    Blf,
}

impl CanLogFormat {
    /// The format of a file name's extension (case-insensitive), if known.
    #[must_use]
    pub fn from_path(path: &Path) -> Option<Self> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "log" => Some(CanLogFormat::Candump),
            "asc" => Some(CanLogFormat::Asc),
            "blf" => Some(CanLogFormat::Blf),
            _ => None,
        }
    }

    /// The name used in messages.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            CanLogFormat::Candump => "candump",
            CanLogFormat::Asc => "Vector ASC",
            CanLogFormat::Blf => "Vector BLF",
        }
    }
}

/// Where a frame (or an error) is in its file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Position {
    /// A 1-based line of a text log.
    Line(usize),
    /// A byte offset in a BLF file.
    Offset(Offset),
    /// A record of an MDF4 bus-logging data group (both 0-based).
    Record {
        /// The data group.
        group: usize,
        /// The record in it.
        record: usize,
    },
}

impl fmt::Display for Position {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Position::Line(l) => write!(f, "line {l}"),
            Position::Offset(o) => write!(f, "{o}"),
            Position::Record { group, record } => {
                write!(f, "data group {group}, record {record}")
            }
        }
    }
}

/// What went wrong, in which file.
#[derive(Debug)]
pub enum CanLogError {
    /// The extension is none of `.log`, `.asc`, `.blf`.
    UnknownFormat(PathBuf),
    /// Opening, creating or writing the file failed.
    Io {
        /// The file.
        path: PathBuf,
        /// What was being done: `open`, `create`, `write`.
        action: &'static str,
        /// The OS error.
        source: io::Error,
    },
    /// A candump line could not be read.
    Candump(PathBuf, CandumpError),
    /// An ASC line could not be read.
    Asc(PathBuf, AscError),
    /// A BLF object could not be read.
    Blf(PathBuf, BlfError),
}

impl fmt::Display for CanLogError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CanLogError::UnknownFormat(p) => write!(
                f,
                "{}: unknown bus-log format (use .log for candump, .asc or .blf for Vector)",
                p.display()
            ),
            CanLogError::Io {
                path,
                action,
                source,
            } => write!(f, "{}: cannot {action}: {source}", path.display()),
            CanLogError::Candump(p, e) => write!(f, "{}: {e}", p.display()),
            CanLogError::Asc(p, e) => write!(f, "{}: {e}", p.display()),
            CanLogError::Blf(p, e) => write!(f, "{}: {e}", p.display()),
        }
    }
}

impl std::error::Error for CanLogError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            CanLogError::Io { source, .. } => Some(source),
            CanLogError::Candump(_, e) => Some(e),
            CanLogError::Asc(_, e) => Some(e),
            CanLogError::Blf(_, e) => Some(e),
            CanLogError::UnknownFormat(_) => None,
        }
    }
}

fn format_of(path: &Path) -> Result<CanLogFormat, CanLogError> {
    CanLogFormat::from_path(path).ok_or_else(|| CanLogError::UnknownFormat(path.to_path_buf()))
}

/// The Vector channel of an interface name: its trailing number plus one
/// (`can0` → 1, as python-can numbers them), else 1.
fn vector_channel(iface: &str) -> u16 {
    let digits = iface.len() - iface.trim_end_matches(|c: char| c.is_ascii_digit()).len();
    iface[iface.len() - digits..]
        .parse::<u16>()
        .ok()
        .and_then(|n| n.checked_add(1))
        .unwrap_or(1)
}

enum Writer {
    Candump(CandumpWriter<BufWriter<File>>),
    Asc(AscWriter<BufWriter<File>>),
    Blf(BlfWriter<BufWriter<File>>),
}

/// Writes frames into a bus log of the format of its extension.
pub struct CanLogWriter {
    path: PathBuf,
    origin: Duration,
    w: Writer,
}

impl CanLogWriter {
    /// Create `path` (`.log`, `.asc` or `.blf`). `iface` labels candump
    /// lines; ASC and BLF get the Vector channel of its trailing number
    /// (`can0` → 1). `origin` is the wall-clock time of clock time 0
    /// (`None`: times are written from 0 s).
    pub fn create(
        path: impl AsRef<Path>,
        iface: &str,
        origin: Option<SystemTime>,
    ) -> Result<Self, CanLogError> {
        let path = path.as_ref();
        let format = format_of(path)?;
        let io_err = |source| CanLogError::Io {
            path: path.to_path_buf(),
            action: "create",
            source,
        };
        let file = BufWriter::new(File::create(path).map_err(io_err)?);
        let w = match format {
            CanLogFormat::Candump => {
                Writer::Candump(CandumpWriter::new(file, iface).map_err(io_err)?)
            }
            CanLogFormat::Asc => Writer::Asc(
                AscWriter::new(file, vector_channel(iface).min(255) as u8, origin)
                    .map_err(io_err)?,
            ),
            CanLogFormat::Blf => {
                Writer::Blf(BlfWriter::new(file, vector_channel(iface), origin).map_err(io_err)?)
            }
        };
        Ok(CanLogWriter {
            path: path.to_path_buf(),
            origin: origin
                .and_then(|o| o.duration_since(SystemTime::UNIX_EPOCH).ok())
                .unwrap_or_default(),
            w,
        })
    }

    /// The file.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn io(&self) -> impl Fn(io::Error) -> CanLogError + '_ {
        move |source| CanLogError::Io {
            path: self.path.clone(),
            action: "write",
            source,
        }
    }

    /// Write one frame at clock time `t`.
    pub fn write(
        &mut self,
        t: Duration,
        frame: &CanFrame,
        direction: Option<Direction>,
    ) -> Result<(), CanLogError> {
        let r = match &mut self.w {
            Writer::Candump(w) => w.write(self.origin + t, frame, direction),
            Writer::Asc(w) => w.write(t, frame, direction),
            Writer::Blf(w) => w.write(t, frame, direction),
        };
        r.map_err(self.io())
    }

    /// Write an error frame at clock time `t`: candump keeps its class and
    /// data bytes (`2000xxxx#…`); ASC (`ErrorFrame`) and BLF
    /// (`CAN_ERROR_EXT`) keep the time and channel only.
    pub fn write_error_frame(
        &mut self,
        t: Duration,
        class: u32,
        data: &[u8],
    ) -> Result<(), CanLogError> {
        let r = match &mut self.w {
            Writer::Candump(w) => w.write_error_frame(self.origin + t, class, data),
            Writer::Asc(w) => w.write_error_frame(t),
            Writer::Blf(w) => w.write_error_frame(t),
        };
        r.map_err(self.io())
    }

    /// Write an [`Entry`] read from another log at its time `time` on the
    /// same clock as this writer's origin (a converter's loop body).
    pub fn write_entry(&mut self, time: Duration, entry: &Entry) -> Result<(), CanLogError> {
        match &entry.payload {
            Payload::Frame(f) => self.write(time, f, entry.direction),
            Payload::ErrorFrame { class, data, len } => {
                self.write_error_frame(time, *class, &data[..usize::from(*len).min(8)])
            }
        }
    }

    /// Make what was written so far reach the file.
    pub fn flush(&mut self) -> Result<(), CanLogError> {
        let r = match &mut self.w {
            Writer::Candump(w) => w.flush(),
            Writer::Asc(w) => w.flush(),
            Writer::Blf(w) => w.flush(),
        };
        r.map_err(self.io())
    }

    /// Close the log (ASC: `End TriggerBlock`; BLF: the last container and
    /// the header's counts).
    pub fn finish(self) -> Result<(), CanLogError> {
        let io = |source| CanLogError::Io {
            path: self.path.clone(),
            action: "write",
            source,
        };
        match self.w {
            Writer::Candump(w) => w.finish().map(drop),
            Writer::Asc(w) => w.finish().map(drop),
            Writer::Blf(w) => w.finish().map(drop),
        }
        .map_err(io)
    }
}

enum Reader {
    Candump(CandumpReader<BufReader<File>>),
    Asc(AscReader<BufReader<File>>),
    Blf(BlfReader<BufReader<File>>),
}

/// Reads the frames of a bus log of the format of its extension.
pub struct CanLogReader {
    path: PathBuf,
    format: CanLogFormat,
    r: Reader,
    failed: bool,
}

impl CanLogReader {
    /// Open `path` (`.log`, `.asc` or `.blf`; for BLF the file header is
    /// read and checked here).
    pub fn open(path: impl AsRef<Path>) -> Result<Self, CanLogError> {
        let path = path.as_ref();
        let format = format_of(path)?;
        let file = BufReader::new(File::open(path).map_err(|source| CanLogError::Io {
            path: path.to_path_buf(),
            action: "open",
            source,
        })?);
        let r = match format {
            CanLogFormat::Candump => Reader::Candump(CandumpReader::new(file)),
            CanLogFormat::Asc => Reader::Asc(AscReader::new(file)),
            CanLogFormat::Blf => Reader::Blf(
                BlfReader::new(file).map_err(|e| CanLogError::Blf(path.to_path_buf(), e))?,
            ),
        };
        Ok(CanLogReader {
            path: path.to_path_buf(),
            format,
            r,
            failed: false,
        })
    }

    /// The file's format.
    #[must_use]
    pub fn format(&self) -> CanLogFormat {
        self.format
    }

    /// Records in the file that are not CAN frames and were skipped (ASC
    /// events such as statistics, BLF objects such as markers; a candump
    /// file has none): how many, and a description of the first.
    #[must_use]
    pub fn skipped(&self) -> (u64, Option<String>) {
        match &self.r {
            Reader::Candump(_) => (0, None),
            Reader::Asc(r) => (r.skipped(), r.first_skipped().map(|l| format!("line {l}"))),
            Reader::Blf(r) => (r.skipped(), None),
        }
    }
}

impl Iterator for CanLogReader {
    type Item = Result<(Position, Entry), CanLogError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.failed {
            return None;
        }
        let path = &self.path;
        let item = match &mut self.r {
            Reader::Candump(r) => r.next().map(|x| {
                x.map(|(l, e)| (Position::Line(l), e))
                    .map_err(|e| CanLogError::Candump(path.clone(), e))
            }),
            Reader::Asc(r) => r.next().map(|x| {
                x.map(|(l, e)| (Position::Line(l), e))
                    .map_err(|e| CanLogError::Asc(path.clone(), e))
            }),
            Reader::Blf(r) => r.next().map(|x| {
                x.map(|(o, e)| (Position::Offset(o), e))
                    .map_err(|e| CanLogError::Blf(path.clone(), e))
            }),
        };
        self.failed = matches!(item, Some(Err(_)));
        item
    }
}
