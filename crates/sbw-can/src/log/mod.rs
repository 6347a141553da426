//! Logging: signal logs (MCAP, Foxglove-readable with JSON-schema
//! channels, and CSV with the same columns), raw-frame logs and the
//! logging thread that writes both off the loop.
//!
//! | module | what |
//! |---|---|
//! | this module | [`Channel`], [`Log`]: a signal log, MCAP or CSV by extension |
//! | [`mcap`], [`csv`] | the two writers behind [`Log`] |
//! | [`ring`] | the preallocated SPSC ring buffer between the loop and the logging thread |
//! | [`thread`] | the logging thread: raw frames and signals into MCAP and a bus log, periodic flushes |
//! | [`canlog`] | a bus log by extension: candump `.log`, Vector `.asc`, Vector `.blf` |
//! | [`candump`] | `candump -L` text logs: writer and line-numbered parser |
//! | [`asc`] | Vector ASC text logs: writer and line-numbered parser |
//! | [`blf`] | Vector BLF binary logs: writer and offset-naming parser |
//! | [`calendar`] | UTC dates of Unix times for the ASC and BLF headers |
//! | [`read`] | reading MCAP, CSV and MDF4 logs back into signals |
//! | [`mdf4`] | ASAM MDF 4 (`.mf4`): writer and reader of sorted, uncompressed numeric channels, reader of CAN bus logging |
//! | [`bus_signals`] | θ_mot, M_tb, M_mot from a bus log's frames decoded with DBC files (one sample per drive command frame) |
//! | [`guard`] | the record-length guard of the MCAP reader |
//! | [`recover`] | completing an MCAP log that was cut off |
//!
//! A log is a fixed set of [`Channel`]s, each a topic with named numeric
//! fields, declared up front. Every record carries the simulation or bus
//! time. `finish()` must be called and its error checked: the MCAP summary
//! and index are written there, and a log that is dropped unfinished is
//! reported as truncated by readers. ([`Log`] does not finish in `Drop`
//! precisely so that an error cannot be swallowed.)
//!
//! ```no_run
//! use sbw_can::log::{Channel, Log};
//! let channels = [Channel::new("/measurement", &["theta_mot", "m_tb"])];
//! let mut log = Log::create("run.mcap", &channels, &[("controller", "torque".into())]).unwrap();
//! log.write(0.001, 0, &[0.01, 0.12]).unwrap();
//! log.finish().unwrap();
//! ```

/// `create`: `create_with` and the default [`LogOptions`], for each writer
/// (`$path`: the type of the path argument).
macro_rules! create_with_default_options {
    ($(#[$doc:meta])* $path:ty) => {
        $(#[$doc])*
        pub fn create(
            path: $path,
            channels: &[Channel],
            metadata: &[(&str, String)],
        ) -> Result<Self, LogError> {
            Self::create_with(path, channels, metadata, LogOptions::default())
        }
    };
}

pub mod asc;
pub mod blf;
pub mod bus_signals;
pub mod calendar;
pub mod candump;
pub mod canlog;
pub mod csv;
pub mod guard;
pub mod mcap;
pub mod mdf4;
pub mod read;
pub mod recover;
pub mod ring;
pub mod thread;

use std::fmt;
use std::path::{Path, PathBuf};

/// One topic with named numeric fields (non-finite values are written as
/// JSON `null` in MCAP and as `nan`/`inf` in CSV).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Channel {
    /// Topic name, e.g. `/measurement`.
    pub topic: &'static str,
    /// Field names, in the order values are passed to [`Log::write`].
    pub fields: &'static [&'static str],
}

impl Channel {
    /// A channel.
    #[must_use]
    pub const fn new(topic: &'static str, fields: &'static [&'static str]) -> Self {
        Channel { topic, fields }
    }

    /// The JSON schema of one message: an object with a number per field.
    #[must_use]
    pub fn json_schema(&self) -> String {
        let props: Vec<String> = self
            .fields
            .iter()
            .map(|f| format!("\"{f}\":{{\"type\":[\"number\",\"null\"]}}"))
            .collect();
        let required: Vec<String> = self.fields.iter().map(|f| format!("\"{f}\"")).collect();
        format!(
            "{{\"type\":\"object\",\"title\":\"{}\",\"properties\":{{{}}},\"required\":[{}]}}",
            self.topic.trim_start_matches('/'),
            props.join(","),
            required.join(",")
        )
    }
}

/// What went wrong writing a log.
#[derive(Debug)]
pub enum LogError {
    /// The file could not be created or written.
    Io {
        /// The log file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The MCAP writer reported an error.
    Mcap {
        /// The log file.
        path: PathBuf,
        /// The writer's message.
        message: String,
    },
    /// The file name has no `.mcap`, `.csv` or `.mf4` extension.
    UnknownFormat(PathBuf),
    /// `write` was called with a channel index that was not declared.
    UnknownChannel(usize),
    /// `write` was called with the wrong number of values for the channel.
    FieldCount {
        /// The channel's topic.
        topic: &'static str,
        /// Declared fields.
        expected: usize,
        /// Values passed.
        got: usize,
    },
    /// Time must be finite, non-negative and non-decreasing.
    BadTime(f64),
    /// A raw-frame record ([`thread::FRAME_CHANNELS`]) that is not a CAN
    /// frame (an id beyond 29 bits, a length above 8, a byte above 255).
    BadFrame {
        /// The channel's topic.
        topic: &'static str,
        /// What is wrong.
        reason: String,
    },
}

impl fmt::Display for LogError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LogError::Io { path, source } => {
                write!(f, "{}: cannot write log: {source}", path.display())
            }
            LogError::Mcap { path, message } => {
                write!(f, "{}: MCAP writer: {message}", path.display())
            }
            LogError::UnknownFormat(p) => write!(
                f,
                "{}: unknown log format (use a .mcap, .csv or .mf4 file name)",
                p.display()
            ),
            LogError::UnknownChannel(i) => write!(f, "log channel {i} was not declared"),
            LogError::FieldCount {
                topic,
                expected,
                got,
            } => {
                write!(f, "log channel {topic}: {got} values for {expected} fields")
            }
            LogError::BadTime(t) => write!(
                f,
                "log time {t} s is not finite, non-negative and non-decreasing"
            ),
            LogError::BadFrame { topic, reason } => {
                write!(f, "log channel {topic}: not a CAN frame: {reason}")
            }
        }
    }
}

impl std::error::Error for LogError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            LogError::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

impl LogError {
    /// The [`LogError::Io`] of an OS error on `path`.
    pub(crate) fn io(path: &Path) -> impl Fn(std::io::Error) -> LogError + Copy + '_ {
        move |source| LogError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// How a log is written.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LogOptions {
    /// `fsync` the file at every [`Log::flush`] and at the end (default
    /// off: a flushed log survives the process being killed, not a power
    /// cut; see [`mcap`] for the trade-off).
    pub fsync: bool,
}

/// A log in either format, chosen by the file extension.
pub enum Log {
    /// MCAP.
    Mcap(Box<mcap::McapLog>),
    /// CSV.
    Csv(csv::CsvLog),
    /// ASAM MDF 4 (streamed at every flush: crash-safe, see [`mdf4`]).
    Mdf4(mdf4::Mdf4Log),
}

impl Log {
    create_with_default_options!(
        /// Create `path` (`.mcap`, `.csv` or `.mf4`) with the given channels and
        /// metadata (stored as an MCAP metadata record named `sbw`, or as `#`
        /// comment lines at the top of a CSV file).
        impl AsRef<Path>
    );

    /// [`create`](Self::create) with options.
    pub fn create_with(
        path: impl AsRef<Path>,
        channels: &[Channel],
        metadata: &[(&str, String)],
        options: LogOptions,
    ) -> Result<Self, LogError> {
        let path = path.as_ref();
        match path.extension().and_then(|e| e.to_str()) {
            Some("mcap") => Ok(Log::Mcap(Box::new(mcap::McapLog::create_with(
                path, channels, metadata, options,
            )?))),
            Some("csv") => Ok(Log::Csv(csv::CsvLog::create_with(
                path, channels, metadata, options,
            )?)),
            Some("mf4") => Ok(Log::Mdf4(mdf4::Mdf4Log::create_with(
                path, channels, metadata, options,
            )?)),
            _ => Err(LogError::UnknownFormat(path.to_path_buf())),
        }
    }

    /// Make what was written so far survive the process being killed: for
    /// MCAP, close the current chunk and flush the file
    /// ([`mcap::McapLog::flush`]); for CSV, flush the complete rows.
    pub fn flush(&mut self) -> Result<(), LogError> {
        match self {
            Log::Mcap(l) => l.flush(),
            Log::Csv(l) => l.flush(),
            Log::Mdf4(l) => l.flush(),
        }
    }

    /// Record `values` of channel `channel` (its index in the declaration)
    /// at time `t` seconds.
    pub fn write(&mut self, t: f64, channel: usize, values: &[f64]) -> Result<(), LogError> {
        match self {
            Log::Mcap(l) => l.write(t, channel, values),
            Log::Csv(l) => l.write(t, channel, values),
            Log::Mdf4(l) => l.write(t, channel, values),
        }
    }

    /// Add a metadata record `name` (MCAP; a CSV file, whose metadata are
    /// its header comments, ignores it).
    pub fn write_metadata(
        &mut self,
        name: &str,
        pairs: &[(String, String)],
    ) -> Result<(), LogError> {
        match self {
            Log::Mcap(l) => l.write_metadata(name, pairs),
            Log::Csv(_) => Ok(()),
            Log::Mdf4(l) => l.write_metadata(name, pairs),
        }
    }

    /// Flush and close; for MCAP writes the summary and index.
    pub fn finish(self) -> Result<(), LogError> {
        match self {
            Log::Mcap(l) => (*l).finish(),
            Log::Csv(l) => l.finish(),
            Log::Mdf4(l) => l.finish(),
        }
    }
}

/// Validate a write against the declared channels and the last time.
pub(crate) fn check_write(
    channels: &[Channel],
    last_t: f64,
    t: f64,
    channel: usize,
    values: &[f64],
) -> Result<Channel, LogError> {
    let ch = *channels
        .get(channel)
        .ok_or(LogError::UnknownChannel(channel))?;
    if ch.fields.len() != values.len() {
        return Err(LogError::FieldCount {
            topic: ch.topic,
            expected: ch.fields.len(),
            got: values.len(),
        });
    }
    if !t.is_finite() || t < 0.0 || t < last_t {
        return Err(LogError::BadTime(t));
    }
    Ok(ch)
}
