//! Vector BLF binary logs (CANalyzer / CANoe): write and parse classic CAN.
//!
//! No official specification is published; the layout follows Tobias
//! Lorenz' `vector_blf` and python-can's `can.io.blf`, the reference the
//! tests check this module against. All integers are little-endian.
//!
//! | part | bytes | content |
//! |---|---|---|
//! | file header | 144 | `LOGG`, header size, application and format versions, file size, uncompressed size, object count, start and stop as Windows `SYSTEMTIME` (UTC, milliseconds) |
//! | log container (type 10) | 16 + 16 + data | `LOBJ` base header (signature, header size, version, object size, type), compression (0 none, 2 zlib) and uncompressed size, then the objects, usually up to 128 KiB of them per container |
//! | object | 16 + 16 or 24 + body | `LOBJ` base header, then a v1 header (flags: 1 = 10 µs, 2 = 1 ns timestamps; client index; object version; timestamp since the start) or a v2 one (with an original timestamp) |
//!
//! Objects are padded to `object size % 4` bytes after their end (what
//! Vector's tools and python-can do) and may continue from one container
//! into the next. Bodies read here:
//!
//! * `CAN_MESSAGE` (1) and `CAN_MESSAGE2` (86): channel (1-based), flags
//!   (bit 0 transmitted, bit 7 remote), DLC, id (bit 31 extended), 8 data
//!   bytes;
//! * `CAN_ERROR_EXT` (73): an error frame, returned as
//!   [`Payload::ErrorFrame`].
//!
//! CAN FD objects (100, 101) are refused with an error, as
//! [`candump`](super::candump) refuses FD frames; other objects (markers,
//! statistics, driver events, other buses) are not CAN frames: they are
//! skipped and counted ([`BlfReader::skipped`]). A truncated file, a bad
//! signature, corrupt zlib data or an object that does not fit its size is
//! an error naming the byte offset in the file (and, inside a container,
//! the offset in its uncompressed data). Entry times are the start plus
//! the object's timestamp, since the Unix epoch (from 0 when the header's
//! start is not a date, as in a run in simulated time).
//!
//! ```
//! use std::io::Cursor;
//! use std::time::Duration;
//! use sbw_can::log::blf::{BlfReader, BlfWriter};
//! use sbw_can::log::candump::Direction;
//! use sbw_can::CanFrame;
//!
//! let f = CanFrame::standard(0x211, &[0, 0x11, 0x22]).unwrap();
//! let mut w = BlfWriter::new(Cursor::new(Vec::new()), 1, None).unwrap();
//! w.write(Duration::from_nanos(1_500_001), &f, Some(Direction::Rx)).unwrap();
//! let bytes = w.finish().unwrap().into_inner();
//! let mut r = BlfReader::new(&bytes[..]).unwrap();
//! let (_, e) = r.next().unwrap().unwrap();
//! assert_eq!((e.time, e.frame()), (Duration::from_nanos(1_500_001), Some(&f)));
//! assert!(r.next().is_none());
//!
//! let err = BlfReader::new(&bytes[..100]).err().unwrap();
//! assert_eq!(err.to_string(), "byte offset 0: truncated: the file header needs 144 bytes, the file has 100");
//! ```

use core::fmt;
use std::io::{self, Read, Seek, SeekFrom, Write};
use std::time::{Duration, SystemTime};

use embedded_can::{ExtendedId, Frame as _, Id, StandardId};
use flate2::read::ZlibDecoder;
use flate2::write::ZlibEncoder;
use flate2::Compression;

use crate::log::calendar::Civil;
use crate::log::candump::{Direction, Entry, Payload, CAN_ERR_BUSERROR};
use crate::CanFrame;

/// The file header's size.
pub const FILE_HEADER_SIZE: usize = 144;
/// The object types this module knows.
pub mod object_type {
    /// A classic CAN frame.
    pub const CAN_MESSAGE: u32 = 1;
    /// A log container.
    pub const LOG_CONTAINER: u32 = 10;
    /// A CAN error frame (extended form).
    pub const CAN_ERROR_EXT: u32 = 73;
    /// A classic CAN frame with frame length and bit count.
    pub const CAN_MESSAGE2: u32 = 86;
    /// A CAN FD frame.
    pub const CAN_FD_MESSAGE: u32 = 100;
    /// A CAN FD frame, 64-byte form.
    pub const CAN_FD_MESSAGE_64: u32 = 101;
}
use object_type::*;

const BASE_HEADER: usize = 16;
const V1_HEADER: usize = 16;
const V2_HEADER: usize = 24;
const CONTAINER_HEADER: usize = 16;
const CAN_MSG_BODY: usize = 16;
const CAN_ERROR_EXT_BODY: usize = 32;
const CAN_MSG_EXT: u32 = 0x8000_0000;
const REMOTE_FLAG: u8 = 0x80;
const DIR_TX: u8 = 0x01;
const TIME_TEN_MICS: u32 = 1;
const TIME_ONE_NANS: u32 = 2;
const NO_COMPRESSION: u16 = 0;
const ZLIB_DEFLATE: u16 = 2;
/// What the writer puts in one container before compressing it.
pub const MAX_CONTAINER: usize = 128 * 1024;
/// The largest uncompressed container the reader accepts (Vector's tools
/// and python-can write 128 KiB; a larger declaration is damage, and would
/// otherwise let a corrupt file decompress gigabytes).
pub const MAX_UNCOMPRESSED: usize = 64 * 1024 * 1024;

/// What was wrong.
#[derive(Debug)]
pub enum ErrorKind {
    /// Reading the input failed.
    Io(io::Error),
    /// The file does not start with `LOGG`.
    NotBlf([u8; 4]),
    /// The file header declares a size below its fixed part.
    HeaderSize(u32),
    /// The input ends inside a header, container or object.
    Truncated {
        /// What was being read.
        what: &'static str,
        /// Bytes it needs.
        need: u64,
        /// Bytes there were.
        have: u64,
    },
    /// An object does not start with `LOBJ`.
    Signature([u8; 4]),
    /// An object's size is smaller than its headers and body.
    ObjectSize {
        /// Its type.
        object_type: u32,
        /// Its declared size.
        size: u32,
    },
    /// An object header version other than 1 or 2.
    HeaderVersion(u16),
    /// Timestamp flags other than 10 µs (1) or 1 ns (2).
    TimeUnit(u32),
    /// A container compressed other than none (0) or zlib (2).
    Compression(u16),
    /// The zlib data of a container is corrupt.
    Zlib(io::Error),
    /// A container's data is not as long as it declares.
    UncompressedSize {
        /// Declared.
        declared: u32,
        /// Found.
        found: usize,
    },
    /// A classic CAN object with a DLC above 8.
    Dlc(u8),
    /// A CAN id out of range.
    Id(u32),
    /// A CAN FD object.
    CanFd,
    /// An object's timestamp does not fit a time.
    TimeRange,
}

impl fmt::Display for ErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ErrorKind::Io(e) => write!(f, "read error: {e}"),
            ErrorKind::NotBlf(s) => {
                write!(f, "not a Vector BLF file: starts with {s:02X?}, not `LOGG`")
            }
            ErrorKind::HeaderSize(n) => write!(f, "file header size {n} below 72 bytes"),
            ErrorKind::Truncated { what, need, have } => write!(
                f,
                "truncated: {what} needs {need} bytes, the file has {have}"
            ),
            ErrorKind::Signature(s) => {
                write!(f, "object signature {s:02X?} is not `LOBJ`")
            }
            ErrorKind::ObjectSize { object_type, size } => write!(
                f,
                "object of type {object_type} declares {size} bytes, less than its headers and body"
            ),
            ErrorKind::HeaderVersion(v) => write!(f, "object header version {v} (1 or 2 known)"),
            ErrorKind::TimeUnit(u) => write!(
                f,
                "timestamp flags {u:#x}: neither 10 µs (0x1) nor 1 ns (0x2)"
            ),
            ErrorKind::Compression(m) => {
                write!(f, "container compression {m} (0 none and 2 zlib known)")
            }
            ErrorKind::Zlib(e) => write!(f, "corrupt zlib data in a container: {e}"),
            ErrorKind::UncompressedSize { declared, found } => write!(
                f,
                "container declares {declared} uncompressed bytes (at most {MAX_UNCOMPRESSED} read), holds {found}"
            ),
            ErrorKind::Dlc(d) => write!(f, "CAN frame DLC {d} above 8: classic CAN only"),
            ErrorKind::Id(id) => write!(f, "CAN id {id:#X} out of range"),
            ErrorKind::CanFd => f.write_str("CAN FD object not supported: classic CAN only"),
            ErrorKind::TimeRange => f.write_str("object timestamp out of range"),
        }
    }
}

/// Where in the file something is: the byte offset of the top-level
/// object (a container, or the file header), and inside a container the
/// offset in its uncompressed data (counting from the first container
/// that the data continues from).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Offset {
    /// Byte offset in the file.
    pub file: u64,
    /// Byte offset in the container's uncompressed data.
    pub inner: Option<u64>,
}

impl fmt::Display for Offset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "byte offset {}", self.file)?;
        if let Some(i) = self.inner {
            write!(f, " (container), object at uncompressed offset {i}")?;
        }
        Ok(())
    }
}

/// An error with where it was found.
#[derive(Debug)]
pub struct BlfError {
    /// Where.
    pub offset: Offset,
    /// What.
    pub kind: ErrorKind,
}

impl fmt::Display for BlfError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.offset, self.kind)
    }
}

impl std::error::Error for BlfError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match &self.kind {
            ErrorKind::Io(e) | ErrorKind::Zlib(e) => Some(e),
            _ => None,
        }
    }
}

fn u16_at(b: &[u8], i: usize) -> u16 {
    u16::from_le_bytes([b[i], b[i + 1]])
}
fn u32_at(b: &[u8], i: usize) -> u32 {
    u32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]])
}
fn u64_at(b: &[u8], i: usize) -> u64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[i..i + 8]);
    u64::from_le_bytes(a)
}

fn systemtime(ms: Option<u64>) -> [u16; 8] {
    match ms {
        // python-can writes zeros for a time that is not a date (before
        // 1990): a run in simulated time starts at 0 s.
        Some(ms) if ms >= 631_152_000_000 => {
            let c = Civil::from_unix_ms(ms);
            [
                c.year,
                c.month,
                c.weekday,
                c.day,
                c.hour,
                c.minute,
                c.second,
                c.millisecond,
            ]
        }
        _ => [0; 8],
    }
}

fn unix_ms(st: &[u16; 8]) -> Option<u64> {
    Civil {
        year: st[0],
        month: st[1],
        weekday: st[2],
        day: st[3],
        hour: st[4],
        minute: st[5],
        second: st[6],
        millisecond: st[7],
    }
    .to_unix_ms()
}

/// Writes a BLF log: the header at creation (rewritten with the counts at
/// every [`flush`](Self::flush) and at [`finish`](Self::finish)), frames
/// as `CAN_MESSAGE` objects with nanosecond timestamps, in zlib-compressed
/// containers of up to [`MAX_CONTAINER`] bytes.
pub struct BlfWriter<W: Write + Seek> {
    out: W,
    channel: u16,
    start_ms: Option<u64>,
    /// Nanoseconds from the header's (millisecond) start to time 0.
    offset_ns: u64,
    buf: Vec<u8>,
    objects: u32,
    file_size: u64,
    uncompressed: u64,
    last: Duration,
}

impl<W: Write + Seek> BlfWriter<W> {
    /// A writer labelling every frame with the 1-based Vector `channel`;
    /// `start` is the wall-clock time of timestamp 0 (`None`: the header's
    /// start is left zero and times count from 0 s).
    pub fn new(mut out: W, channel: u16, start: Option<SystemTime>) -> io::Result<Self> {
        if channel == 0 {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                "BLF channels are numbered from 1",
            ));
        }
        let since = start.and_then(|s| s.duration_since(SystemTime::UNIX_EPOCH).ok());
        // The header holds milliseconds; the rest goes into the timestamps.
        let (start_ms, offset_ns) = match since {
            Some(d) if d.as_millis() >= 631_152_000_000 => (
                Some(d.as_millis() as u64),
                u64::from(d.subsec_nanos() % 1_000_000),
            ),
            _ => (None, 0),
        };
        let mut w = BlfWriter {
            out: {
                out.seek(SeekFrom::Start(0))?;
                out
            },
            channel,
            start_ms,
            offset_ns,
            buf: Vec::with_capacity(MAX_CONTAINER + 64),
            objects: 0,
            file_size: FILE_HEADER_SIZE as u64,
            uncompressed: FILE_HEADER_SIZE as u64,
            last: Duration::ZERO,
        };
        w.write_header()?;
        Ok(w)
    }

    fn write_header(&mut self) -> io::Result<()> {
        let mut h = Vec::with_capacity(FILE_HEADER_SIZE);
        h.extend_from_slice(b"LOGG");
        h.extend_from_slice(&(FILE_HEADER_SIZE as u32).to_le_bytes());
        // Application id 5 (as python-can), version 0.0.0; BLF format 2.6.8.1.
        h.extend_from_slice(&[5, 0, 0, 0, 2, 6, 8, 1]);
        h.extend_from_slice(&self.file_size.to_le_bytes());
        h.extend_from_slice(&self.uncompressed.to_le_bytes());
        h.extend_from_slice(&self.objects.to_le_bytes());
        h.extend_from_slice(&0u32.to_le_bytes());
        let stop = self
            .start_ms
            .map(|s| s + ((self.offset_ns + self.last.as_nanos() as u64) / 1_000_000));
        for v in systemtime(self.start_ms).iter().chain(&systemtime(stop)) {
            h.extend_from_slice(&v.to_le_bytes());
        }
        h.resize(FILE_HEADER_SIZE, 0);
        let end = self.out.stream_position()?;
        self.out.seek(SeekFrom::Start(0))?;
        self.out.write_all(&h)?;
        if end > FILE_HEADER_SIZE as u64 {
            self.out.seek(SeekFrom::Start(end))?;
        }
        Ok(())
    }

    fn object(&mut self, kind: u32, time: Duration, body: &[u8]) -> io::Result<()> {
        let size = (BASE_HEADER + V1_HEADER + body.len()) as u32;
        self.buf.extend_from_slice(b"LOBJ");
        self.buf
            .extend_from_slice(&((BASE_HEADER + V1_HEADER) as u16).to_le_bytes());
        self.buf.extend_from_slice(&1u16.to_le_bytes());
        self.buf.extend_from_slice(&size.to_le_bytes());
        self.buf.extend_from_slice(&kind.to_le_bytes());
        self.buf.extend_from_slice(&TIME_ONE_NANS.to_le_bytes());
        self.buf.extend_from_slice(&[0; 4]);
        let ns = self.offset_ns + u64::try_from(time.as_nanos()).unwrap_or(u64::MAX);
        self.buf.extend_from_slice(&ns.to_le_bytes());
        self.buf.extend_from_slice(body);
        self.buf.resize(self.buf.len() + size as usize % 4, 0);
        self.objects += 1;
        self.last = self.last.max(time);
        if self.buf.len() >= MAX_CONTAINER {
            self.write_container()?;
        }
        Ok(())
    }

    /// Write one frame at `time` since the start.
    pub fn write(
        &mut self,
        time: Duration,
        frame: &CanFrame,
        direction: Option<Direction>,
    ) -> io::Result<()> {
        let mut body = [0u8; CAN_MSG_BODY];
        body[..2].copy_from_slice(&self.channel.to_le_bytes());
        let mut flags = 0;
        if frame.is_remote_frame() {
            flags |= REMOTE_FLAG;
        }
        if direction == Some(Direction::Tx) {
            flags |= DIR_TX;
        }
        body[2] = flags;
        body[3] = frame.dlc() as u8;
        let id = match frame.id() {
            Id::Standard(id) => u32::from(id.as_raw()),
            Id::Extended(id) => id.as_raw() | CAN_MSG_EXT,
        };
        body[4..8].copy_from_slice(&id.to_le_bytes());
        if !frame.is_remote_frame() {
            body[8..8 + frame.data().len()].copy_from_slice(frame.data());
        }
        self.object(CAN_MESSAGE, time, &body)
    }

    /// Write an error frame at `time` (`CAN_ERROR_EXT`, no details).
    pub fn write_error_frame(&mut self, time: Duration) -> io::Result<()> {
        let mut body = [0u8; CAN_ERROR_EXT_BODY];
        body[..2].copy_from_slice(&self.channel.to_le_bytes());
        self.object(CAN_ERROR_EXT, time, &body)
    }

    fn write_container(&mut self) -> io::Result<()> {
        if self.buf.is_empty() {
            return Ok(());
        }
        let take = self.buf.len().min(MAX_CONTAINER);
        let mut z = ZlibEncoder::new(Vec::with_capacity(take / 2), Compression::default());
        z.write_all(&self.buf[..take])?;
        let data = z.finish()?;
        let size = (BASE_HEADER + CONTAINER_HEADER + data.len()) as u32;
        let mut h = [0u8; BASE_HEADER + CONTAINER_HEADER];
        h[..4].copy_from_slice(b"LOBJ");
        h[4..6].copy_from_slice(&(BASE_HEADER as u16).to_le_bytes());
        h[6..8].copy_from_slice(&1u16.to_le_bytes());
        h[8..12].copy_from_slice(&size.to_le_bytes());
        h[12..16].copy_from_slice(&LOG_CONTAINER.to_le_bytes());
        h[16..18].copy_from_slice(&ZLIB_DEFLATE.to_le_bytes());
        h[24..28].copy_from_slice(&(take as u32).to_le_bytes());
        self.out.write_all(&h)?;
        self.out.write_all(&data)?;
        self.out.write_all(&[0; 3][..size as usize % 4])?;
        self.file_size += u64::from(size) + u64::from(size % 4);
        self.uncompressed += (BASE_HEADER + CONTAINER_HEADER + take) as u64;
        self.buf.drain(..take);
        Ok(())
    }

    /// Write the buffered objects as a container, rewrite the header's
    /// counts and flush the inner writer: a log cut off after this reads
    /// back up to here.
    pub fn flush(&mut self) -> io::Result<()> {
        while !self.buf.is_empty() {
            self.write_container()?;
        }
        self.write_header()?;
        self.out.flush()
    }

    /// [`flush`](Self::flush) and return the inner writer.
    pub fn finish(mut self) -> io::Result<W> {
        self.flush()?;
        Ok(self.out)
    }
}

/// Reads the classic CAN frames of a BLF log, one [`Entry`] per frame
/// object with its [`Offset`]; `iface` is the channel number.
pub struct BlfReader<R: Read> {
    input: R,
    /// File offset of the next top-level object.
    pos: u64,
    /// Offset of the container the pending data started in.
    container: u64,
    /// Uncompressed data not yet parsed, and the offset of its start in
    /// the container's uncompressed data.
    pending: Vec<u8>,
    at: usize,
    inner_base: u64,
    start_ns: u64,
    done: bool,
    skipped: u64,
    /// The header's object count.
    declared_objects: u32,
    objects: u64,
}

impl<R: Read> BlfReader<R> {
    /// Read the file header (errors here: not BLF, truncated).
    pub fn new(mut input: R) -> Result<Self, BlfError> {
        let at0 = |kind| BlfError {
            offset: Offset {
                file: 0,
                inner: None,
            },
            kind,
        };
        let mut h = [0u8; FILE_HEADER_SIZE];
        let n = read_full(&mut input, &mut h).map_err(|e| at0(ErrorKind::Io(e)))?;
        if n >= 4 && &h[..4] != b"LOGG" {
            return Err(at0(ErrorKind::NotBlf([h[0], h[1], h[2], h[3]])));
        }
        if n < FILE_HEADER_SIZE {
            return Err(at0(ErrorKind::Truncated {
                what: "the file header",
                need: FILE_HEADER_SIZE as u64,
                have: n as u64,
            }));
        }
        let header_size = u32_at(&h, 4);
        if header_size < 72 {
            return Err(at0(ErrorKind::HeaderSize(header_size)));
        }
        if header_size as usize > FILE_HEADER_SIZE {
            let extra = u64::from(header_size) - FILE_HEADER_SIZE as u64;
            let got = io::copy(&mut (&mut input).take(extra), &mut io::sink())
                .map_err(|e| at0(ErrorKind::Io(e)))?;
            if got < extra {
                return Err(at0(ErrorKind::Truncated {
                    what: "the file header",
                    need: u64::from(header_size),
                    have: FILE_HEADER_SIZE as u64 + got,
                }));
            }
        }
        let mut st = [0u16; 8];
        for (i, v) in st.iter_mut().enumerate() {
            *v = u16_at(&h, 40 + 2 * i);
        }
        let start_ns = unix_ms(&st).map_or(0, |ms| ms * 1_000_000);
        Ok(BlfReader {
            input,
            pos: u64::from(header_size.max(FILE_HEADER_SIZE as u32)),
            container: 0,
            pending: Vec::new(),
            at: 0,
            inner_base: 0,
            start_ns,
            done: false,
            skipped: 0,
            declared_objects: u32_at(&h, 32),
            objects: 0,
        })
    }

    /// Objects that are not CAN frames (markers, statistics, other
    /// buses), skipped so far.
    #[must_use]
    pub fn skipped(&self) -> u64 {
        self.skipped
    }

    /// Objects read so far (frames and skipped), and the count the file
    /// header declares (0 in a file whose writer was cut off).
    #[must_use]
    pub fn object_counts(&self) -> (u64, u32) {
        (self.objects, self.declared_objects)
    }

    fn err(&self, inner: Option<u64>, kind: ErrorKind) -> BlfError {
        BlfError {
            offset: Offset {
                file: self.container,
                inner,
            },
            kind,
        }
    }

    /// Read the next top-level object into `pending`; `false` at the end.
    fn next_top(&mut self) -> Result<bool, BlfError> {
        let mut base = [0u8; BASE_HEADER];
        let here = self.pos;
        let at = |kind| BlfError {
            offset: Offset {
                file: here,
                inner: None,
            },
            kind,
        };
        let n = read_full(&mut self.input, &mut base).map_err(|e| at(ErrorKind::Io(e)))?;
        if n == 0 {
            return Ok(false);
        }
        if n < BASE_HEADER {
            return Err(at(ErrorKind::Truncated {
                what: "an object header",
                need: BASE_HEADER as u64,
                have: n as u64,
            }));
        }
        if &base[..4] != b"LOBJ" {
            return Err(at(ErrorKind::Signature([
                base[0], base[1], base[2], base[3],
            ])));
        }
        let size = u32_at(&base, 8);
        let kind = u32_at(&base, 12);
        let min = if kind == LOG_CONTAINER {
            BASE_HEADER + CONTAINER_HEADER
        } else {
            BASE_HEADER
        };
        if (size as usize) < min {
            return Err(at(ErrorKind::ObjectSize {
                object_type: kind,
                size,
            }));
        }
        // Read through `take`, not into a buffer of the declared size: a
        // corrupt size must not allocate gigabytes before the file ends.
        let want = u64::from(size) - BASE_HEADER as u64;
        let mut body = Vec::new();
        let got = (&mut self.input)
            .take(want)
            .read_to_end(&mut body)
            .map_err(|e| at(ErrorKind::Io(e)))?;
        if (got as u64) < want {
            return Err(at(ErrorKind::Truncated {
                what: if kind == LOG_CONTAINER {
                    "a log container"
                } else {
                    "an object"
                },
                need: u64::from(size),
                have: (BASE_HEADER + got) as u64,
            }));
        }
        // Padding; a file may end without it.
        let pad = size as usize % 4;
        let mut p = [0u8; 3];
        let padded = read_full(&mut self.input, &mut p[..pad]).map_err(|e| at(ErrorKind::Io(e)))?;
        self.pos += u64::from(size) + padded as u64;
        if self.at >= self.pending.len() {
            self.pending.clear();
            self.at = 0;
            self.container = here;
            self.inner_base = 0;
        } else if self.at > 0 {
            self.inner_base += self.at as u64;
            self.pending.drain(..self.at);
            self.at = 0;
        }
        if kind != LOG_CONTAINER {
            // A top-level object outside any container.
            self.pending.extend_from_slice(&base);
            self.pending.extend_from_slice(&body);
            self.pending.resize(self.pending.len() + pad, 0);
            return Ok(true);
        }
        let method = u16_at(&body, 0);
        let declared = u32_at(&body, 8);
        if declared as usize > MAX_UNCOMPRESSED {
            return Err(at(ErrorKind::UncompressedSize { declared, found: 0 }));
        }
        let data = &body[CONTAINER_HEADER..];
        let before = self.pending.len();
        match method {
            NO_COMPRESSION => self.pending.extend_from_slice(data),
            ZLIB_DEFLATE => {
                let mut z = ZlibDecoder::new(data).take(u64::from(declared) + 1);
                z.read_to_end(&mut self.pending)
                    .map_err(|e| at(ErrorKind::Zlib(e)))?;
            }
            m => return Err(at(ErrorKind::Compression(m))),
        }
        let found = self.pending.len() - before;
        if found != declared as usize {
            return Err(at(ErrorKind::UncompressedSize { declared, found }));
        }
        Ok(true)
    }

    /// Parse the object at `self.at` in `pending`: `None` if it is not
    /// complete yet.
    fn parse_object(&mut self) -> Option<Result<Option<(Offset, Entry)>, BlfError>> {
        let b = &self.pending[self.at..];
        let inner = Some(self.inner_base + self.at as u64);
        if b.len() < BASE_HEADER {
            return None;
        }
        if &b[..4] != b"LOBJ" {
            return Some(Err(
                self.err(inner, ErrorKind::Signature([b[0], b[1], b[2], b[3]]))
            ));
        }
        let header_size = usize::from(u16_at(b, 4));
        let version = u16_at(b, 6);
        let size = u32_at(b, 8) as usize;
        let kind = u32_at(b, 12);
        let bad_size = ErrorKind::ObjectSize {
            object_type: kind,
            size: size as u32,
        };
        let ext = match version {
            1 => V1_HEADER,
            2 => V2_HEADER,
            v => return Some(Err(self.err(inner, ErrorKind::HeaderVersion(v)))),
        };
        if size < BASE_HEADER + ext || header_size > size {
            return Some(Err(self.err(inner, bad_size)));
        }
        if b.len() < size {
            return None;
        }
        let padded = (size + size % 4).min(b.len());
        let flags = u32_at(b, BASE_HEADER);
        // The timestamp follows the flags and two 16-bit fields in v1, and
        // the flags, status, reserved byte and version in v2: offset 8 in both.
        let stamp = u64_at(b, BASE_HEADER + 8);
        let body_at = header_size.max(BASE_HEADER + ext);
        let body = &b[body_at..size];
        let result = (|| {
            let ns = match flags {
                TIME_TEN_MICS => stamp.checked_mul(10_000),
                TIME_ONE_NANS => Some(stamp),
                u => return Err(ErrorKind::TimeUnit(u)),
            }
            .and_then(|ns| ns.checked_add(self.start_ns))
            .ok_or(ErrorKind::TimeRange)?;
            let time = Duration::from_nanos(ns);
            let (channel, payload, direction) = match kind {
                CAN_MESSAGE | CAN_MESSAGE2 => {
                    if body.len() < CAN_MSG_BODY {
                        return Err(bad_size);
                    }
                    let dlc = body[3];
                    if dlc > 8 {
                        return Err(ErrorKind::Dlc(dlc));
                    }
                    let raw = u32_at(body, 4);
                    let id = if raw & CAN_MSG_EXT != 0 {
                        ExtendedId::new(raw & !CAN_MSG_EXT).map(Id::Extended)
                    } else {
                        u16::try_from(raw)
                            .ok()
                            .and_then(StandardId::new)
                            .map(Id::Standard)
                    }
                    .ok_or(ErrorKind::Id(raw))?;
                    let f = if body[2] & REMOTE_FLAG != 0 {
                        CanFrame::new_remote(id, usize::from(dlc))
                    } else {
                        CanFrame::new(id, &body[8..8 + usize::from(dlc)])
                    }
                    .ok_or(ErrorKind::Dlc(dlc))?;
                    let dir = if body[2] & DIR_TX != 0 {
                        Direction::Tx
                    } else {
                        Direction::Rx
                    };
                    (u16_at(body, 0), Payload::Frame(f), dir)
                }
                CAN_ERROR_EXT => {
                    if body.len() < CAN_ERROR_EXT_BODY {
                        return Err(bad_size);
                    }
                    let len = body[9].min(8);
                    let mut data = [0u8; 8];
                    data[..usize::from(len)].copy_from_slice(&body[24..24 + usize::from(len)]);
                    (
                        u16_at(body, 0),
                        // A bus error (SocketCAN's CAN_ERR_BUSERROR), as
                        // python-can maps Vector's error frames.
                        Payload::ErrorFrame {
                            class: CAN_ERR_BUSERROR,
                            data,
                            len,
                        },
                        Direction::Rx,
                    )
                }
                CAN_FD_MESSAGE | CAN_FD_MESSAGE_64 => return Err(ErrorKind::CanFd),
                _ => return Ok(None),
            };
            Ok(Some(Entry {
                time,
                iface: channel.to_string(),
                payload,
                direction: Some(direction),
            }))
        })();
        self.at += padded;
        self.objects += 1;
        Some(match result {
            Ok(Some(e)) => Ok(Some((
                Offset {
                    file: self.container,
                    inner,
                },
                e,
            ))),
            Ok(None) => {
                self.skipped += 1;
                Ok(None)
            }
            Err(kind) => Err(self.err(inner, kind)),
        })
    }
}

impl<R: Read> Iterator for BlfReader<R> {
    type Item = Result<(Offset, Entry), BlfError>;

    fn next(&mut self) -> Option<Self::Item> {
        while !self.done {
            match self.parse_object() {
                Some(Ok(Some(e))) => return Some(Ok(e)),
                Some(Ok(None)) => continue,
                Some(Err(e)) => {
                    self.done = true;
                    return Some(Err(e));
                }
                None => {}
            }
            match self.next_top() {
                Ok(true) => continue,
                Ok(false) => {
                    self.done = true;
                    let left = self.pending.len() - self.at;
                    if left > 0 {
                        let need = if left >= BASE_HEADER {
                            u64::from(u32_at(&self.pending[self.at..], 8))
                        } else {
                            BASE_HEADER as u64
                        };
                        return Some(Err(self.err(
                            Some(self.inner_base + self.at as u64),
                            ErrorKind::Truncated {
                                what: "the last object",
                                need,
                                have: left as u64,
                            },
                        )));
                    }
                }
                Err(e) => {
                    self.done = true;
                    return Some(Err(e));
                }
            }
        }
        None
    }
}

/// Read until `buf` is full or the input ends; the bytes read.
fn read_full(input: &mut impl Read, buf: &mut [u8]) -> io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match input.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    fn frames() -> Vec<CanFrame> {
        let mut v = Vec::new();
        for i in 0..20_000u32 {
            let b = i.to_le_bytes();
            v.push(CanFrame::standard((i % 0x800) as u16, &b[..(i % 5) as usize]).unwrap());
        }
        v.push(
            CanFrame::new_remote(Id::Extended(ExtendedId::new(0x1FFF_FFFF).unwrap()), 8).unwrap(),
        );
        v
    }

    fn write(frames: &[CanFrame], start: Option<SystemTime>) -> Vec<u8> {
        let mut w = BlfWriter::new(Cursor::new(Vec::new()), 2, start).unwrap();
        for (i, f) in frames.iter().enumerate() {
            let dir = if i % 2 == 0 {
                Direction::Rx
            } else {
                Direction::Tx
            };
            w.write(Duration::from_nanos(123_457 * i as u64), f, Some(dir))
                .unwrap();
        }
        w.finish().unwrap().into_inner()
    }

    #[test]
    fn round_trip_over_several_containers() {
        let fs = frames();
        let origin = SystemTime::UNIX_EPOCH + Duration::new(1_798_068_472, 123_456_789);
        let bytes = write(&fs, Some(origin));
        let back: Vec<_> = BlfReader::new(&bytes[..])
            .unwrap()
            .map(|r| r.unwrap().1)
            .collect();
        assert_eq!(back.len(), fs.len());
        let t0 = origin.duration_since(SystemTime::UNIX_EPOCH).unwrap();
        for (i, (f, e)) in fs.iter().zip(&back).enumerate() {
            assert_eq!(e.frame(), Some(f), "frame {i}");
            assert_eq!(e.time, t0 + Duration::from_nanos(123_457 * i as u64));
            assert_eq!(e.iface, "2");
        }
        // The counts in the header.
        assert_eq!(u32_at(&bytes, 32) as usize, fs.len());
        assert_eq!(u64_at(&bytes, 16), bytes.len() as u64);
    }

    #[test]
    fn truncation_and_corruption_are_errors_with_offsets() {
        let fs = frames();
        let bytes = write(&fs, None);
        // Cut inside the first container.
        let cut = &bytes[..FILE_HEADER_SIZE + 100];
        let errs: Vec<_> = BlfReader::new(cut)
            .unwrap()
            .filter_map(Result::err)
            .collect();
        assert_eq!(errs.len(), 1);
        assert_eq!(errs[0].offset.file, FILE_HEADER_SIZE as u64);
        assert!(
            errs[0].to_string().contains("truncated: a log container"),
            "{}",
            errs[0]
        );
        // A corrupt signature.
        let mut bad = bytes.clone();
        bad[FILE_HEADER_SIZE] = b'X';
        let e = BlfReader::new(&bad[..])
            .unwrap()
            .find_map(Result::err)
            .unwrap();
        assert_eq!(
            e.to_string(),
            "byte offset 144: object signature [58, 4F, 42, 4A] is not `LOBJ`"
        );
        // Corrupt zlib data.
        let mut bad = bytes.clone();
        for b in &mut bad[FILE_HEADER_SIZE + 40..FILE_HEADER_SIZE + 60] {
            *b ^= 0x5A;
        }
        let e = BlfReader::new(&bad[..])
            .unwrap()
            .find_map(Result::err)
            .unwrap();
        assert!(e.to_string().starts_with("byte offset 144: "), "{e}");
        // Not BLF at all.
        let e = BlfReader::new(&b"(1.0) can0 123#00\n"[..]).err().unwrap();
        assert!(e.to_string().contains("not a Vector BLF file"), "{e}");
    }

    #[test]
    fn damaged_files_never_panic() {
        // Every byte of a small file flipped in turn, and every cut: an
        // error or frames, never a panic or a runaway allocation.
        let bytes = write(&frames()[..40], None);
        for i in 0..bytes.len() {
            for x in [0x01u8, 0x80, 0xFF] {
                let mut b = bytes.clone();
                b[i] ^= x;
                if let Ok(r) = BlfReader::new(&b[..]) {
                    for _ in r.take(100) {}
                }
            }
            if let Ok(r) = BlfReader::new(&bytes[..i]) {
                assert!(
                    i < FILE_HEADER_SIZE + 32
                        || r.take(100).any(|e| e.is_err())
                        || i == bytes.len()
                );
            }
        }
    }

    #[test]
    fn uncompressed_containers_and_v2_headers_read() {
        // One container, no compression, one v2 CAN_MESSAGE2 object in
        // 10 µs units and one unknown object (skipped).
        let mut obj = Vec::new();
        obj.extend_from_slice(b"LOBJ");
        obj.extend_from_slice(&40u16.to_le_bytes());
        obj.extend_from_slice(&2u16.to_le_bytes());
        obj.extend_from_slice(&(40u32 + 24).to_le_bytes());
        obj.extend_from_slice(&CAN_MESSAGE2.to_le_bytes());
        obj.extend_from_slice(&TIME_TEN_MICS.to_le_bytes());
        obj.extend_from_slice(&[0; 4]);
        obj.extend_from_slice(&7u64.to_le_bytes());
        obj.extend_from_slice(&[0; 8]);
        obj.extend_from_slice(&[1, 0, 0, 2, 0x11, 0x02, 0, 0, 0xAB, 0xCD, 0, 0, 0, 0, 0, 0]);
        obj.extend_from_slice(&[0; 8]);
        let mut other = obj.clone();
        other[12..16].copy_from_slice(&96u32.to_le_bytes());
        obj.extend_from_slice(&other);
        let mut file = vec![0u8; FILE_HEADER_SIZE];
        file[..4].copy_from_slice(b"LOGG");
        file[4..8].copy_from_slice(&144u32.to_le_bytes());
        file.extend_from_slice(b"LOBJ");
        file.extend_from_slice(&16u16.to_le_bytes());
        file.extend_from_slice(&1u16.to_le_bytes());
        file.extend_from_slice(&((32 + obj.len()) as u32).to_le_bytes());
        file.extend_from_slice(&LOG_CONTAINER.to_le_bytes());
        file.extend_from_slice(&[0; 8]);
        file.extend_from_slice(&(obj.len() as u32).to_le_bytes());
        file.extend_from_slice(&[0; 4]);
        file.extend_from_slice(&obj);
        let mut r = BlfReader::new(&file[..]).unwrap();
        let (at, e) = r.next().unwrap().unwrap();
        assert_eq!(
            at,
            Offset {
                file: 144,
                inner: Some(0)
            }
        );
        assert_eq!(e.time, Duration::from_micros(70));
        let f = e.frame().unwrap();
        assert_eq!((f.raw_id(), f.data()), (0x211, &[0xAB, 0xCD][..]));
        assert!(r.next().is_none());
        assert_eq!(r.skipped(), 1);
    }
}
