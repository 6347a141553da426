//! `sbw simulate --realtime [--live [ADDR]]`: the simulated closed loop
//! paced to the wall clock, one period per sample period at absolute
//! deadlines ([`pacing`](super::pacing), the timer of `sbw run
//! --realtime`), so the live view can be tried without hardware.
//!
//! # The same trace as without `--realtime`
//!
//! The loop steps the same [`ClosedLoop`] once per deadline, so the trace,
//! the metrics and the logged values are those of the run as fast as it
//! can (same seed, same values, bit for bit; a test checks the log). A
//! deadline the loop missed (the runtime skips it rather than wake twice)
//! is stepped in the next period, before the period's own step: simulated
//! time stays locked to the wall clock and no period is lost, the live
//! view sees the late ones in a burst, and the `/latency` topic's
//! `skipped` says so. Periods still owed when the last deadline passes are
//! stepped after the loop.
//!
//! # The log and the live view: the logger thread
//!
//! Without `--realtime` the trace is written at the end
//! ([`write_log`](super::simulate::write_log)). With it, and a log file or
//! `--live`, each period goes through `sbw run`'s path: fixed-size records
//! pushed into the logger's preallocated ring (never blocking, never
//! allocating: a full ring drops the record and counts it, reported with
//! the run), the logger thread writing the file (flushed every second, so
//! a killed run keeps its log but the last second) and handing each
//! record to the live view's tap. The file then also has the (empty)
//! frame topics `/can/rx` and `/can/tx` of every logger-thread log, and the
//! `/latency` topic ([`period_topics`](super::period_topics)); the signal
//! topics are the same as without `--realtime`.
//!
//! # No progress bar
//!
//! A run in real time takes its `--duration` of wall time, known in
//! advance: one line says so at the start. The loop thread writes nothing
//! to the terminal (a write can block on a slow terminal, and the bar's
//! formatting allocates); the live view is the progress display.
//!
//! The trace is preallocated for every period, so recording it allocates
//! nothing in the loop either.

use std::time::Duration;

use sbw::analysis::sim::{ClosedLoop, Trace, CHANNELS, N_SIGNALS};
use sbw::can::clock::{Clock, RtClock};
use sbw::can::log::thread::{LogSender, Logger, LoggerConfig, LoggerStats, RecordTap};
use sbw::can::log::Channel;
use sbw::can::runtime::Summary;

use super::pacing::paced;
use super::period_topics::{self, LATENCY};
use super::Error;

/// The log topics of a paced simulation: the simulator's, then `/latency`.
#[must_use]
pub fn channels() -> Vec<Channel> {
    let mut c: Vec<Channel> = CHANNELS.iter().map(|(t, f)| Channel::new(t, f)).collect();
    c.push(LATENCY);
    c
}

/// What a paced simulation returns.
pub struct Paced {
    /// The trace (all periods).
    pub trace: Trace,
    /// The period statistics.
    pub summary: Summary,
    /// The logger's counts (when a log or the live view was on).
    pub log: Option<LoggerStats>,
}

/// Where the periods go besides the trace.
pub struct Outputs<'a> {
    /// Log file (`.mcap`, `.csv`, `.mf4`).
    pub out: Option<&'a std::path::Path>,
    /// The log's metadata.
    pub meta: &'a [(&'a str, String)],
    /// The live view's tap.
    pub tap: Option<RecordTap>,
}

/// Push one period's records (allocation-free; a full ring drops and
/// counts).
fn push(tx: &mut LogSender, at: Duration, v: &[f64; N_SIGNALS], latency: &[f64; 4]) {
    let mut col = 0;
    for (ci, (_, fields)) in CHANNELS.iter().enumerate() {
        tx.signal(at, ci, &v[col..col + fields.len()]);
        col += fields.len();
    }
    tx.signal(at, CHANNELS.len(), latency);
}

/// The sample's time as the log's clock time (whole nanoseconds, as the
/// MCAP writer rounds an `f64` time).
fn at(t: f64) -> Duration {
    Duration::from_nanos((t * 1e9).round() as u64)
}

/// Run `periods` periods of `sim` paced at `period`, into the trace and
/// `outputs`.
pub fn run(
    sim: &mut ClosedLoop<f64>,
    periods: usize,
    period: Duration,
    outputs: Outputs<'_>,
) -> Result<Paced, Error> {
    let mut logger = match (outputs.out, &outputs.tap) {
        (None, None) => None,
        _ => {
            let chans = channels();
            let mut cfg = LoggerConfig::new(&chans);
            if let Some(path) = outputs.out {
                cfg = cfg.mcap(path);
            }
            for (k, v) in outputs.meta {
                cfg = cfg.metadata(k, v.clone());
            }
            if let Some(tap) = outputs.tap {
                cfg = cfg.tap(tap);
            }
            Some(Logger::spawn(cfg)?)
        }
    };
    println!(
        "simulate: {periods} periods paced at {period:?} ({:.3} s of wall time)",
        period.as_secs_f64() * periods as f64
    );
    let mut trace = Trace::with_capacity(periods);
    let clock = RtClock::new();
    let summary = paced(clock, period, periods as u64, |tick| {
        // Deadlines missed before this one first (module docs).
        let owed = (tick.skipped as usize + 1).min(periods - trace.len());
        for _ in 0..owed {
            let s = sim.step();
            trace.push(&s);
            if let Some((tx, _)) = logger.as_mut() {
                let lat = period_topics::latency(Some((tick, clock.now())), None);
                push(tx, at(s.t), &s.values(), &lat);
            }
        }
    })?;
    while trace.len() < periods {
        let s = sim.step();
        trace.push(&s);
        if let Some((tx, _)) = logger.as_mut() {
            push(
                tx,
                at(s.t),
                &s.values(),
                &period_topics::latency(None, None),
            );
        }
    }
    let log = match logger.take() {
        Some((tx, lg)) => {
            drop(tx);
            Some(lg.finish()?)
        }
        None => None,
    };
    Ok(Paced {
        trace,
        summary,
        log,
    })
}
