//! The measured command-to-effect latency of a drive on the bus
//! ([`LatencyMeter`]): how long after the host sent a torque command the
//! drive shows that it acts on it. `sbw run` prints its histogram, writes it
//! into the MCAP log (metadata record `sbw_summary`) and its preflight can
//! take the delay from such a log (`--latency-from LOG`).
//!
//! | drive | what is measured | [`LatencySource`] |
//! |---|---|---|
//! | SENSO-Wheel | the 0x211 feedback echoes the torque the drive applies (1 mNm): the time from sending a command to the first feedback that reports exactly that torque | `Echo` |
//! | ODrive (CANSimple) | its encoder-estimates frame carries no torque: the time from sending a command to the next fresh feedback frame, the earliest the command's effect can be seen | `FrameTiming` |
//!
//! Echo matching is unambiguous only for a command that differs from the
//! one before it (by more than 2 mNm) and that the echo equals to within
//! 0.6 mNm (half the frame's resolution plus rounding): only such commands
//! are timed, each at most once, and an echo matches the newest command
//! it equals, so a drive applying an older command is never credited with
//! a newer one. Commands older than the ring (32 periods) are forgotten: a
//! latency beyond 32 periods is not measured (the feedback timeout trips
//! long before).
//!
//! Per period O(32) comparisons at most, no allocation (the histogram is
//! allocated once): fit for the 1 kHz loop. Histogram buckets of 100 µs up
//! to 10 ms.
//!
//! ```
//! use std::time::Duration;
//! use sbw_can::latency::{LatencyMeter, LatencySource};
//! use sbw_can::status::Feedback;
//!
//! let ms = Duration::from_millis;
//! let mut m = LatencyMeter::new();
//! m.sent(ms(0), 0.10);
//! m.sent(ms(1), 0.25);
//! // The drive reports 0.25 Nm applied in the frame read at 2 ms.
//! let fb = Feedback { theta_mot: 0.0, omega_mot: 0.0, m_mot: Some(0.25), at: ms(2), seq: 1 };
//! m.feedback(&fb);
//! assert_eq!(m.source(), Some(LatencySource::Echo));
//! assert_eq!(m.histogram().count(), 1);
//! assert_eq!(m.histogram().max(), ms(1));
//! ```

use core::fmt;
use std::time::Duration;

use crate::runtime::Histogram;
use crate::status::Feedback;

/// How the latency was measured (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LatencySource {
    /// The drive's feedback echoes the applied torque (SENSO-Wheel 0x211).
    Echo,
    /// The next fresh feedback frame after a command (ODrive).
    FrameTiming,
}

impl fmt::Display for LatencySource {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            LatencySource::Echo => "torque echo in the drive's feedback",
            LatencySource::FrameTiming => "next feedback frame after a command",
        })
    }
}

const RING: usize = 32;
/// Echo tolerance \[Nm\]: half the 1 mNm resolution plus rounding.
const ECHO_TOL: f64 = 0.6e-3;
/// A command is timed by echo only if it differs from the one before by this \[Nm\].
const CHANGE: f64 = 2e-3;

/// The latency meter (module docs).
#[derive(Clone, Debug)]
pub struct LatencyMeter {
    /// `(sent at, value, distinct from its predecessor, timed already)`.
    ring: [(Duration, f64, bool, bool); RING],
    head: usize,
    len: usize,
    last_value: Option<f64>,
    last_seq: Option<u32>,
    /// Frame timing: the send not yet answered by a fresh frame.
    waiting: Option<Duration>,
    source: Option<LatencySource>,
    hist: Histogram,
    /// The latest measured latency.
    last: Option<Duration>,
}

impl Default for LatencyMeter {
    fn default() -> Self {
        Self::new()
    }
}

impl LatencyMeter {
    /// Empty, with 100 buckets of 100 µs.
    #[must_use]
    pub fn new() -> Self {
        LatencyMeter {
            ring: [(Duration::ZERO, 0.0, false, false); RING],
            head: 0,
            len: 0,
            last_value: None,
            last_seq: None,
            waiting: None,
            source: None,
            last: None,
            // Non-zero width and count: cannot fail.
            hist: Histogram::new(Duration::from_micros(100), 100)
                .unwrap_or_else(|_| unreachable!("valid histogram")),
        }
    }

    /// A command `m_mot` \[Nm\] was sent at `at`.
    pub fn sent(&mut self, at: Duration, m_mot: f64) {
        let distinct = self.last_value.is_none_or(|v| (m_mot - v).abs() > CHANGE);
        self.last_value = Some(m_mot);
        self.ring[self.head] = (at, m_mot, distinct, false);
        self.head = (self.head + 1) % RING;
        self.len = (self.len + 1).min(RING);
        if self.waiting.is_none() {
            self.waiting = Some(at);
        }
    }

    /// The driver's newest feedback (called every period; only a fresh
    /// sample, a changed `seq`, counts).
    pub fn feedback(&mut self, fb: &Feedback) {
        if self.last_seq == Some(fb.seq) {
            return;
        }
        self.last_seq = Some(fb.seq);
        match fb.m_mot {
            Some(echo) if echo.is_finite() => {
                self.source = Some(LatencySource::Echo);
                // The newest command the echo equals.
                for i in 0..self.len {
                    let idx = (self.head + RING - 1 - i) % RING;
                    let (at, v, distinct, timed) = self.ring[idx];
                    if (v - echo).abs() <= ECHO_TOL {
                        if distinct && !timed && fb.at >= at {
                            self.record(fb.at - at);
                            self.ring[idx].3 = true;
                        }
                        break;
                    }
                }
            }
            _ => {
                self.source = Some(LatencySource::FrameTiming);
                if let Some(at) = self.waiting.take() {
                    if fb.at >= at {
                        self.record(fb.at - at);
                    }
                }
            }
        }
    }

    fn record(&mut self, d: Duration) {
        self.hist.record(d);
        self.last = Some(d);
    }

    /// The latest latency measured (`None`: none yet): what a per-period
    /// record (`sbw run`'s `/latency` topic) carries; it holds between
    /// measurements (an echo times only commands that changed).
    #[must_use]
    pub fn last(&self) -> Option<Duration> {
        self.last
    }

    /// How the latency was measured (`None`: no feedback yet).
    #[must_use]
    pub fn source(&self) -> Option<LatencySource> {
        self.source
    }

    /// The histogram of the measured latencies.
    #[must_use]
    pub fn histogram(&self) -> &Histogram {
        &self.hist
    }

    /// The summary as `key, value` pairs for a log's metadata
    /// (`latency_source`, `latency_samples`, `latency_p50_ms`,
    /// `latency_p99_ms`, `latency_max_ms`, `latency_histogram`: `lower
    /// edge ms: count` per non-empty 100 µs bucket; overflow beyond 10 ms is
    /// not listed, the maximum is exact).
    #[must_use]
    pub fn summary(&self) -> Vec<(String, String)> {
        let h = &self.hist;
        let ms = |d: Duration| format!("{:.3}", d.as_secs_f64() * 1e3);
        let buckets: Vec<String> = h
            .nonempty_buckets()
            .map(|(edge, n)| format!("{}: {n}", ms(edge)))
            .collect();
        vec![
            (
                "latency_source".into(),
                self.source.map_or("none".into(), |s| s.to_string()),
            ),
            ("latency_samples".into(), h.count().to_string()),
            ("latency_p50_ms".into(), ms(h.quantile(0.5))),
            ("latency_p99_ms".into(), ms(h.quantile(0.99))),
            ("latency_max_ms".into(), ms(h.max())),
            ("latency_histogram".into(), buckets.join("; ")),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fb(seq: u32, ms: u64, m_mot: Option<f64>) -> Feedback {
        Feedback {
            theta_mot: 0.0,
            omega_mot: 0.0,
            m_mot,
            at: Duration::from_millis(ms),
            seq,
        }
    }

    #[test]
    fn echo_times_each_distinct_command_once_and_frames_time_the_next_frame() {
        let mut m = LatencyMeter::new();
        // Commands every ms; the drive echoes each 2 ms later; a constant
        // stretch (ambiguous) is not timed.
        let cmds = [0.1, 0.2, 0.3, 0.3, 0.3, 0.4];
        for (k, &u) in cmds.iter().enumerate() {
            m.sent(Duration::from_millis(k as u64), u);
            if k >= 2 {
                m.feedback(&fb(k as u32, k as u64, Some(cmds[k - 2])));
                // The same frame again (not fresh): nothing.
                m.feedback(&fb(k as u32, k as u64, Some(cmds[k - 2])));
            }
        }
        let h = m.histogram();
        // Timed: 0.1 (echoed at 2), 0.2 (at 3). The 0.3 echoed at 4 equals
        // the newest command 0.3, a repeat: ambiguous, not timed (nor is
        // the first 0.3 credited with it).
        assert_eq!(h.count(), 2);
        assert_eq!(h.max(), Duration::from_millis(2));
        assert_eq!(m.source(), Some(LatencySource::Echo));
        assert_eq!(m.last(), Some(Duration::from_millis(2)));
        // ODrive: no torque in the feedback.
        let mut o = LatencyMeter::new();
        o.sent(Duration::from_millis(0), 1.0);
        o.sent(Duration::from_millis(1), 1.0);
        o.feedback(&fb(1, 1, None)); // answers the send at 0
        o.sent(Duration::from_millis(2), 1.0);
        o.feedback(&fb(2, 3, None)); // answers the send at 2
        assert_eq!(o.histogram().count(), 2);
        assert_eq!(o.histogram().max(), Duration::from_millis(1));
        assert_eq!(o.source(), Some(LatencySource::FrameTiming));
        assert_eq!(o.last(), Some(Duration::from_millis(1)));
        assert_eq!(LatencyMeter::new().last(), None);
        let s = o.summary();
        assert_eq!(s[1], ("latency_samples".to_string(), "2".to_string()));
        assert_eq!(s[4].1, "1.000");
    }
}
