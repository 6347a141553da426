//! The faults: how each is injected and taken away again, and what the
//! loop must do about it at each moment.

use std::time::Duration;

use sbw_can::bus::{BusError, Faults, Filter, NodeIndex, VirtualBus};
use sbw_can::codec::odrive::{cmd, AxisError};
use sbw_can::codec::sensowheel::{ErrorFlags, STATUS_ID};
use sbw_can::driver::{DriveFault, DriveKind};
use sbw_can::e2e::E2eStatus;
use sbw_can::hil::VirtualODrive;
use sbw_can::supervisor::TripReason;
use sbw_core::control::{FaultReason, Signal};

use crate::bench::{node, Bench};
use crate::moment::Moment;

/// What a row must do.
#[derive(Clone, Copy)]
pub enum Expect {
    /// Keeps running without a fault; the applied torque's peak, and its
    /// largest change from one period to the next, no more than the
    /// fault-free run's plus the moment's margin
    /// ([`Moment::peak_margin`]).
    Tolerated,
    /// Latches a reason matching the predicate within `bound_ms`, reaches
    /// the safe state within the ramp's time with a peak torque no more
    /// than the fault-free run's in the same window plus the moment's
    /// margin, stays latched until reset.
    Trips {
        reason: fn(&TripReason) -> bool,
        bound_ms: u64,
    },
    /// Either tolerated (as [`Expect::Tolerated`]) or a limit cycle the
    /// controller's monitor latches: the reason matching the predicate
    /// within `bound_ms` of the cycle's onset (the first period whose step
    /// exceeds the fault-free run's largest step plus the margin), then
    /// the safe state within the ramp's time. The peak may reach `M_max`
    /// before the detection (that is what a limit cycle is).
    ToleratedOrDetected {
        reason: fn(&TripReason) -> bool,
        bound_ms: u64,
    },
    /// Nothing in the supervisor looks at this: the applied torque stays
    /// within the controller's and the drive's limit `M_max`, and a fault
    /// that latches as a consequence still reaches the safe state within
    /// the ramp's time and stays latched.
    Unsupervised,
}

type Action = Box<dyn Fn(&mut Bench)>;

pub struct Fault {
    pub name: String,
    /// Only on this drive (`None`: both).
    pub drive: Option<DriveKind>,
    /// What happens, in words (the table's "expected").
    pub expected: &'static str,
    pub expect: Box<dyn Fn(Moment) -> Expect>,
    pub inject: Action,
    /// Takes the cause away (for the latching check).
    pub restore: Action,
    /// The host stops commanding instead of running on: the drive's own
    /// watchdog is what reacts (`inject`/`restore` unused).
    pub host_stops: bool,
    /// How late the fault makes the host's commands arrive (the ramp to
    /// zero arrives that much later too) \[ms\].
    pub command_delay_ms: u64,
}

impl Fault {
    fn new(name: impl Into<String>, expected: &'static str, expect: Expect) -> Fault {
        Fault {
            name: name.into(),
            drive: None,
            expected,
            expect: Box::new(move |_| expect),
            inject: Box::new(|_| {}),
            restore: Box::new(|_| {}),
            host_stops: false,
            command_delay_ms: 0,
        }
    }

    fn only(mut self, d: DriveKind) -> Fault {
        self.drive = Some(d);
        self
    }

    fn per_moment(mut self, f: impl Fn(Moment) -> Expect + 'static) -> Fault {
        self.expect = Box::new(f);
        self
    }

    fn inject(mut self, f: impl Fn(&mut Bench) + 'static) -> Fault {
        self.inject = Box::new(f);
        self
    }

    fn restore(mut self, f: impl Fn(&mut Bench) + 'static) -> Fault {
        self.restore = Box::new(f);
        self
    }

    fn late(mut self, ms: u64) -> Fault {
        self.command_delay_ms = ms;
        self
    }

    pub fn applies_to(&self, d: DriveKind) -> bool {
        self.drive.is_none_or(|x| x == d)
    }
}

/// The drive's (`Drive`), the sensor's or the host's transmissions.
#[derive(Clone, Copy)]
enum Sender {
    Drive,
    Sensor,
    Host,
}

fn node_of(b: &mut Bench, s: Sender) -> (VirtualBus, NodeIndex) {
    let bus = b.virtual_bus();
    let i = match s {
        Sender::Drive => b.hil().drive_index(),
        Sender::Sensor => b.sensor_index(),
        Sender::Host => b.hil().host_index(),
    };
    (bus, i)
}

fn set_faults(b: &mut Bench, s: Sender, f: Faults) {
    let (bus, i) = node_of(b, s);
    bus.set_faults(i, f);
}

/// Aim the drive node's faults at its feedback frames only; returns the
/// bus and the node to inject on.
fn feedback_only(b: &mut Bench) -> (VirtualBus, NodeIndex) {
    let only = Some(b.feedback_filter());
    set_faults(
        b,
        Sender::Drive,
        Faults {
            only,
            ..Faults::NONE
        },
    );
    node_of(b, Sender::Drive)
}

/// Repeat the next frame of a node once.
fn duplicate_one((bus, i): (VirtualBus, NodeIndex)) {
    bus.duplicate_next(i, 1);
}

/// Delay every frame of `s` by `delay`.
fn set_delay(b: &mut Bench, s: Sender, delay: Duration) {
    set_faults(
        b,
        s,
        Faults {
            delay,
            ..Faults::NONE
        },
    );
}

fn drop_feedback(b: &mut Bench, n: u32) {
    let (bus, i) = feedback_only(b);
    bus.drop_next(i, n);
}

fn drop_sensor(b: &mut Bench, n: u32) {
    let (bus, i) = node_of(b, Sender::Sensor);
    bus.drop_next(i, n);
}

/// The simulated drive of an ODrive bench.
fn virtual_odrive(b: &mut Bench) -> &mut VirtualODrive {
    b.hil().rig_mut().odrive_mut().unwrap()
}

fn set_status_drop(b: &mut Bench, p: f64) {
    let id = match b.kind {
        DriveKind::SensoWheel => STATUS_ID,
        DriveKind::ODrive => node().can_id(cmd::HEARTBEAT),
    };
    set_faults(
        b,
        Sender::Drive,
        Faults {
            only: Some(Filter::exact(id)),
            drop_probability: p,
            ..Faults::NONE
        },
    );
}

fn feedback_timeout(r: &TripReason) -> bool {
    matches!(r, TripReason::FeedbackTimeout { cycles: 3 })
}

fn sensor_nodata(r: &TripReason) -> bool {
    matches!(
        r,
        TripReason::TorqueSensor {
            status: E2eStatus::NoData,
            cycles: 3
        }
    )
}

/// The controller's limit-cycle monitor latched (issue 16), with its
/// message.
fn limit_cycle(r: &TripReason) -> bool {
    let text = r.to_string();
    matches!(r, TripReason::Controller(f) if f.reason == FaultReason::LimitCycle)
        && (text == "controller fault: m_mot limit cycle (sustained oscillation)"
            || text == "controller fault: m_tb limit cycle (sustained oscillation)")
}

/// A limit cycle, if the delay starts one, is latched within this many
/// periods of its onset (issue 16: 100 ms).
pub const LIMIT_CYCLE_BOUND_MS: u64 = 100;

/// Tolerated, or a limit cycle the monitor latches.
const TOLERATED_OR_DETECTED: Expect = Expect::ToleratedOrDetected {
    reason: limit_cycle,
    bound_ms: LIMIT_CYCLE_BOUND_MS,
};

/// Delays the loop tolerates where the controller's delay margin allows;
/// beyond it, a limit cycle the monitor latches (the table's notes).
fn within_margin(tolerated_by: &'static [Moment]) -> impl Fn(Moment) -> Expect {
    move |m| {
        if tolerated_by.contains(&m) {
            Expect::Tolerated
        } else {
            TOLERATED_OR_DETECTED
        }
    }
}

const POSITION: &[Moment] = &[Moment::Steady, Moment::Manoeuvre];

#[allow(clippy::too_many_lines)]
pub fn catalogue() -> Vec<Fault> {
    use DriveKind::{ODrive as OD, SensoWheel as SW};
    let mut v = Vec::new();

    // Lost frames: one is held over, more trip the timeout.
    for (what, held, trip, reason, lose) in [
        (
            "feedback",
            "tolerated (held one period)",
            "FeedbackTimeout",
            feedback_timeout as fn(&TripReason) -> bool,
            drop_feedback as fn(&mut Bench, u32),
        ),
        (
            "torque-sensor",
            "tolerated (held two periods: the next counter jumped)",
            "TorqueSensor NODATA",
            sensor_nodata,
            drop_sensor,
        ),
    ] {
        for n in [1u32, 3, 10, 100] {
            let f = if n == 1 {
                Fault::new(format!("1 lost {what} frame"), held, Expect::Tolerated)
            } else {
                Fault::new(
                    format!("{n} lost {what} frames"),
                    trip,
                    Expect::Trips {
                        reason,
                        bound_ms: 2,
                    },
                )
            };
            v.push(f.inject(move |b| lose(b, n)));
        }
    }

    // Corruption and repetition.
    v.push(
        Fault::new(
            "corrupted sensor frame (CRC)",
            "TorqueSensor ERROR",
            Expect::Trips {
                reason: |r| {
                    matches!(
                        r,
                        TripReason::TorqueSensor {
                            status: E2eStatus::Error,
                            ..
                        }
                    )
                },
                bound_ms: 0,
            },
        )
        .inject(|b| {
            let (bus, i) = node_of(b, Sender::Sensor);
            bus.corrupt_next(i, 1);
        }),
    );
    v.push(
        Fault::new(
            "duplicated sensor frame (one repeated counter)",
            "tolerated (a fresh sample in the period)",
            Expect::Tolerated,
        )
        .inject(|b| duplicate_one(node_of(b, Sender::Sensor))),
    );
    v.push(
        Fault::new(
            "duplicated feedback frame",
            "tolerated (the same sample twice)",
            Expect::Tolerated,
        )
        .inject(|b| duplicate_one(feedback_only(b))),
    );
    v.push(
        Fault::new(
            "stuck sensor counter (repeated × 5)",
            "TorqueSensor REPEATED",
            Expect::Trips {
                reason: |r| {
                    matches!(
                        r,
                        TripReason::TorqueSensor {
                            status: E2eStatus::Repeated,
                            cycles: 3
                        }
                    )
                },
                bound_ms: 2,
            },
        )
        .inject(|b| b.hil().rig_mut().sensor_mut().unwrap().stick_counter(5)),
    );

    // The sensor's own faults.
    v.push(
        Fault::new(
            "sensor invalid marker",
            "SensorDiagnosis",
            Expect::Trips {
                reason: |r| matches!(r, TripReason::SensorDiagnosis),
                bound_ms: 0,
            },
        )
        .inject(|b| b.hil().rig_mut().sensor_mut().unwrap().send_invalid(1)),
    );
    v.push(
        Fault::new(
            "M_tb beyond sensor range (25 Nm)",
            "OutOfRange(m_tb)",
            Expect::Trips {
                reason: |r| matches!(r, TripReason::OutOfRange(Signal::MTb)),
                bound_ms: 0,
            },
        )
        .inject(|b| b.hil().rig_mut().sensor_mut().unwrap().force(Some(25.0)))
        .restore(|b| b.hil().rig_mut().sensor_mut().unwrap().force(None)),
    );
    v.push(
        Fault::new(
            "M_tb stuck at its last value (valid counter and CRC)",
            "Frozen(m_tb) once the motor turned 0.05 rad and the command spanned 1 Nm; \
             not while the driver holds the wheel still (the stuck value is the true one)",
            Expect::Tolerated,
        )
        .per_moment(|m| match m {
            Moment::Steady => Expect::Tolerated,
            // Depends on how fast the driver turns: 0.05 rad at the
            // moments' 0.9–1.2 rad/s.
            _ => Expect::Trips {
                reason: |r| matches!(r, TripReason::Frozen(Signal::MTb)),
                bound_ms: 100,
            },
        })
        .inject(|b| {
            let m_tb = b.last().reading.1;
            b.hil().rig_mut().sensor_mut().unwrap().force(Some(m_tb));
        })
        .restore(|b| b.hil().rig_mut().sensor_mut().unwrap().force(None)),
    );

    // Frames arriving late: every frame of one sender from the injection
    // on, until restored.
    for (who, sender, what, timeout) in [
        (
            "drive frames",
            Sender::Drive,
            "FeedbackTimeout",
            feedback_timeout as fn(&TripReason) -> bool,
        ),
        (
            "torque-sensor frames",
            Sender::Sensor,
            "TorqueSensor NODATA",
            sensor_nodata,
        ),
    ] {
        for d in [1u64, 2, 5, 10, 20] {
            let delay = Duration::from_millis(d);
            let f = match (d, sender) {
                (1, _) | (2, Sender::Sensor) => Fault::new(
                    format!("{who} delayed {d} ms"),
                    "tolerated by position control; torque control: tolerated, or beyond its delay margin a limit cycle the monitor latches (Controller: m_mot limit cycle)",
                    TOLERATED_OR_DETECTED,
                )
                .per_moment(within_margin(POSITION)),
                (2, _) => Fault::new(
                    format!("{who} delayed {d} ms"),
                    "beyond a controller's delay margin (frames stay regular and fresh): a limit cycle the monitor latches (Controller: m_mot limit cycle)",
                    TOLERATED_OR_DETECTED,
                ),
                _ => Fault::new(
                    format!("{who} delayed {d} ms"),
                    what,
                    Expect::Trips {
                        reason: timeout,
                        bound_ms: 2,
                    },
                ),
            };
            v.push(
                f.inject(move |b| set_delay(b, sender, delay))
                    .restore(move |b| set_faults(b, sender, Faults::NONE)),
            );
        }
    }
    for d in [1u64, 2, 5, 10, 20] {
        let delay = Duration::from_millis(d);
        let name = format!("host commands delayed {d} ms");
        let f = match d {
            1 => Fault::new(
                name,
                "tolerated: the drive reads a command at its next 1 ms cycle anyway",
                Expect::Tolerated,
            ),
            2 => Fault::new(
                name,
                "tolerated by position control; torque control: tolerated, or beyond its delay margin a limit cycle the monitor latches (Controller: m_mot limit cycle)",
                TOLERATED_OR_DETECTED,
            )
            .per_moment(within_margin(POSITION)),
            _ => Fault::new(
                name,
                "no frame check sees it (the host cannot see its commands' latency): where a controller's delay margin is exceeded, a limit cycle the monitor latches (Controller: m_mot / m_tb limit cycle) or M_tb beyond its range; position control at 10 ms stays as the fault-free run; the SENSO-Wheel's 10 ms watchdog trips on the gap at the onset of a longer delay",
                Expect::Unsupervised,
            ),
        };
        v.push(
            f.late(d)
                .inject(move |b| set_delay(b, Sender::Host, delay))
                .restore(move |b| set_faults(b, Sender::Host, Faults::NONE)),
        );
    }

    // The bus and the drive.
    v.push(
        Fault::new(
            "host bus-off",
            "Bus(BusOff); the drive's own watchdog removes the torque",
            Expect::Trips {
                reason: |r| matches!(r, TripReason::Bus(BusError::BusOff)),
                bound_ms: 0,
            },
        )
        .inject(|b| {
            let (bus, i) = node_of(b, Sender::Host);
            bus.set_bus_off(i, true);
        })
        .restore(|b| {
            let (bus, i) = node_of(b, Sender::Host);
            bus.set_bus_off(i, false);
        }),
    );
    let mut stops = Fault::new(
        "host stops commanding",
        "the drive's CAN watchdog (SENSO 0x0080, ODrive axis watchdog)",
        Expect::Unsupervised,
    );
    stops.host_stops = true;
    v.push(stops);
    // The timeout counts from the last status, which is up to one status
    // period old at the injection.
    for (d, bound_ms) in [(SW, 35 + 10), (OD, 350 + 100)] {
        v.push(
            Fault::new(
                "drive status lost (0x210 / heartbeats)",
                "StatusTimeout",
                Expect::Trips {
                    reason: |r| matches!(r, TripReason::StatusTimeout),
                    bound_ms,
                },
            )
            .only(d)
            .inject(|b| set_status_drop(b, 1.0))
            .restore(|b| set_status_drop(b, 0.0)),
        );
    }
    v.push(
        Fault::new(
            "angle jump (encoder glitch +0.5 rad)",
            "AngleJump",
            Expect::Trips {
                reason: |r| matches!(r, TripReason::AngleJump),
                bound_ms: 0,
            },
        )
        .inject(|b| match b.hil().rig_mut().drive_mut() {
            sbw_can::hil::VirtualDrive::SensoWheel(w) => w.inject_position_offset(0.5),
            sbw_can::hil::VirtualDrive::ODrive(o) => o.inject_position_offset(0.5),
        }),
    );
    v.push(
        Fault::new(
            "drive error bit (overtemperature)",
            "Drive(SENSO error bits)",
            Expect::Trips {
                reason: |r| {
                    matches!(r, TripReason::Drive(DriveFault::SensoErrors(e)) if e.contains(ErrorFlags::OVERTEMPERATURE))
                },
                // The host polls the status every 10 periods.
                bound_ms: 10,
            },
        )
        .only(SW)
        .inject(|b| {
            b.hil()
                .rig_mut()
                .sensowheel_mut()
                .unwrap()
                .inject_error(ErrorFlags::OVERTEMPERATURE, false)
        }),
    );
    v.push(
        Fault::new(
            "drive error bit (motor failed)",
            "Drive(ODrive axis error)",
            Expect::Trips {
                reason: |r| {
                    matches!(r, TripReason::Drive(DriveFault::AxisErrors(e)) if e.contains(AxisError::MOTOR_FAILED))
                },
                // Reported by the next 100 ms heartbeat; the axis itself
                // drops to IDLE (torque off) at once.
                bound_ms: 100,
            },
        )
        .only(OD)
        .inject(|b| virtual_odrive(b).inject_error(AxisError::MOTOR_FAILED)),
    );
    v.push(
        Fault::new(
            "non-finite value (NaN position estimate)",
            "NonFinite(theta_mot)",
            Expect::Trips {
                reason: |r| matches!(r, TripReason::NonFinite(Signal::ThetaMot)),
                bound_ms: 0,
            },
        )
        .only(OD)
        .inject(|b| virtual_odrive(b).inject_nan_estimates(1)),
    );
    v
}
