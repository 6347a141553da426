//! The periodic loop in simulated time (exact counts, no timing
//! assertions), its allocation-free claim, and one short real run on the
//! monotonic clock whose jitter figures are printed, not asserted.
//!
//! The counting allocator counts per thread, so the other tests of this
//! binary running in parallel do not disturb the measurement.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::ops::ControlFlow;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use sbw_can::clock::{Clock, RtClock, SimClock};
use sbw_can::log::thread::{Logger, LoggerConfig};
use sbw_can::log::Channel;
use sbw_can::runtime::{RtOutcome, RtRequest, Runtime, RuntimeConfig, StopReason};
use sbw_can::CanFrame;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn bump() {
    // `try_with`: the slot may be gone while a thread is being torn down.
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

// SAFETY: forwards every call unchanged to the system allocator, which
// upholds the `GlobalAlloc` contract; the const-initialised thread-local
// counter needs no allocation itself and has no effect on memory.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        bump();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        bump();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

const MS: Duration = Duration::from_millis(1);

fn sim(n: u64) -> (SimClock, Runtime<SimClock>) {
    let clock = SimClock::new();
    let rt = Runtime::new(RuntimeConfig::new(MS).with_deadlines(n), clock.clone()).unwrap();
    (clock, rt)
}

#[test]
fn on_time_ticks_hit_every_deadline_exactly() {
    let (clock, mut rt) = sim(1000);
    clock.advance(Duration::from_micros(250)); // the start need not be aligned
    let mut seen = Vec::new();
    let s = rt.run(|t| {
        seen.push((t.index, t.count, t.skipped, t.deadline));
        clock.advance(Duration::from_micros(300)); // well within the period
        ControlFlow::Continue(())
    });
    assert_eq!(s.ticks, 1000);
    assert_eq!((s.missed, s.overruns), (0, 0));
    assert_eq!(s.stop, StopReason::Completed);
    for (k, &(index, count, skipped, deadline)) in seen.iter().enumerate() {
        assert_eq!((index, count, skipped), (k as u64, k as u64, 0));
        assert_eq!(deadline, Duration::from_micros(250) + MS * k as u32);
    }
    // The last tick ends 300 µs after the last deadline, 999 ms in.
    assert_eq!(s.elapsed, Duration::from_micros(999_300));
    assert_eq!(s.lateness.max, Duration::ZERO);
    assert_eq!(s.execution.p50, Duration::from_micros(300));
    assert_eq!(s.execution.max, Duration::from_micros(300));
}

#[test]
fn an_overrun_skips_to_the_next_future_deadline_without_catch_up() {
    let (clock, mut rt) = sim(100);
    let mut indices = Vec::new();
    let mut skips = Vec::new();
    let s = rt.run(|t| {
        indices.push(t.index);
        skips.push(t.skipped);
        match t.index {
            10 => clock.advance(Duration::from_micros(2_500)), // ends at 12.5 ms
            20 => clock.advance(MS),                           // ends exactly at 21 ms: on time
            30 => clock.advance(MS + Duration::from_nanos(1)), // ends just past 31 ms
            _ => {}
        }
        ControlFlow::Continue(())
    });
    // 11 and 12 passed during tick 10; 31 passed during tick 30.
    assert_eq!(s.missed, 3);
    assert_eq!(s.overruns, 2);
    assert_eq!(s.max_consecutive_missed, 2);
    assert_eq!(s.ticks + s.missed, 100);
    assert!(!indices.contains(&11) && !indices.contains(&12) && !indices.contains(&31));
    assert!(indices.contains(&13) && indices.contains(&21) && indices.contains(&32));
    let at = |i: u64| skips[indices.iter().position(|&k| k == i).unwrap()];
    assert_eq!((at(13), at(21), at(32), at(33)), (2, 0, 1, 0));
    // Strictly increasing: never a burst of two ticks for one deadline.
    assert!(indices.windows(2).all(|w| w[1] > w[0]));
}

#[test]
fn an_overrun_past_the_last_deadline_is_not_counted_as_missed() {
    let (clock, mut rt) = sim(10);
    let s = rt.run(|t| {
        if t.index == 8 {
            clock.advance(MS * 5);
        }
        ControlFlow::Continue(())
    });
    // Deadline 9 was missed; 10.. are beyond the run.
    assert_eq!((s.ticks, s.missed, s.overruns), (9, 1, 1));
}

/// Wakes `pattern[k % len]` after each deadline: a deterministic
/// stand-in for scheduler latency.
struct LateClock {
    inner: SimClock,
    pattern: Vec<Duration>,
    k: Mutex<usize>,
}

impl Clock for LateClock {
    fn now(&self) -> Duration {
        self.inner.now()
    }
    fn sleep_until(&self, t: Duration) {
        let mut k = self.k.lock().unwrap();
        self.inner
            .advance_to(t + self.pattern[*k % self.pattern.len()]);
        *k += 1;
    }
}

#[test]
fn the_jitter_histogram_reports_the_latency_pattern() {
    // 1000 wake-ups: 989 at 2 µs, 10 at 40 µs, one at 300 µs.
    let mut pattern = vec![Duration::from_micros(2); 1000];
    for k in 0..10 {
        pattern[100 * k + 50] = Duration::from_micros(40);
    }
    pattern[777] = Duration::from_micros(300);
    let clock = Arc::new(LateClock {
        inner: SimClock::new(),
        pattern,
        k: Mutex::new(0),
    });
    struct Shared(Arc<LateClock>);
    impl Clock for Shared {
        fn now(&self) -> Duration {
            self.0.now()
        }
        fn sleep_until(&self, t: Duration) {
            self.0.sleep_until(t);
        }
    }
    let mut rt = Runtime::new(
        RuntimeConfig::new(MS).with_deadlines(1000),
        Shared(Arc::clone(&clock)),
    )
    .unwrap();
    let s = rt.run(|_| ControlFlow::Continue(()));
    assert_eq!(s.ticks, 1000);
    assert_eq!(s.missed, 0);
    assert_eq!(s.lateness.count, 1000);
    assert_eq!(s.lateness.p50, Duration::from_micros(3)); // upper edge of [2, 3) µs
    assert_eq!(s.lateness.p99, Duration::from_micros(41)); // rank 990: the 40 µs bucket
    assert_eq!(s.lateness.p999, Duration::from_micros(41));
    assert_eq!(s.lateness.max, Duration::from_micros(300));
    let buckets: Vec<_> = rt.lateness_histogram().nonempty_buckets().collect();
    assert_eq!(
        buckets,
        vec![
            (Duration::from_micros(2), 989),
            (Duration::from_micros(40), 10),
            (Duration::from_micros(300), 1)
        ]
    );
}

#[test]
fn the_tick_and_the_stop_handle_end_a_run() {
    let (_clock, mut rt) = sim(u64::MAX);
    let s = rt.run(|t| {
        if t.index == 41 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    });
    assert_eq!((s.ticks, s.stop), (42, StopReason::Closure));

    let clock = SimClock::new();
    let mut rt = Runtime::new(RuntimeConfig::new(MS), clock).unwrap();
    let stop = rt.stop_handle();
    let s = rt.run(|t| {
        if t.index == 9 {
            stop.stop();
        }
        ControlFlow::Continue(())
    });
    assert_eq!((s.ticks, s.stop), (10, StopReason::Stopped));
    // A second run starts afresh.
    let s = rt.run(|t| {
        if t.count == 4 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    });
    assert_eq!(s.ticks, 5);
    assert_eq!(s.lateness.count, 5);
}

#[test]
fn invalid_configurations_are_refused_up_front() {
    let c = SimClock::new();
    assert!(Runtime::new(RuntimeConfig::new(Duration::ZERO), c.clone()).is_err());
    let bad_prio = RuntimeConfig::default().with_realtime(RtRequest {
        fifo_priority: Some(100),
        ..RtRequest::NONE
    });
    let e = Runtime::new(bad_prio, c.clone()).err().unwrap();
    assert_eq!(e.to_string(), "SCHED_FIFO priority 100 outside 1..=99");
    assert!(Runtime::new(RuntimeConfig::default().with_histogram(MS, 0), c).is_err());
    assert_eq!(
        RuntimeConfig::new(MS)
            .with_duration(Duration::from_micros(10_500))
            .deadlines,
        Some(11)
    );
}

#[test]
fn the_loop_allocates_nothing() {
    const SIGNALS: [Channel; 1] = [Channel::new("/measurement", &["theta_mot", "m_tb"])];
    // A logger without output files still runs its thread and ring: the
    // loop pushes a frame pair and a signal per tick, as `sbw run` will.
    let (mut log, logger) = Logger::spawn(LoggerConfig::new(&SIGNALS).capacity(1 << 18)).unwrap();
    let (clock, mut rt) = sim(100_000);
    let frame = CanFrame::standard(0x201, &[1, 2, 3, 4, 5, 6, 7, 8]).unwrap();
    // The counter sees this thread's allocations (the test could fail).
    let probe = allocations();
    std::hint::black_box(vec![0u8; 16]);
    assert!(allocations() > probe);
    let before = allocations();
    let s = rt.run(|t| {
        log.tx(t.deadline, &frame);
        log.rx(t.deadline, &frame);
        log.signal(t.deadline, 0, &[t.t(), -t.t()]);
        if t.index % 10_000 == 5 {
            clock.advance(MS * 3); // exercise the overrun path too
        }
        ControlFlow::Continue(())
    });
    let n = allocations() - before;
    assert_eq!(
        n, 0,
        "Runtime::run allocated {n} times over {} ticks",
        s.ticks
    );
    assert_eq!(s.missed, 20);
    assert_eq!(log.rejected(), 0);
    let stats = logger.finish().unwrap();
    // Every record is either written or counted as dropped.
    assert_eq!(
        stats.rx_frames + stats.tx_frames + stats.signals + stats.dropped,
        3 * s.ticks
    );
}

#[test]
fn real_time_run_on_the_monotonic_clock() {
    // ~200 ms at 1 kHz for real. Counts are checked, times are printed:
    // this VM is shared and noisy, so no timing is asserted.
    let config = RuntimeConfig::new(MS)
        .with_deadlines(200)
        .with_realtime(RtRequest {
            cpu: Some(0),
            ..RtRequest::best_effort()
        });
    let mut rt = Runtime::new(config, RtClock::new()).unwrap();
    let mut work = 0u64;
    let s = rt.run(|t| {
        work = work.wrapping_add(t.index);
        ControlFlow::Continue(())
    });
    println!("{s}");
    assert!(s.ticks >= 1);
    assert_eq!(s.ticks + s.missed, 200);
    assert_eq!(s.stop, StopReason::Completed);
    // ≥ 199 ms by construction (the last deadline is 199 ms after the first).
    assert!(s.elapsed >= Duration::from_millis(199));
    // Every request ends granted or as a reported shortfall, never silently.
    for o in [s.realtime.fifo, s.realtime.lock_memory, s.realtime.affinity] {
        assert_ne!(o, RtOutcome::NotRequested);
    }
    assert_eq!(
        s.warnings().len(),
        [s.realtime.fifo, s.realtime.lock_memory, s.realtime.affinity]
            .iter()
            .filter(|o| o.is_shortfall())
            .count()
    );
}

/// The 10 s figure for the notes: `cargo test -p sbw-can --test runtime
/// -- --ignored --nocapture ten_second`. Prints the summary and the
/// non-empty histogram buckets; asserts only the counts.
#[test]
#[ignore = "takes 10 s of wall time; run by hand for the jitter figures"]
fn ten_second_real_run() {
    // SBW_RT=none: the same run without real-time requests, for comparison.
    let rt_request = match std::env::var("SBW_RT").as_deref() {
        Ok("none") => RtRequest::NONE,
        _ => RtRequest {
            cpu: Some(1),
            ..RtRequest::best_effort()
        },
    };
    let config = RuntimeConfig::new(MS)
        .with_duration(Duration::from_secs(10))
        .with_realtime(rt_request);
    let mut rt = Runtime::new(config, RtClock::new()).unwrap();
    let s = rt.run(|_| ControlFlow::Continue(()));
    println!("{s}");
    let h = rt.lateness_histogram();
    let mut coarse = std::collections::BTreeMap::<u64, u64>::new();
    for (lo, n) in h.nonempty_buckets() {
        // 10 µs bins below 100 µs, 100 µs bins above.
        let us = lo.as_micros() as u64;
        let bin = if us < 100 {
            us / 10 * 10
        } else {
            us / 100 * 100
        };
        *coarse.entry(bin).or_default() += n;
    }
    println!("lateness histogram (bin start µs: count):");
    for (bin, n) in coarse {
        println!("  {bin:>6}: {n}");
    }
    println!(
        "  beyond {:?}: {}",
        h.bucket_width() * h.buckets() as u32,
        h.overflow()
    );
    assert_eq!(s.ticks + s.missed, 10_000);
}
