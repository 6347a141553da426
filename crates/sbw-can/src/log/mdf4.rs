//! ASAM MDF 4 measurement files (`.mf4`, as dSPACE ControlDesk, Vector
//! CANape and `asammdf` write them): a minimal writer and reader of
//! sorted, uncompressed data groups of numeric channels, and a reader of
//! CAN bus logging (frames, decoded elsewhere: [`crate::dbc`],
//! [`super::bus_signals`]); the logger's raw frames are written as CAN bus
//! logging too.
//!
//! Why not a crate: `mdf4-rs` 0.6.0 (the newest on crates.io, 2026-12;
//! it declares Rust 1.97) was evaluated against asammdf 8.8.28 on the
//! files sbw must handle, in a scratch build not kept in this repository:
//!
//! - **signals:** float64 groups with units and linear conversions read
//!   right (sbw's `simulate` log: 22 of 22 channels equal to asammdf's); its
//!   main read path refuses compressed (`DZ`) data and MDF 4.00, and a
//!   linear conversion it *writes* is dropped by asammdf (its `CC` block
//!   lacks the physical-range fields);
//! - **CAN bus logging:** the `CAN_DataFrame` structure's members are
//!   never exposed (the composition link is not followed), and its frame
//!   reader refuses asammdf's, python-can's and sbw's files ("No raw CAN
//!   channel groups found"); its CAN writer's layout is read as 0 messages
//!   by python-can, and frames written before a flush were lost;
//! - **crash safety:** records flushed but not finished read as none
//!   (length and cycle count are set at the end), and records of two
//!   groups written alternately (as the logger does) gave a corrupt file
//!   without an error;
//! - **damaged input:** 167–186 of 200 truncations of sbw's logs panicked
//!   (unchecked slicing), and lengths from the file drove allocations of up
//!   to 7·10¹⁸ bytes (an abort `catch_unwind` cannot stop).
//!
//! The subset sbw needs is small and fully specified by ASAM MDF 4.1, so
//! this module implements it; `asammdf` (pinned in
//! `scripts/requirements-test.txt`) and python-can are the references the
//! tests check both directions against.
//!
//! | block | what this module writes / reads |
//! |---|---|
//! | `ID` | `MDF     `, `4.10`, program `sbw` |
//! | `HD` | start time (ns since the epoch), first data group, file history |
//! | `FH` | one file-history entry naming sbw (MDF 4.1 requires one) |
//! | `DG` | one per signal [`Channel`] (topic); record id size 0 (sorted) |
//! | `CG` | one per data group, acquisition name = the topic, cycle count, record size |
//! | `CN` | the master `t` (type 2, time, s), then one per field, `topic.field`, float64 LE; unit from the field name |
//! | bus logging | the raw-frame channels [`FRAME_CHANNELS`] (`/can/rx`, `/can/tx`): two groups, `CAN_DataFrame` and `CAN_RemoteFrame`, flagged bus event with a CAN bus source (`SI`), `Dir` 0 received / 1 sent, asammdf 8.8's byte-aligned member layout (table below); `asammdf`'s `extract_bus_logging`, python-can's `MF4Reader` and CANape decode them with a DBC |
//! | `TX` / `MD` | names, units, comments (`MD` XML: the metadata as `<e name="key">` of the header comment) |
//! | `CC` | read: identity (0) and linear (1, `phys = a0 + a1·raw`); not written (the values are physical) |
//! | `DT` / `DL` | records: written as a chain of `DL` lists, one `DL` naming one `DT` per group per flush; read from a `DT` or a `DL` chain |
//!
//! Read as well: unsigned and signed integer channels (8, 16, 32, 64
//! bits, little-endian, byte-aligned) and float32, the invalidation bit
//! (an invalid sample is NaN). Refused with an error naming the file and
//! the channel or block: unsorted groups, compressed data (`DZ`, `HL`),
//! other conversions (tables, formulas), big-endian or bit-packed
//! channels, a truncated file, a link outside it.
//!
//! **CAN bus logging** (ASAM MDF 4.1 bus logging, as asammdf 8.8 — also
//! through python-can's `MF4Writer` — CANape and ControlDesk write it):
//! a channel group flagged *bus event* (CG flags bit 1) holds frames, not
//! signals. [`read_mdf4_with_frames`] returns them as [`BusFrame`]s in time
//! order, the same [`Entry`] the candump/ASC/BLF readers give
//! ([`super::canlog`]), so every frame path of `sbw replay` and
//! `sbw identify` takes them unchanged:
//!
//! | channel | read as |
//! |---|---|
//! | master (`t`) | time since the header's start time (the entry's time: start + t) |
//! | `CAN_DataFrame` / `CAN_RemoteFrame` / `CAN_ErrorFrame` | the group's frame type: the structure channel (data type 10, its members through the composition link), or flat members of that name |
//! | `.ID` | the id; bit 31 set or `.IDE` ≠ 0: a 29-bit id |
//! | `.DataLength`, else `.DLC` | the number of data bytes (a remote frame: `.DLC`) |
//! | `.DataBytes` | a fixed byte array in the record (asammdf: 8 or 64 bytes), or VLSD (64-bit offset into an `SD` block: 32-bit length, bytes) |
//! | `.BusChannel` | the entry's interface name (the number as text, as the Vector formats give it) |
//! | `.Dir` | 0 received, 1 transmitted (asammdf's convention) |
//! | `.EDL` | must be 0: CAN FD frames are refused |
//!
//! Refused with an error naming the file, the data group and the record:
//! a CAN FD frame (`EDL` set or more than 8 data bytes), an 11-bit id above
//! 0x7FF, `DataBytes` outside the record or its signal data, a time before
//! 1970 or not finite; and, as for signals, unsorted and compressed files.
//! Members are read with checked bit access (unsigned, little-endian, any
//! bit position, up to 64 bits); no length read from the file sizes an
//! allocation before it is checked against the bytes the file has.
//! [`read_mdf4_bytes`] skips bus-logging groups (they are not signals).
//!
//! **Crash safety.** The writer streams: [`Mdf4Log::create`] writes the
//! header and every channel group with no records, and each
//! [`Mdf4Log::flush`] (the logger thread's periodic one, or
//! [`AUTO_FLUSH_BYTES`] of pending records) appends the new records and
//! only then links them in and raises the cycle counts. The file on disk
//! is therefore a complete, finalised MDF4 file after every step: a run
//! killed at any moment loses at most the records since the last flush,
//! and needs no recovery (unlike the MCAP log, whose summary is written at
//! the end: `sbw log recover`). The cost is one `DL` and one `DT` block
//! header (80 bytes) per group per flush. The ASAM "unfinalised" scheme
//! (`UnFinMF `, records appended to an open `DT` with the lengths fixed up
//! by the reader) was not used: it leaves the repair to every reader, and
//! readers differ in which of its flags they honour.
//!
//! ```no_run
//! use sbw_can::log::{Channel, Log};
//! let channels = [Channel::new("/measurement", &["theta_mot", "m_tb"])];
//! let mut log = Log::create("run.mf4", &channels, &[("controller", "none".into())]).unwrap();
//! log.write(0.001, 0, &[0.01, 0.12]).unwrap();
//! log.finish().unwrap();
//! let back = sbw_can::log::read::read("run.mf4").unwrap();
//! assert_eq!(back.signal("/measurement", "m_tb").unwrap().1, &[0.12]);
//! ```

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

use super::candump::{Direction, Entry, Payload, CAN_ERR_BUSERROR};
use super::read::{Format, LogData, ReadError, Series};
use super::thread::FRAME_CHANNELS;
use super::{check_write, Channel, LogError, LogOptions};
use crate::CanFrame;
use embedded_can::Frame as _;

/// The SI unit sbw writes for a field, by its name.
#[must_use]
pub fn unit_of(field: &str) -> &'static str {
    if field == "t" {
        "s"
    } else if field.starts_with("theta") {
        "rad"
    } else if field.starts_with("omega") {
        "rad/s"
    } else if field.starts_with("m_") {
        "Nm"
    } else {
        ""
    }
}

// ----- writing -------------------------------------------------------------

/// Blocks assembled in memory before they are appended to the file at
/// byte offset `base`: 8-byte aligned, links are absolute file offsets.
struct Blocks {
    base: u64,
    buf: Vec<u8>,
}

impl Blocks {
    fn at(base: u64) -> Self {
        Blocks {
            base,
            buf: Vec::new(),
        }
    }

    /// Append a block; returns its file offset.
    fn block(&mut self, id: &[u8; 2], links: &[u64], data: &[u8]) -> u64 {
        let at = self.base + self.buf.len() as u64;
        let len = 24 + 8 * links.len() + data.len();
        self.buf.extend_from_slice(b"##");
        self.buf.extend_from_slice(id);
        self.buf.extend_from_slice(&[0; 4]);
        self.buf.extend_from_slice(&(len as u64).to_le_bytes());
        self.buf
            .extend_from_slice(&(links.len() as u64).to_le_bytes());
        for l in links {
            self.buf.extend_from_slice(&l.to_le_bytes());
        }
        self.buf.extend_from_slice(data);
        while !self.buf.len().is_multiple_of(8) {
            self.buf.push(0);
        }
        at
    }

    fn text(&mut self, id: &[u8; 2], s: &str) -> u64 {
        let mut d = s.as_bytes().to_vec();
        d.push(0);
        while !d.len().is_multiple_of(8) {
            d.push(0);
        }
        self.block(id, &[], &d)
    }

    /// Set link `link` of the block at file offset `at` (in this buffer).
    fn patch(&mut self, at: u64, link: usize, to: u64) {
        let i = (at - self.base) as usize + 24 + 8 * link;
        self.buf[i..i + 8].copy_from_slice(&to.to_le_bytes());
    }
}

/// The file offset of link `link` of the block at `at`.
fn link_offset(at: u64, link: usize) -> u64 {
    at + 24 + 8 * link as u64
}

/// The file offset of a CG block's `cg_cycle_count` (after its six links
/// and `cg_record_id`).
fn cycle_count_offset(cg: u64) -> u64 {
    cg + 24 + 8 * 6 + 8
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The header comment (`MD`) with the metadata as `<e name="key">`.
fn header_comment(metadata: &[(String, String)]) -> String {
    let mut comment = String::from("<HDcomment><TX>sbw log</TX><common_properties>");
    for (k, v) in metadata {
        comment.push_str(&format!(
            "<e name=\"{}\">{}</e>",
            xml_escape(k),
            xml_escape(v)
        ));
    }
    comment.push_str("</common_properties></HDcomment>");
    comment
}

/// How a log channel's records are stored.
#[derive(Clone, Copy)]
enum Route {
    /// In the signal group of this index.
    Signals(usize),
    /// A raw-frame channel ([`FRAME_CHANNELS`]): ASAM CAN bus logging, in
    /// the data-frame or the remote-frame group, with this `Dir`.
    Frames { dir: u8, data: usize, remote: usize },
}

/// `Dir` of a raw-frame channel of the logger (0 received, 1 sent, as
/// asammdf and python-can read it), `None` for a signal channel.
fn frame_direction(ch: &Channel) -> Option<u8> {
    if *ch == FRAME_CHANNELS[0] {
        Some(0)
    } else if *ch == FRAME_CHANNELS[1] {
        Some(1)
    } else {
        None
    }
}

/// The two bus-logging groups the writer makes (the reader's [`BusKind`]
/// without error frames, which the logger does not record).
#[derive(Clone, Copy, PartialEq)]
enum BusLayout {
    Data,
    Remote,
}

impl BusLayout {
    fn name(self) -> &'static str {
        match self {
            BusLayout::Data => "CAN_DataFrame",
            BusLayout::Remote => "CAN_RemoteFrame",
        }
    }

    /// The members after the master time (8 bytes): name, data type
    /// (0 unsigned, 10 byte array), byte offset, bits. asammdf 8.8's
    /// layout (byte-aligned, as from a numpy structured array).
    fn members(self) -> &'static [(&'static str, u8, u32, u32)] {
        match self {
            BusLayout::Data => &[
                ("BusChannel", 0, 8, 8),
                ("ID", 0, 9, 32),
                ("IDE", 0, 13, 8),
                ("DLC", 0, 14, 8),
                ("DataLength", 0, 15, 8),
                ("DataBytes", 10, 16, 64),
                ("Dir", 0, 24, 8),
            ],
            BusLayout::Remote => &[
                ("BusChannel", 0, 8, 8),
                ("ID", 0, 9, 32),
                ("IDE", 0, 13, 8),
                ("DLC", 0, 14, 8),
                ("DataLength", 0, 15, 8),
                ("Dir", 0, 16, 8),
            ],
        }
    }

    /// Bytes per record, the master time included.
    fn record(self) -> usize {
        match self {
            BusLayout::Data => 25,
            BusLayout::Remote => 17,
        }
    }
}

/// `cn_flags` bit 10: a bus event channel (ASAM MDF 4.1 bus logging).
const CN_BUS_EVENT: u32 = 0x400;
/// `cg_flags` bits 1 and 2: bus event, plain bus event.
const CG_BUS_EVENT: u16 = 0x6;

/// One fixed-length channel block (`kind` 0 fixed, 2 master; `dt` data
/// type; no unit).
fn channel_block(
    b: &mut Blocks,
    name: &str,
    kind: u8,
    dt: u8,
    byte: u32,
    bits: u32,
    flags: u32,
) -> u64 {
    let tx = b.text(b"TX", name);
    let mut d = Vec::with_capacity(72);
    d.push(kind);
    d.push(u8::from(kind == 2)); // sync: time for the master
    d.push(dt);
    d.push(0); // bit offset
    d.extend_from_slice(&byte.to_le_bytes());
    d.extend_from_slice(&bits.to_le_bytes());
    d.extend_from_slice(&flags.to_le_bytes());
    d.extend_from_slice(&0u32.to_le_bytes()); // inval bit
    d.extend_from_slice(&[0; 4]); // precision, reserved, attachments
    d.extend_from_slice(&[0; 48]); // ranges and limits (invalid)
    b.block(b"CN", &[0, 0, tx, 0, 0, 0, 0, 0], &d)
}

/// A bus-logging data group with no records: `DG`, `CG` flagged bus event
/// with a CAN bus source (`SI`: type bus, bus type CAN, as asammdf and
/// CANape look for it), the master `t` and the frame's structure channel
/// (data type 10) with its members through the composition link.
/// Returns the `DG` and the `CG`.
fn bus_group(b: &mut Blocks, kind: BusLayout) -> (u64, u64) {
    let dg = b.block(b"DG", &[0; 4], &[0; 8]);
    let record = kind.record() as u32;
    let mut cg_data = Vec::with_capacity(32);
    cg_data.extend_from_slice(&0u64.to_le_bytes()); // record id
    cg_data.extend_from_slice(&0u64.to_le_bytes()); // cycle count: patched
    cg_data.extend_from_slice(&CG_BUS_EVENT.to_le_bytes());
    cg_data.extend_from_slice(&u16::from(b'.').to_le_bytes());
    cg_data.extend_from_slice(&[0; 4]);
    cg_data.extend_from_slice(&record.to_le_bytes());
    cg_data.extend_from_slice(&0u32.to_le_bytes());
    let acq = b.text(b"TX", "CAN");
    let si_name = b.text(b"TX", "CAN");
    // si_type 2 (bus), si_bus_type 2 (CAN), flags 0, 5 reserved bytes.
    let si = b.block(b"SI", &[si_name, 0, 0], &[2, 2, 0, 0, 0, 0, 0, 0]);
    let cg = b.block(b"CG", &[0, 0, acq, si, 0, 0], &cg_data);
    b.patch(dg, 1, cg);
    let t = channel_block(b, "t", 2, 4, 0, 64, 0);
    b.patch(cg, 1, t);
    let top = channel_block(b, kind.name(), 0, 10, 8, 8 * (record - 8), CN_BUS_EVENT);
    b.patch(t, 0, top);
    let mut prev: Option<u64> = None;
    for (name, dt, byte, bits) in kind.members() {
        let c = channel_block(
            b,
            &format!("{}.{name}", kind.name()),
            0,
            *dt,
            *byte,
            *bits,
            CN_BUS_EVENT,
        );
        match prev {
            None => b.patch(top, 1, c),
            Some(p) => b.patch(p, 0, c),
        }
        prev = Some(c);
    }
    (dg, cg)
}

/// A raw-frame record's values (`id, extended, remote, dlc, b0..b7`).
struct FrameValues {
    id: u32,
    extended: bool,
    remote: bool,
    dlc: u8,
    data: [u8; 8],
}

impl FrameValues {
    fn parse(v: &[f64]) -> Result<Self, String> {
        let int = |x: f64, max: f64, what: &str| -> Result<u64, String> {
            if x.is_finite() && x >= 0.0 && x <= max && x.fract() == 0.0 {
                Ok(x as u64)
            } else {
                Err(format!("{what} {x} is not an integer in 0..={max}"))
            }
        };
        let extended = int(v[1], 1.0, "extended")? == 1;
        let id = int(
            v[0],
            if extended {
                0x1FFF_FFFF as f64
            } else {
                0x7FF as f64
            },
            "id",
        )? as u32;
        let remote = int(v[2], 1.0, "remote")? == 1;
        let dlc = int(v[3], 8.0, "dlc")? as u8;
        let mut data = [0u8; 8];
        for (i, (d, x)) in data.iter_mut().zip(&v[4..]).enumerate() {
            *d = int(*x, 255.0, &format!("byte {i}"))? as u8;
        }
        Ok(FrameValues {
            id,
            extended,
            remote,
            dlc,
            data,
        })
    }

    /// Append one record of `kind`'s layout. `ID` carries bit 31 for a
    /// 29-bit id (ASAM) besides `IDE`; a remote frame's `DataLength` is 0
    /// (no bytes on the bus), its `DLC` the requested length.
    fn encode(&self, t: f64, dir: u8, kind: BusLayout, out: &mut Vec<u8>) {
        out.extend_from_slice(&t.to_le_bytes());
        out.push(1); // BusChannel
        let id = self.id | if self.extended { 0x8000_0000 } else { 0 };
        out.extend_from_slice(&id.to_le_bytes());
        out.push(u8::from(self.extended));
        out.push(self.dlc);
        match kind {
            BusLayout::Data => {
                out.push(self.dlc);
                let mut d = [0u8; 8];
                d[..usize::from(self.dlc)].copy_from_slice(&self.data[..usize::from(self.dlc)]);
                out.extend_from_slice(&d);
            }
            BusLayout::Remote => out.push(0),
        }
        out.push(dir);
    }
}

/// Pending records beyond this many bytes are flushed from
/// [`Mdf4Log::write`] itself, so memory stays bounded on a run that is
/// never flushed (`sbw simulate`).
pub const AUTO_FLUSH_BYTES: usize = 8 << 20;

/// Where a channel group's blocks are in the file.
struct Group {
    dg: u64,
    cg: u64,
    /// Bytes per record.
    record: u64,
    /// The last `DL` of the group's chain (0: no data yet).
    last_dl: u64,
    /// Records in the file (the CG's cycle count).
    records: u64,
    /// Data bytes in the file (the next `DL`'s `dl_offset`).
    bytes: u64,
    /// Records since the last flush.
    pending: Vec<u8>,
}

/// An MDF4 log being written, streamed to the file at every
/// [`flush`](Self::flush) (module docs: a complete, finalised MDF4 file
/// after each one).
pub struct Mdf4Log {
    path: PathBuf,
    file: File,
    /// The file's length: where the next blocks go.
    end: u64,
    hd: u64,
    channels: Vec<Channel>,
    metadata: Vec<(String, String)>,
    groups: Vec<Group>,
    /// Where each log channel's records go.
    routes: Vec<Route>,
    pending_bytes: usize,
    last_t: f64,
    fsync: bool,
}

impl Mdf4Log {
    create_with_default_options!(
        /// Create the file and write its header, file history and channel
        /// groups (no records yet: a valid MDF4 file from here on).
        &Path
    );

    /// [`create`](Self::create) with options.
    pub fn create_with(
        path: &Path,
        channels: &[Channel],
        metadata: &[(&str, String)],
        options: LogOptions,
    ) -> Result<Self, LogError> {
        let io = LogError::io(path);
        let mut file = File::create(path).map_err(io)?;
        let metadata: Vec<(String, String)> = metadata
            .iter()
            .map(|(k, v)| ((*k).to_string(), v.clone()))
            .collect();
        let mut b = Blocks::at(0);
        // ID block (64 bytes). The identifier is the finalised `MDF     `:
        // after every flush the file is complete (no `UnFinMF ` flags to
        // resolve).
        b.buf.extend_from_slice(b"MDF     4.10    sbw     ");
        b.buf.extend_from_slice(&[0; 4]);
        b.buf.extend_from_slice(&410u16.to_le_bytes());
        b.buf.resize(64, 0);
        let start_ns = SystemTime::now()
            .duration_since(SystemTime::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos() as u64);
        let mut hd_data = Vec::with_capacity(32);
        hd_data.extend_from_slice(&start_ns.to_le_bytes());
        // tz/dst offsets 0, time flags 0 (UTC), class 0, flags 0.
        hd_data.extend_from_slice(&[0; 8]);
        hd_data.extend_from_slice(&[0; 16]);
        let hd = b.block(b"HD", &[0; 6], &hd_data);
        let md = b.text(b"MD", &header_comment(&metadata));
        b.patch(hd, 5, md);
        let fh_md = b.text(
            b"MD",
            &format!(
                "<FHcomment><TX>written by sbw</TX><tool_id>sbw</tool_id><tool_vendor>sbw developers</tool_vendor><tool_version>{}</tool_version></FHcomment>",
                env!("CARGO_PKG_VERSION")
            ),
        );
        let mut fh_data = start_ns.to_le_bytes().to_vec();
        fh_data.extend_from_slice(&[0; 8]);
        let fh = b.block(b"FH", &[0, fh_md], &fh_data);
        b.patch(hd, 1, fh);
        let mut groups = Vec::with_capacity(channels.len() + 2);
        let mut routes = Vec::with_capacity(channels.len());
        let mut prev_dg: Option<u64> = None;
        // The raw-frame channels share two bus-logging groups (data and
        // remote frames, `Dir` telling received from sent), made once.
        let mut bus: Option<(usize, usize)> = None;
        for ch in channels {
            if let Some(dir) = frame_direction(ch) {
                let (data, remote) = match bus {
                    Some(g) => g,
                    None => {
                        let mut pair = [0usize; 2];
                        for (k, kind) in
                            [BusLayout::Data, BusLayout::Remote].into_iter().enumerate()
                        {
                            let (dg, cg) = bus_group(&mut b, kind);
                            match prev_dg {
                                None => b.patch(hd, 0, dg),
                                Some(p) => b.patch(p, 0, dg),
                            }
                            prev_dg = Some(dg);
                            pair[k] = groups.len();
                            groups.push(Group {
                                dg,
                                cg,
                                record: kind.record() as u64,
                                last_dl: 0,
                                records: 0,
                                bytes: 0,
                                pending: Vec::new(),
                            });
                        }
                        bus = Some((pair[0], pair[1]));
                        (pair[0], pair[1])
                    }
                };
                routes.push(Route::Frames { dir, data, remote });
                continue;
            }
            let dg = b.block(b"DG", &[0; 4], &[0; 8]);
            match prev_dg {
                None => b.patch(hd, 0, dg),
                Some(p) => b.patch(p, 0, dg),
            }
            prev_dg = Some(dg);
            let record = 8 * (1 + ch.fields.len()) as u32;
            let mut cg_data = Vec::with_capacity(32);
            cg_data.extend_from_slice(&0u64.to_le_bytes()); // record id
            cg_data.extend_from_slice(&0u64.to_le_bytes()); // cycle count: patched
            cg_data.extend_from_slice(&0u16.to_le_bytes());
            cg_data.extend_from_slice(&u16::from(b'.').to_le_bytes());
            cg_data.extend_from_slice(&[0; 4]);
            cg_data.extend_from_slice(&record.to_le_bytes());
            cg_data.extend_from_slice(&0u32.to_le_bytes());
            let acq = b.text(b"TX", ch.topic);
            let cg = b.block(b"CG", &[0, 0, acq, 0, 0, 0], &cg_data);
            b.patch(dg, 1, cg);
            let topic = ch.topic.trim_start_matches('/');
            let names: Vec<String> = std::iter::once("t".to_string())
                .chain(ch.fields.iter().map(|f| format!("{topic}.{f}")))
                .collect();
            let mut prev_cn: Option<u64> = None;
            for (i, name) in names.iter().enumerate() {
                let field = if i == 0 { "t" } else { ch.fields[i - 1] };
                let tx = b.text(b"TX", name);
                let unit = match unit_of(field) {
                    "" => 0,
                    u => b.text(b"TX", u),
                };
                let mut d = Vec::with_capacity(72);
                d.push(if i == 0 { 2 } else { 0 }); // master / fixed-length
                d.push(if i == 0 { 1 } else { 0 }); // sync: time
                d.push(4); // float LE
                d.push(0); // bit offset
                d.extend_from_slice(&(8 * i as u32).to_le_bytes());
                d.extend_from_slice(&64u32.to_le_bytes());
                d.extend_from_slice(&0u32.to_le_bytes()); // flags
                d.extend_from_slice(&0u32.to_le_bytes()); // inval bit
                d.extend_from_slice(&[0; 4]); // precision, reserved, attachments
                d.extend_from_slice(&[0; 48]); // ranges and limits (invalid)
                let cn = b.block(b"CN", &[0, 0, tx, 0, 0, 0, unit, 0], &d);
                match prev_cn {
                    None => b.patch(cg, 1, cn),
                    Some(p) => b.patch(p, 0, cn),
                }
                prev_cn = Some(cn);
            }
            routes.push(Route::Signals(groups.len()));
            groups.push(Group {
                dg,
                cg,
                record: u64::from(record),
                last_dl: 0,
                records: 0,
                bytes: 0,
                pending: Vec::new(),
            });
        }
        file.write_all(&b.buf).map_err(io)?;
        let mut log = Mdf4Log {
            path: path.to_path_buf(),
            file,
            end: b.buf.len() as u64,
            hd,
            channels: channels.to_vec(),
            metadata,
            groups,
            routes,
            pending_bytes: 0,
            last_t: 0.0,
            fsync: options.fsync,
        };
        log.sync()?;
        Ok(log)
    }

    /// Record `values` of channel `channel` at time `t` seconds (kept in
    /// memory until the next flush, or written now past
    /// [`AUTO_FLUSH_BYTES`]).
    pub fn write(&mut self, t: f64, channel: usize, values: &[f64]) -> Result<(), LogError> {
        let ch = check_write(&self.channels, self.last_t, t, channel, values)?;
        let added = match self.routes[channel] {
            Route::Signals(gi) => {
                let r = &mut self.groups[gi].pending;
                r.extend_from_slice(&t.to_le_bytes());
                for v in values {
                    r.extend_from_slice(&v.to_le_bytes());
                }
                8 * (1 + values.len())
            }
            Route::Frames { dir, data, remote } => {
                let f = FrameValues::parse(values).map_err(|reason| LogError::BadFrame {
                    topic: ch.topic,
                    reason,
                })?;
                let kind = if f.remote {
                    BusLayout::Remote
                } else {
                    BusLayout::Data
                };
                let gi = if f.remote { remote } else { data };
                f.encode(t, dir, kind, &mut self.groups[gi].pending);
                kind.record()
            }
        };
        self.last_t = t;
        self.pending_bytes += added;
        if self.pending_bytes > AUTO_FLUSH_BYTES {
            self.flush()?;
        }
        Ok(())
    }

    /// Add metadata: a new header comment with all of it is appended and
    /// the header's link moved to it (the old comment stays, unlinked).
    pub fn write_metadata(
        &mut self,
        _name: &str,
        pairs: &[(String, String)],
    ) -> Result<(), LogError> {
        self.metadata.extend(pairs.iter().cloned());
        let mut b = Blocks::at(self.end);
        let md = b.text(b"MD", &header_comment(&self.metadata));
        self.append(&b.buf)?;
        self.put_u64(link_offset(self.hd, 5), md)?;
        self.sync()
    }

    /// Write the records since the last flush: per channel group, one `DT`
    /// with them and one `DL` naming it are appended, then the previous
    /// `DL`'s next link (or the `DG`'s data link) is set to the new `DL`,
    /// then the `CG`'s cycle count. A crash at any point leaves a complete
    /// file: blocks appended but not yet linked are ignored by readers, and
    /// a cycle count that lags its data reads as fewer records.
    pub fn flush(&mut self) -> Result<(), LogError> {
        if self.pending_bytes == 0 {
            return Ok(());
        }
        for gi in 0..self.groups.len() {
            let g = &self.groups[gi];
            if g.pending.is_empty() {
                continue;
            }
            let record = g.record;
            let added = g.pending.len() as u64;
            let mut b = Blocks::at(self.end);
            let dt = b.block(b"DT", &[], &g.pending);
            // dl_flags 0 (offsets listed), 3 reserved bytes, dl_count 1,
            // dl_offset: where this DT's data starts in the group's records.
            let mut dl_data = vec![0u8; 4];
            dl_data.extend_from_slice(&1u32.to_le_bytes());
            dl_data.extend_from_slice(&g.bytes.to_le_bytes());
            let dl = b.block(b"DL", &[0, dt], &dl_data);
            let (link, count_at) = (
                if g.last_dl == 0 {
                    link_offset(g.dg, 2)
                } else {
                    link_offset(g.last_dl, 0)
                },
                cycle_count_offset(g.cg),
            );
            self.append(&b.buf)?;
            self.put_u64(link, dl)?;
            let g = &mut self.groups[gi];
            g.records += added / record;
            g.bytes += added;
            g.last_dl = dl;
            g.pending.clear();
            let records = g.records;
            self.put_u64(count_at, records)?;
        }
        self.pending_bytes = 0;
        self.sync()
    }

    /// Flush what is left.
    pub fn finish(mut self) -> Result<(), LogError> {
        self.flush()?;
        if self.fsync {
            // `flush` synced only if it wrote; the header may be newer.
            self.file.sync_all().map_err(LogError::io(&self.path))?;
        }
        Ok(())
    }

    fn append(&mut self, bytes: &[u8]) -> Result<(), LogError> {
        let io = LogError::io(&self.path);
        self.file.seek(SeekFrom::Start(self.end)).map_err(io)?;
        self.file.write_all(bytes).map_err(io)?;
        self.end += bytes.len() as u64;
        Ok(())
    }

    fn put_u64(&mut self, at: u64, v: u64) -> Result<(), LogError> {
        let io = LogError::io(&self.path);
        self.file.seek(SeekFrom::Start(at)).map_err(io)?;
        self.file.write_all(&v.to_le_bytes()).map_err(io)
    }

    fn sync(&mut self) -> Result<(), LogError> {
        if self.fsync {
            self.file.sync_data().map_err(LogError::io(&self.path))?;
        }
        Ok(())
    }
}

// ----- reading -------------------------------------------------------------

/// The bytes of a file with checked block access.
struct Reader<'a> {
    path: &'a Path,
    b: &'a [u8],
}

struct Block<'a> {
    id: [u8; 2],
    links: Vec<u64>,
    data: &'a [u8],
}

impl<'a> Reader<'a> {
    fn err(&self, message: String) -> ReadError {
        ReadError::Mdf4 {
            path: self.path.to_path_buf(),
            message,
        }
    }

    fn block(&self, at: u64, what: &str) -> Result<Block<'a>, ReadError> {
        let i = at as usize;
        if at < 64 || i.checked_add(24).is_none_or(|e| e > self.b.len()) {
            return Err(self.err(format!(
                "{what} at byte offset {at}: outside the file ({} bytes; truncated?)",
                self.b.len()
            )));
        }
        let h = &self.b[i..i + 24];
        if &h[..2] != b"##" {
            return Err(self.err(format!(
                "{what} at byte offset {at}: no block there (found {:02X?})",
                &h[..4]
            )));
        }
        let len = u64::from_le_bytes(h[8..16].try_into().unwrap_or_default());
        let n = u64::from_le_bytes(h[16..24].try_into().unwrap_or_default());
        let end = at.checked_add(len);
        let min = n.checked_mul(8).and_then(|l| l.checked_add(24));
        if end.is_none_or(|e| e > self.b.len() as u64) || min.is_none_or(|m| len < m) {
            return Err(self.err(format!(
                "{what} ##{} at byte offset {at}: declares {len} bytes, the file has {} after it \
                 (truncated?)",
                String::from_utf8_lossy(&h[2..4]),
                self.b.len() - i
            )));
        }
        let links = (0..n as usize)
            .map(|k| {
                let o = i + 24 + 8 * k;
                u64::from_le_bytes(self.b[o..o + 8].try_into().unwrap_or_default())
            })
            .collect();
        Ok(Block {
            id: [h[2], h[3]],
            links,
            data: &self.b[i + 24 + 8 * n as usize..i + len as usize],
        })
    }

    fn expect(&self, at: u64, id: &[u8; 2], what: &str) -> Result<Block<'a>, ReadError> {
        let blk = self.block(at, what)?;
        if &blk.id != id {
            return Err(self.err(format!(
                "{what} at byte offset {at}: expected ##{}, found ##{}",
                String::from_utf8_lossy(id),
                String::from_utf8_lossy(&blk.id)
            )));
        }
        Ok(blk)
    }

    /// The text of a TX block, or the XML of an MD block (0: none).
    fn text(&self, at: u64, what: &str) -> Result<Option<String>, ReadError> {
        if at == 0 {
            return Ok(None);
        }
        let blk = self.block(at, what)?;
        if &blk.id != b"TX" && &blk.id != b"MD" {
            return Err(self.err(format!(
                "{what} at byte offset {at}: not a ##TX or ##MD block"
            )));
        }
        let end = blk
            .data
            .iter()
            .position(|&c| c == 0)
            .unwrap_or(blk.data.len());
        let s = String::from_utf8_lossy(&blk.data[..end]).into_owned();
        if &blk.id == b"MD" {
            // A unit or name as MD: the text inside <TX>.
            if let Some(inner) = s.split("<TX>").nth(1).and_then(|r| r.split("</TX>").next()) {
                return Ok(Some(inner.to_string()));
            }
        }
        Ok(Some(s))
    }

    /// The records of a data group: a DT, or a DL list of DTs.
    fn data(&self, at: u64, what: &str) -> Result<Vec<u8>, ReadError> {
        self.data_of(at, b"DT", what)
    }

    /// A data block of kind `kind` (`DT`: records, `SD`: the signal data of
    /// a VLSD channel), or a `DL` list of them.
    fn data_of(&self, at: u64, kind: &[u8; 2], what: &str) -> Result<Vec<u8>, ReadError> {
        if at == 0 {
            return Ok(Vec::new());
        }
        let blk = self.block(at, what)?;
        match &blk.id {
            id if id == kind => Ok(blk.data.to_vec()),
            b"DL" => {
                let mut out = Vec::new();
                let mut next = Some(blk);
                let mut guard = 0;
                while let Some(dl) = next {
                    guard += 1;
                    if guard > 1_000_000 {
                        return Err(self.err(format!("{what}: a ##DL chain that loops")));
                    }
                    for &l in dl.links.iter().skip(1) {
                        if l != 0 {
                            out.extend_from_slice(self.expect(l, kind, what)?.data);
                        }
                    }
                    next = match dl.links.first() {
                        Some(&n) if n != 0 => Some(self.expect(n, b"DL", what)?),
                        _ => None,
                    };
                }
                Ok(out)
            }
            b"DZ" | b"HL" => Err(self.err(format!(
                "{what} at byte offset {at}: compressed data (##{}) is not supported: save the \
                 file uncompressed (asammdf: compression=0)",
                String::from_utf8_lossy(&blk.id)
            ))),
            other => Err(self.err(format!(
                "{what} at byte offset {at}: ##{} is not a ##{} data block",
                String::from_utf8_lossy(other),
                String::from_utf8_lossy(kind)
            ))),
        }
    }
}

fn f64_at(d: &[u8], i: usize) -> f64 {
    f64::from_le_bytes(d[i..i + 8].try_into().unwrap_or_default())
}
fn u32_at(d: &[u8], i: usize) -> u32 {
    u32::from_le_bytes(d[i..i + 4].try_into().unwrap_or_default())
}

/// `bits` bits (1..=64) of `rec` from byte `byte`, bit `bit` on,
/// little-endian (Intel); `None` when they are not all inside `rec`.
fn bits_at(rec: &[u8], byte: usize, bit: u8, bits: u32) -> Option<u64> {
    if bits == 0 || bits > 64 || bit > 7 {
        return None;
    }
    let n = (usize::from(bit) + bits as usize).div_ceil(8);
    let s = rec.get(byte..byte.checked_add(n)?)?;
    let v = s
        .iter()
        .enumerate()
        .fold(0u128, |v, (i, b)| v | u128::from(*b) << (8 * i));
    Some(((v >> bit) & ((1u128 << bits) - 1)) as u64)
}

/// One channel as found: name, unit, how to read a value from a record.
struct ChannelSpec {
    name: String,
    unit: Option<String>,
    master: bool,
    data_type: u8,
    byte_offset: usize,
    bytes: usize,
    /// `phys = a0 + a1 * raw`.
    linear: (f64, f64),
    inval_bit: Option<u32>,
}

impl ChannelSpec {
    fn value(&self, rec: &[u8], data_bytes: usize) -> f64 {
        if let Some(bit) = self.inval_bit {
            let byte = data_bytes + bit as usize / 8;
            if rec.get(byte).is_some_and(|b| b >> (bit % 8) & 1 == 1) {
                return f64::NAN;
            }
        }
        let r = &rec[self.byte_offset..self.byte_offset + self.bytes];
        let mut a = [0u8; 8];
        a[..self.bytes].copy_from_slice(r);
        let raw = match (self.data_type, self.bytes) {
            (4, 8) => f64::from_le_bytes(a),
            (4, 4) => f64::from(f32::from_le_bytes([a[0], a[1], a[2], a[3]])),
            (0, _) => u64::from_le_bytes(a) as f64,
            (2, n) => {
                // Sign-extend from n bytes.
                let shift = 64 - 8 * n as u32;
                ((u64::from_le_bytes(a) << shift) as i64 >> shift) as f64
            }
            _ => f64::NAN,
        };
        self.linear.0 + self.linear.1 * raw
    }
}

/// How to read the numeric channel `cn` (named `name`; `cw` names it in
/// errors) from a record of `data_bytes` bytes plus `inval_bytes`
/// invalidation bytes.
fn channel_spec(
    r: &Reader<'_>,
    cn: &Block<'_>,
    cw: &str,
    name: String,
    data_bytes: usize,
    inval_bytes: usize,
) -> Result<ChannelSpec, ReadError> {
    let (cn_type, data_type, bit_offset) = (cn.data[0], cn.data[2], cn.data[3]);
    let byte_offset = u32_at(cn.data, 4) as usize;
    let bit_count = u32_at(cn.data, 8);
    let cn_flags = u32_at(cn.data, 12);
    let inval_pos = u32_at(cn.data, 16);
    if cn_type != 0 && cn_type != 2 && cn_type != 3 {
        return Err(r.err(format!(
            "{cw}: channel type {cn_type} (only fixed-length and master channels)"
        )));
    }
    let ok_type = match data_type {
        4 => bit_count == 32 || bit_count == 64,
        0 | 2 => matches!(bit_count, 8 | 16 | 32 | 64),
        _ => false,
    };
    if !ok_type || bit_offset != 0 {
        return Err(r.err(format!(
            "{cw}: data type {data_type} with {bit_count} bits at bit offset {bit_offset} \
             is not supported (little-endian byte-aligned integers and floats only)"
        )));
    }
    let bytes = bit_count as usize / 8;
    if byte_offset + bytes > data_bytes {
        return Err(r.err(format!(
            "{cw}: bytes {byte_offset}..{} outside the {data_bytes}-byte record",
            byte_offset + bytes
        )));
    }
    let mut unit = r.text(cn.links[6], &format!("{cw}, its unit"))?;
    let mut linear = (0.0, 1.0);
    if cn.links[4] != 0 {
        let cc = r.expect(cn.links[4], b"CC", &format!("{cw}, its conversion"))?;
        let cc_type = cc.data.first().copied().unwrap_or(255);
        let vals = if cc.data.len() >= 24 {
            u16::from_le_bytes([cc.data[6], cc.data[7]]) as usize
        } else {
            0
        };
        match cc_type {
            0 => {}
            1 if vals >= 2 && cc.data.len() >= 24 + 16 => {
                linear = (f64_at(cc.data, 24), f64_at(cc.data, 32));
            }
            t => {
                return Err(r.err(format!(
                    "{cw}: conversion type {t} is not supported (identity and linear only)"
                )))
            }
        }
        if unit.as_deref().is_none_or(str::is_empty) {
            unit = r.text(cc.links.get(1).copied().unwrap_or(0), cw)?;
        }
    }
    Ok(ChannelSpec {
        name,
        unit: unit.filter(|u| !u.is_empty()),
        master: cn_type == 2 || cn_type == 3,
        data_type,
        byte_offset,
        bytes,
        linear,
        inval_bit: (cn_flags & 0x2 != 0 && inval_bytes > 0).then_some(inval_pos),
    })
}

/// A channel block with its name (checked long enough to read).
fn channel<'a>(r: &Reader<'a>, at: u64, what: &str) -> Result<(Block<'a>, String), ReadError> {
    let cn = r.expect(at, b"CN", &format!("{what}, a channel"))?;
    if cn.links.len() < 8 || cn.data.len() < 24 {
        return Err(r.err(format!("{what}: a channel block too short")));
    }
    let name = r
        .text(cn.links[2], &format!("{what}, a channel name"))?
        .unwrap_or_default();
    Ok((cn, name))
}

// ----- bus logging ---------------------------------------------------------

/// What a bus-logging channel group holds, by the name of its structure
/// channel (ASAM MDF 4.1 bus logging, §"CAN bus logging").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum BusKind {
    /// `CAN_DataFrame`.
    Data,
    /// `CAN_RemoteFrame`.
    Remote,
    /// `CAN_ErrorFrame`.
    Error,
}

impl BusKind {
    fn of(name: &str) -> Option<Self> {
        match name.split('.').next().unwrap_or_default() {
            "CAN_DataFrame" => Some(BusKind::Data),
            "CAN_RemoteFrame" => Some(BusKind::Remote),
            "CAN_ErrorFrame" => Some(BusKind::Error),
            _ => None,
        }
    }
}

/// Where a member of the `CAN_*Frame` structure is in a record.
#[derive(Clone, Debug)]
struct Member {
    byte: usize,
    bit: u8,
    bits: u32,
    /// A VLSD `DataBytes`: the record holds a 64-bit offset into this
    /// signal data (each entry a 32-bit length, then the bytes).
    sd: Option<Vec<u8>>,
}

/// The members sbw reads, by their name after `CAN_DataFrame.`.
#[derive(Default)]
struct Members {
    bus_channel: Option<Member>,
    id: Option<Member>,
    ide: Option<Member>,
    dlc: Option<Member>,
    data_length: Option<Member>,
    data_bytes: Option<Member>,
    dir: Option<Member>,
    edl: Option<Member>,
}

/// A frame of a bus-logging group: the frame as the other bus logs give it
/// ([`Entry`]: time since the epoch from the header's start time plus the
/// master channel, interface = `BusChannel`, `Dir` 0 = Rx, 1 = Tx), and
/// where it came from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BusFrame {
    /// The frame.
    pub entry: Entry,
    /// Its data group (0-based, the file's order).
    pub group: usize,
    /// Its record in that group (0-based).
    pub record: usize,
}

/// Read one bus-logging channel group (CG flag bit 1, "bus event") into
/// `frames`. See the module docs for what is read and refused.
fn read_bus_group(
    r: &Reader<'_>,
    dg: &Block<'_>,
    cg: &Block<'_>,
    what: &str,
    gi: usize,
    start: Duration,
    frames: &mut Vec<BusFrame>,
) -> Result<(), ReadError> {
    let cycles = u64::from_le_bytes(cg.data[8..16].try_into().unwrap_or_default());
    let flags = u16::from_le_bytes([cg.data[16], cg.data[17]]);
    let data_bytes = u32_at(cg.data, 24) as usize;
    let inval_bytes = u32_at(cg.data, 28) as usize;
    let record = data_bytes + inval_bytes;
    if flags & 1 != 0 {
        return Err(r.err(format!(
            "{what}: a bus-logging group stored as a variable-length (VLSD) channel group is \
             not supported"
        )));
    }
    let mut master: Option<ChannelSpec> = None;
    let mut kind: Option<(BusKind, String)> = None;
    let mut m = Members::default();
    // The top-level channels, then the members of a structure channel
    // (composition); flat `CAN_DataFrame.ID` channels are read as members
    // too (older CANape files).
    let mut todo = vec![cg.links.get(1).copied().unwrap_or(0)];
    let mut seen = 0usize;
    while let Some(mut cn_at) = todo.pop() {
        while cn_at != 0 {
            seen += 1;
            if seen > 65_536 {
                return Err(r.err(format!("{what}: a channel chain that loops")));
            }
            let (cn, name) = channel(r, cn_at, what)?;
            let cw = format!("{what}, channel `{name}`");
            let (cn_type, data_type) = (cn.data[0], cn.data[2]);
            let composition = cn.links[1];
            if cn_type == 2 || cn_type == 3 {
                master = Some(channel_spec(
                    r,
                    &cn,
                    &cw,
                    name.clone(),
                    data_bytes,
                    inval_bytes,
                )?);
            } else if let Some(k) = BusKind::of(&name) {
                if let Some((k0, n0)) = &kind {
                    if *k0 != k {
                        return Err(r.err(format!(
                            "{cw}: the group mixes `{n0}` and `{name}` (one frame type per group)"
                        )));
                    }
                } else {
                    kind = Some((k, name.split('.').next().unwrap_or_default().to_string()));
                }
                if composition != 0 {
                    let c = r.block(composition, &format!("{cw}, its structure"))?;
                    if &c.id != b"CN" {
                        return Err(r.err(format!(
                            "{cw}: its composition is ##{}, not a structure of channels (##CN)",
                            String::from_utf8_lossy(&c.id)
                        )));
                    }
                    todo.push(composition);
                } else if let Some((_, field)) = name.split_once('.') {
                    let member = |sd: Option<Vec<u8>>| Member {
                        byte: u32_at(cn.data, 4) as usize,
                        bit: cn.data[3],
                        bits: u32_at(cn.data, 8),
                        sd,
                    };
                    let slot = match field {
                        "BusChannel" => Some(&mut m.bus_channel),
                        "ID" => Some(&mut m.id),
                        "IDE" => Some(&mut m.ide),
                        "DLC" => Some(&mut m.dlc),
                        "DataLength" => Some(&mut m.data_length),
                        "DataBytes" => Some(&mut m.data_bytes),
                        "Dir" => Some(&mut m.dir),
                        "EDL" => Some(&mut m.edl),
                        _ => None,
                    };
                    if let Some(slot) = slot {
                        let sd = match (field, cn_type) {
                            ("DataBytes", 1) => {
                                Some(r.data_of(cn.links[5], b"SD", &format!("{cw}, its data"))?)
                            }
                            (_, 0) => None,
                            (_, t) => {
                                return Err(r.err(format!(
                                    "{cw}: channel type {t} is not supported here (fixed-length, \
                                     or VLSD DataBytes)"
                                )))
                            }
                        };
                        let mb = member(sd);
                        let ok = if field == "DataBytes" {
                            mb.bit == 0
                                && if mb.sd.is_some() {
                                    mb.bits == 64
                                } else {
                                    data_type == 10 && mb.bits % 8 == 0
                                }
                        } else {
                            (data_type == 0 || data_type == 10) && mb.bits <= 64
                        };
                        let n = (usize::from(mb.bit) + mb.bits as usize).div_ceil(8);
                        if !ok
                            || mb.bits == 0
                            || mb.byte.checked_add(n).is_none_or(|e| e > data_bytes)
                        {
                            return Err(r.err(format!(
                                "{cw}: data type {data_type}, {} bits at byte {} bit {} is not \
                                 a layout sbw reads (unsigned little-endian inside the \
                                 {data_bytes}-byte record; DataBytes a byte array)",
                                mb.bits, mb.byte, mb.bit
                            )));
                        }
                        *slot = Some(mb);
                    }
                }
            }
            cn_at = cn.links[0];
        }
    }
    let Some((kind, kind_name)) = kind else {
        return Err(r.err(format!(
            "{what}: a bus-logging group without a CAN_DataFrame, CAN_RemoteFrame or \
             CAN_ErrorFrame channel (only CAN bus logging is read)"
        )));
    };
    let cw = format!("{what} ({kind_name})");
    let Some(master) = master else {
        return Err(r.err(format!("{cw}: no master (time) channel")));
    };
    let Some(id_m) = m.id.clone() else {
        return Err(r.err(format!("{cw}: no {kind_name}.ID channel")));
    };
    if kind == BusKind::Data && m.data_bytes.is_none() {
        return Err(r.err(format!("{cw}: no {kind_name}.DataBytes channel")));
    }
    if m.data_length.is_none() && m.dlc.is_none() && kind != BusKind::Error {
        return Err(r.err(format!(
            "{cw}: neither {kind_name}.DataLength nor {kind_name}.DLC"
        )));
    }
    let data = r.data(dg.links.get(2).copied().unwrap_or(0), what)?;
    let need = (record as u64).saturating_mul(cycles);
    if record == 0 || (data.len() as u64) < need {
        return Err(r.err(format!(
            "{cw}: {cycles} records of {record} bytes need {need} bytes of data, the file has \
             {} (truncated?)",
            data.len()
        )));
    }
    let get = |mb: &Option<Member>, rec: &[u8]| -> Option<u64> {
        mb.as_ref()
            .and_then(|x| bits_at(rec, x.byte, x.bit, x.bits))
    };
    frames.reserve(cycles as usize);
    for (i, rec) in data.chunks_exact(record).take(cycles as usize).enumerate() {
        let at = |msg: String| r.err(format!("{cw}, record {i}: {msg}"));
        let t = master.value(rec, data_bytes);
        // Since the epoch: the start time plus t (t may be negative, as
        // python-can writes frames stamped before the file's start).
        let ns = (t * 1e9).round();
        let time = (ns.is_finite() && ns.abs() < 1e19)
            .then(|| start.as_nanos() as i128 + ns as i128)
            .and_then(|n| u64::try_from(n).ok())
            .map(Duration::from_nanos);
        let Some(time) = time else {
            return Err(at(format!(
                "time {t} s (from the start at {} s) is not a time after 1970",
                start.as_secs()
            )));
        };
        if get(&m.edl, rec).is_some_and(|e| e != 0) {
            return Err(at(
                "a CAN FD frame (EDL set): CAN FD is not supported (sbw speaks classic CAN)".into(),
            ));
        }
        let raw = get(&Some(id_m.clone()), rec).unwrap_or(0);
        let extended = get(&m.ide, rec).is_some_and(|x| x != 0) || raw & 0x8000_0000 != 0;
        let id_raw = (raw & 0x1FFF_FFFF) as u32;
        let id = if extended {
            embedded_can::ExtendedId::new(id_raw).map(embedded_can::Id::Extended)
        } else {
            u16::try_from(id_raw)
                .ok()
                .and_then(embedded_can::StandardId::new)
                .map(embedded_can::Id::Standard)
        };
        let Some(id) = id else {
            return Err(at(format!(
                "id 0x{id_raw:X} is not an 11-bit id and IDE is not set"
            )));
        };
        let len = get(&m.data_length, rec)
            .or_else(|| get(&m.dlc, rec))
            .unwrap_or(0);
        if len > 8 {
            return Err(at(format!(
                "{len} data bytes: more than a classic CAN frame's 8 (CAN FD is not supported)"
            )));
        }
        let len = len as usize;
        let mut bytes = [0u8; 8];
        if let Some(db) = &m.data_bytes {
            let src: &[u8] = match &db.sd {
                None => &rec[db.byte..db.byte + db.bits as usize / 8],
                Some(sd) => {
                    let off = bits_at(rec, db.byte, 0, 64).unwrap_or(u64::MAX);
                    let n = usize::try_from(off)
                        .ok()
                        .and_then(|o| Some((o, sd.get(o..o.checked_add(4)?)?)))
                        .map(|(o, l)| (o + 4, u32_at(l, 0) as usize));
                    match n.and_then(|(o, n)| sd.get(o..o.checked_add(n)?)) {
                        Some(s) => s,
                        None => {
                            return Err(at(format!(
                                "DataBytes at offset {off} outside the {}-byte signal data \
                                 (truncated?)",
                                sd.len()
                            )))
                        }
                    }
                }
            };
            if kind != BusKind::Remote {
                if src.len() < len {
                    return Err(at(format!(
                        "{len} data bytes declared, DataBytes holds {}",
                        src.len()
                    )));
                }
                bytes[..len].copy_from_slice(&src[..len]);
            }
        }
        let payload = match kind {
            BusKind::Data => match CanFrame::new(id, &bytes[..len]) {
                Some(f) => Payload::Frame(f),
                None => return Err(at("not a CAN frame".into())),
            },
            BusKind::Remote => {
                let dlc = get(&m.dlc, rec)
                    .or_else(|| get(&m.data_length, rec))
                    .unwrap_or(0);
                match CanFrame::new_remote(id, dlc.min(8) as usize) {
                    Some(f) => Payload::Frame(f),
                    None => return Err(at("not a CAN remote frame".into())),
                }
            }
            BusKind::Error => Payload::ErrorFrame {
                class: CAN_ERR_BUSERROR,
                data: bytes,
                len: len as u8,
            },
        };
        let iface = get(&m.bus_channel, rec).map_or_else(|| "1".to_string(), |c| c.to_string());
        let direction = match get(&m.dir, rec) {
            Some(0) => Some(Direction::Rx),
            Some(_) => Some(Direction::Tx),
            None => None,
        };
        frames.push(BusFrame {
            entry: Entry {
                time,
                iface,
                payload,
                direction,
            },
            group: gi,
            record: i,
        });
    }
    Ok(())
}

/// Read an MDF4 file held in memory into one [`Series`] per channel group
/// (topic: the group's acquisition name, else `/group<N>`; fields: the
/// channel names; times: the master channel). The header comment's
/// `<e name="key">value</e>` properties become the metadata; each
/// channel's unit is in the metadata as `unit:<topic>.<name>`. Bus-logging
/// groups are not signals: [`read_mdf4_with_frames`] reads them.
pub fn read_mdf4_bytes(path: &Path, bytes: &[u8]) -> Result<LogData, ReadError> {
    read_mdf4_with_frames(path, bytes).map(|(log, _)| log)
}

/// [`read_mdf4_bytes`], and the frames of the CAN bus-logging groups
/// (`CAN_DataFrame`, `CAN_RemoteFrame`, `CAN_ErrorFrame`), merged in time
/// order (a stable sort: frames at the same time keep the file's order).
pub fn read_mdf4_with_frames(
    path: &Path,
    bytes: &[u8],
) -> Result<(LogData, Vec<BusFrame>), ReadError> {
    let r = Reader { path, b: bytes };
    if bytes.len() < 64 || &bytes[..8] != b"MDF     " {
        return Err(r.err("not an MDF file (no `MDF     ` identification block)".into()));
    }
    let version = String::from_utf8_lossy(&bytes[8..16]).trim().to_string();
    if !version.starts_with('4') {
        return Err(r.err(format!(
            "MDF version {version}: only MDF 4.x is read (convert with asammdf)"
        )));
    }
    let hd = r.expect(64, b"HD", "the header block")?;
    let start = Duration::from_nanos(
        hd.data
            .get(..8)
            .and_then(|b| b.try_into().ok())
            .map_or(0, u64::from_le_bytes),
    );
    let mut frames = Vec::new();
    let mut metadata = BTreeMap::new();
    let comment_at = hd.links.get(5).copied().unwrap_or(0);
    if comment_at != 0 {
        let blk = r.block(comment_at, "the header comment")?;
        {
            let end = blk
                .data
                .iter()
                .position(|&c| c == 0)
                .unwrap_or(blk.data.len());
            let s = String::from_utf8_lossy(&blk.data[..end]);
            for part in s.split("<e name=\"").skip(1) {
                if let Some((k, rest)) = part.split_once('"') {
                    let v = rest
                        .split_once('>')
                        .and_then(|(_, v)| v.split("</e>").next())
                        .unwrap_or_default();
                    let un = |x: &str| {
                        x.replace("&lt;", "<")
                            .replace("&gt;", ">")
                            .replace("&quot;", "\"")
                            .replace("&amp;", "&")
                    };
                    metadata.insert(un(k), un(v));
                }
            }
        }
    }
    let mut topics = Vec::new();
    let mut dg_at = hd.links.first().copied().unwrap_or(0);
    let mut gi = 0usize;
    while dg_at != 0 {
        let what = format!("data group {gi}");
        let dg = r.expect(dg_at, b"DG", &what)?;
        let rec_id = dg.data.first().copied().unwrap_or(0);
        let cg_at = dg.links.get(1).copied().unwrap_or(0);
        if cg_at == 0 {
            // A data group without channel groups, possibly without links
            // at all (fuzz find: `dg.links[0]` of a link-less DG panicked).
            dg_at = dg.links.first().copied().unwrap_or(0);
            gi += 1;
            if gi > 100_000 {
                return Err(r.err("a data-group chain that loops".into()));
            }
            continue;
        }
        let cg = r.expect(cg_at, b"CG", &what)?;
        if rec_id != 0 || cg.links.first().copied().unwrap_or(0) != 0 {
            return Err(r.err(format!(
                "{what}: unsorted (several channel groups, record ids): sort the file first \
                 (asammdf: MDF(...).save() sorts)"
            )));
        }
        if cg.data.len() < 32 {
            return Err(r.err(format!("{what}: channel group block too short")));
        }
        let cycles = u64::from_le_bytes(cg.data[8..16].try_into().unwrap_or_default());
        let flags = u16::from_le_bytes([cg.data[16], cg.data[17]]);
        if flags & 0x2 != 0 {
            // Bus event (bus logging): frames, not signals.
            read_bus_group(&r, &dg, &cg, &what, gi, start, &mut frames)?;
            dg_at = dg.links[0];
            gi += 1;
            if gi > 100_000 {
                return Err(r.err("a data-group chain that loops".into()));
            }
            continue;
        }
        if flags & 1 != 0 {
            return Err(r.err(format!(
                "{what}: a variable-length (VLSD) channel group is not supported"
            )));
        }
        let data_bytes = u32_at(cg.data, 24) as usize;
        let inval_bytes = u32_at(cg.data, 28) as usize;
        let record = data_bytes + inval_bytes;
        if cg.links.len() < 6 || dg.links.len() < 4 {
            return Err(r.err(format!("{what}: a DG or CG block with too few links")));
        }
        let topic = match r.text(cg.links[2], &what)? {
            Some(t) if !t.is_empty() => {
                if t.starts_with('/') {
                    t
                } else {
                    format!("/{t}")
                }
            }
            _ => format!("/group{gi}"),
        };
        let mut specs = Vec::new();
        let mut cn_at = cg.links.get(1).copied().unwrap_or(0);
        while cn_at != 0 {
            if specs.len() > 65_536 {
                return Err(r.err(format!("{what}: a channel chain that loops")));
            }
            let (cn, name) = channel(&r, cn_at, &what)?;
            let cw = format!("{what}, channel `{name}`");
            specs.push(channel_spec(&r, &cn, &cw, name, data_bytes, inval_bytes)?);
            cn_at = cn.links[0];
        }
        let data = r.data(dg.links.get(2).copied().unwrap_or(0), &what)?;
        let need = (record as u64).saturating_mul(cycles);
        if record == 0 || (data.len() as u64) < need {
            return Err(r.err(format!(
                "{what} ({topic}): {cycles} records of {record} bytes need {need} bytes of data, \
                 the file has {} (truncated?)",
                data.len()
            )));
        }
        let Some(mi) = specs.iter().position(|s| s.master) else {
            return Err(r.err(format!("{what} ({topic}): no master (time) channel")));
        };
        let mut t = Vec::with_capacity(cycles as usize);
        let mut values: Vec<Vec<f64>> = vec![Vec::with_capacity(cycles as usize); specs.len() - 1];
        for rec in data.chunks_exact(record).take(cycles as usize) {
            t.push(specs[mi].value(rec, data_bytes));
            for (col, s) in specs
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != mi)
                .map(|(_, s)| s)
                .enumerate()
            {
                values[col].push(s.value(rec, data_bytes));
            }
        }
        let mut fields = Vec::new();
        for s in specs
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != mi)
            .map(|(_, s)| s)
        {
            if let Some(u) = &s.unit {
                metadata.insert(format!("unit:{topic}.{}", s.name), u.clone());
            }
            fields.push(s.name.clone());
        }
        topics.push(Series {
            topic,
            fields,
            t,
            values,
        });
        dg_at = dg.links[0];
        gi += 1;
        if gi > 100_000 {
            return Err(r.err("a data-group chain that loops".into()));
        }
    }
    frames.sort_by_key(|f: &BusFrame| f.entry.time);
    Ok((
        LogData {
            path: path.to_path_buf(),
            format: Format::Mdf4,
            metadata,
            topics,
        },
        frames,
    ))
}

// ----- finding θ_mot, M_tb, M_mot --------------------------------------------

/// The signals `sbw identify` and `sbw replay` look for, with their topic
/// and SI unit.
pub const SBW_SIGNALS: [(&str, &str, &str); 3] = [
    ("/measurement", "theta_mot", "rad"),
    ("/measurement", "m_tb", "Nm"),
    ("/command", "m_mot", "Nm"),
];

/// One entry of a channel map: which channel of the file is an sbw signal,
/// and how to turn it into SI units (`si = factor · value + offset`).
#[derive(Clone, Debug, PartialEq)]
pub struct MapEntry {
    /// The sbw signal: `theta_mot`, `m_tb` or `m_mot`.
    pub signal: String,
    /// The channel's name in the file (as ControlDesk or CANape name it).
    pub name: String,
    /// The unit the file must give the channel (`None`: not checked).
    pub unit: Option<String>,
    /// Scale factor to SI.
    pub factor: f64,
    /// Offset in SI units.
    pub offset: f64,
}

/// A channel map: the file it came from (for errors) and its entries.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ChannelMap {
    /// The map file.
    pub path: PathBuf,
    /// Its entries.
    pub entries: Vec<MapEntry>,
}

fn is_si(unit: &str, si: &str) -> bool {
    let u: String = unit.chars().filter(|c| !c.is_whitespace()).collect();
    match si {
        "Nm" => matches!(u.as_str(), "Nm" | "N·m" | "N*m" | "N.m" | "Nm."),
        other => u == other,
    }
}

/// Make the sbw signals of [`SBW_SIGNALS`] available as
/// `/measurement.theta_mot`, `/measurement.m_tb`, `/command.m_mot` in an
/// MDF4 log read with [`read_mdf4_bytes`]: by the `map`'s names and
/// scaling, or, without a map, by sbw's names (`theta_mot`,
/// `measurement.theta_mot`, `/measurement.theta_mot`, …, in any group).
///
/// Errors, naming the file and the channel: a map entry whose channel is
/// not in the file (listing what is), a name found in several groups, a
/// unit other than the map's (or, without a map, other than the SI unit),
/// and, without a map, a recognised channel without a unit (rad and deg
/// cannot be told apart). A signal that is simply absent is left to the
/// caller's missing-channel error.
pub fn resolve_sbw_signals(log: &mut LogData, map: Option<&ChannelMap>) -> Result<(), ReadError> {
    let err = |message: String| ReadError::Mdf4 {
        path: log.path.clone(),
        message,
    };
    if let Some(m) = map {
        for e in &m.entries {
            if !SBW_SIGNALS.iter().any(|(_, f, _)| *f == e.signal) {
                return Err(err(format!(
                    "channel map {}: `{}` is not an sbw signal (theta_mot, m_tb, m_mot)",
                    m.path.display(),
                    e.signal
                )));
            }
        }
    }
    for (topic, field, si) in SBW_SIGNALS {
        let entry = map.and_then(|m| m.entries.iter().find(|e| e.signal == field));
        let bare = topic.trim_start_matches('/');
        let candidates: Vec<String> = match entry {
            Some(e) => vec![e.name.clone()],
            None => vec![
                field.to_string(),
                format!("{bare}.{field}"),
                format!("{topic}.{field}"),
                format!("{topic}/{field}"),
            ],
        };
        let mut found = Vec::new();
        for (si_, s) in log.topics.iter().enumerate() {
            for (fi, f) in s.fields.iter().enumerate() {
                if candidates.iter().any(|c| c == f) {
                    found.push((si_, fi));
                }
            }
        }
        let (si_, fi) = match (found.as_slice(), entry) {
            ([one], _) => *one,
            ([], Some(e)) => {
                let available: Vec<String> = log
                    .topics
                    .iter()
                    .flat_map(|s| s.fields.iter().cloned())
                    .collect();
                return Err(err(format!(
                    "channel map {}: {field} is channel `{}`, which the file does not have (it has: {})",
                    map.map(|m| m.path.display().to_string()).unwrap_or_default(),
                    e.name,
                    available.join(", ")
                )));
            }
            ([], None) => continue,
            (many, _) => {
                let groups: Vec<String> = many
                    .iter()
                    .map(|(s, f)| {
                        format!("{} in {}", log.topics[*s].fields[*f], log.topics[*s].topic)
                    })
                    .collect();
                return Err(err(format!(
                    "{field}: several channels match ({}): name one in a channel map",
                    groups.join(", ")
                )));
            }
        };
        let src = &log.topics[si_];
        let name = src.fields[fi].clone();
        let unit = log
            .metadata
            .get(&format!("unit:{}.{name}", src.topic))
            .cloned();
        let (factor, offset) = entry.map_or((1.0, 0.0), |e| (e.factor, e.offset));
        match (entry.and_then(|e| e.unit.as_deref()), unit.as_deref()) {
            (Some(want), Some(got)) if want.trim() != got.trim() => {
                return Err(err(format!(
                    "channel `{name}` ({field}) has unit `{got}`, the channel map says `{want}`"
                )))
            }
            (Some(_), _) => {}
            (None, None) if entry.is_none() => {
                return Err(err(format!(
                    "channel `{name}` ({field}) has no unit: give it one ({si}) or map it in a \
                     channel map with its unit and scaling"
                )))
            }
            (None, Some(got)) if entry.is_none() && !is_si(got, si) => {
                return Err(err(format!(
                    "channel `{name}` ({field}) has unit `{got}`, not {si}: map it in a channel \
                     map with its scaling"
                )))
            }
            _ => {}
        }
        if src.topic == topic && name == field {
            continue;
        }
        let v: Vec<f64> = src.values[fi].iter().map(|x| factor * x + offset).collect();
        if src.topic == topic {
            // sbw's own `measurement.theta_mot` in `/measurement`: renamed
            // in place rather than listed twice.
            let dst = &mut log.topics[si_];
            dst.fields[fi] = field.to_string();
            dst.values[fi] = v;
            log.metadata
                .insert(format!("unit:{topic}.{field}"), si.to_string());
            continue;
        }
        let t = src.t.clone();
        match log.topics.iter_mut().find(|s| s.topic == topic) {
            Some(dst) if dst.t == t => {
                dst.fields.push(field.to_string());
                dst.values.push(v);
            }
            Some(_) => {
                return Err(err(format!(
                    "channel `{name}` ({field}) is sampled at other times than the other \
                     {topic} channels"
                )))
            }
            None => log.topics.push(Series {
                topic: topic.to_string(),
                fields: vec![field.to_string()],
                t,
                values: vec![v],
            }),
        }
        log.metadata
            .insert(format!("unit:{topic}.{field}"), si.to_string());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A folder of this test process for the files of test `tag`.
    fn temp_dir(tag: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("sbw-mdf4-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn sample_file(name: &str) -> (PathBuf, Vec<u8>) {
        let dir = temp_dir("unit");
        let path = dir.join(name);
        const CH: [Channel; 2] = [
            Channel::new("/measurement", &["theta_mot", "m_tb"]),
            Channel::new("/command", &["m_mot"]),
        ];
        let mut log = Mdf4Log::create(&path, &CH, &[("controller", "none".into())]).unwrap();
        for k in 0..50 {
            let t = f64::from(k) * 1e-3;
            log.write(t, 0, &[t.sin(), f64::NAN]).unwrap();
            log.write(t, 1, &[-t]).unwrap();
        }
        log.finish().unwrap();
        let bytes = std::fs::read(&path).unwrap();
        (path, bytes)
    }

    #[test]
    fn writes_and_reads_back() {
        let (path, bytes) = sample_file("back.mf4");
        let mut log = read_mdf4_bytes(&path, &bytes).unwrap();
        assert_eq!(
            log.metadata.get("controller").map(String::as_str),
            Some("none")
        );
        let s = log.topic("/measurement").unwrap();
        assert_eq!(s.t.len(), 50);
        assert_eq!(s.values[0][7], (7e-3f64).sin());
        assert!(s.values[1][3].is_nan());
        log.metadata
            .insert("unit:/command.command.m_mot".into(), "Nm".into());
        resolve_sbw_signals(&mut log, None).unwrap();
        assert_eq!(log.signal("/command", "m_mot").unwrap().1[2], -2e-3);
        std::fs::remove_file(&path).unwrap();
    }

    /// A bus-logging file laid out as asammdf 8.8 writes one (CG flags
    /// bus event | plain bus event; the `CAN_DataFrame` structure channel,
    /// data type 10, its members at the byte offsets asammdf uses), one
    /// group of data frames and one of remote frames.
    /// `vlsd`: `DataBytes` as a VLSD channel (a 64-bit offset into an `SD`
    /// block), as CANape writes it.
    fn bus_file(
        data: &[(f64, u32, bool, &[u8])],
        remote: &[(f64, u32, u8)],
        vlsd: bool,
    ) -> Vec<u8> {
        let mut b = Blocks::at(0);
        b.buf.extend_from_slice(b"MDF     4.10    sbw     ");
        b.buf.extend_from_slice(&[0; 4]);
        b.buf.extend_from_slice(&410u16.to_le_bytes());
        b.buf.resize(64, 0);
        let mut hd_data = 1_700_000_000_000_000_000u64.to_le_bytes().to_vec();
        hd_data.extend_from_slice(&[0; 24]);
        let hd = b.block(b"HD", &[0; 6], &hd_data);
        let cn =
            |b: &mut Blocks, name: &str, kind: u8, dt: u8, byte: u32, bits: u32, flags: u32| {
                let tx = b.text(b"TX", name);
                let mut d = vec![kind, u8::from(kind == 2), dt, 0];
                d.extend_from_slice(&byte.to_le_bytes());
                d.extend_from_slice(&bits.to_le_bytes());
                d.extend_from_slice(&flags.to_le_bytes());
                d.extend_from_slice(&[0; 56]);
                b.block(b"CN", &[0, 0, tx, 0, 0, 0, 0, 0], &d)
            };
        let mut prev_dg = None;
        for (frame, rows) in [
            ("CAN_DataFrame", data.len()),
            ("CAN_RemoteFrame", remote.len()),
        ] {
            let members: &[(&str, u8, u32, u32)] = if frame == "CAN_DataFrame" {
                &[
                    ("BusChannel", 0, 8, 8),
                    ("ID", 0, 9, 32),
                    ("IDE", 0, 13, 8),
                    ("DLC", 0, 14, 8),
                    ("DataLength", 0, 15, 8),
                    ("DataBytes", 10, 16, 64),
                    ("Dir", 0, 24, 8),
                ]
            } else {
                &[
                    ("BusChannel", 0, 8, 8),
                    ("ID", 0, 9, 32),
                    ("IDE", 0, 13, 8),
                    ("DLC", 0, 14, 8),
                    ("DataLength", 0, 15, 8),
                    ("Dir", 0, 16, 8),
                ]
            };
            let record: u32 = if frame == "CAN_DataFrame" { 25 } else { 17 };
            let dg = b.block(b"DG", &[0; 4], &[0; 8]);
            match prev_dg {
                None => b.patch(hd, 0, dg),
                Some(p) => b.patch(p, 0, dg),
            }
            prev_dg = Some(dg);
            let mut cg_data = 0u64.to_le_bytes().to_vec();
            cg_data.extend_from_slice(&(rows as u64).to_le_bytes());
            cg_data.extend_from_slice(&6u16.to_le_bytes());
            cg_data.extend_from_slice(&[0; 6]);
            cg_data.extend_from_slice(&(record - 8 + 8).to_le_bytes());
            cg_data.extend_from_slice(&0u32.to_le_bytes());
            let acq = b.text(b"TX", "CAN");
            let cg = b.block(b"CG", &[0, 0, acq, 0, 0, 0], &cg_data);
            b.patch(dg, 1, cg);
            let t = cn(&mut b, "t", 2, 4, 0, 64, 0);
            b.patch(cg, 1, t);
            let top = cn(&mut b, frame, 0, 10, 8, 8 * (record - 8), 0x400);
            b.patch(t, 0, top);
            let mut prev: Option<u64> = None;
            let mut sd_cn = None;
            for (name, dt, byte, bits) in members {
                let kind = u8::from(vlsd && *name == "DataBytes");
                let c = cn(
                    &mut b,
                    &format!("{frame}.{name}"),
                    kind,
                    *dt,
                    *byte,
                    *bits,
                    0x400,
                );
                if kind == 1 {
                    sd_cn = Some(c);
                }
                match prev {
                    None => b.patch(top, 1, c),
                    Some(p) => b.patch(p, 0, c),
                }
                prev = Some(c);
            }
            let mut recs = Vec::new();
            let mut sd = Vec::new();
            if frame == "CAN_DataFrame" {
                for (t, id, ext, bytes) in data {
                    recs.extend_from_slice(&t.to_le_bytes());
                    recs.push(1);
                    recs.extend_from_slice(
                        &(id | if *ext { 0x8000_0000 } else { 0 }).to_le_bytes(),
                    );
                    recs.extend_from_slice(&[u8::from(*ext), bytes.len() as u8, bytes.len() as u8]);
                    if vlsd {
                        recs.extend_from_slice(&(sd.len() as u64).to_le_bytes());
                        sd.extend_from_slice(&(bytes.len() as u32).to_le_bytes());
                        sd.extend_from_slice(bytes);
                    } else {
                        let mut d = [0u8; 8];
                        d[..bytes.len()].copy_from_slice(bytes);
                        recs.extend_from_slice(&d);
                    }
                    recs.push(1);
                }
            } else {
                for (t, id, dlc) in remote {
                    recs.extend_from_slice(&t.to_le_bytes());
                    recs.push(1);
                    recs.extend_from_slice(&id.to_le_bytes());
                    recs.extend_from_slice(&[0, *dlc, 0, 0]);
                }
            }
            if let Some(c) = sd_cn {
                let sd = b.block(b"SD", &[], &sd);
                b.patch(c, 5, sd);
            }
            let dt = b.block(b"DT", &[], &recs);
            b.patch(dg, 2, dt);
        }
        b.buf
    }

    fn bus_sample() -> Vec<u8> {
        bus_sample_with(false)
    }

    fn bus_sample_with(vlsd: bool) -> Vec<u8> {
        bus_file(
            &[
                (0.001, 0x211, false, &[1, 2, 3, 4, 5, 6, 7, 8]),
                (0.003, 0x1234_5678, true, &[9]),
                (0.004, 0x0F0, false, &[]),
            ],
            &[(0.002, 0x209, 8)],
            vlsd,
        )
    }

    #[test]
    fn reads_vlsd_data_bytes_like_fixed_ones() {
        let path = Path::new("bus.mf4");
        let fixed = read_mdf4_with_frames(path, &bus_sample()).unwrap().1;
        let vlsd = read_mdf4_with_frames(path, &bus_sample_with(true))
            .unwrap()
            .1;
        assert_eq!(fixed, vlsd);
        // An offset outside the signal data: an error, not a panic.
        let mut b = bus_sample_with(true);
        let dt = b.windows(4).position(|w| w == b"##DT").unwrap();
        b[dt + 24 + 16] = 0xF0;
        let e = read_mdf4_with_frames(path, &b).unwrap_err().to_string();
        assert!(
            e.contains("record 0: DataBytes at offset 240 outside the 21-byte signal data"),
            "{e}"
        );
        // And damaged anywhere, never a panic.
        let bytes = bus_sample_with(true);
        for i in 0..bytes.len() {
            let mut b = bytes.clone();
            b[i] ^= 0xFF;
            let _ = read_mdf4_with_frames(path, &b);
        }
    }

    #[test]
    fn reads_can_bus_logging() {
        let path = Path::new("bus.mf4");
        let (log, frames) = read_mdf4_with_frames(path, &bus_sample()).unwrap();
        assert!(log.topics.is_empty());
        let got: Vec<(u64, Option<CanFrame>, &str, usize)> = frames
            .iter()
            .map(|f| {
                (
                    f.entry.time.as_micros() as u64 - 1_700_000_000_000_000,
                    f.entry.frame().copied(),
                    f.entry.iface.as_str(),
                    f.group,
                )
            })
            .collect();
        use embedded_can::{ExtendedId, Id, StandardId};
        let std = |id| Id::Standard(StandardId::new(id).unwrap());
        assert_eq!(
            got,
            vec![
                (
                    1000,
                    CanFrame::standard(0x211, &[1, 2, 3, 4, 5, 6, 7, 8]),
                    "1",
                    0
                ),
                (2000, CanFrame::new_remote(std(0x209), 8), "1", 1),
                (
                    3000,
                    CanFrame::new(Id::Extended(ExtendedId::new(0x1234_5678).unwrap()), &[9]),
                    "1",
                    0
                ),
                (4000, CanFrame::standard(0x0F0, &[]), "1", 0),
            ]
        );
        assert_eq!(frames[0].entry.direction, Some(Direction::Tx));
        assert_eq!(frames[2].record, 1);
    }

    #[test]
    fn bus_logging_refusals_name_the_group() {
        let path = Path::new("bus.mf4");
        let mut b = bus_sample();
        // CAN FD: 12 data bytes in the first record's DataLength.
        let dt = b.windows(4).rposition(|w| w == b"##DT").unwrap();
        let dt = b.windows(4).take(dt).rposition(|w| w == b"##DT").unwrap();
        b[dt + 24 + 15] = 12;
        let e = read_mdf4_with_frames(path, &b).unwrap_err().to_string();
        assert!(
            e.contains("bus.mf4") && e.contains("data group 0 (CAN_DataFrame), record 0"),
            "{e}"
        );
        assert!(e.contains("CAN FD"), "{e}");
        // A standard id above 0x7FF without IDE.
        let mut b = bus_sample();
        b[dt + 24 + 9..dt + 24 + 13].copy_from_slice(&0x800u32.to_le_bytes());
        let e = read_mdf4_with_frames(path, &b).unwrap_err().to_string();
        assert!(e.contains("id 0x800"), "{e}");
    }

    #[test]
    fn damaged_bus_logging_never_panics() {
        let path = Path::new("bus.mf4");
        let bytes = bus_sample();
        // The last block ends before the file's alignment padding.
        let last = bytes.windows(4).rposition(|w| w == b"##DT").unwrap();
        let end =
            last + u64::from_le_bytes(bytes[last + 8..last + 16].try_into().unwrap()) as usize;
        for i in 0..bytes.len() {
            for x in [0x01u8, 0x80, 0xFF] {
                let mut b = bytes.clone();
                b[i] ^= x;
                let _ = read_mdf4_with_frames(path, &b);
            }
            if i < end {
                assert!(
                    read_mdf4_with_frames(path, &bytes[..i]).is_err(),
                    "cut at {i}"
                );
            }
        }
    }

    #[test]
    fn damaged_files_never_panic() {
        let (path, bytes) = sample_file("damaged.mf4");
        for i in 0..bytes.len() {
            for x in [0x01u8, 0x80, 0xFF] {
                let mut b = bytes.clone();
                b[i] ^= x;
                let _ = read_mdf4_bytes(&path, &b);
            }
            assert!(read_mdf4_bytes(&path, &bytes[..i]).is_err(), "cut at {i}");
        }
        std::fs::remove_file(&path).unwrap();
    }

    /// The crash model of the streaming writer: after every flush the
    /// file on disk (the log still open, never finished) reads back with
    /// every record flushed so far; an append cut short and a cycle count
    /// not yet raised (a crash inside a flush) read as the previous flush.
    #[test]
    fn every_flush_leaves_a_complete_file() {
        let dir = temp_dir("flush");
        let path = dir.join("flushed.mf4");
        const CH: [Channel; 2] = [
            Channel::new("/measurement", &["theta_mot", "m_tb"]),
            Channel::new("/command", &["m_mot"]),
        ];
        let mut log = Mdf4Log::create(&path, &CH, &[("bus", "virtual".into())]).unwrap();
        let empty = std::fs::read(&path).unwrap();
        let back = read_mdf4_bytes(&path, &empty).unwrap();
        assert_eq!(back.topic("/measurement").unwrap().t.len(), 0);
        let mut k = 0u32;
        let mut previous: Option<(Vec<u8>, usize)> = None;
        for (flush, n) in [7usize, 1, 30, 12].into_iter().enumerate() {
            for _ in 0..n {
                let t = f64::from(k) * 1e-3;
                log.write(t, 0, &[t.cos(), 2.0 * t]).unwrap();
                if k.is_multiple_of(2) {
                    log.write(t, 1, &[-t]).unwrap();
                }
                k += 1;
            }
            if flush == 2 {
                log.write_metadata("late", &[("latency".into(), "3 ms".into())])
                    .unwrap();
            }
            log.flush().unwrap();
            let bytes = std::fs::read(&path).unwrap();
            let back = read_mdf4_bytes(&path, &bytes).unwrap();
            let m = back.topic("/measurement").unwrap();
            assert_eq!(m.t.len(), k as usize, "flush {flush}");
            let want: Vec<f64> = (0..k).map(|j| f64::from(j) * 1e-3).collect();
            assert_eq!(m.t, want);
            assert_eq!(m.values[0][k as usize - 1], (f64::from(k - 1) * 1e-3).cos());
            let c = back.topic("/command").unwrap();
            assert_eq!(c.t.len(), k.div_ceil(2) as usize);
            assert_eq!(
                back.metadata.get("bus").map(String::as_str),
                Some("virtual")
            );
            assert_eq!(
                back.metadata.contains_key("latency"),
                flush >= 2,
                "flush {flush}"
            );
            // An append cut short: half of a DT block after the end.
            let mut torn = bytes.clone();
            torn.extend_from_slice(b"##DT\0\0\0\0");
            torn.extend_from_slice(&4096u64.to_le_bytes());
            torn.extend_from_slice(&[0; 13]);
            let back = read_mdf4_bytes(&path, &torn).unwrap();
            assert_eq!(back.topic("/measurement").unwrap().t.len(), k as usize);
            // Linked, but the cycle counts not yet raised: the previous
            // flush's records.
            if let Some((_, before)) = &previous {
                let mut lagging = bytes.clone();
                for g in &log.groups {
                    let at = cycle_count_offset(g.cg) as usize;
                    let was = u64::from_le_bytes(lagging[at..at + 8].try_into().unwrap());
                    let ch = &CH[log.groups.iter().position(|x| x.cg == g.cg).unwrap()];
                    let lag = if ch.topic == "/measurement" {
                        *before as u64
                    } else {
                        (*before as u64).div_ceil(2)
                    };
                    assert!(lag <= was);
                    lagging[at..at + 8].copy_from_slice(&lag.to_le_bytes());
                }
                let back = read_mdf4_bytes(&path, &lagging).unwrap();
                assert_eq!(back.topic("/measurement").unwrap().t.len(), *before);
            }
            previous = Some((bytes, k as usize));
        }
        log.finish().unwrap();
        let done = std::fs::read(&path).unwrap();
        assert_eq!(
            done,
            previous.unwrap().0,
            "finish after a flush adds nothing"
        );
        std::fs::remove_file(&path).unwrap();
    }

    /// Pending records past AUTO_FLUSH_BYTES reach the file without a flush.
    #[test]
    fn large_runs_flush_themselves() {
        let dir = temp_dir("auto");
        let path = dir.join("auto.mf4");
        const CH: [Channel; 1] = [Channel::new("/measurement", &["theta_mot", "m_tb"])];
        let mut log = Mdf4Log::create(&path, &CH, &[]).unwrap();
        let per = 24;
        let n = AUTO_FLUSH_BYTES / per + 2;
        for k in 0..n {
            log.write(k as f64 * 1e-3, 0, &[1.0, 2.0]).unwrap();
        }
        let bytes = std::fs::read(&path).unwrap();
        let on_disk = read_mdf4_bytes(&path, &bytes).unwrap();
        let m = on_disk.topic("/measurement").unwrap().t.len();
        assert!(m > 0 && m < n, "{m} of {n} records on disk before finish");
        log.finish().unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(
            read_mdf4_bytes(&path, &bytes)
                .unwrap()
                .topic("/measurement")
                .unwrap()
                .t
                .len(),
            n
        );
        std::fs::remove_file(&path).unwrap();
    }

    /// The logger's raw-frame channels are written as ASAM CAN bus
    /// logging (a data-frame and a remote-frame group, `Dir` from the
    /// channel) and read back by the bus-logging reader frame for frame;
    /// the signal groups beside them are unchanged, and a record that is
    /// no CAN frame is an error naming the channel.
    #[test]
    fn frame_channels_are_written_as_can_bus_logging() {
        use crate::log::candump::Direction;
        let dir = temp_dir("bus");
        let path = dir.join("frames.mf4");
        let mut chans = FRAME_CHANNELS.to_vec();
        chans.push(Channel::new("/measurement", &["theta_mot", "m_tb"]));
        let mut log = Mdf4Log::create(&path, &chans, &[]).unwrap();
        /// (t, channel, id, extended, remote, dlc, bytes)
        type Row = (f64, usize, u32, bool, bool, u8, &'static [u8]);
        let frames: [Row; 5] = [
            (0.001, 1, 0x201, false, false, 8, &[1, 2, 3, 4, 5, 6, 7, 8]),
            (0.0015, 0, 0x211, false, false, 6, &[9, 8, 7, 6, 5, 4]),
            (0.002, 1, 0x06E, false, true, 8, &[]),
            (0.0025, 0, 0x1ABC_DEF0, true, false, 0, &[]),
            (0.003, 0, 0x7FF, false, false, 1, &[0xFF]),
        ];
        for (k, (t, ch, id, ext, rtr, dlc, bytes)) in frames.iter().enumerate() {
            let mut v = vec![
                f64::from(*id),
                f64::from(u8::from(*ext)),
                f64::from(u8::from(*rtr)),
                f64::from(*dlc),
            ];
            v.extend((0..8).map(|i| f64::from(bytes.get(i).copied().unwrap_or(0))));
            log.write(*t, *ch, &v).unwrap();
            log.write(*t, 2, &[k as f64, -(k as f64)]).unwrap();
            if k == 2 {
                log.flush().unwrap();
            }
        }
        let mut bad = vec![2048.0, 0.0, 0.0, 8.0];
        bad.extend([0.0; 8]);
        let e = log.write(0.004, 0, &bad).unwrap_err().to_string();
        assert!(e.contains("/can/rx") && e.contains("id 2048"), "{e}");
        bad[0] = 1.0;
        bad[3] = 9.0;
        let e = log.write(0.004, 1, &bad).unwrap_err().to_string();
        assert!(e.contains("/can/tx") && e.contains("dlc 9"), "{e}");
        log.finish().unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let (sig, back) = read_mdf4_with_frames(&path, &bytes).unwrap();
        let m = sig.topic("/measurement").unwrap();
        assert_eq!(m.t.len(), 5);
        assert_eq!(m.values[1][4], -4.0);
        assert_eq!(back.len(), frames.len());
        let start = back[0].entry.time - Duration::from_secs_f64(0.001);
        for (got, (t, ch, id, ext, rtr, dlc, data)) in back.iter().zip(&frames) {
            let e = &got.entry;
            let f = e.frame().expect("a data or remote frame");
            assert_eq!(f.raw_id(), *id);
            assert_eq!(f.is_extended(), *ext);
            assert_eq!(f.is_remote_frame(), *rtr);
            assert_eq!(f.dlc(), usize::from(*dlc));
            if !rtr {
                assert_eq!(f.data(), *data);
            }
            let want = if *ch == 0 {
                Direction::Rx
            } else {
                Direction::Tx
            };
            assert_eq!(e.direction, Some(want));
            let dt = (e.time.as_secs_f64() - start.as_secs_f64() - t).abs();
            assert!(dt < 1e-6, "{dt}");
        }
        std::fs::remove_file(&path).unwrap();
    }

    /// Fuzz find (`fuzz/fuzz_targets/mdf4.rs`, 23 077 runs): a data group
    /// with no links at all (so no channel group) made the reader index
    /// its first link and panic. Now it ends the chain; a chain of empty
    /// groups that loops is an error.
    #[test]
    fn a_data_group_without_links_is_not_a_panic() {
        let path = Path::new("fuzz.mf4");
        let mut b = Blocks::at(0);
        b.buf.extend_from_slice(b"MDF     4.10    sbw     ");
        b.buf.extend_from_slice(&[0; 4]);
        b.buf.extend_from_slice(&410u16.to_le_bytes());
        b.buf.resize(64, 0);
        let hd = b.block(b"HD", &[0; 6], &[0; 32]);
        let dg = b.block(b"DG", &[], &[0; 8]);
        b.patch(hd, 0, dg);
        let (log, frames) = read_mdf4_with_frames(path, &b.buf).unwrap();
        assert!(log.topics.is_empty() && frames.is_empty());
        // A DG whose next link is itself, with no channel group: a loop.
        let mut b2 = Blocks::at(0);
        b2.buf.extend_from_slice(&b.buf[..64]);
        let hd = b2.block(b"HD", &[0; 6], &[0; 32]);
        let dg = b2.block(b"DG", &[0, 0, 0, 0], &[0; 8]);
        b2.patch(hd, 0, dg);
        b2.patch(dg, 0, dg);
        let e = read_mdf4_with_frames(path, &b2.buf)
            .unwrap_err()
            .to_string();
        assert!(e.contains("loops"), "{e}");
    }
}
