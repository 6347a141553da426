//! CSV writer with the columns of the MCAP log: `t` then `topic.field` for
//! every declared field. Channels written at the same time form one row; a
//! channel not written for a row leaves its cells empty.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use super::{check_write, Channel, LogError, LogOptions};

/// A CSV log being written.
pub struct CsvLog {
    path: PathBuf,
    out: BufWriter<File>,
    channels: Vec<Channel>,
    offsets: Vec<usize>,
    row: Vec<Option<f64>>,
    row_t: Option<f64>,
    last_t: f64,
    fsync: bool,
}

impl CsvLog {
    create_with_default_options!(
        /// Create the file, write the metadata comments and the header.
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
        let mut out = BufWriter::new(File::create(path).map_err(io)?);
        for (k, v) in metadata {
            for (i, line) in v.lines().enumerate() {
                let key = if i == 0 { *k } else { "" };
                writeln!(out, "# {key}: {line}").map_err(io)?;
            }
        }
        let mut header = vec!["t".to_string()];
        let mut offsets = Vec::with_capacity(channels.len());
        for ch in channels {
            offsets.push(header.len() - 1);
            for f in ch.fields {
                header.push(format!("{}.{f}", ch.topic.trim_start_matches('/')));
            }
        }
        writeln!(out, "{}", header.join(",")).map_err(io)?;
        Ok(CsvLog {
            path: path.to_path_buf(),
            out,
            channels: channels.to_vec(),
            offsets,
            row: vec![None; header.len() - 1],
            row_t: None,
            last_t: 0.0,
            fsync: options.fsync,
        })
    }

    fn flush_row(&mut self) -> Result<(), LogError> {
        if let Some(t) = self.row_t.take() {
            let mut line = format!("{t:?}");
            for v in &mut self.row {
                line.push(',');
                if let Some(x) = v.take() {
                    line.push_str(&format!("{x:?}"));
                }
            }
            writeln!(self.out, "{line}").map_err(LogError::io(&self.path))?;
        }
        Ok(())
    }

    /// Record one channel's values at `t`.
    pub fn write(&mut self, t: f64, channel: usize, values: &[f64]) -> Result<(), LogError> {
        check_write(&self.channels, self.last_t, t, channel, values)?;
        self.last_t = t;
        if self.row_t != Some(t) {
            self.flush_row()?;
            self.row_t = Some(t);
        }
        let off = self.offsets[channel];
        for (slot, v) in self.row[off..off + values.len()].iter_mut().zip(values) {
            *slot = Some(*v);
        }
        Ok(())
    }

    /// Hand the complete rows to the operating system (and the disk with
    /// [`LogOptions::fsync`]). The row of the latest time stays in memory:
    /// more channels may still be written at that time.
    pub fn flush(&mut self) -> Result<(), LogError> {
        let io = LogError::io(&self.path);
        self.out.flush().map_err(io)?;
        if self.fsync {
            self.out.get_ref().sync_data().map_err(io)?;
        }
        Ok(())
    }

    /// Write the last row and close the file.
    pub fn finish(mut self) -> Result<(), LogError> {
        self.flush_row()?;
        self.flush()
    }
}
