//! Recovering an MCAP log whose writer never finished (`sbw log recover`).
//!
//! A log cut off by `kill -9`, a crash or a full disk has no summary, no
//! footer and possibly half a record at its end; the seeking readers (this
//! crate's [`read`](super::read), Foxglove, the Python `make_reader`)
//! refuse it. [`recover`] reads it front to back without seeking — the
//! 8 magic bytes, then one record at a time (opcode, length, body), chunks
//! decompressed one at a time — and writes every complete record it finds
//! into a new, complete MCAP file: schemas, channels, messages (from
//! complete chunks or top-level), metadata and attachments; indexes and
//! summary records are rebuilt by the writer, not copied.
//!
//! Reading stops at the first record that is not complete (the file ends
//! inside it: [`End::Truncated`]) or not sound ([`End::Damaged`]: a length
//! prefix that lies, a chunk that does not decompress to its declared size
//! or fails its CRC, a channel naming an unknown schema); everything from
//! there on is dropped and counted. A chunk is kept whole or not at all.
//! Every record passes [`guard::check_record`] before the `mcap` crate
//! parses it, and a chunk is decompressed only up to its declared size
//! (at most [`guard::MAX_CHUNK_BYTES`]), so a corrupted length costs an
//! error, not an allocation of the size it declares. Memory is one record
//! (and one decompressed chunk) at a time.
//!
//! ```no_run
//! use std::path::Path;
//! use sbw_can::log::recover::recover;
//! let r = recover(Path::new("killed.mcap"), Path::new("fixed.mcap")).unwrap();
//! println!("{r}"); // messages per channel, bytes dropped and why
//! assert_eq!(r.messages(), r.channels.iter().map(|c| c.messages).sum::<u64>());
//! ```

use std::collections::BTreeMap;
use std::fmt;
use std::fs::File;
use std::io::{self, BufReader, BufWriter, Read, Seek, Write};
use std::path::{Path, PathBuf};

use super::guard::{self, op, RecordError, RECORD_HEADER};

/// The largest top-level record read into memory \[bytes\] (1 GiB). A
/// record is read only if the file really holds that many bytes after it.
pub const MAX_RECORD_BYTES: u64 = 1 << 30;

/// Messages recovered on one channel.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ChannelCount {
    /// The channel id.
    pub id: u16,
    /// Its topic.
    pub topic: String,
    /// Messages kept.
    pub messages: u64,
}

/// Where and why reading stopped.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum End {
    /// The data section ended (a DataEnd or Footer record): the file was
    /// complete, it is rewritten as it was.
    Complete,
    /// The file ends exactly after a complete record (no summary).
    Clean,
    /// The file ends inside a record.
    Truncated {
        /// The record's name.
        record: &'static str,
        /// Where it starts \[byte\].
        offset: u64,
        /// What is missing.
        message: String,
    },
    /// A complete but unsound record; it and everything after it dropped.
    Damaged(RecordError),
}

impl fmt::Display for End {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            End::Complete => f.write_str("the file was complete (it has its summary)"),
            End::Clean => f.write_str("the file ends after a complete record, without its summary"),
            End::Truncated {
                record,
                offset,
                message,
            } => write!(
                f,
                "cut off inside the {record} record at byte {offset}: {message}"
            ),
            End::Damaged(e) => write!(f, "damaged: {e}"),
        }
    }
}

/// What [`recover`] found and kept.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Recovery {
    /// Size of the input \[bytes\].
    pub file_bytes: u64,
    /// Bytes of the input up to the end of the last record kept.
    pub kept_bytes: u64,
    /// Where and why reading stopped.
    pub end: End,
    /// Messages per channel, by channel id (channels without messages
    /// included).
    pub channels: Vec<ChannelCount>,
    /// Schemas kept.
    pub schemas: usize,
    /// Metadata records kept.
    pub metadata: usize,
    /// Attachments kept.
    pub attachments: usize,
    /// Complete chunks read.
    pub chunks: u64,
    /// Index, summary and unknown records skipped (the writer makes its own).
    pub skipped: u64,
    /// Messages dropped because their channel was never declared.
    pub orphans: u64,
    /// Log time of the earliest and the latest message kept \[ns\].
    pub time_range: Option<(u64, u64)>,
}

impl Recovery {
    /// Messages kept, all channels.
    #[must_use]
    pub fn messages(&self) -> u64 {
        self.channels.iter().map(|c| c.messages).sum()
    }

    /// Bytes at the end of the input that were dropped (0 for a complete
    /// file, whose summary is rebuilt rather than dropped).
    #[must_use]
    pub fn dropped_bytes(&self) -> u64 {
        match self.end {
            End::Complete => 0,
            _ => self.file_bytes - self.kept_bytes,
        }
    }

    /// Messages kept on `topic`.
    #[must_use]
    pub fn messages_on(&self, topic: &str) -> u64 {
        self.channels
            .iter()
            .filter(|c| c.topic == topic)
            .map(|c| c.messages)
            .sum()
    }
}

impl fmt::Display for Recovery {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "read {} of {} bytes; {} trailing bytes dropped; {}",
            self.kept_bytes,
            self.file_bytes,
            self.dropped_bytes(),
            self.end
        )?;
        write!(
            f,
            "recovered {} messages from {} chunks, {} schemas, {} channels, {} metadata, {} attachments",
            self.messages(),
            self.chunks,
            self.schemas,
            self.channels.len(),
            self.metadata,
            self.attachments
        )?;
        if let Some((a, b)) = self.time_range {
            write!(
                f,
                ", log time {:.3}–{:.3} s",
                a as f64 * 1e-9,
                b as f64 * 1e-9
            )?;
        }
        if self.orphans > 0 {
            write!(
                f,
                "; {} messages of undeclared channels dropped",
                self.orphans
            )?;
        }
        for c in &self.channels {
            write!(f, "\n  {:<24} {:>10} messages", c.topic, c.messages)?;
        }
        Ok(())
    }
}

/// Why nothing could be recovered.
#[derive(Debug)]
pub enum Failure {
    /// The input could not be read.
    Read(io::Error),
    /// The output could not be written.
    Write(String),
    /// The input is empty.
    Empty,
    /// The input does not start with the MCAP magic bytes.
    NotMcap,
    /// The input ends (or is damaged) before its Header record is complete.
    NoHeader {
        /// Size of the input \[bytes\].
        bytes: u64,
        /// What is wrong.
        message: String,
    },
    /// `--out` names the input.
    SameFile,
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Failure::Read(e) => write!(f, "cannot read: {e}"),
            Failure::Write(e) => write!(f, "cannot write the recovered log: {e}"),
            Failure::Empty => f.write_str("empty file: nothing to recover"),
            Failure::NotMcap => f.write_str(
                "not an MCAP file (it does not start with the MCAP magic bytes): nothing to recover",
            ),
            Failure::NoHeader { bytes, message } => write!(
                f,
                "MCAP file of {bytes} bytes without a complete Header record ({message}): nothing to recover"
            ),
            Failure::SameFile => {
                f.write_str("the output is the input: give --out another file name")
            }
        }
    }
}

/// A [`Failure`] and the file it concerns.
#[derive(Debug)]
pub struct RecoverError {
    /// The input, or the output for [`Failure::Write`].
    pub path: PathBuf,
    /// What went wrong.
    pub failure: Failure,
}

impl fmt::Display for RecoverError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.path.display(), self.failure)
    }
}

impl std::error::Error for RecoverError {}

/// Read as much of `buf` as the input has; the count read.
fn read_up_to(input: &mut impl Read, buf: &mut [u8]) -> io::Result<usize> {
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

#[derive(Clone, PartialEq, Eq)]
struct SchemaInfo {
    name: String,
    encoding: String,
    data: Vec<u8>,
}

#[derive(Clone, PartialEq, Eq)]
struct ChannelInfo {
    schema_id: u16,
    topic: String,
    encoding: String,
    metadata: BTreeMap<String, String>,
}

/// The schemas and channels declared so far.
#[derive(Clone, Default)]
struct Registry {
    schemas: BTreeMap<u16, SchemaInfo>,
    channels: BTreeMap<u16, ChannelInfo>,
}

/// What to write for one record that passed every check.
enum Action<'a> {
    Schema(u16),
    Channel(u16),
    Message(mcap::records::MessageHeader, &'a [u8]),
    Metadata(mcap::records::Metadata),
    Attachment(mcap::Attachment<'a>),
    Orphan,
    Skip,
}

impl Registry {
    /// Check one record (already past [`guard::check_record`]) against
    /// what is declared, declare what it declares, and say what to write.
    fn admit<'a>(&mut self, opcode: u8, body: &'a [u8]) -> Result<Action<'a>, String> {
        let rec = mcap::parse_record(opcode, body).map_err(|e| e.to_string())?;
        Ok(match rec {
            mcap::records::Record::Schema { header, data } => {
                if header.id == 0 {
                    return Err("schema id 0 is reserved".into());
                }
                let info = SchemaInfo {
                    name: header.name,
                    encoding: header.encoding,
                    data: data.into_owned(),
                };
                match self.schemas.get(&header.id) {
                    Some(old) if *old != info => {
                        return Err(format!("schema {} redefined differently", header.id))
                    }
                    _ => {
                        self.schemas.insert(header.id, info);
                    }
                }
                Action::Schema(header.id)
            }
            mcap::records::Record::Channel(c) => {
                if c.schema_id != 0 && !self.schemas.contains_key(&c.schema_id) {
                    return Err(format!(
                        "channel {} ({}) names schema {}, which was not declared",
                        c.id, c.topic, c.schema_id
                    ));
                }
                let info = ChannelInfo {
                    schema_id: c.schema_id,
                    topic: c.topic,
                    encoding: c.message_encoding,
                    metadata: c.metadata,
                };
                match self.channels.get(&c.id) {
                    Some(old) if *old != info => {
                        return Err(format!("channel {} redefined differently", c.id))
                    }
                    _ => {
                        self.channels.insert(c.id, info);
                    }
                }
                Action::Channel(c.id)
            }
            mcap::records::Record::Message { header, .. } => {
                if self.channels.contains_key(&header.channel_id) {
                    // The data: what follows the 22-byte header (checked).
                    Action::Message(header, &body[22..])
                } else {
                    Action::Orphan
                }
            }
            mcap::records::Record::Metadata(m) => Action::Metadata(m),
            mcap::records::Record::Attachment { header, data, .. } => {
                Action::Attachment(mcap::Attachment {
                    log_time: header.log_time,
                    create_time: header.create_time,
                    name: header.name,
                    media_type: header.media_type,
                    data,
                })
            }
            _ => Action::Skip,
        })
    }
}

/// The recovery in progress: what was declared, counted and written.
struct Out<W: Write + Seek> {
    writer: mcap::Writer<W>,
    registry: Registry,
    written: Registry,
    counts: BTreeMap<u16, u64>,
    r: Recovery,
}

impl<W: Write + Seek> Out<W> {
    fn apply(&mut self, actions: Vec<Action<'_>>) -> Result<(), Failure> {
        let werr = |e: mcap::McapError| Failure::Write(e.to_string());
        for a in actions {
            match a {
                Action::Schema(id) => {
                    if !self.written.schemas.contains_key(&id) {
                        let s = &self.registry.schemas[&id];
                        self.writer
                            .add_schema_with_id(id, &s.name, &s.encoding, &s.data)
                            .map_err(werr)?;
                        self.written.schemas.insert(id, s.clone());
                        self.r.schemas += 1;
                    }
                }
                Action::Channel(id) => {
                    if !self.written.channels.contains_key(&id) {
                        let c = &self.registry.channels[&id];
                        self.writer
                            .add_channel_with_id(
                                id,
                                c.schema_id,
                                &c.topic,
                                &c.encoding,
                                &c.metadata,
                            )
                            .map_err(werr)?;
                        self.written.channels.insert(id, c.clone());
                        self.counts.entry(id).or_insert(0);
                    }
                }
                Action::Message(header, data) => {
                    self.writer
                        .write_to_known_channel(&header, data)
                        .map_err(werr)?;
                    *self.counts.entry(header.channel_id).or_insert(0) += 1;
                    let t = header.log_time;
                    self.r.time_range = Some(match self.r.time_range {
                        None => (t, t),
                        Some((a, b)) => (a.min(t), b.max(t)),
                    });
                }
                Action::Metadata(m) => {
                    self.writer.write_metadata(&m).map_err(werr)?;
                    self.r.metadata += 1;
                }
                Action::Attachment(a) => {
                    self.writer.attach(&a).map_err(werr)?;
                    self.r.attachments += 1;
                }
                Action::Orphan => self.r.orphans += 1,
                Action::Skip => self.r.skipped += 1,
            }
        }
        Ok(())
    }

    /// Admit one top-level record (a chunk: all of its records, or none),
    /// then write it. `Err(Ok(e))` for a damaged record.
    fn record(
        &mut self,
        opcode: u8,
        offset: u64,
        body: &[u8],
        scratch: &mut Vec<u8>,
    ) -> Result<Result<(), RecordError>, Failure> {
        let damaged =
            |record: &'static str, chunk: Option<u64>, at: u64, message: String| RecordError {
                record,
                opcode,
                offset: at,
                chunk,
                message,
            };
        if let Err(m) = guard::check_record(opcode, body) {
            return Ok(Err(damaged(guard::record_name(opcode), None, offset, m)));
        }
        let mut tentative = self.registry.clone();
        let mut actions = Vec::new();
        if opcode == op::CHUNK {
            let name = "Chunk";
            let fields = match guard::chunk_fields(body) {
                Ok(f) => f,
                Err(m) => return Ok(Err(damaged(name, None, offset, m))),
            };
            let data = match guard::chunk_data(&fields, scratch) {
                Ok(d) => d,
                Err(m) => return Ok(Err(damaged(name, None, offset, m))),
            };
            if fields.uncompressed_crc != 0 {
                let crc = crc32fast::hash(data);
                if crc != fields.uncompressed_crc {
                    return Ok(Err(damaged(
                        name,
                        None,
                        offset,
                        format!(
                            "CRC of the records {crc:#010x}, the chunk says {:#010x}",
                            fields.uncompressed_crc
                        ),
                    )));
                }
            }
            let walked = guard::walk_records(data, 0, Some(offset), |r| {
                let a = tentative.admit(r.opcode, r.body).map_err(|m| RecordError {
                    record: guard::record_name(r.opcode),
                    opcode: r.opcode,
                    offset: r.offset,
                    chunk: Some(offset),
                    message: m,
                })?;
                actions.push(a);
                Ok(())
            });
            if let Err(e) = walked {
                return Ok(Err(e));
            }
            self.r.chunks += 1;
        } else {
            match tentative.admit(opcode, body) {
                Ok(a) => actions.push(a),
                Err(m) => return Ok(Err(damaged(guard::record_name(opcode), None, offset, m))),
            }
        }
        self.registry = tentative;
        self.apply(actions)?;
        Ok(Ok(()))
    }
}

/// Recover `input` (`len` bytes, read front to back) into `out`. Returns
/// what was kept and the output; the output is a complete MCAP file.
pub fn recover_from<R: Read, W: Write + Seek>(
    mut input: R,
    len: u64,
    out: W,
) -> Result<(Recovery, W), Failure> {
    let mut magic = [0u8; 8];
    let got = read_up_to(&mut input, &mut magic).map_err(Failure::Read)?;
    if got == 0 {
        return Err(Failure::Empty);
    }
    if magic[..got] != mcap::MAGIC[..got] {
        return Err(Failure::NotMcap);
    }
    let no_header = |message: String| Failure::NoHeader {
        bytes: len.max(got as u64),
        message,
    };
    if got < magic.len() {
        return Err(no_header(format!("only {got} of the 8 magic bytes")));
    }
    let mut pos = magic.len() as u64;
    let mut body = Vec::new();
    let mut scratch = Vec::new();

    // One record: `Ok(None)` at the end of the file, `Err(end)` when it is
    // cut off.
    let next = |input: &mut R,
                pos: u64,
                body: &mut Vec<u8>|
     -> Result<Option<u8>, Result<End, Failure>> {
        let mut head = [0u8; RECORD_HEADER];
        let got = read_up_to(input, &mut head).map_err(|e| Err(Failure::Read(e)))?;
        if got == 0 {
            return Ok(None);
        }
        let opcode = head[0];
        let record = guard::record_name(opcode);
        let cut = |message: String| {
            Err(Ok(End::Truncated {
                record,
                offset: pos,
                message,
            }))
        };
        if got < RECORD_HEADER {
            return cut(format!(
                "its opcode and length need {RECORD_HEADER} bytes, {got} remain"
            ));
        }
        let mut l = [0u8; 8];
        l.copy_from_slice(&head[1..]);
        let n = u64::from_le_bytes(l);
        let remain = len.saturating_sub(pos + RECORD_HEADER as u64);
        if n == u64::MAX {
            return cut(format!(
                "its length is the writer's placeholder (never finished); {remain} bytes remain"
            ));
        }
        if n > remain {
            return cut(format!("it claims {n} bytes, {remain} remain"));
        }
        if n > MAX_RECORD_BYTES {
            return Err(Ok(End::Damaged(RecordError {
                record,
                opcode,
                offset: pos,
                chunk: None,
                message: format!("{n} bytes, more than this reader's limit of {MAX_RECORD_BYTES}"),
            })));
        }
        body.clear();
        body.resize(n as usize, 0);
        let got = read_up_to(input, body).map_err(|e| Err(Failure::Read(e)))?;
        if got < body.len() {
            // The file shrank while it was read.
            return cut(format!("it claims {n} bytes, {got} remain"));
        }
        Ok(Some(opcode))
    };

    // The Header first: its profile and library name the output.
    let header = match next(&mut input, pos, &mut body) {
        Ok(Some(op::HEADER)) => match guard::check_record(op::HEADER, &body)
            .and_then(|()| mcap::parse_record(op::HEADER, &body).map_err(|e| e.to_string()))
        {
            Ok(mcap::records::Record::Header(h)) => h,
            Ok(_) => unreachable!("a Header opcode parses as a Header"),
            Err(m) => return Err(no_header(m)),
        },
        Ok(Some(other)) => {
            return Err(no_header(format!(
                "the first record is a {} record (opcode {other:#04x})",
                guard::record_name(other)
            )))
        }
        Ok(None) => return Err(no_header("the file ends after the magic".into())),
        Err(Ok(end)) => return Err(no_header(end.to_string())),
        Err(Err(f)) => return Err(f),
    };
    pos += (RECORD_HEADER + body.len()) as u64;
    let library = if header.library.is_empty() {
        concat!("sbw log recover ", env!("CARGO_PKG_VERSION")).to_string()
    } else {
        format!(
            "{}; recovered by sbw {}",
            header.library,
            env!("CARGO_PKG_VERSION")
        )
    };
    let writer = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .profile(header.profile)
        .library(library)
        .create(out)
        .map_err(|e| Failure::Write(e.to_string()))?;
    let mut o = Out {
        writer,
        registry: Registry::default(),
        written: Registry::default(),
        counts: BTreeMap::new(),
        r: Recovery {
            file_bytes: len,
            kept_bytes: pos,
            end: End::Clean,
            channels: Vec::new(),
            schemas: 0,
            metadata: 0,
            attachments: 0,
            chunks: 0,
            skipped: 0,
            orphans: 0,
            time_range: None,
        },
    };
    let end = loop {
        let opcode = match next(&mut input, pos, &mut body) {
            Ok(Some(opcode)) => opcode,
            Ok(None) => break End::Clean,
            Err(Ok(end)) => break end,
            Err(Err(f)) => return Err(f),
        };
        if let Err(e) = o.record(opcode, pos, &body, &mut scratch)? {
            break End::Damaged(e);
        }
        pos += (RECORD_HEADER + body.len()) as u64;
        o.r.kept_bytes = pos;
        if opcode == op::DATA_END || opcode == op::FOOTER {
            o.r.kept_bytes = len;
            break End::Complete;
        }
    };
    o.writer
        .finish()
        .map_err(|e| Failure::Write(e.to_string()))?;
    let mut r = o.r;
    r.end = end;
    r.channels = o
        .counts
        .iter()
        .map(|(&id, &messages)| ChannelCount {
            id,
            topic: o.written.channels[&id].topic.clone(),
            messages,
        })
        .collect();
    Ok((r, o.writer.into_inner()))
}

/// Recover the MCAP file `input` into `output` (a new file: written under
/// a temporary name, then renamed, so a failed recovery leaves no partial
/// output).
pub fn recover(input: &Path, output: &Path) -> Result<Recovery, RecoverError> {
    let in_err = |failure| RecoverError {
        path: input.to_path_buf(),
        failure,
    };
    let out_err = |failure| RecoverError {
        path: output.to_path_buf(),
        failure,
    };
    let file = File::open(input).map_err(|e| in_err(Failure::Read(e)))?;
    let len = file.metadata().map_err(|e| in_err(Failure::Read(e)))?.len();
    if let (Ok(a), Ok(b)) = (input.canonicalize(), output.canonicalize()) {
        if a == b {
            return Err(in_err(Failure::SameFile));
        }
    }
    let mut partial = output.as_os_str().to_owned();
    partial.push(".partial");
    let partial = PathBuf::from(partial);
    let out = File::create(&partial).map_err(|e| out_err(Failure::Write(e.to_string())))?;
    let result = recover_from(BufReader::new(file), len, BufWriter::new(out));
    let done = result
        .map_err(|f| match f {
            Failure::Write(_) => out_err(f),
            f => in_err(f),
        })
        .and_then(|(r, w)| {
            let file = w
                .into_inner()
                .map_err(|e| out_err(Failure::Write(e.error().to_string())))?;
            file.sync_all()
                .map_err(|e| out_err(Failure::Write(e.to_string())))?;
            std::fs::rename(&partial, output)
                .map_err(|e| out_err(Failure::Write(e.to_string())))?;
            Ok(r)
        });
    if done.is_err() {
        let _ = std::fs::remove_file(&partial);
    }
    done
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::log::{Channel, Log};
    use std::io::Cursor;

    const CHANNELS: [Channel; 2] = [Channel::new("/a", &["x"]), Channel::new("/b", &["y", "z"])];

    /// A finished log of `n` periods, flushed (a chunk closed) every
    /// `every` periods.
    fn log(name: &str, n: usize, every: usize) -> Vec<u8> {
        let d = std::env::temp_dir().join(format!("sbw-recover-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let p = d.join(name);
        let mut l = Log::create(&p, &CHANNELS, &[("k", "v".into())]).unwrap();
        for k in 0..n {
            let t = k as f64 * 1e-3;
            l.write(t, 0, &[k as f64]).unwrap();
            l.write(t, 1, &[1.0, -(k as f64)]).unwrap();
            if (k + 1) % every == 0 {
                l.flush().unwrap();
            }
        }
        l.finish().unwrap();
        std::fs::read(p).unwrap()
    }

    fn run(bytes: &[u8]) -> Result<(Recovery, Vec<u8>), Failure> {
        recover_from(bytes, bytes.len() as u64, Cursor::new(Vec::new()))
            .map(|(r, w)| (r, w.into_inner()))
    }

    #[test]
    fn a_complete_log_is_rewritten_whole() {
        let bytes = log("whole.mcap", 500, 100);
        let (r, out) = run(&bytes).unwrap();
        assert_eq!(r.end, End::Complete);
        assert_eq!((r.messages_on("/a"), r.messages_on("/b")), (500, 500));
        assert_eq!((r.schemas, r.metadata, r.dropped_bytes()), (2, 1, 0));
        assert_eq!(r.time_range, Some((0, 499_000_000)));
        let back = crate::log::read::read_mcap_bytes(Path::new("out.mcap"), &out).unwrap();
        assert_eq!(back.metadata["k"], "v");
        assert_eq!(back.signal("/b", "z").unwrap().1[7], -7.0);
    }

    #[test]
    fn every_cut_keeps_the_complete_chunks_before_it() {
        let bytes = log("cut.mcap", 1000, 100);
        // The data section: cut anywhere before the DataEnd record.
        let mut last = 0;
        let mut saw_truncated = false;
        for cut in (64..bytes.len() * 3 / 4).step_by(97) {
            let (r, out) = run(&bytes[..cut]).unwrap_or_else(|f| panic!("{cut}: {f}"));
            assert!(r.kept_bytes <= cut as u64 && r.dropped_bytes() == cut as u64 - r.kept_bytes);
            assert!(
                matches!(r.end, End::Clean | End::Truncated { .. }),
                "{cut}: {}",
                r.end
            );
            saw_truncated |= matches!(r.end, End::Truncated { .. });
            let n = r.messages_on("/a");
            // Whole flushes only, and never fewer than at a shorter cut.
            assert_eq!(n % 100, 0, "{cut}: {n}");
            assert_eq!(n, r.messages_on("/b"), "{cut}");
            assert!(n >= last, "{cut}: {n} < {last}");
            last = n;
            let back = crate::log::read::read_mcap_bytes(Path::new("out.mcap"), &out)
                .unwrap_or_else(|e| panic!("{cut}: {e}"));
            if n > 0 {
                assert_eq!(back.topic("/a").unwrap().t.len() as u64, n);
            }
        }
        assert!(saw_truncated && last >= 700, "{last}");
    }

    #[test]
    fn bad_inputs_are_failures() {
        assert!(matches!(run(b""), Err(Failure::Empty)));
        assert!(matches!(run(b"hello, world"), Err(Failure::NotMcap)));
        assert!(matches!(run(b"\x89MCA"), Err(Failure::NoHeader { .. })));
        let e = run(b"\x89MCAP0\r\n").unwrap_err();
        assert!(e.to_string().contains("ends after the magic"), "{e}");
        let bytes = log("short.mcap", 10, 100);
        let e = run(&bytes[..12]).unwrap_err();
        assert!(e.to_string().contains("without a complete Header"), "{e}");
    }

    #[test]
    fn a_lying_length_inside_a_kept_region_stops_there() {
        let bytes = log("lie.mcap", 300, 100);
        // The Metadata record (named `sbw` by the writer): make its map lie.
        let at = bytes
            .windows(7)
            .position(|w| w == b"\x03\0\0\0sbw")
            .expect("the metadata name");
        let mut bad = bytes.clone();
        bad[at + 7..at + 11].copy_from_slice(&4_000_000_000u32.to_le_bytes());
        let (r, _) = run(&bad).unwrap();
        let End::Damaged(e) = &r.end else {
            panic!("{}", r.end)
        };
        assert_eq!(e.record, "Metadata");
        assert!(e.message.contains("claims 4000000000 bytes"), "{e}");
        assert_eq!(r.kept_bytes, e.offset);
    }
}
