//! The periodic loop: a closure called at absolute deadlines
//! `start + k·T`, with missed-deadline accounting, wake-up jitter
//! statistics and best-effort real-time setup.
//!
//! # Timing model
//!
//! Deadline `k` is `start + k·period` on the injected [`Clock`]; the loop
//! sleeps *until* it (never *for* a computed interval, so no error
//! accumulates) and calls the tick closure. If a tick's body (or a late
//! wake-up) runs past the next deadline, the deadlines already in the past
//! are **skipped and counted as missed**, and the loop waits for the first
//! deadline still in the future: a controller then sees one longer sample
//! interval ([`Tick::skipped`] says how long) instead of a burst of
//! back-to-back catch-up ticks with stale measurements, which would be the
//! worst thing to feed a discrete-time controller designed for `T_s`.
//!
//! The *lateness* of a tick is its wake-up time minus its deadline (what
//! `cyclictest` calls latency); its distribution goes into a preallocated
//! [`Histogram`] and the run [`Summary`] quotes p50 / p99 / p99.9 / max.
//! The tick body's execution time is kept the same way.
//!
//! # Clocks
//!
//! On a rig the clock is [`RtClock`](crate::clock::RtClock)
//! (`clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)`). In tests it is a
//! [`SimClock`](crate::clock::SimClock): sleeping jumps simulated time to
//! the deadline, and a tick body that "takes" time advances the clock
//! itself, so overruns and missed deadlines are tested exactly and without
//! timing assertions.
//!
//! # Budget
//!
//! Between two ticks the loop does a clock read, a sleep, a second clock
//! read and two histogram increments: no allocation, no lock, no system
//! call other than the sleep and (on [`RtClock`](crate::clock::RtClock))
//! `clock_gettime`, which the vDSO serves without entering the kernel.
//! `tests/runtime.rs` checks the whole of [`Runtime::run`] allocates
//! nothing with a counting allocator.
//!
//! ```
//! use std::ops::ControlFlow;
//! use std::time::Duration;
//! use sbw_can::clock::{Clock, SimClock};
//! use sbw_can::runtime::{Runtime, RuntimeConfig};
//!
//! let clock = SimClock::new();
//! let config = RuntimeConfig::new(Duration::from_millis(1)).with_deadlines(100);
//! let mut rt = Runtime::new(config, clock.clone()).unwrap();
//! let summary = rt.run(|tick| {
//!     if tick.index == 10 {
//!         clock.advance(Duration::from_micros(3_500)); // one slow tick
//!     }
//!     ControlFlow::Continue(())
//! });
//! assert_eq!(summary.missed, 3); // deadlines 11, 12, 13 were in the past
//! assert_eq!(summary.ticks, 97);
//! assert_eq!(summary.overruns, 1);
//! ```

mod histogram;
mod rt;

use core::fmt;
use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use crate::clock::Clock;

pub use histogram::{Histogram, Quantiles};
pub use rt::{RtOutcome, RtReport, RtRequest};

/// How the loop runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RuntimeConfig {
    /// The period `T_s` (default 1 ms: the paper's 1 kHz).
    pub period: Duration,
    /// Stop after this many deadlines (ticks run plus deadlines missed);
    /// `None` runs until the closure or a [`StopHandle`] stops it.
    pub deadlines: Option<u64>,
    /// Real-time treatment of the loop thread.
    pub realtime: RtRequest,
    /// Width of a jitter-histogram bucket (default 1 µs).
    pub histogram_bucket: Duration,
    /// Number of histogram buckets (default 20 000: 20 ms of range at
    /// 1 µs; beyond it samples are counted and the max stays exact).
    pub histogram_buckets: usize,
}

impl RuntimeConfig {
    /// The default histogram bucket.
    pub const DEFAULT_BUCKET: Duration = Duration::from_micros(1);
    /// The default number of histogram buckets.
    pub const DEFAULT_BUCKETS: usize = 20_000;

    /// `period`, unbounded, no real-time requests, default histogram.
    #[must_use]
    pub const fn new(period: Duration) -> Self {
        RuntimeConfig {
            period,
            deadlines: None,
            realtime: RtRequest::NONE,
            histogram_bucket: Self::DEFAULT_BUCKET,
            histogram_buckets: Self::DEFAULT_BUCKETS,
        }
    }

    /// Stop after `n` deadlines.
    #[must_use]
    pub const fn with_deadlines(mut self, n: u64) -> Self {
        self.deadlines = Some(n);
        self
    }

    /// Stop after the deadlines that fall within `d` of the start
    /// (`⌈d / period⌉` of them; a zero period is left for
    /// [`validate`](Self::validate) to refuse).
    #[must_use]
    pub fn with_duration(mut self, d: Duration) -> Self {
        let p = self.period.as_nanos();
        if p > 0 {
            let n = d.as_nanos().div_ceil(p);
            self.deadlines = Some(u64::try_from(n).unwrap_or(u64::MAX));
        }
        self
    }

    /// Request real-time treatment.
    #[must_use]
    pub const fn with_realtime(mut self, rt: RtRequest) -> Self {
        self.realtime = rt;
        self
    }

    /// The jitter histogram's bucket width and count.
    #[must_use]
    pub const fn with_histogram(mut self, bucket: Duration, buckets: usize) -> Self {
        self.histogram_bucket = bucket;
        self.histogram_buckets = buckets;
        self
    }

    /// Check the configuration (done by [`Runtime::new`]; the loop does not
    /// re-check).
    pub fn validate(&self) -> Result<(), RuntimeError> {
        if self.period.is_zero() || u64::try_from(self.period.as_nanos()).is_err() {
            return Err(RuntimeError::Period(self.period));
        }
        if let Some(p) = self.realtime.fifo_priority {
            if !(1..=99).contains(&p) {
                return Err(RuntimeError::Priority(p));
            }
        }
        if self.histogram_bucket.is_zero() || self.histogram_buckets == 0 {
            return Err(RuntimeError::Histogram {
                width: self.histogram_bucket,
                buckets: self.histogram_buckets,
            });
        }
        Ok(())
    }
}

impl Default for RuntimeConfig {
    fn default() -> Self {
        Self::new(Duration::from_millis(1))
    }
}

/// An invalid [`RuntimeConfig`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RuntimeError {
    /// The period is zero (or beyond 584 years).
    Period(Duration),
    /// SCHED_FIFO priorities are 1..=99.
    Priority(i32),
    /// The histogram needs a non-zero bucket width and count.
    Histogram {
        /// Bucket width given.
        width: Duration,
        /// Bucket count given.
        buckets: usize,
    },
}

impl fmt::Display for RuntimeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            RuntimeError::Period(p) => write!(f, "runtime period {p:?} must be positive"),
            RuntimeError::Priority(p) => {
                write!(f, "SCHED_FIFO priority {p} outside 1..=99")
            }
            RuntimeError::Histogram { width, buckets } => write!(
                f,
                "jitter histogram needs a positive bucket width and count (got {width:?} x {buckets})"
            ),
        }
    }
}

impl std::error::Error for RuntimeError {}

/// What the tick closure is told.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tick {
    /// The deadline's number since the start (counts skipped deadlines, so
    /// `index · period` is the nominal time of this tick).
    pub index: u64,
    /// Ticks run before this one.
    pub count: u64,
    /// Deadlines skipped just before this tick (0 normally; `n` means the
    /// sample interval ending here is `(n + 1) · period`).
    pub skipped: u64,
    /// The deadline, on the clock.
    pub deadline: Duration,
    /// When the loop woke for it, on the clock.
    pub woke: Duration,
    /// The period.
    pub period: Duration,
}

impl Tick {
    /// Wake-up time minus deadline.
    #[must_use]
    pub fn lateness(&self) -> Duration {
        self.woke.saturating_sub(self.deadline)
    }

    /// The deadline in seconds on the clock (for logs).
    #[must_use]
    pub fn t(&self) -> f64 {
        self.deadline.as_secs_f64()
    }

    /// The time since the previous tick's deadline (`period` unless
    /// deadlines were skipped): the `dt` a controller should integrate
    /// over.
    #[must_use]
    pub fn interval(&self) -> Duration {
        let n = u32::try_from(self.skipped.saturating_add(1)).unwrap_or(u32::MAX);
        self.period.saturating_mul(n)
    }
}

/// Why a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopReason {
    /// The configured number of deadlines passed.
    Completed,
    /// The tick closure returned `ControlFlow::Break`.
    Closure,
    /// A [`StopHandle`] was used.
    Stopped,
}

impl fmt::Display for StopReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            StopReason::Completed => "completed",
            StopReason::Closure => "stopped by the tick",
            StopReason::Stopped => "stopped by request",
        })
    }
}

/// Stops a running loop from another thread (e.g. a Ctrl-C handler); the
/// loop finishes its current tick and returns before the next one.
#[derive(Clone, Debug)]
pub struct StopHandle(Arc<AtomicBool>);

impl StopHandle {
    /// Ask the loop to stop.
    pub fn stop(&self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

/// The figures of one run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Summary {
    /// The period.
    pub period: Duration,
    /// Ticks run.
    pub ticks: u64,
    /// Deadlines skipped because they had passed when the loop got to them.
    pub missed: u64,
    /// Ticks after which at least one deadline was skipped.
    pub overruns: u64,
    /// The longest run of consecutive skipped deadlines.
    pub max_consecutive_missed: u64,
    /// From the start to the end of the last tick, on the clock.
    pub elapsed: Duration,
    /// Wake-up lateness (jitter).
    pub lateness: Quantiles,
    /// Tick body execution time.
    pub execution: Quantiles,
    /// The real-time setup.
    pub realtime: RtReport,
    /// Why the run ended.
    pub stop: StopReason,
}

impl Summary {
    /// One line per real-time request that was not granted.
    #[must_use]
    pub fn warnings(&self) -> Vec<String> {
        self.realtime.warnings()
    }
}

impl fmt::Display for Summary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "runtime: {} ticks at {:?} over {:?} ({}), {} deadlines missed in {} overruns (longest run {})",
            self.ticks,
            self.period,
            self.elapsed,
            self.stop,
            self.missed,
            self.overruns,
            self.max_consecutive_missed
        )?;
        writeln!(f, "wake-up lateness: {}", self.lateness)?;
        writeln!(f, "tick execution:   {}", self.execution)?;
        write!(f, "real-time: {}", self.realtime)?;
        for w in self.warnings() {
            write!(f, "\nwarning: {w}")?;
        }
        Ok(())
    }
}

/// The periodic loop on clock `C`.
pub struct Runtime<C: Clock> {
    config: RuntimeConfig,
    period_ns: u64,
    clock: C,
    lateness: Histogram,
    execution: Histogram,
    stop: Arc<AtomicBool>,
}

fn nanos(d: Duration) -> u64 {
    u64::try_from(d.as_nanos()).unwrap_or(u64::MAX)
}

impl<C: Clock> Runtime<C> {
    /// Validate `config` and preallocate the histograms.
    pub fn new(config: RuntimeConfig, clock: C) -> Result<Self, RuntimeError> {
        config.validate()?;
        Ok(Runtime {
            period_ns: nanos(config.period),
            lateness: Histogram::new(config.histogram_bucket, config.histogram_buckets)?,
            execution: Histogram::new(config.histogram_bucket, config.histogram_buckets)?,
            config,
            clock,
            stop: Arc::new(AtomicBool::new(false)),
        })
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &RuntimeConfig {
        &self.config
    }

    /// The clock.
    #[must_use]
    pub fn clock(&self) -> &C {
        &self.clock
    }

    /// A handle that stops the loop from another thread.
    #[must_use]
    pub fn stop_handle(&self) -> StopHandle {
        StopHandle(Arc::clone(&self.stop))
    }

    /// The wake-up lateness histogram of the last run (every bucket, for a
    /// detailed report).
    #[must_use]
    pub fn lateness_histogram(&self) -> &Histogram {
        &self.lateness
    }

    /// The execution-time histogram of the last run.
    #[must_use]
    pub fn execution_histogram(&self) -> &Histogram {
        &self.execution
    }

    /// Run `tick` at every deadline until the configured count passes, the
    /// closure breaks or the stop handle is used. Real-time settings apply
    /// to the calling thread for the duration of the call and are undone
    /// when it returns. Allocates nothing (beyond what `tick` does).
    pub fn run<F>(&mut self, mut tick: F) -> Summary
    where
        F: FnMut(&Tick) -> ControlFlow<()>,
    {
        self.lateness.reset();
        self.execution.reset();
        self.stop.store(false, Ordering::Relaxed);
        let (realtime, guard) = rt::apply(&self.config.realtime);

        let period = self.period_ns;
        let limit = self.config.deadlines.unwrap_or(u64::MAX);
        let start = self.clock.now();
        let start_ns = nanos(start);
        let mut index = 0u64;
        let mut skipped = 0u64;
        let mut ticks = 0u64;
        let mut missed = 0u64;
        let mut overruns = 0u64;
        let mut longest = 0u64;
        let mut end = start;
        let stop = loop {
            if index >= limit {
                break StopReason::Completed;
            }
            if self.stop.load(Ordering::Relaxed) {
                break StopReason::Stopped;
            }
            let deadline =
                Duration::from_nanos(start_ns.saturating_add(index.saturating_mul(period)));
            self.clock.sleep_until(deadline);
            let woke = self.clock.now();
            self.lateness.record(woke.saturating_sub(deadline));
            let info = Tick {
                index,
                count: ticks,
                skipped,
                deadline,
                woke,
                period: self.config.period,
            };
            let flow = tick(&info);
            let done = self.clock.now();
            end = done;
            self.execution.record(done.saturating_sub(woke));
            ticks += 1;
            if flow.is_break() {
                break StopReason::Closure;
            }
            // The next deadline is the first one not yet in the past; one
            // exactly at `done` is still on time (the sleep returns at once).
            let on_time = index + 1;
            let since_start = nanos(done).saturating_sub(start_ns);
            let next = since_start.div_ceil(period).max(on_time);
            // Deadlines beyond the limit are not "missed": the run ends there.
            skipped = next.min(limit).saturating_sub(on_time);
            if next > on_time {
                overruns += 1;
                missed += skipped;
                longest = longest.max(skipped);
            }
            index = next;
        };
        drop(guard);

        Summary {
            period: self.config.period,
            ticks,
            missed,
            overruns,
            max_consecutive_missed: longest,
            elapsed: end.saturating_sub(start),
            lateness: self.lateness.quantiles(),
            execution: self.execution.quantiles(),
            realtime,
            stop,
        }
    }
}
