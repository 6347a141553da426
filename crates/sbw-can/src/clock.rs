//! Time for the bus and the loop: a monotonic wall clock, or a simulated
//! clock that only moves when told to.
//!
//! Both count a [`Duration`] from their own epoch (creation), so the same
//! code runs against real time on a rig and against simulated time in a
//! test, where a 60 s run takes milliseconds and is exactly repeatable.
//!
//! ```
//! use std::time::Duration;
//! use sbw_can::clock::{Clock, SimClock};
//!
//! let clock = SimClock::new();
//! let other = clock.clone(); // the same clock, shared
//! clock.advance(Duration::from_millis(1));
//! assert_eq!(other.now(), Duration::from_millis(1));
//! other.sleep_until(Duration::from_millis(5)); // returns at once, time jumps
//! assert_eq!(clock.now(), Duration::from_millis(5));
//! ```

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// A source of monotonic time since the clock's epoch.
pub trait Clock: Send + Sync {
    /// Time since the epoch; never decreases.
    fn now(&self) -> Duration;

    /// Block until `now() >= t` (returns at once if already past).
    fn sleep_until(&self, t: Duration);
}

/// Real time: [`Instant`] since creation.
#[derive(Clone, Copy, Debug)]
pub struct MonotonicClock {
    epoch: Instant,
}

impl MonotonicClock {
    /// A clock whose epoch is now.
    #[must_use]
    pub fn new() -> Self {
        MonotonicClock {
            epoch: Instant::now(),
        }
    }
}

impl Default for MonotonicClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for MonotonicClock {
    fn now(&self) -> Duration {
        self.epoch.elapsed()
    }

    fn sleep_until(&self, t: Duration) {
        let now = self.now();
        if t > now {
            std::thread::sleep(t - now);
        }
    }
}

/// Real time for the 1 kHz loop (Linux): `CLOCK_MONOTONIC` read with
/// `clock_gettime`, and [`sleep_until`](Clock::sleep_until) as
/// `clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)`.
///
/// [`MonotonicClock`] sleeps for a *relative* interval computed from a
/// reading taken just before: if the thread is preempted between the
/// reading and the sleep, the wake-up is late by the preemption and the
/// error accumulates over a run. An absolute deadline has neither
/// problem, which is why a periodic loop uses this clock. Interrupted
/// sleeps (`EINTR`) resume towards the same deadline.
#[cfg(target_os = "linux")]
#[derive(Clone, Copy, Debug)]
pub struct RtClock {
    /// `CLOCK_MONOTONIC` at creation.
    epoch: Duration,
}

#[cfg(target_os = "linux")]
impl RtClock {
    /// A clock whose epoch is now.
    #[must_use]
    pub fn new() -> Self {
        RtClock {
            epoch: Self::raw_now(),
        }
    }

    /// `CLOCK_MONOTONIC` since boot.
    fn raw_now() -> Duration {
        use nix::time::{clock_gettime, ClockId};
        // CLOCK_MONOTONIC always exists on Linux; the call cannot fail with
        // a valid clock id and a valid pointer (nix provides both).
        clock_gettime(ClockId::CLOCK_MONOTONIC)
            .map(Duration::from)
            .unwrap_or_default()
    }
}

#[cfg(target_os = "linux")]
impl Default for RtClock {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(target_os = "linux")]
impl Clock for RtClock {
    fn now(&self) -> Duration {
        Self::raw_now().saturating_sub(self.epoch)
    }

    fn sleep_until(&self, t: Duration) {
        use nix::errno::Errno;
        use nix::sys::time::TimeSpec;
        use nix::time::{clock_nanosleep, ClockId, ClockNanosleepFlags};
        let deadline = TimeSpec::from(self.epoch.saturating_add(t));
        loop {
            match clock_nanosleep(
                ClockId::CLOCK_MONOTONIC,
                ClockNanosleepFlags::TIMER_ABSTIME,
                &deadline,
            ) {
                Err(Errno::EINTR) => continue,
                // Ok, or an error that cannot occur with these arguments
                // (EINVAL for an out-of-range time, ENOTSUP for the clock):
                // never spin on it.
                _ => return,
            }
        }
    }
}

/// Simulated time, shared by every clone, advanced explicitly (nanosecond
/// resolution, 584 years of range).
#[derive(Clone, Debug, Default)]
pub struct SimClock {
    nanos: Arc<AtomicU64>,
}

fn to_nanos(d: Duration) -> u64 {
    u64::try_from(d.as_nanos()).unwrap_or(u64::MAX)
}

impl SimClock {
    /// A clock at time zero.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Move time forward by `dt`.
    pub fn advance(&self, dt: Duration) {
        let dt = to_nanos(dt);
        // fetch_update never fails with a closure that always returns Some.
        let _ = self
            .nanos
            .fetch_update(Ordering::SeqCst, Ordering::SeqCst, |n| {
                Some(n.saturating_add(dt))
            });
    }

    /// Move time forward to `t`; a `t` in the past leaves the clock as is
    /// (time never runs backwards).
    pub fn advance_to(&self, t: Duration) {
        self.nanos.fetch_max(to_nanos(t), Ordering::SeqCst);
    }
}

impl Clock for SimClock {
    fn now(&self) -> Duration {
        Duration::from_nanos(self.nanos.load(Ordering::SeqCst))
    }

    /// Jumps to `t`: in simulated time nothing else can happen while
    /// "sleeping".
    fn sleep_until(&self, t: Duration) {
        self.advance_to(t);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sim_clock_never_runs_backwards() {
        let c = SimClock::new();
        c.advance_to(Duration::from_micros(10));
        c.advance_to(Duration::from_micros(3));
        assert_eq!(c.now(), Duration::from_micros(10));
        c.advance(Duration::from_nanos(1));
        assert_eq!(c.now(), Duration::from_nanos(10_001));
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn rt_clock_sleeps_to_an_absolute_deadline() {
        let c = RtClock::new();
        let a = c.now();
        c.sleep_until(a + Duration::from_millis(1));
        assert!(c.now() >= a + Duration::from_millis(1));
        // A deadline in the past returns at once (no error, no spin).
        c.sleep_until(Duration::ZERO);
    }

    #[test]
    fn monotonic_clock_moves() {
        let c = MonotonicClock::new();
        let a = c.now();
        c.sleep_until(a + Duration::from_millis(1));
        assert!(c.now() >= a + Duration::from_millis(1));
    }
}
