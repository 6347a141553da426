//! MCAP writer: one JSON-schema channel per [`Channel`], zstd-compressed
//! chunks, a metadata record `sbw` with the run's parameters.
//!
//! # Crash safety
//!
//! Chunks are compressed in memory (the writer never seeks back into the
//! file, `mcap::WriteOptions::disable_seeking`) and reach the file only
//! whole, so the file on disk is always a run of complete records, except
//! when the process dies inside a `write` call. [`McapLog::flush`] closes
//! the current chunk and hands everything to the operating system
//! (`mcap::Writer::flush`, then the `BufWriter`), and, with
//! [`LogOptions::fsync`], to the disk (`fsync`). A log killed between two
//! flushes (`kill -9`, a panic that aborts, an out-of-memory kill) then
//! lacks only what came after the last flush and its summary; `sbw log
//! recover` (`sbw_can::log::recover`) rewrites it as a complete file. Without
//! `fsync` the data survives the process but not a power cut before the
//! kernel writes it back (typically within 30 s on Linux); with it each
//! flush waits for the disk (milliseconds on an SSD, far more on an SD
//! card), on the logging thread only.
//!
//! # Why not the Foxglove SDK's MCAP writer
//!
//! `sbw run --live` serves the same channels with the `foxglove` SDK,
//! whose `McapWriter` is a sink on the SDK's `Context`: every message
//! logged to a channel goes to the WebSocket server and the file alike.
//! It was evaluated as a replacement (foxglove 0.25.3) and not taken:
//!
//! - **Crash safety would not improve and is ours either way.** The SDK
//!   writer is `mcap::Writer` over a `BufWriter<File>`; its `flush` closes
//!   the chunk like ours, and `McapWriteOptions` does have
//!   `disable_seeking`, so the same guarantee needs the same `LogFile`
//!   wrapper (position-only `Seek`, `fsync` at flush) passed through
//!   `McapWriter::create`. What the SDK would add is the routing, not
//!   the file handling.
//! - **`sbw-can` must log without the SDK.** This module is the library's,
//!   used by firmware-adjacent and headless users who build without the
//!   `live` feature; the SDK brings tokio and a second copy
//!   of `mcap` (0.25, against the 0.26 the reader, [`super::guard`] and
//!   [`super::recover`] use). Switching would split MCAP logging off
//!   [`super::Log`] (which also writes CSV and MDF4 behind one interface)
//!   into the binary.
//! - **The record-length guard is on the reading side** and is unaffected
//!   by which writer made the file.
//!
//! The live view therefore taps the logger thread's records
//! ([`super::thread::RecordTap`]) and this writer stays; both see the same
//! records, so the file and the view cannot disagree.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::fs::File;
use std::io::{self, BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use super::{check_write, Channel, LogError, LogOptions};

/// The file under the MCAP writer: buffered, and a `Seek` that only
/// reports its position (the writer runs with `disable_seeking`, so it
/// asks for the position but never moves it). `flush` empties the buffer
/// and, if asked, `fsync`s.
struct LogFile {
    out: BufWriter<File>,
    pos: u64,
    fsync: bool,
}

impl Write for LogFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let n = self.out.write(buf)?;
        self.pos += n as u64;
        Ok(n)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.out.flush()?;
        if self.fsync {
            self.out.get_ref().sync_data()?;
        }
        Ok(())
    }
}

impl Seek for LogFile {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        match pos {
            SeekFrom::Current(0) | SeekFrom::End(0) => Ok(self.pos),
            SeekFrom::Start(p) if p == self.pos => Ok(self.pos),
            _ => Err(io::Error::new(
                io::ErrorKind::Unsupported,
                "the MCAP log is written without seeking",
            )),
        }
    }

    fn stream_position(&mut self) -> io::Result<u64> {
        Ok(self.pos)
    }
}

/// An MCAP log being written.
pub struct McapLog {
    path: PathBuf,
    writer: mcap::Writer<LogFile>,
    channels: Vec<Channel>,
    ids: Vec<u16>,
    sequence: u32,
    last_t: f64,
    buf: String,
}

fn mcap_err(path: &Path, e: mcap::McapError) -> LogError {
    match e {
        mcap::McapError::Io(source) => LogError::io(path)(source),
        other => LogError::Mcap {
            path: path.to_path_buf(),
            message: other.to_string(),
        },
    }
}

impl McapLog {
    create_with_default_options!(
        /// Create the file and declare the channels and metadata (with the
        /// default [`LogOptions`]).
        &Path
    );

    /// Create the file and declare the channels and metadata, then
    /// [`flush`](Self::flush) so that even a log killed at once has its
    /// header, schemas, channels and metadata on disk.
    pub fn create_with(
        path: &Path,
        channels: &[Channel],
        metadata: &[(&str, String)],
        options: LogOptions,
    ) -> Result<Self, LogError> {
        let file = File::create(path).map_err(LogError::io(path))?;
        let out = LogFile {
            out: BufWriter::new(file),
            pos: 0,
            fsync: options.fsync,
        };
        let mut writer = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .profile("")
            .library(concat!("sbw ", env!("CARGO_PKG_VERSION")))
            // Chunks are built in memory and written whole (module docs).
            .disable_seeking(true)
            .create(out)
            .map_err(|e| mcap_err(path, e))?;
        let mut ids = Vec::with_capacity(channels.len());
        for ch in channels {
            let schema = writer
                .add_schema(
                    ch.topic.trim_start_matches('/'),
                    "jsonschema",
                    ch.json_schema().as_bytes(),
                )
                .map_err(|e| mcap_err(path, e))?;
            let id = writer
                .add_channel(schema, ch.topic, "json", &BTreeMap::new())
                .map_err(|e| mcap_err(path, e))?;
            ids.push(id);
        }
        let meta = mcap::records::Metadata {
            name: "sbw".into(),
            metadata: metadata
                .iter()
                .map(|(k, v)| ((*k).to_string(), v.clone()))
                .collect(),
        };
        writer
            .write_metadata(&meta)
            .map_err(|e| mcap_err(path, e))?;
        let mut log = McapLog {
            path: path.to_path_buf(),
            writer,
            channels: channels.to_vec(),
            ids,
            sequence: 0,
            last_t: 0.0,
            buf: String::with_capacity(256),
        };
        log.flush()?;
        Ok(log)
    }

    /// Close the current chunk and hand the file's buffered bytes to the
    /// operating system (and, with [`LogOptions::fsync`], to the disk):
    /// what was written so far survives the process being killed (module
    /// docs). Costs a chunk boundary (a little compression) per call.
    pub fn flush(&mut self) -> Result<(), LogError> {
        self.writer.flush().map_err(|e| mcap_err(&self.path, e))
    }

    /// Record one message (see [`super::Log::write`]).
    pub fn write(&mut self, t: f64, channel: usize, values: &[f64]) -> Result<(), LogError> {
        let ch = check_write(&self.channels, self.last_t, t, channel, values)?;
        self.last_t = t;
        self.buf.clear();
        self.buf.push('{');
        for (i, (name, v)) in ch.fields.iter().zip(values).enumerate() {
            if i > 0 {
                self.buf.push(',');
            }
            // `{:?}` prints the shortest representation that round-trips.
            let _ = if v.is_finite() {
                write!(self.buf, "\"{name}\":{v:?}")
            } else {
                write!(self.buf, "\"{name}\":null")
            };
        }
        self.buf.push('}');
        let ns = (t * 1e9).round() as u64;
        let header = mcap::records::MessageHeader {
            channel_id: self.ids[channel],
            sequence: self.sequence,
            log_time: ns,
            publish_time: ns,
        };
        self.sequence = self.sequence.wrapping_add(1);
        self.writer
            .write_to_known_channel(&header, self.buf.as_bytes())
            .map_err(|e| mcap_err(&self.path, e))
    }

    /// Add a metadata record `name` (e.g. a run summary known only at the
    /// end: `sbw run`'s latency histogram).
    pub fn write_metadata(
        &mut self,
        name: &str,
        pairs: &[(String, String)],
    ) -> Result<(), LogError> {
        let meta = mcap::records::Metadata {
            name: name.into(),
            metadata: pairs.iter().cloned().collect(),
        };
        self.writer
            .write_metadata(&meta)
            .map_err(|e| mcap_err(&self.path, e))
    }

    /// Write the summary and index and close the file (`fsync`ed with
    /// [`LogOptions::fsync`]).
    pub fn finish(mut self) -> Result<(), LogError> {
        self.writer.finish().map_err(|e| mcap_err(&self.path, e))?;
        let LogFile { out, fsync, .. } = self.writer.into_inner();
        let io = LogError::io(&self.path);
        let file = out.into_inner().map_err(|e| io(e.into_error()))?;
        if fsync {
            file.sync_all().map_err(io)?;
        }
        Ok(())
    }
}
