//! The supervisor's checks one by one, on hand-made observations: what
//! trips, what is tolerated, after how many periods, what is latched and
//! what clears it.

use std::time::Duration;

use sbw_can::bus::BusError;
use sbw_can::codec::sensowheel::ErrorFlags;
use sbw_can::codec::torque_sensor::TorqueSample;
use sbw_can::driver::{DriveFault, DriveStatus, Feedback, PowerState};
use sbw_can::e2e::E2eStatus;
use sbw_can::supervisor::{
    Observation, SafeState, SensorCycle, Supervisor, SupervisorConfig, TripReason,
};
use sbw_can::DecodeError;
use sbw_core::control::Signal;

const MS: Duration = Duration::from_millis(1);

/// A healthy source of observations: fresh feedback, a fresh sensor sample
/// and a recent status every period. The motor turns at 1 rad/s and `M_tb`
/// follows its angle as a steering feel's spring does ([`m_tb_at`]): a
/// constant `M_tb` while the motor turns is what the frozen-sensor check
/// looks for.
struct Feed {
    k: u32,
    fresh: Option<Feedback>,
}

impl Feed {
    fn new() -> Self {
        Feed { k: 0, fresh: None }
    }

    fn obs(&mut self) -> Observation {
        self.k += 1;
        let now = MS * self.k;
        let theta = 0.001 * f64::from(self.k);
        let mut o = Observation::at(now);
        o.feedback = Some(Feedback {
            theta_mot: theta,
            omega_mot: 1.0,
            m_mot: Some(0.5),
            at: now,
            seq: self.k,
        });
        self.fresh = o.feedback;
        o.status = Some((
            DriveStatus {
                state: PowerState::On,
                fault: None,
                updated_at: Some(now),
            },
            Duration::from_millis(35),
        ));
        o.sensor = Some(SensorCycle {
            status: E2eStatus::Ok,
            sample: Some(Ok(TorqueSample::new(m_tb_at(theta)))),
        });
        o
    }

    /// Feedback unchanged since the last fresh one.
    fn stale_feedback(&mut self) -> Observation {
        let fresh = self.fresh;
        let mut o = self.obs();
        o.feedback = fresh;
        self.fresh = fresh;
        o
    }
}

/// The feed's `M_tb` at motor angle `theta`: 1.5 Nm plus 12 Nm/rad.
fn m_tb_at(theta: f64) -> f64 {
    1.5 + 12.0 * theta
}

fn sup() -> Supervisor {
    Supervisor::new(SupervisorConfig::default()).unwrap()
}

/// Periods until `f` trips (1 = the first observation), and the reason.
fn trips_after(
    s: &mut Supervisor,
    mut f: impl FnMut(&mut Feed) -> Observation,
) -> (u32, TripReason) {
    let mut feed = Feed::new();
    // Two healthy periods first.
    for _ in 0..2 {
        assert_eq!(s.observe(&feed.obs()), None);
    }
    for n in 1..=1000 {
        if let Some(fault) = s.observe(&f(&mut feed)) {
            return (n, fault.reason);
        }
    }
    panic!("never tripped");
}

#[test]
fn healthy_periods_run_and_the_measurement_is_passed_on() {
    let mut s = sup();
    let mut feed = Feed::new();
    for _ in 0..100 {
        assert_eq!(s.observe(&feed.obs()), None);
        assert_eq!(s.limit(2.0).m_mot, 2.0);
    }
    assert_eq!(s.measurement(), Some((0.1, m_tb_at(0.1))));
    assert_eq!(s.state(), SafeState::Running);
}

#[test]
fn feedback_timeout_after_the_configured_periods_holding_the_last_value() {
    for cycles in [1, 3, 5] {
        let mut s = Supervisor::new(SupervisorConfig {
            feedback_timeout_cycles: cycles,
            ..SupervisorConfig::default()
        })
        .unwrap();
        let mut feed = Feed::new();
        s.observe(&feed.obs());
        let held = s.measurement().unwrap().0;
        for k in 1..=cycles {
            let f = s.observe(&feed.stale_feedback());
            if k < cycles {
                assert_eq!(f, None);
                assert_eq!(s.measurement().unwrap().0, held, "held over a stale period");
            } else {
                assert_eq!(f.unwrap().reason, TripReason::FeedbackTimeout { cycles });
            }
        }
    }
}

#[test]
fn status_timeout_and_drive_faults() {
    let mut s = sup();
    let (n, r) = trips_after(&mut s, |f| {
        let mut o = f.obs();
        let (st, to) = o.status.unwrap();
        o.status = Some((
            DriveStatus {
                updated_at: Some(Duration::ZERO),
                ..st
            },
            to,
        ));
        o
    });
    // Status last at t = 0, timeout 35 ms, observations from t = 3 ms on:
    // the first period beyond 35 ms is t = 36 ms, the 34th.
    assert_eq!((n, r), (34, TripReason::StatusTimeout));

    let mut s = sup();
    let fault = DriveFault::SensoErrors(ErrorFlags::OVERCURRENT);
    let (n, r) = trips_after(&mut s, |f| {
        let mut o = f.obs();
        let (st, to) = o.status.unwrap();
        o.status = Some((
            DriveStatus {
                state: PowerState::Error,
                fault: Some(fault),
                ..st
            },
            to,
        ));
        o
    });
    assert_eq!((n, r), (1, TripReason::Drive(fault)));
    assert_eq!(
        r.to_string(),
        "drive fault: SENSO-Wheel error bits 0x0001 (overcurrent)"
    );
}

#[test]
fn only_fatal_bus_errors_trip() {
    let mut s = sup();
    let mut feed = Feed::new();
    for e in [
        BusError::ErrorPassive,
        BusError::ErrorWarning,
        BusError::Overrun,
    ] {
        let mut o = feed.obs();
        o.bus_error = Some(e);
        assert_eq!(s.observe(&o), None, "{e}");
    }
    let mut o = feed.obs();
    o.bus_error = Some(BusError::BusOff);
    assert_eq!(
        s.observe(&o).unwrap().reason,
        TripReason::Bus(BusError::BusOff)
    );
}

#[test]
fn e2e_errors_trip_at_the_limit_and_stale_sensor_periods_at_the_timeout() {
    let error = |f: &mut Feed| {
        let mut o = f.obs();
        o.sensor = Some(SensorCycle {
            status: E2eStatus::Error,
            sample: None,
        });
        o
    };
    let (n, r) = trips_after(&mut sup(), error);
    assert_eq!(n, 1);
    assert_eq!(
        r,
        TripReason::TorqueSensor {
            status: E2eStatus::Error,
            cycles: 1
        }
    );
    let mut two = Supervisor::new(SupervisorConfig {
        e2e_error_limit: 2,
        ..SupervisorConfig::default()
    })
    .unwrap();
    assert_eq!(trips_after(&mut two, error).0, 2);

    for status in [
        E2eStatus::NoData,
        E2eStatus::Repeated,
        E2eStatus::WrongSequence,
    ] {
        let (n, r) = trips_after(&mut sup(), |f| {
            let mut o = f.obs();
            o.sensor = Some(SensorCycle {
                status,
                sample: None,
            });
            o
        });
        assert_eq!((n, r), (3, TripReason::TorqueSensor { status, cycles: 3 }));
    }
}

#[test]
fn one_lost_sensor_frame_costs_two_stale_periods_and_is_tolerated() {
    let mut s = sup();
    let mut feed = Feed::new();
    s.observe(&feed.obs());
    let held = m_tb_at(0.001);
    let seq = [
        SensorCycle::NONE, // the lost frame
        SensorCycle {
            status: E2eStatus::WrongSequence, // the next one, counter + 2
            sample: None,
        },
    ];
    for c in seq {
        let mut o = feed.obs();
        o.sensor = Some(c);
        assert_eq!(s.observe(&o), None);
        assert_eq!(s.measurement().unwrap().1, held, "held");
    }
    assert_eq!(s.observe(&feed.obs()), None);
}

#[test]
fn plausibility_checks() {
    type Edit = fn(&mut Observation);
    let cases: [(Edit, TripReason); 7] = [
        (
            |o| o.feedback.as_mut().unwrap().theta_mot = f64::NAN,
            TripReason::NonFinite(Signal::ThetaMot),
        ),
        (
            |o| o.feedback.as_mut().unwrap().omega_mot = f64::INFINITY,
            TripReason::NonFinite(Signal::OmegaMot),
        ),
        (
            |o| o.feedback.as_mut().unwrap().theta_mot += 0.2,
            TripReason::AngleJump,
        ),
        (
            |o| o.sensor.as_mut().unwrap().sample = Some(Ok(TorqueSample::new(-20.5))),
            TripReason::OutOfRange(Signal::MTb),
        ),
        (
            |o| {
                o.sensor.as_mut().unwrap().sample = Some(Ok(TorqueSample {
                    saturated: true,
                    ..TorqueSample::new(3.0)
                }))
            },
            TripReason::SensorDiagnosis,
        ),
        (
            |o| {
                o.sensor.as_mut().unwrap().sample =
                    Some(Err(DecodeError::OutOfRange { field: "M_tb" }))
            },
            TripReason::SensorDiagnosis,
        ),
        (
            |o| {
                o.controller_fault = Some(sbw_core::control::Fault {
                    signal: sbw_core::control::Signal::MTb,
                    reason: sbw_core::control::FaultReason::OutOfRange,
                })
            },
            TripReason::Controller(sbw_core::control::Fault {
                signal: sbw_core::control::Signal::MTb,
                reason: sbw_core::control::FaultReason::OutOfRange,
            }),
        ),
    ];
    for (edit, want) in cases {
        let (n, r) = trips_after(&mut sup(), |f| {
            let mut o = f.obs();
            edit(&mut o);
            o
        });
        assert_eq!((n, r), (1, want), "{want}");
    }
}

/// Periods until the supervisor trips on `feed` edited by `edit`, with the
/// command `u(k)` sent each period (`None`: not within 1000 periods).
fn trips_with_commands(
    s: &mut Supervisor,
    edit: impl Fn(u32, &mut Observation),
    u: impl Fn(u32) -> f64,
) -> Option<(u32, TripReason)> {
    let mut feed = Feed::new();
    for k in 1..=1000 {
        let mut o = feed.obs();
        edit(k, &mut o);
        if let Some(f) = s.observe(&o) {
            return Some((k, f.reason));
        }
        s.limit(u(k));
    }
    None
}

#[test]
fn frozen_m_tb_while_the_motor_turns_and_the_command_moves() {
    let stuck = |_: u32, o: &mut Observation| {
        o.sensor.as_mut().unwrap().sample = Some(Ok(TorqueSample::new(2.0)));
    };
    // Stuck at 2.0 Nm (valid frames), the motor turning at 1 rad/s, the
    // command rising 0.05 Nm per period against the driver: tripped once
    // the motor is 0.05 rad from where the value first came (the command
    // has spanned 1 Nm after 20 periods).
    let theta = |k: u32| 0.001 * f64::from(k);
    let want = (1..).find(|&k| theta(k) - theta(1) >= 0.05).unwrap();
    let r = trips_with_commands(&mut sup(), stuck, |k| 0.05 * f64::from(k));
    assert_eq!(r, Some((want, TripReason::Frozen(Signal::MTb))));
    assert!(
        (50..=52).contains(&want),
        "{want}: 50 mrad at 1 mrad per period"
    );
    // The command spanning 1 Nm only later (the supervisor sees the one
    // sent the period before): it trips then.
    let u = |k: u32| 0.01 * f64::from(k);
    let want = (2..).find(|&k| u(k - 1) - u(0) >= 1.0).unwrap();
    let r = trips_with_commands(&mut sup(), stuck, u);
    assert_eq!(r, Some((want, TripReason::Frozen(Signal::MTb))));
    assert_eq!(want, 101);

    // A driver turning the wheel against a saturated motor: M_tb constant
    // over any travel, the command too (saturated before the run began).
    // Never.
    let later = |k: u32, o: &mut Observation| {
        if k > 1 {
            stuck(k, o);
        }
    };
    assert_eq!(trips_with_commands(&mut sup(), later, |_| 7.5), None);
    // Frozen while the motor stands still (a driver holding the wheel),
    // whatever the command does: never.
    let still = |k: u32, o: &mut Observation| {
        stuck(k, o);
        o.feedback.as_mut().unwrap().theta_mot = 0.3;
    };
    assert_eq!(
        trips_with_commands(&mut sup(), still, |k| f64::from(k % 7)),
        None
    );
    // One different sample restarts the run: 40 periods frozen, one other
    // value, 40 periods frozen again.
    let blip = |k: u32, o: &mut Observation| {
        let m = if k > 80 || k == 41 { 2.001 } else { 2.0 };
        o.sensor.as_mut().unwrap().sample = Some(Ok(TorqueSample::new(m)));
    };
    let r = trips_with_commands(&mut sup(), blip, |k| 0.05 * f64::from(k));
    let want = (81..).find(|&k| theta(k) - theta(81) >= 0.05).unwrap();
    assert_eq!(r.map(|r| r.0), Some(want), "the third run, 50 periods on");
    // Switched off.
    let mut off = Supervisor::new(SupervisorConfig {
        frozen_m_tb: None,
        ..SupervisorConfig::default()
    })
    .unwrap();
    assert_eq!(
        trips_with_commands(&mut off, stuck, |k| 0.05 * f64::from(k)),
        None
    );
}

#[test]
fn first_reason_is_latched_until_reset() {
    let mut s = sup();
    let mut feed = Feed::new();
    s.observe(&feed.obs());
    s.limit(-3.0);
    let mut o = feed.obs();
    o.bus_error = Some(BusError::BusOff);
    let first = s.observe(&o).unwrap();
    assert_eq!(first.tick, 1);
    assert_eq!(first.at, MS * 2);
    // A later, different problem does not replace it; healthy periods do
    // not clear it.
    let mut o = feed.obs();
    o.feedback.as_mut().unwrap().theta_mot = f64::NAN;
    assert_eq!(s.observe(&o), Some(first));
    for _ in 0..100 {
        assert_eq!(s.observe(&feed.obs()), Some(first));
        s.limit(5.0);
    }
    assert_eq!(s.state(), SafeState::Disabled);
    assert!(!s.limit(5.0).send);
    s.reset();
    assert_eq!((s.fault(), s.state()), (None, SafeState::Running));
    assert_eq!(s.observe(&feed.obs()), None);
    assert_eq!(s.limit(1.0).m_mot, 1.0);
}

#[test]
fn the_ramp_follows_the_slope_from_a_negative_command_and_never_passes_nan() {
    let mut s = Supervisor::new(SupervisorConfig {
        ramp_slope: 50.0,
        ..SupervisorConfig::default()
    })
    .unwrap();
    s.limit(-1.0);
    // A non-finite controller output trips and is never sent.
    let o = s.limit(f64::NAN);
    assert_eq!(
        s.fault().unwrap().reason,
        TripReason::NonFinite(Signal::Command)
    );
    assert_eq!(o.m_mot, -0.95);
    let mut prev = o.m_mot;
    let mut n = 1;
    loop {
        let o = s.limit(7.0);
        assert!(o.m_mot.is_finite());
        assert!((o.m_mot - prev).abs() <= 0.05 + 1e-12);
        assert!(o.m_mot <= 0.0, "no overshoot through zero");
        prev = o.m_mot;
        n += 1;
        if o.disable {
            break;
        }
    }
    assert_eq!(n, 20, "1 Nm at 50 Nm/s = 20 periods");
    assert_eq!(prev, 0.0);
}

/// `feedback_frame` judges each frame of a period against the last
/// period's good sample: an implausible frame trips even when a plausible
/// one follows it in the period (the observation carries only the latest).
#[test]
fn an_implausible_frame_within_a_period_trips() {
    let mut s = sup();
    let mut feed = Feed::new();
    for _ in 0..10 {
        assert_eq!(s.observe(&feed.obs()), None);
    }
    let o = feed.obs();
    let good = o.feedback.unwrap();
    let stale = Feedback {
        theta_mot: good.theta_mot + 12.6,
        seq: good.seq.wrapping_sub(1),
        ..good
    };
    assert_eq!(
        s.feedback_frame(&stale).unwrap().reason,
        TripReason::AngleJump
    );
    assert_eq!(
        s.feedback_frame(&good).unwrap().reason,
        TripReason::AngleJump,
        "latched"
    );
    assert_eq!(s.observe(&o).unwrap().reason, TripReason::AngleJump);
}

/// A backlog read at once after a 20 ms stall: 20 frames with one read
/// time, 10 mrad apart (10 rad/s). Each is plausible against the last
/// period's sample 20 ms before (1 rad allowed at the default 50 rad/s);
/// none trips, although consecutive frames differ by 10 times the
/// tolerance with no time between their stamps.
#[test]
fn a_backlog_read_at_once_does_not_trip() {
    let mut s = sup();
    let mut feed = Feed::new();
    for _ in 0..10 {
        assert_eq!(s.observe(&feed.obs()), None);
    }
    let mut last = None;
    for _ in 0..20 {
        last = Some(feed.obs());
    }
    let o = last.unwrap();
    let now = o.now;
    let at = o.feedback.unwrap();
    for k in 0..20u32 {
        let fb = Feedback {
            theta_mot: at.theta_mot - 0.01 * f64::from(19 - k),
            seq: at.seq - (19 - k),
            at: now,
            ..at
        };
        assert_eq!(s.feedback_frame(&fb), None, "frame {k}");
    }
    assert_eq!(s.observe(&o), None);
}
