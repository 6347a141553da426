//! MCAP writer: one JSON-schema channel per [`Channel`], zstd-compressed
//! chunks, a metadata record `sbw` with the run's parameters.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use super::{check_write, Channel, LogError};

/// An MCAP log being written.
pub struct McapLog {
    path: PathBuf,
    writer: mcap::Writer<BufWriter<File>>,
    channels: Vec<Channel>,
    ids: Vec<u16>,
    sequence: u32,
    last_t: f64,
    buf: String,
}

fn mcap_err(path: &Path, e: mcap::McapError) -> LogError {
    match e {
        mcap::McapError::Io(source) => LogError::Io {
            path: path.to_path_buf(),
            source,
        },
        other => LogError::Mcap {
            path: path.to_path_buf(),
            message: other.to_string(),
        },
    }
}

impl McapLog {
    /// Create the file and declare the channels and metadata.
    pub fn create(
        path: &Path,
        channels: &[Channel],
        metadata: &[(&str, String)],
    ) -> Result<Self, LogError> {
        let file = File::create(path).map_err(|source| LogError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mut writer = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .profile("")
            .library(concat!("sbw ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file))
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
        Ok(McapLog {
            path: path.to_path_buf(),
            writer,
            channels: channels.to_vec(),
            ids,
            sequence: 0,
            last_t: 0.0,
            buf: String::with_capacity(256),
        })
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

    /// Write the summary and index and close the file.
    pub fn finish(mut self) -> Result<(), LogError> {
        self.writer.finish().map_err(|e| mcap_err(&self.path, e))?;
        let inner = self.writer.into_inner();
        inner.into_inner().map_err(|e| LogError::Io {
            path: self.path.clone(),
            source: e.into_error(),
        })?;
        Ok(())
    }
}
