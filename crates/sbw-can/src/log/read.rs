//! Log reader: the inverse of the MCAP and CSV writers ([`super::mcap`],
//! [`super::csv`]). The whole file is read into memory and turned into one
//! [`Series`] per topic (time stamps and one column per field) plus the
//! `sbw` metadata record.
//!
//! Damaged input is an error, never a partial result: a file that is not
//! MCAP, an MCAP file cut short (no closing magic: the writer's `finish()`
//! never ran, or the copy was interrupted — `sbw log recover` rewrites such
//! a file, see [`super::recover`]), a record whose length prefixes claim
//! more bytes than it has, a chunk that does not decompress, a message that
//! is not the JSON object of numbers the writer produces, or a CSV row with
//! the wrong number of cells. `null` (MCAP) and `nan` (CSV) read back as
//! NaN, the way the writers store non-finite values.
//!
//! Before the `mcap` crate sees an MCAP file, [`super::guard::check_mcap`]
//! checks every record's length prefixes (inside chunks too, each chunk
//! decompressed only up to its declared size): the crate allocates what a
//! length declares, so a corrupted length would otherwise be an
//! out-of-memory abort instead of [`ReadError::Damaged`].
//!
//! ```no_run
//! use sbw_can::log::read;
//! let log = read::read("run.mcap").unwrap();
//! let (t, m_tb) = log.signal("/measurement", "m_tb").unwrap();
//! println!("{} samples, controller {:?}", t.len(), log.metadata.get("controller"));
//! ```

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

/// The file format of a log.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// MCAP with JSON-encoded messages (the [`super::mcap`] writer).
    Mcap,
    /// CSV with `t,topic.field,…` columns (the [`super::csv`] writer).
    Csv,
    /// ASAM MDF 4 ([`super::mdf4`]: sbw's writer, asammdf, ControlDesk,
    /// CANape).
    Mdf4,
}

/// One topic: its fields and, per message, the time and the values.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Topic name, e.g. `/measurement`.
    pub topic: String,
    /// Field names, in the writer's order.
    pub fields: Vec<String>,
    /// Message times \[s\].
    pub t: Vec<f64>,
    /// `values[i]` is the column of `fields[i]`, one value per message
    /// (NaN for `null` / `nan` / a missing field).
    pub values: Vec<Vec<f64>>,
}

impl Series {
    /// The column of `field`, if the topic has it.
    #[must_use]
    pub fn field(&self, field: &str) -> Option<&[f64]> {
        self.fields
            .iter()
            .position(|f| f == field)
            .map(|i| self.values[i].as_slice())
    }
}

/// A log read back.
#[derive(Clone, Debug, PartialEq)]
pub struct LogData {
    /// The file read.
    pub path: PathBuf,
    /// Its format.
    pub format: Format,
    /// The metadata (`sbw` and, where written at the end of a run,
    /// `sbw_summary` records of MCAP; `# key: value` lines of CSV).
    pub metadata: BTreeMap<String, String>,
    /// One series per topic, in order of first appearance.
    pub topics: Vec<Series>,
}

impl LogData {
    /// The series of `topic`.
    #[must_use]
    pub fn topic(&self, topic: &str) -> Option<&Series> {
        self.topics.iter().find(|s| s.topic == topic)
    }

    /// Times and values of `topic`'s `field`, or
    /// [`ReadError::MissingChannel`] naming what the log has.
    pub fn signal(&self, topic: &str, field: &str) -> Result<(&[f64], &[f64]), ReadError> {
        self.topic(topic)
            .and_then(|s| s.field(field).map(|v| (s.t.as_slice(), v)))
            .ok_or_else(|| ReadError::MissingChannel {
                path: self.path.clone(),
                channel: format!("{topic}.{field}"),
                available: self
                    .topics
                    .iter()
                    .flat_map(|s| s.fields.iter().map(move |f| format!("{}.{f}", s.topic)))
                    .collect(),
            })
    }
}

/// Why a log could not be read.
#[derive(Debug)]
pub enum ReadError {
    /// The file could not be opened or read.
    Io {
        /// The log file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// Neither MCAP (no leading magic bytes) nor a `.csv` file.
    NotMcap {
        /// The file.
        path: PathBuf,
    },
    /// An MCAP file that ends early (no closing magic, or a record cut off).
    Truncated {
        /// The file.
        path: PathBuf,
        /// Size of the file \[bytes\].
        bytes: usize,
    },
    /// A record's length prefix claims more bytes than the record has, or
    /// a chunk does not decompress to its declared size (found before the
    /// `mcap` crate parses the file).
    Damaged {
        /// The file.
        path: PathBuf,
        /// Which record, where, and what is wrong.
        error: super::guard::RecordError,
    },
    /// The MCAP reader rejected the file.
    Mcap {
        /// The file.
        path: PathBuf,
        /// The reader's message.
        message: String,
    },
    /// A message is not a JSON object of numbers.
    BadMessage {
        /// The file.
        path: PathBuf,
        /// Its topic.
        topic: String,
        /// Index of the message within the topic.
        index: usize,
        /// What is wrong.
        message: String,
    },
    /// A CSV line could not be parsed.
    Csv {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// An MDF4 file that cannot be read (truncated, an unsupported block
    /// or channel, a channel without the unit it needs).
    Mdf4 {
        /// The file.
        path: PathBuf,
        /// What and where (block offset, data group, channel).
        message: String,
    },
    /// A bus log whose frames do not give the signals: a DBC that describes
    /// none of them, a length mismatch, a missing source
    /// ([`super::bus_signals`]).
    Bus {
        /// The file.
        path: PathBuf,
        /// What and where (the frame id, the DBC file).
        message: String,
    },
    /// A channel (`topic.field`) that the log does not contain.
    MissingChannel {
        /// The file.
        path: PathBuf,
        /// The channel asked for.
        channel: String,
        /// The channels the log has.
        available: Vec<String>,
    },
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ReadError::Io { path, source } => {
                write!(f, "{}: cannot read log: {source}", path.display())
            }
            ReadError::NotMcap { path } => write!(
                f,
                "{}: not an MCAP file (no MCAP magic bytes) and not a .csv log",
                path.display()
            ),
            ReadError::Truncated { path, bytes } => write!(
                f,
                "{}: truncated MCAP file ({bytes} bytes, the end of the file is missing: \
                 was the writer finished?)",
                path.display()
            ),
            ReadError::Damaged { path, error } => {
                write!(f, "{}: corrupt MCAP file: {error}", path.display())
            }
            ReadError::Mcap { path, message } => {
                write!(f, "{}: corrupt MCAP file: {message}", path.display())
            }
            ReadError::BadMessage {
                path,
                topic,
                index,
                message,
            } => write!(
                f,
                "{}: message {index} of {topic}: {message}",
                path.display()
            ),
            ReadError::Csv {
                path,
                line,
                message,
            } => write!(f, "{}:{line}: {message}", path.display()),
            ReadError::Mdf4 { path, message } => write!(f, "{}: MDF4: {message}", path.display()),
            ReadError::Bus { path, message } => write!(f, "{}: {message}", path.display()),
            ReadError::MissingChannel {
                path,
                channel,
                available,
            } => write!(
                f,
                "{}: the log has no channel {channel} (it has: {})",
                path.display(),
                if available.is_empty() {
                    "none".to_string()
                } else {
                    available.join(", ")
                }
            ),
        }
    }
}

impl std::error::Error for ReadError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ReadError::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// Read a log: MCAP when the file starts with the MCAP magic bytes, MDF4
/// when it starts with `MDF     ` or is named `.mf4` (its θ_mot, M_tb,
/// M_mot found by sbw's names: [`super::mdf4::resolve_sbw_signals`]), CSV
/// when its name ends in `.csv`, otherwise [`ReadError::NotMcap`].
pub fn read(path: impl AsRef<Path>) -> Result<LogData, ReadError> {
    read_with_map(path, None)
}

/// [`read`], an MDF4 log's signals found through a channel map
/// ([`super::mdf4::resolve_sbw_signals`]); a map given for a log of
/// another format is an error (its channels are sbw's own).
pub fn read_with_map(
    path: impl AsRef<Path>,
    map: Option<&super::mdf4::ChannelMap>,
) -> Result<LogData, ReadError> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|source| ReadError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    if bytes.starts_with(mcap::MAGIC) {
        read_mcap_bytes(path, &bytes)
    } else if bytes.starts_with(b"MDF     ")
        || path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("mf4"))
    {
        let mut log = super::mdf4::read_mdf4_bytes(path, &bytes)?;
        super::mdf4::resolve_sbw_signals(&mut log, map)?;
        Ok(log)
    } else if let Some(m) = map {
        Err(ReadError::Mdf4 {
            path: path.to_path_buf(),
            message: format!(
                "the channel map {} applies to MDF4 logs; this log is not one",
                m.path.display()
            ),
        })
    } else if path.extension().and_then(|e| e.to_str()) == Some("csv") {
        let text = String::from_utf8(bytes).map_err(|e| ReadError::Csv {
            path: path.to_path_buf(),
            line: 0,
            message: format!("not UTF-8 text: {e}"),
        })?;
        read_csv_str(path, &text)
    } else {
        Err(ReadError::NotMcap {
            path: path.to_path_buf(),
        })
    }
}

/// Parse an MCAP file held in memory (`path` names it in errors).
pub fn read_mcap_bytes(path: &Path, bytes: &[u8]) -> Result<LogData, ReadError> {
    let p = || path.to_path_buf();
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(ReadError::NotMcap { path: p() });
    }
    // A finished file ends with the footer and the magic; anything else was
    // cut off (the writer writes the summary and magic in `finish()`).
    if bytes.len() < 2 * mcap::MAGIC.len() || !bytes.ends_with(mcap::MAGIC) {
        return Err(ReadError::Truncated {
            path: p(),
            bytes: bytes.len(),
        });
    }
    // Every length prefix checked before the crate allocates by it.
    super::guard::check_mcap(bytes).map_err(|error| ReadError::Damaged { path: p(), error })?;
    let mcap_err = |e: mcap::McapError| match e {
        mcap::McapError::UnexpectedEof | mcap::McapError::UnexpectedEoc => ReadError::Truncated {
            path: p(),
            bytes: bytes.len(),
        },
        other => ReadError::Mcap {
            path: p(),
            message: other.to_string(),
        },
    };

    // Metadata records live outside the chunks: a linear scan of the
    // top-level records finds them without decompressing anything.
    let mut metadata = BTreeMap::new();
    for rec in mcap::read::LinearReader::new(bytes).map_err(mcap_err)? {
        if let mcap::records::Record::Metadata(m) = rec.map_err(mcap_err)? {
            if m.name == "sbw" || m.name == "sbw_summary" {
                metadata.extend(m.metadata);
            }
        }
    }

    let mut topics: Vec<Series> = Vec::new();
    let mut by_channel: BTreeMap<u16, usize> = BTreeMap::new();
    for msg in mcap::MessageStream::new(bytes).map_err(mcap_err)? {
        let msg = msg.map_err(mcap_err)?;
        let idx = match by_channel.get(&msg.channel.id) {
            Some(&i) => i,
            None => {
                let fields = msg
                    .channel
                    .schema
                    .as_ref()
                    .and_then(|s| schema_fields(&s.data))
                    .unwrap_or_default();
                let i = match topics.iter().position(|s| s.topic == msg.channel.topic) {
                    Some(i) => i,
                    None => {
                        topics.push(Series {
                            topic: msg.channel.topic.clone(),
                            values: vec![Vec::new(); fields.len()],
                            fields,
                            t: Vec::new(),
                        });
                        topics.len() - 1
                    }
                };
                by_channel.insert(msg.channel.id, i);
                i
            }
        };
        let series = &mut topics[idx];
        let index = series.t.len();
        let bad = |message: String| ReadError::BadMessage {
            path: p(),
            topic: msg.channel.topic.clone(),
            index,
            message,
        };
        if msg.channel.message_encoding != "json" {
            return Err(bad(format!(
                "message encoding `{}` (only json is read)",
                msg.channel.message_encoding
            )));
        }
        let obj: serde_json::Map<String, serde_json::Value> = serde_json::from_slice(&msg.data)
            .map_err(|e| bad(format!("not a JSON object: {e}")))?;
        if series.fields.is_empty() && index == 0 {
            // No schema: take the fields of the first message.
            series.fields = obj.keys().cloned().collect();
            series.values = vec![Vec::new(); series.fields.len()];
        }
        for (name, col) in series.fields.iter().zip(series.values.iter_mut()) {
            let v = match obj.get(name) {
                None | Some(serde_json::Value::Null) => f64::NAN,
                Some(serde_json::Value::Number(n)) => n.as_f64().unwrap_or(f64::NAN),
                Some(other) => {
                    return Err(bad(format!("field `{name}` is not a number: {other}")));
                }
            };
            col.push(v);
        }
        series.t.push(msg.log_time as f64 * 1e-9);
    }
    Ok(LogData {
        path: p(),
        format: Format::Mcap,
        metadata,
        topics,
    })
}

/// The field names of a channel's JSON schema: its `required` list (the
/// writer's field order), else the keys of `properties`.
fn schema_fields(schema: &[u8]) -> Option<Vec<String>> {
    let v: serde_json::Value = serde_json::from_slice(schema).ok()?;
    let names = |a: &serde_json::Value| -> Option<Vec<String>> {
        a.as_array()?
            .iter()
            .map(|x| x.as_str().map(str::to_string))
            .collect()
    };
    names(v.get("required")?)
        .or_else(|| Some(v.get("properties")?.as_object()?.keys().cloned().collect()))
}

/// Parse a CSV log held in memory (`path` names it in errors).
///
/// `# key: value` lines before the header are the metadata (a line
/// `# : more` continues the previous value on a new line); the header is
/// `t,topic.field,…`; a topic's cells are empty in rows where it was not
/// written.
pub fn read_csv_str(path: &Path, text: &str) -> Result<LogData, ReadError> {
    let err = |line: usize, message: String| ReadError::Csv {
        path: path.to_path_buf(),
        line,
        message,
    };
    // The writer ends every line with a newline: a file that does not was
    // cut off, possibly inside a number (which would still parse).
    if !text.is_empty() && !text.ends_with('\n') {
        return Err(err(
            text.lines().count(),
            "the last line has no newline: the file was cut off".into(),
        ));
    }
    let mut metadata: BTreeMap<String, String> = BTreeMap::new();
    let mut last_key: Option<String> = None;
    let mut lines = text.lines().enumerate();
    let header = loop {
        let Some((i, line)) = lines.next() else {
            return Err(err(0, "no header line".into()));
        };
        if let Some(rest) = line.strip_prefix('#') {
            let rest = rest.strip_prefix(' ').unwrap_or(rest);
            if let Some((k, v)) = rest.split_once(": ").or_else(|| {
                // `# key:` with an empty value.
                rest.strip_suffix(':').map(|k| (k, ""))
            }) {
                if k.is_empty() {
                    if let Some(prev) = last_key.as_ref().and_then(|k| metadata.get_mut(k)) {
                        prev.push('\n');
                        prev.push_str(v);
                    }
                } else {
                    metadata.insert(k.to_string(), v.to_string());
                    last_key = Some(k.to_string());
                }
            }
            continue;
        }
        break (i + 1, line);
    };
    let cols: Vec<&str> = header.1.split(',').map(str::trim).collect();
    if cols.first() != Some(&"t") {
        return Err(err(header.0, "the header must start with `t`".into()));
    }
    // Group the columns by topic (`topic.field`).
    let mut topics: Vec<Series> = Vec::new();
    let mut col_of: Vec<(usize, usize)> = Vec::new(); // (topic, field) per column
    for c in &cols[1..] {
        let (topic, field) = c
            .rsplit_once('.')
            .ok_or_else(|| err(header.0, format!("column `{c}` is not `topic.field`")))?;
        let topic = format!("/{topic}");
        let ti = match topics.iter().position(|s| s.topic == topic) {
            Some(i) => i,
            None => {
                topics.push(Series {
                    topic,
                    fields: Vec::new(),
                    t: Vec::new(),
                    values: Vec::new(),
                });
                topics.len() - 1
            }
        };
        topics[ti].fields.push(field.to_string());
        topics[ti].values.push(Vec::new());
        col_of.push((ti, topics[ti].fields.len() - 1));
    }
    let mut cells: Vec<Option<f64>> = vec![None; col_of.len()];
    for (i, line) in lines {
        let n = i + 1;
        if line.trim().is_empty() {
            continue;
        }
        let mut it = line.split(',');
        let t: f64 = it
            .next()
            .unwrap_or("")
            .trim()
            .parse()
            .map_err(|e| err(n, format!("time: {e}")))?;
        let mut count = 0;
        for (slot, c) in cells.iter_mut().zip(&mut it) {
            count += 1;
            let c = c.trim();
            *slot = if c.is_empty() {
                None
            } else {
                Some(
                    c.parse()
                        .map_err(|e| err(n, format!("cell `{c}` (column {}): {e}", count + 1)))?,
                )
            };
        }
        if count != col_of.len() || it.next().is_some() {
            return Err(err(
                n,
                format!(
                    "{} cells, the header has {} (a cut-off or malformed row)",
                    line.split(',').count(),
                    cols.len()
                ),
            ));
        }
        // A topic belongs to this row when any of its cells is filled.
        for (ti, s) in topics.iter_mut().enumerate() {
            let mine = || col_of.iter().zip(&cells).filter(|((t, _), _)| *t == ti);
            if mine().any(|(_, c)| c.is_some()) {
                s.t.push(t);
                for ((_, fi), c) in mine() {
                    s.values[*fi].push(c.unwrap_or(f64::NAN));
                }
            }
        }
    }
    Ok(LogData {
        path: path.to_path_buf(),
        format: Format::Csv,
        metadata,
        topics,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::log::{Channel, Log};

    const CHANNELS: [Channel; 2] = [
        Channel::new("/measurement", &["theta_mot", "m_tb"]),
        Channel::new("/command", &["m_mot"]),
    ];

    fn write(path: &Path, n: usize) {
        let meta = [
            ("controller", "none".to_string()),
            ("params_toml", "[plant]\nj_mot = 0.0045\n\nb: 1".to_string()),
        ];
        let mut log = Log::create(path, &CHANNELS, &meta).unwrap();
        for k in 0..n {
            let t = k as f64 * 1e-3;
            log.write(t, 0, &[0.1 * (k as f64).sin(), 1.0 / (k as f64 + 3.0)])
                .unwrap();
            let c = if k == 4 { f64::NAN } else { -(k as f64) / 7.0 };
            log.write(t, 1, &[c]).unwrap();
        }
        log.finish().unwrap();
    }

    fn dir() -> PathBuf {
        let d = std::env::temp_dir().join(format!("sbw-read-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn check(log: &LogData, n: usize) {
        assert_eq!(log.metadata["controller"], "none");
        assert_eq!(
            log.metadata["params_toml"],
            "[plant]\nj_mot = 0.0045\n\nb: 1"
        );
        let (t, th) = log.signal("/measurement", "theta_mot").unwrap();
        let (_, m) = log.signal("/measurement", "m_tb").unwrap();
        let (tc, c) = log.signal("/command", "m_mot").unwrap();
        assert_eq!((t.len(), tc.len()), (n, n));
        for k in 0..n {
            assert!((t[k] - k as f64 * 1e-3).abs() < 1e-12);
            assert_eq!(th[k], 0.1 * (k as f64).sin());
            assert_eq!(m[k], 1.0 / (k as f64 + 3.0));
            if k == 4 {
                assert!(c[k].is_nan());
            } else {
                assert_eq!(c[k], -(k as f64) / 7.0);
            }
        }
        let e = log.signal("/command", "nope").unwrap_err();
        let s = e.to_string();
        assert!(s.contains("no channel /command.nope"), "{s}");
        assert!(s.contains("/measurement.m_tb"), "{s}");
    }

    #[test]
    fn mcap_and_csv_read_back_what_was_written() {
        for ext in ["mcap", "csv"] {
            let path = dir().join(format!("rt.{ext}"));
            write(&path, 300);
            let log = read(&path).unwrap();
            assert_eq!(
                log.format,
                if ext == "mcap" {
                    Format::Mcap
                } else {
                    Format::Csv
                }
            );
            check(&log, 300);
        }
    }

    #[test]
    fn damaged_files_are_errors() {
        let path = dir().join("cut.mcap");
        write(&path, 2000);
        let bytes = std::fs::read(&path).unwrap();
        for cut in [bytes.len() / 2, bytes.len() - 1, 9] {
            let e = read_mcap_bytes(&path, &bytes[..cut]).unwrap_err();
            assert!(matches!(e, ReadError::Truncated { .. }), "{cut}: {e:?}");
            assert!(e.to_string().contains("truncated MCAP"), "{e}");
        }
        let e = read_mcap_bytes(&path, b"hello, world").unwrap_err();
        assert!(matches!(e, ReadError::NotMcap { .. }), "{e:?}");
        // Corrupt a byte in the middle (inside a compressed chunk).
        let mut bad = bytes.clone();
        let mid = bad.len() / 2;
        for b in &mut bad[mid..mid + 64] {
            *b ^= 0x5A;
        }
        assert!(read_mcap_bytes(&path, &bad).is_err());

        let csv = dir().join("cut.csv");
        write(&csv, 10);
        let text = std::fs::read_to_string(&csv).unwrap();
        let cut = &text[..text.len() - 8];
        let e = read_csv_str(&csv, cut).unwrap_err();
        assert!(e.to_string().contains("the file was cut off"), "{e}");
        let short = format!("{}\n", &text[..text.rfind(',').unwrap()]);
        let e = read_csv_str(&csv, &short).unwrap_err();
        assert!(e.to_string().contains("cells, the header has 4"), "{e}");
        let e = read_csv_str(&csv, "x,y\n1,2\n").unwrap_err();
        assert!(e.to_string().contains("must start with `t`"), "{e}");
        let e = read(dir().join("missing.mcap")).unwrap_err();
        assert!(matches!(e, ReadError::Io { .. }), "{e:?}");
    }
}
