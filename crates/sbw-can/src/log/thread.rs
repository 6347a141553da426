//! Logging off the loop thread: the loop pushes fixed-size [`Record`]s
//! into a preallocated [`ring`]; a logger thread drains them
//! into an MCAP (or CSV) [`Log`] and, optionally, a bus log of the
//! frames: `candump -L`, Vector ASC or Vector BLF by its extension
//! ([`canlog`](crate::log::canlog)).
//!
//! The loop's side, [`LogSender`], never blocks and never allocates: a
//! full ring drops the record and counts it, and a signal with the wrong
//! number of values is refused and counted, so neither a slow disk nor a
//! programming slip can cost a deadline. [`Logger::finish`] drains what is
//! left, writes the MCAP summary and returns the counts, including every
//! loss.
//!
//! # Crash safety
//!
//! Every [`LoggerConfig::flush_interval`] (default 1 s) of wall-clock time
//! in which something was written, the logger thread closes the MCAP
//! chunk and flushes the files ([`Log::flush`]): a run killed with
//! `kill -9` loses at most the records of the last interval (plus any
//! still waiting in the ring), and `sbw log recover` turns the rest into
//! a complete file. Wall-clock rather than log time, so that a loop that
//! hangs (and is then killed) still gets its last records out, and a run
//! in simulated time does not flush a hundred times a second; in such a
//! run an interval of wall time holds many seconds of log time. The
//! flushing happens on the logger thread only: the loop's side is
//! unchanged. With [`LoggerConfig::fsync`] each flush also waits for the
//! disk (survives a power cut, costs milliseconds per flush).
//!
//! # Live view
//!
//! A [`RecordTap`] ([`LoggerConfig::tap`]) gets every record on the logger
//! thread after it is written: `sbw run --live` publishes them over the
//! Foxglove WebSocket protocol there, so a live view adds nothing to the
//! loop's side (a slow view fills the ring, which drops and counts).
//!
//! # Topics
//!
//! | topic | fields |
//! |---|---|
//! | `/can/rx`, `/can/tx` | `id`, `extended` (0/1), `remote` (0/1), `dlc`, `b0`…`b7` (bytes beyond the DLC are 0) |
//! | each declared signal channel | its own fields |
//!
//! Frames are numbers like everything else in [`log`](crate::log), so
//! Foxglove plots a byte or an id directly; the bus log keeps the same
//! frames in the form can-utils (`.log`) or Vector's tools (`.asc`,
//! `.blf`) read.
//!
//! ```no_run
//! use std::time::Duration;
//! use sbw_can::log::Channel;
//! use sbw_can::log::thread::{Logger, LoggerConfig};
//! use sbw_can::CanFrame;
//!
//! const SIGNALS: [Channel; 1] = [Channel::new("/measurement", &["theta_mot", "m_tb"])];
//! let config = LoggerConfig::new(&SIGNALS).mcap("run.mcap").candump("run.log", "can0");
//! let (mut tx, logger) = Logger::spawn(config).unwrap();
//! let t = Duration::from_millis(1);
//! tx.rx(t, &CanFrame::standard(0x211, &[0; 8]).unwrap());
//! tx.signal(t, 0, &[0.01, 0.2]);
//! let stats = logger.finish().unwrap();
//! assert_eq!(stats.dropped, 0);
//! ```

use core::fmt;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant, SystemTime};

use crate::log::candump::Direction;
use crate::log::canlog::{CanLogError, CanLogWriter};
use crate::log::ring::{self, Consumer, Producer};
use crate::log::{Channel, Log, LogError, LogOptions};
use crate::CanFrame;

/// The most values one signal record carries.
pub const MAX_SIGNAL_VALUES: usize = 8;

/// The frame channels every log starts with.
pub const FRAME_CHANNELS: [Channel; 2] = [
    Channel::new("/can/rx", FRAME_FIELDS),
    Channel::new("/can/tx", FRAME_FIELDS),
];

const FRAME_FIELDS: &[&str] = &[
    "id", "extended", "remote", "dlc", "b0", "b1", "b2", "b3", "b4", "b5", "b6", "b7",
];

/// One log record, `Copy` and fixed-size so the ring holds it by value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Record {
    /// A frame received or sent at `t` (clock time).
    Frame {
        /// Time on the loop's clock.
        t: Duration,
        /// Received or sent.
        direction: Direction,
        /// The frame.
        frame: CanFrame,
    },
    /// Values of a declared signal channel.
    Signal {
        /// Time on the loop's clock.
        t: Duration,
        /// The channel's index in [`LoggerConfig::signals`].
        channel: u8,
        /// How many of `values` are used.
        len: u8,
        /// The values.
        values: [f64; MAX_SIGNAL_VALUES],
    },
}

/// A function the logger thread hands every record to, after writing it
/// (a live view's publisher). It runs on the logger thread, never on the
/// loop's: it may allocate, and if it is slow the ring fills and the loop
/// drops and counts records rather than waiting.
#[derive(Clone)]
pub struct RecordTap(pub Arc<dyn Fn(&Record) + Send + Sync>);

impl fmt::Debug for RecordTap {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("RecordTap")
    }
}

/// What to log where.
#[derive(Clone, Debug)]
pub struct LoggerConfig {
    /// Signal channels (at most [`MAX_SIGNAL_VALUES`] fields each).
    pub signals: Vec<Channel>,
    /// MCAP (`.mcap`) or CSV (`.csv`) log of frames and signals.
    pub log: Option<PathBuf>,
    /// Bus log of the frames (`.log` candump, `.asc`, `.blf`), and its
    /// interface name (candump's label; ASC and BLF take the Vector
    /// channel from its trailing number, `can0` → 1).
    pub candump: Option<(PathBuf, String)>,
    /// Metadata for the MCAP `sbw` record.
    pub metadata: Vec<(String, String)>,
    /// Ring capacity in records (default 16 384, about 1.5 MiB: 4 s of four
    /// records per millisecond before anything is dropped if the logger
    /// stalls; it normally drains every 2 ms).
    pub capacity: usize,
    /// How long the logger sleeps when the ring is empty (default 2 ms).
    pub poll: Duration,
    /// The wall-clock time of clock time zero, for candump timestamps
    /// (`None`: clock time is written as is, from 0 s).
    pub wall_clock_origin: Option<SystemTime>,
    /// Flush the files (close the MCAP chunk) this often, in wall-clock
    /// time, while records arrive (default 1 s; `None`: only at the end).
    pub flush_interval: Option<Duration>,
    /// `fsync` the MCAP / CSV log at every flush (default off; see the
    /// module docs; the candump file is flushed, not synced).
    pub fsync: bool,
    /// Every record also goes to this tap (see [`RecordTap`]).
    pub tap: Option<RecordTap>,
}

impl LoggerConfig {
    /// Default capacity.
    pub const DEFAULT_CAPACITY: usize = 16_384;

    /// Default [`flush_interval`](Self::flush_interval).
    pub const DEFAULT_FLUSH_INTERVAL: Duration = Duration::from_secs(1);

    /// Log `signals` (plus the frames), with no output file yet.
    #[must_use]
    pub fn new(signals: &[Channel]) -> Self {
        LoggerConfig {
            signals: signals.to_vec(),
            log: None,
            candump: None,
            metadata: Vec::new(),
            capacity: Self::DEFAULT_CAPACITY,
            poll: Duration::from_millis(2),
            wall_clock_origin: None,
            flush_interval: Some(Self::DEFAULT_FLUSH_INTERVAL),
            fsync: false,
            tap: None,
        }
    }

    /// Flush this often (`None`: only when the logger finishes).
    #[must_use]
    pub fn flush_interval(mut self, every: Option<Duration>) -> Self {
        self.flush_interval = every;
        self
    }

    /// Hand every record to `tap` on the logger thread as well.
    #[must_use]
    pub fn tap(mut self, tap: RecordTap) -> Self {
        self.tap = Some(tap);
        self
    }

    /// `fsync` the files at every flush.
    #[must_use]
    pub fn fsync(mut self, fsync: bool) -> Self {
        self.fsync = fsync;
        self
    }

    /// Write frames and signals to `path` (`.mcap` or `.csv`).
    #[must_use]
    pub fn mcap(mut self, path: impl AsRef<Path>) -> Self {
        self.log = Some(path.as_ref().to_path_buf());
        self
    }

    /// Also write the frames as a bus log labelled `iface`, in the format
    /// of the extension: `.log` (candump), `.asc` or `.blf` (Vector).
    #[must_use]
    pub fn canlog(mut self, path: impl AsRef<Path>, iface: &str) -> Self {
        self.candump = Some((path.as_ref().to_path_buf(), iface.to_string()));
        self
    }

    /// [`canlog`](Self::canlog), under its older name (a `.log` path is a
    /// candump file).
    #[must_use]
    pub fn candump(self, path: impl AsRef<Path>, iface: &str) -> Self {
        self.canlog(path, iface)
    }

    /// The ring capacity.
    #[must_use]
    pub fn capacity(mut self, records: usize) -> Self {
        self.capacity = records;
        self
    }

    /// Add a metadata entry.
    #[must_use]
    pub fn metadata(mut self, key: &str, value: impl Into<String>) -> Self {
        self.metadata.push((key.to_string(), value.into()));
        self
    }

    /// Candump timestamps as wall-clock time: clock time `t` is written as
    /// `origin + t` since the Unix epoch.
    #[must_use]
    pub fn wall_clock_origin(mut self, origin: SystemTime) -> Self {
        self.wall_clock_origin = Some(origin);
        self
    }
}

/// Why the logger could not start or finish.
#[derive(Debug)]
pub enum LoggerError {
    /// A signal channel declares more than [`MAX_SIGNAL_VALUES`] fields,
    /// or more than 255 channels were declared.
    TooWide(&'static str),
    /// The MCAP / CSV log failed.
    Log(LogError),
    /// The bus log failed.
    CanLog(CanLogError),
    /// The logger thread could not be started.
    Spawn(std::io::Error),
    /// The logger thread panicked.
    Panicked,
}

impl fmt::Display for LoggerError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LoggerError::TooWide(topic) => write!(
                f,
                "log channel {topic}: more than {MAX_SIGNAL_VALUES} fields (or more than 255 channels)"
            ),
            LoggerError::Log(e) => write!(f, "{e}"),
            LoggerError::CanLog(e) => write!(f, "bus log: {e}"),
            LoggerError::Spawn(e) => write!(f, "cannot start the logger thread: {e}"),
            LoggerError::Panicked => f.write_str("the logger thread panicked"),
        }
    }
}

impl std::error::Error for LoggerError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            LoggerError::Log(e) => Some(e),
            LoggerError::CanLog(e) => Some(e),
            LoggerError::Spawn(e) => Some(e),
            _ => None,
        }
    }
}

impl From<LogError> for LoggerError {
    fn from(e: LogError) -> Self {
        LoggerError::Log(e)
    }
}

/// The loop's side: push records, never block.
pub struct LogSender {
    ring: Producer<Record>,
    widths: Vec<u8>,
    rejected: u64,
}

impl LogSender {
    /// Log a received frame; `false` if the ring was full (counted).
    pub fn rx(&mut self, t: Duration, frame: &CanFrame) -> bool {
        self.ring.push(Record::Frame {
            t,
            direction: Direction::Rx,
            frame: *frame,
        })
    }

    /// Log a sent frame; `false` if the ring was full (counted).
    pub fn tx(&mut self, t: Duration, frame: &CanFrame) -> bool {
        self.ring.push(Record::Frame {
            t,
            direction: Direction::Tx,
            frame: *frame,
        })
    }

    /// Log `values` of signal channel `channel`; `false` if the ring was
    /// full (counted as dropped) or the channel / value count does not
    /// match the declaration (counted as rejected).
    pub fn signal(&mut self, t: Duration, channel: usize, values: &[f64]) -> bool {
        match self.widths.get(channel) {
            Some(&w) if usize::from(w) == values.len() => {
                let mut v = [0.0; MAX_SIGNAL_VALUES];
                v[..values.len()].copy_from_slice(values);
                self.ring.push(Record::Signal {
                    t,
                    channel: channel as u8,
                    len: w,
                    values: v,
                })
            }
            _ => {
                self.rejected += 1;
                false
            }
        }
    }

    /// Records dropped because the ring was full.
    #[must_use]
    pub fn dropped(&self) -> u64 {
        self.ring.dropped()
    }

    /// Wait (sleeping 100 µs at a time) until the ring has room for `n`
    /// records: for producers that may wait, such as a run in simulated
    /// time, never for a real-time loop.
    pub fn wait_for_room(&self, n: usize) {
        while self.ring.free() < n {
            std::thread::sleep(std::time::Duration::from_micros(100));
        }
    }

    /// Signal records refused for a wrong channel or value count.
    #[must_use]
    pub fn rejected(&self) -> u64 {
        self.rejected
    }
}

/// What the logger wrote and lost.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoggerStats {
    /// Received frames written.
    pub rx_frames: u64,
    /// Sent frames written.
    pub tx_frames: u64,
    /// Signal records written.
    pub signals: u64,
    /// Records dropped because the ring was full.
    pub dropped: u64,
    /// Records whose time was earlier than the previous record's and was
    /// raised to it (the log's time must not decrease).
    pub time_raised: u64,
    /// The most records that waited in the ring at once.
    pub high_water: usize,
    /// Periodic flushes done (the final one of `finish` not counted).
    pub flushes: u64,
    /// The longest flush, on the logger thread.
    pub flush_max: Duration,
    /// All flushes together.
    pub flush_total: Duration,
}

impl fmt::Display for LoggerStats {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "log: {} rx frames, {} tx frames, {} signal records, {} dropped (ring full), \
             ring high-water {}",
            self.rx_frames, self.tx_frames, self.signals, self.dropped, self.high_water
        )?;
        if self.time_raised > 0 {
            write!(f, ", {} out-of-order times raised", self.time_raised)?;
        }
        if self.flushes > 0 {
            write!(
                f,
                ", {} flushes (longest {:.2} ms, mean {:.2} ms)",
                self.flushes,
                self.flush_max.as_secs_f64() * 1e3,
                self.flush_total.as_secs_f64() * 1e3 / self.flushes as f64
            )?;
        }
        Ok(())
    }
}

/// The logger thread.
pub struct Logger {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<Result<LoggerStats, LoggerError>>>,
    /// Metadata known only at the end ([`Logger::finish_with`]).
    end_metadata: Arc<Mutex<Vec<(String, String)>>>,
}

struct Sink {
    log: Option<Log>,
    canlog: Option<CanLogWriter>,
    signal_base: usize,
    tap: Option<RecordTap>,
    last_t: Duration,
    stats: LoggerStats,
    frame_values: [f64; 12],
}

impl Sink {
    fn write(&mut self, r: &Record) -> Result<(), LoggerError> {
        let t = match r {
            Record::Frame { t, .. } | Record::Signal { t, .. } => *t,
        };
        let t = if t < self.last_t {
            self.stats.time_raised += 1;
            self.last_t
        } else {
            t
        };
        self.last_t = t;
        if let Some(tap) = &self.tap {
            (tap.0)(r);
        }
        match r {
            Record::Frame {
                direction, frame, ..
            } => {
                let channel = match direction {
                    Direction::Rx => {
                        self.stats.rx_frames += 1;
                        0
                    }
                    Direction::Tx => {
                        self.stats.tx_frames += 1;
                        1
                    }
                };
                if let Some(log) = &mut self.log {
                    let v = &mut self.frame_values;
                    v[0] = f64::from(frame.raw_id());
                    v[1] = f64::from(u8::from(frame.is_extended()));
                    v[2] = f64::from(u8::from(frame.is_remote_frame()));
                    v[3] = frame.dlc() as f64;
                    for (dst, b) in v[4..].iter_mut().zip(frame.data_padded()) {
                        *dst = f64::from(*b);
                    }
                    log.write(t.as_secs_f64(), channel, &self.frame_values)?;
                }
                if let Some(w) = &mut self.canlog {
                    w.write(t, frame, Some(*direction))
                        .map_err(LoggerError::CanLog)?;
                }
            }
            Record::Signal {
                channel,
                len,
                values,
                ..
            } => {
                self.stats.signals += 1;
                if let Some(log) = &mut self.log {
                    log.write(
                        t.as_secs_f64(),
                        self.signal_base + usize::from(*channel),
                        &values[..usize::from(*len)],
                    )?;
                }
            }
        }
        Ok(())
    }

    /// Make what was written so far survive the process (module docs).
    fn flush(&mut self) -> Result<(), LoggerError> {
        let start = Instant::now();
        if let Some(log) = &mut self.log {
            log.flush()?;
        }
        if let Some(w) = &mut self.canlog {
            w.flush().map_err(LoggerError::CanLog)?;
        }
        let took = start.elapsed();
        self.stats.flushes += 1;
        self.stats.flush_max = self.stats.flush_max.max(took);
        self.stats.flush_total += took;
        Ok(())
    }

    fn finish(self, end: &Mutex<Vec<(String, String)>>) -> Result<LoggerStats, LoggerError> {
        if let Some(mut log) = self.log {
            let pairs = end.lock().map(|v| v.clone()).unwrap_or_default();
            if !pairs.is_empty() {
                log.write_metadata("sbw_summary", &pairs)?;
            }
            log.finish()?;
        }
        if let Some(w) = self.canlog {
            w.finish().map_err(LoggerError::CanLog)?;
        }
        Ok(self.stats)
    }
}

/// Write up to `limit` records from the ring (bounded, so that a producer
/// as fast as the logger cannot keep it from its flushes).
fn drain(ring: &mut Consumer<Record>, sink: &mut Sink, limit: usize) -> Result<usize, LoggerError> {
    sink.stats.high_water = sink.stats.high_water.max(ring.len());
    let mut n = 0;
    while n < limit {
        let Some(r) = ring.pop() else { break };
        sink.write(&r)?;
        n += 1;
    }
    Ok(n)
}

impl Logger {
    /// Open the outputs (errors here, before the loop starts) and start
    /// the logger thread. Returns the loop's sender and the thread handle.
    pub fn spawn(config: LoggerConfig) -> Result<(LogSender, Logger), LoggerError> {
        if config.signals.len() > 255 - FRAME_CHANNELS.len() {
            return Err(LoggerError::TooWide("(signals)"));
        }
        let mut widths = Vec::with_capacity(config.signals.len());
        for ch in &config.signals {
            if ch.fields.len() > MAX_SIGNAL_VALUES {
                return Err(LoggerError::TooWide(ch.topic));
            }
            widths.push(ch.fields.len() as u8);
        }
        let mut channels = FRAME_CHANNELS.to_vec();
        channels.extend_from_slice(&config.signals);
        let meta: Vec<(&str, String)> = config
            .metadata
            .iter()
            .map(|(k, v)| (k.as_str(), v.clone()))
            .collect();
        let options = LogOptions {
            fsync: config.fsync,
        };
        let log = match &config.log {
            Some(p) => Some(Log::create_with(p, &channels, &meta, options)?),
            None => None,
        };
        let canlog = match &config.candump {
            Some((path, iface)) => Some(
                CanLogWriter::create(path, iface, config.wall_clock_origin)
                    .map_err(LoggerError::CanLog)?,
            ),
            None => None,
        };
        let mut sink = Sink {
            log,
            canlog,
            signal_base: FRAME_CHANNELS.len(),
            tap: config.tap.clone(),
            last_t: Duration::ZERO,
            stats: LoggerStats::default(),
            frame_values: [0.0; 12],
        };
        let (producer, mut consumer) = ring::channel(config.capacity);
        let stop = Arc::new(AtomicBool::new(false));
        let stop_flag = Arc::clone(&stop);
        let end_metadata = Arc::new(Mutex::new(Vec::new()));
        let end = Arc::clone(&end_metadata);
        let poll = config.poll;
        let flush_every = config.flush_interval;
        let batch = config.capacity.max(1);
        let thread = std::thread::Builder::new()
            .name("sbw-logger".into())
            .spawn(move || {
                let result = (|| {
                    let mut last_flush = Instant::now();
                    let mut unflushed = false;
                    loop {
                        // Read the flag before draining: whatever was pushed
                        // before `finish` set it is drained by this pass.
                        let stopping = stop_flag.load(Ordering::Acquire);
                        let limit = if stopping { usize::MAX } else { batch };
                        let n = drain(&mut consumer, &mut sink, limit)?;
                        if stopping {
                            break;
                        }
                        unflushed |= n > 0;
                        if let Some(every) = flush_every {
                            if unflushed && last_flush.elapsed() >= every {
                                sink.flush()?;
                                last_flush = Instant::now();
                                unflushed = false;
                            }
                        }
                        if n == 0 {
                            if !consumer.producer_alive() {
                                drain(&mut consumer, &mut sink, usize::MAX)?;
                                break;
                            }
                            std::thread::sleep(poll);
                        }
                    }
                    Ok(())
                })();
                sink.stats.dropped = consumer.dropped();
                result.and_then(|()| sink.finish(&end))
            })
            .map_err(LoggerError::Spawn)?;
        Ok((
            LogSender {
                ring: producer,
                widths,
                rejected: 0,
            },
            Logger {
                stop,
                thread: Some(thread),
                end_metadata,
            },
        ))
    }

    /// Whether the thread is still running (it stops early only on a write
    /// error, which [`finish`](Self::finish) returns).
    #[must_use]
    pub fn is_running(&self) -> bool {
        self.thread.as_ref().is_some_and(|t| !t.is_finished())
    }

    /// Drain what is left, close the files (MCAP summary and index) and
    /// return the counts. Records pushed after this call starts may or
    /// may not be written.
    pub fn finish(self) -> Result<LoggerStats, LoggerError> {
        self.finish_with(Vec::new())
    }

    /// [`finish`](Self::finish), first writing `pairs` as an MCAP metadata
    /// record `sbw_summary` (what is known only at the end of a run, e.g.
    /// `sbw run`'s measured latency).
    pub fn finish_with(mut self, pairs: Vec<(String, String)>) -> Result<LoggerStats, LoggerError> {
        if let Ok(mut v) = self.end_metadata.lock() {
            *v = pairs;
        }
        self.stop.store(true, Ordering::Release);
        match self.thread.take() {
            Some(t) => t.join().map_err(|_| LoggerError::Panicked)?,
            None => Err(LoggerError::Panicked),
        }
    }
}

impl Drop for Logger {
    /// Stops the thread without waiting for it; call
    /// [`finish`](Self::finish) to get the files closed and the errors.
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Release);
    }
}
