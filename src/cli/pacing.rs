//! Wall-clock pacing for `sbw run --realtime` and `sbw simulate
//! --realtime`: the period body called at absolute deadlines
//! `start + k·T` on the monotonic clock, by [`sbw::can::runtime`]'s
//! [`Runtime`] on an [`RtClock`] (the same timer for both commands: one
//! implementation of the deadline arithmetic, the missed-deadline
//! accounting and the lateness histogram).
//!
//! Absolute deadlines, not `sleep(T)` after each body: a late wake-up or a
//! slow period does not shift the deadlines after it, so no drift
//! accumulates; deadlines already past when the body returns are skipped
//! and counted as missed ([`Tick::skipped`]), never caught up in a burst.
//! Best-effort real time (SCHED_FIFO, locked memory): refused requests are
//! printed as warnings, the run goes on.

use std::ops::ControlFlow;
use std::time::Duration;

use sbw::can::clock::RtClock;
use sbw::can::runtime::{RtRequest, Runtime, RuntimeConfig, Summary, Tick};

use super::Error;

/// `periods` deadlines of `period` on `clock` (the body may read the same
/// `Copy` clock, e.g. for its compute time: [`Tick::woke`] is on it),
/// `body` called at each one not skipped; returns the run summary (missed deadlines,
/// wake-up lateness and execution-time percentiles) and prints the
/// warnings of the real-time setup.
pub fn paced(
    clock: RtClock,
    period: Duration,
    periods: u64,
    mut body: impl FnMut(&Tick),
) -> Result<Summary, Error> {
    let cfg = RuntimeConfig::new(period)
        .with_deadlines(periods)
        .with_realtime(RtRequest::best_effort());
    let mut rt = Runtime::new(cfg, clock)?;
    let summary = rt.run(|tick| {
        body(tick);
        ControlFlow::Continue(())
    });
    for w in summary.warnings() {
        eprintln!("warning: {w}");
    }
    Ok(summary)
}
