//! The per-period topics beside the simulator's signal topics:
//! `/latency` (the period's timing) and `/supervisor` (the safety
//! supervisor's state). Log topics like the others, so the MCAP / MDF4 /
//! CSV log and the live view (`--live`) carry them alike; each is one
//! fixed-size signal record per period, filled on the stack from values
//! the loop has already (no allocation, no lock), pushed through the
//! logger's ring.
//!
//! # `/latency`
//!
//! | field | meaning |
//! |---|---|
//! | `wake_late_us` | wake-up lateness: the wake-up minus the period's deadline \[µs\] (`null`/NaN when not paced: a run in simulated time has no deadline) |
//! | `compute_us` | the period's compute time, wake-up to this record (the tick, the logging of its frames and signals) \[µs\] (NaN when not paced) |
//! | `skipped` | deadlines skipped just before this period (0 normally; a missed deadline shows here) |
//! | `drive_ms` | the drive's command-to-effect latency, the latest measured ([`LatencyMeter::last`](sbw::can::latency::LatencyMeter::last)) \[ms\]; NaN until one is measured, and always for `sbw simulate` (no drive protocol) |
//!
//! # `/supervisor` (`sbw run` only: `sbw simulate` has no CAN supervisor)
//!
//! | field | meaning |
//! |---|---|
//! | `fault` | the latched trip's reason as a number, 0 = no fault ([`TripReason::code`](sbw::can::supervisor::TripReason): 1 feedback timeout, 2 status timeout, 3 drive fault, 4 torque-sensor E2E, 5 sensor diagnosis, 6 non-finite, 7 out of range, 8 angle jump, 9 frozen signal, 10 controller, 11 bus, 12 send failed) |
//! | `state` | 0 running, 1 ramping the torque to zero, 2 disabled ([`SafeState`]) |
//! | `safe` | 1 when in the safe state (`state` ≠ 0), else 0 |
//! | `missed_feedback` | consecutive periods without fresh drive feedback (trips at `--feedback-timeout-periods`) |
//! | `stale_sensor` | consecutive periods without an `OK` torque-sensor sample (trips at `--sensor-timeout-periods`) |
//! | `e2e_errors` | consecutive periods with a corrupted torque-sensor frame |
//!
//! Numbers, like every log field, so that a plot shows a fault's onset and
//! a counter's rise directly.

use std::time::Duration;

use sbw::can::log::Channel;
use sbw::can::runtime::Tick;
use sbw::can::supervisor::{SafeState, Supervisor};

/// The `/latency` topic (module docs).
pub const LATENCY: Channel = Channel::new(
    "/latency",
    &["wake_late_us", "compute_us", "skipped", "drive_ms"],
);

/// The `/supervisor` topic (module docs).
pub const SUPERVISOR: Channel = Channel::new(
    "/supervisor",
    &[
        "fault",
        "state",
        "safe",
        "missed_feedback",
        "stale_sensor",
        "e2e_errors",
    ],
);

fn us(d: Duration) -> f64 {
    d.as_secs_f64() * 1e6
}

/// One `/latency` record: `paced` is the period's tick and the clock time
/// now (`None` in simulated time), `drive` the latest measured drive
/// latency.
#[must_use]
pub fn latency(paced: Option<(&Tick, Duration)>, drive: Option<Duration>) -> [f64; 4] {
    let (late, compute, skipped) = match paced {
        Some((tick, now)) => (
            us(tick.lateness()),
            us(now.saturating_sub(tick.woke)),
            tick.skipped as f64,
        ),
        None => (f64::NAN, f64::NAN, 0.0),
    };
    [
        late,
        compute,
        skipped,
        drive.map_or(f64::NAN, |d| d.as_secs_f64() * 1e3),
    ]
}

/// One `/supervisor` record of the supervisor after the period.
#[must_use]
pub fn supervisor(s: &Supervisor) -> [f64; 6] {
    let state = match s.state() {
        SafeState::Running => 0.0,
        SafeState::Ramping => 1.0,
        SafeState::Disabled => 2.0,
    };
    let c = s.counters();
    [
        s.fault().map_or(0.0, |t| f64::from(t.reason.code())),
        state,
        f64::from(u8::from(state != 0.0)),
        f64::from(c.missed_feedback),
        f64::from(c.stale_sensor),
        f64::from(c.e2e_errors),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use sbw::can::supervisor::{SupervisorConfig, TripReason};

    #[test]
    fn latency_record_of_a_paced_and_an_unpaced_period() {
        let us = Duration::from_micros;
        let tick = Tick {
            index: 7,
            count: 5,
            skipped: 2,
            deadline: us(7000),
            woke: us(7012),
            period: us(1000),
        };
        let v = latency(Some((&tick, us(7050))), Some(Duration::from_millis(1)));
        assert_eq!(v.len(), LATENCY.fields.len());
        assert!((v[0] - 12.0).abs() < 1e-9 && (v[1] - 38.0).abs() < 1e-9);
        assert_eq!((v[2], v[3]), (2.0, 1.0));
        let u = latency(None, None);
        assert!(u[0].is_nan() && u[1].is_nan() && u[3].is_nan());
        assert_eq!(u[2], 0.0);
    }

    #[test]
    fn supervisor_record_running_then_tripped() {
        let mut s = Supervisor::new(SupervisorConfig::default()).unwrap();
        let v = supervisor(&s);
        assert_eq!(v.len(), SUPERVISOR.fields.len());
        assert_eq!(v, [0.0; 6]);
        s.trip(TripReason::StatusTimeout, Duration::ZERO);
        let v = supervisor(&s);
        assert_eq!((v[0], v[1], v[2]), (2.0, 1.0, 1.0));
    }
}
