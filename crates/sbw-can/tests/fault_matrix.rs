//! The fault-injection matrix: every fault, on both drives where it
//! applies, injected into a running closed loop over the virtual bus
//! (position control, the rig's 0.03 Nm quantum, a driver steering with
//! band-limited noise). Each row asserts the reason latched, the time to
//! detection against a stated bound, that the torque actually applied to
//! the motor reaches zero and the drive ends disabled, that the fault stays
//! latched after the cause went away, and that only an explicit reset (and
//! a new bring-up) restarts the loop.
//!
//! The reaction table is written to `target/tmp/fault_reactions.md`
//! (`CARGO_TARGET_TMPDIR`) and printed.
//!
//! Times are simulated, in 1 ms periods. "Detected" counts from the period
//! in which the first faulty (or missing) frame was due to the period that
//! latched the fault (0 = the same period). "Motor torque 0" is the period
//! from which on the torque the drive applies to the motor stays exactly
//! zero, measured at the virtual drive (not what the host believes it
//! sent); the ramp's start torque is the applied torque at detection.

use std::fmt::Write as _;
use std::time::Duration;

use sbw_can::bus::{Faults, Filter, VirtualBus};
use sbw_can::clock::{Clock, SimClock};
use sbw_can::codec::odrive::{cmd, AxisError, AxisState, NodeId};
use sbw_can::codec::sensowheel::{DriveState, ErrorFlags, FEEDBACK_ID};
use sbw_can::codec::torque_sensor::TorqueSensorConfig;
use sbw_can::driver::{
    DriveError, DriveFault, DriveKind, MotorDriver, ODrive, ODriveConfig, SensoWheel,
    SensoWheelConfig,
};
use sbw_can::e2e::E2eStatus;
use sbw_can::hil::{
    HilBus, PlantSim, PlantStart, Session, TickReport, VirtualDrive, VirtualODrive,
    VirtualODriveConfig, VirtualSensoWheel,
};
use sbw_can::supervisor::{FaultReason, SafeState, Signal, SupervisorConfig};
use sbw_core::control::{Haptic, Kind, Limits};
use sbw_core::driver::Excitation;
use sbw_core::params::Params;
use sbw_core::plant::Config;
use sbw_core::sim::Options;

const NODE: u8 = 3;
const WARM_UP: usize = 500;
const RUN: usize = 600;

fn node() -> NodeId {
    NodeId::new(NODE).unwrap()
}

type Host = Session<HilBus, Box<dyn MotorDriver>, Haptic<f64>>;

struct Bench {
    s: Host,
    clock: SimClock,
    kind: DriveKind,
}

impl Bench {
    fn build(kind: DriveKind) -> Bench {
        let p = Params::start();
        let limits = Limits {
            quantum: Some(Limits::SENSO_QUANTUM),
            ..Limits::default()
        };
        let opts = Options {
            delay_samples: 1,
            limits,
            ..Options::default()
        };
        let ex = Excitation::Noise {
            rms: 0.15,
            cutoff_hz: 2.0,
        };
        let plant = PlantSim::new(&p, Config::Impedance, ex, 11, &opts).unwrap();
        let clock = SimClock::new();
        let bus = VirtualBus::new(clock.clone(), 11);
        let (virt, driver): (VirtualDrive, Box<dyn MotorDriver>) = match kind {
            DriveKind::SensoWheel => (
                VirtualDrive::SensoWheel(VirtualSensoWheel::new(Default::default())),
                Box::new(SensoWheel::new(SensoWheelConfig::default())),
            ),
            DriveKind::ODrive => (
                VirtualDrive::ODrive(VirtualODrive::new(VirtualODriveConfig::new(node()))),
                Box::new(ODrive::new(ODriveConfig::new(node()))),
            ),
        };
        let sensor = TorqueSensorConfig::DEFAULT;
        let hil = HilBus::new(&bus, plant, virt, Some(sensor), PlantStart::OnEnable).unwrap();
        let h = Haptic::<f64>::try_new(&p, &limits, Kind::Position).unwrap();
        let s = Session::new(hil, driver, h, SupervisorConfig::default(), Some(sensor)).unwrap();
        Bench { s, clock, kind }
    }

    fn running(kind: DriveKind) -> Bench {
        let mut b = Bench::build(kind);
        b.s.start(&b.clock).unwrap();
        for _ in 0..WARM_UP {
            let r = b.tick();
            assert_eq!(r.state, SafeState::Running, "{kind} warm-up: {:?}", r.fault);
        }
        b
    }

    fn tick(&mut self) -> TickReport {
        let t = self.s.bus().rig().next_tick();
        self.clock.advance_to(t);
        self.s.tick(t)
    }

    fn hil(&mut self) -> &mut HilBus {
        self.s.bus_mut()
    }

    fn feedback_filter(&self) -> Filter {
        match self.kind {
            DriveKind::SensoWheel => Filter::exact(FEEDBACK_ID),
            DriveKind::ODrive => Filter::exact(node().can_id(cmd::GET_ENCODER_ESTIMATES)),
        }
    }

    fn drive_state(&self) -> String {
        match self.s.bus().rig().drive() {
            VirtualDrive::SensoWheel(w) => {
                format!("{:?} ({})", w.state(), w.errors()).to_uppercase()
            }
            VirtualDrive::ODrive(o) => format!("{:?} ({})", o.state(), o.error()),
        }
    }

    fn drive_disabled(&self) -> bool {
        match self.s.bus().rig().drive() {
            VirtualDrive::SensoWheel(w) => w.state() != DriveState::On,
            VirtualDrive::ODrive(o) => o.state() != AxisState::ClosedLoopControl,
        }
    }
}

/// What a row expects.
#[derive(Clone, Copy)]
enum Expect {
    /// Keeps running, no fault.
    Tolerated,
    /// Latches a reason matching the predicate within `bound_ms`.
    Trips {
        reason: fn(&FaultReason) -> bool,
        bound_ms: u64,
    },
}

struct Row {
    fault: &'static str,
    drive: DriveKind,
    expected: &'static str,
    bound: String,
    detected: String,
    torque_zero: String,
    latched: String,
    end: String,
    ok: Result<(), String>,
}

type Inject = fn(&mut Bench);

fn run_row(
    fault: &'static str,
    drive: DriveKind,
    expected: &'static str,
    expect: Expect,
    inject: Inject,
    restore: Inject,
) -> Row {
    let mut b = Bench::running(drive);
    let t0 = b.s.bus().rig().next_tick();
    let mut m0 = b.s.bus().rig().last().m_mot_applied;
    inject(&mut b);
    let mut detected: Option<(Duration, FaultReason)> = None;
    let mut zero: Option<Duration> = None;
    let mut errs = Vec::new();
    for _ in 0..RUN {
        let r = b.tick();
        if let (None, Some(f)) = (detected, r.fault) {
            detected = Some((r.at, f.reason));
            // The torque the ramp starts from.
            m0 = b.s.bus().rig().last().m_mot_applied;
        }
        // From when on the motor torque stays zero to the end of the run.
        let last = b.s.bus().rig().last();
        if last.m_mot_applied != 0.0 {
            zero = None;
        } else if zero.is_none() {
            zero = Some(last.at);
        }
    }
    let ms = |d: Duration| (d.saturating_sub(t0)).as_millis() as u64;
    let mut row = Row {
        fault,
        drive,
        expected,
        bound: String::new(),
        detected: "—".into(),
        torque_zero: "—".into(),
        latched: "—".into(),
        end: String::new(),
        ok: Ok(()),
    };
    match expect {
        Expect::Tolerated => {
            row.bound = "keeps running".into();
            if let Some((_, r)) = detected {
                errs.push(format!("expected no fault, got {r}"));
            }
            row.end = format!("{}, drive {}", b.s.supervisor().state(), b.drive_state());
        }
        Expect::Trips { reason, bound_ms } => {
            row.bound = format!("≤ {bound_ms} ms");
            match detected {
                None => errs.push("no fault latched".into()),
                Some((at, r)) => {
                    row.detected = format!("{} ms: {r}", ms(at));
                    if !reason(&r) {
                        errs.push(format!("wrong reason: {r}"));
                    }
                    if ms(at) > bound_ms {
                        errs.push(format!("detected after {} ms > {bound_ms} ms", ms(at)));
                    }
                }
            }
            match (zero, detected) {
                (Some(z), Some((at, r))) => {
                    row.torque_zero = format!("{} ms (from {m0:+.2} Nm)", ms(z));
                    // The ramp: |M| / (slope · T_s) periods after detection,
                    // plus the bus's one-period delay and one for rounding;
                    // on a dead bus the drive's watchdog instead.
                    let slope = SupervisorConfig::default().ramp_slope;
                    let limit = match (r, drive) {
                        (FaultReason::Bus(_), DriveKind::SensoWheel) => 10 + 2,
                        (FaultReason::Bus(_), DriveKind::ODrive) => 200 + 2,
                        _ => ms(at) + (m0.abs() / (slope * 1e-3)).ceil() as u64 + 2,
                    };
                    if ms(z) > limit {
                        errs.push(format!("torque zero after {} ms > {limit} ms", ms(z)));
                    }
                }
                _ => errs.push("motor torque never reached 0".into()),
            }
            if b.s.supervisor().state() != SafeState::Disabled {
                errs.push(format!("supervisor {}", b.s.supervisor().state()));
            }
            if !b.drive_disabled() {
                errs.push(format!("drive still on: {}", b.drive_state()));
            }
            row.end = format!("{}, drive {}", b.s.supervisor().state(), b.drive_state());
            // The cause goes away; the fault stays latched.
            restore(&mut b);
            for _ in 0..200 {
                b.tick();
            }
            let still = b.s.supervisor().fault().is_some()
                && b.s.supervisor().state() == SafeState::Disabled
                && b.s.bus().rig().last().m_mot_applied == 0.0;
            if !still {
                errs.push("fault did not stay latched after the cause went away".into());
            }
            // Only an explicit reset and a new bring-up restart the loop.
            b.s.reset();
            let restart = b.s.start(&b.clock);
            row.latched = match restart {
                Ok(()) => {
                    let mut ok = true;
                    for _ in 0..100 {
                        ok &= b.tick().state == SafeState::Running;
                    }
                    if !ok {
                        errs.push("did not run after reset".into());
                    }
                    "yes; runs after reset".into()
                }
                Err(e) => format!("yes; restart refused: {e}"),
            };
        }
    }
    row.ok = if errs.is_empty() {
        Ok(())
    } else {
        Err(errs.join("; "))
    };
    row
}

fn drop_feedback(b: &mut Bench, n: u32) {
    let f = b.feedback_filter();
    let bus = b.hil().virtual_bus().clone();
    let i = b.hil().drive_index();
    bus.set_faults(
        i,
        Faults {
            only: Some(f),
            ..Faults::NONE
        },
    );
    bus.drop_next(i, n);
}

fn set_status_drop(b: &mut Bench, p: f64) {
    let id = match b.kind {
        DriveKind::SensoWheel => sbw_can::codec::sensowheel::STATUS_ID,
        DriveKind::ODrive => node().can_id(cmd::HEARTBEAT),
    };
    let bus = b.hil().virtual_bus().clone();
    bus.set_faults(
        b.hil().drive_index(),
        Faults {
            only: Some(Filter::exact(id)),
            drop_probability: p,
            ..Faults::NONE
        },
    );
}

fn sensor_bus(b: &mut Bench) -> (VirtualBus, sbw_can::bus::NodeIndex) {
    let bus = b.hil().virtual_bus().clone();
    (bus, b.hil().sensor_index().unwrap())
}

fn nothing(_: &mut Bench) {}

fn is_feedback_timeout(r: &FaultReason) -> bool {
    matches!(r, FaultReason::FeedbackTimeout { cycles: 3 })
}

#[allow(clippy::too_many_lines)]
fn matrix() -> Vec<Row> {
    use DriveKind::{ODrive as OD, SensoWheel as SW};
    let mut rows = Vec::new();
    for d in [SW, OD] {
        rows.push(run_row(
            "1 lost feedback frame",
            d,
            "tolerated (held one period)",
            Expect::Tolerated,
            |b| drop_feedback(b, 1),
            nothing,
        ));
        rows.push(run_row(
            "3 lost feedback frames",
            d,
            "FeedbackTimeout",
            Expect::Trips {
                reason: is_feedback_timeout,
                bound_ms: 2,
            },
            |b| drop_feedback(b, 3),
            nothing,
        ));
        rows.push(run_row(
            "10 lost feedback frames",
            d,
            "FeedbackTimeout",
            Expect::Trips {
                reason: is_feedback_timeout,
                bound_ms: 2,
            },
            |b| drop_feedback(b, 10),
            nothing,
        ));
        rows.push(run_row(
            "1 lost torque-sensor frame",
            d,
            "tolerated",
            Expect::Tolerated,
            |b| {
                let (bus, i) = sensor_bus(b);
                bus.drop_next(i, 1);
            },
            nothing,
        ));
        rows.push(run_row(
            "3 lost torque-sensor frames",
            d,
            "TorqueSensor NODATA",
            Expect::Trips {
                reason: |r| {
                    matches!(
                        r,
                        FaultReason::TorqueSensor {
                            status: E2eStatus::NoData,
                            cycles: 3
                        }
                    )
                },
                bound_ms: 2,
            },
            |b| {
                let (bus, i) = sensor_bus(b);
                bus.drop_next(i, 3);
            },
            nothing,
        ));
        rows.push(run_row(
            "corrupted sensor frame (CRC)",
            d,
            "TorqueSensor ERROR",
            Expect::Trips {
                reason: |r| {
                    matches!(
                        r,
                        FaultReason::TorqueSensor {
                            status: E2eStatus::Error,
                            ..
                        }
                    )
                },
                bound_ms: 0,
            },
            |b| {
                let (bus, i) = sensor_bus(b);
                bus.corrupt_next(i, 1);
            },
            nothing,
        ));
        rows.push(run_row(
            "duplicated sensor frame (one repeated counter)",
            d,
            "tolerated (fresh sample in the period)",
            Expect::Tolerated,
            |b| {
                let (bus, i) = sensor_bus(b);
                bus.duplicate_next(i, 1);
            },
            nothing,
        ));
        rows.push(run_row(
            "stuck sensor counter (repeated × 5)",
            d,
            "TorqueSensor REPEATED",
            Expect::Trips {
                reason: |r| {
                    matches!(
                        r,
                        FaultReason::TorqueSensor {
                            status: E2eStatus::Repeated,
                            cycles: 3
                        }
                    )
                },
                bound_ms: 2,
            },
            |b| b.hil().rig_mut().sensor_mut().unwrap().stick_counter(5),
            nothing,
        ));
        rows.push(run_row(
            "sensor invalid marker",
            d,
            "SensorDiagnosis",
            Expect::Trips {
                reason: |r| matches!(r, FaultReason::SensorDiagnosis),
                bound_ms: 0,
            },
            |b| b.hil().rig_mut().sensor_mut().unwrap().send_invalid(1),
            nothing,
        ));
        rows.push(run_row(
            "M_tb beyond sensor range (25 Nm)",
            d,
            "OutOfRange(m_tb)",
            Expect::Trips {
                reason: |r| matches!(r, FaultReason::OutOfRange(Signal::MTb)),
                bound_ms: 0,
            },
            |b| b.hil().rig_mut().sensor_mut().unwrap().force(Some(25.0)),
            |b| b.hil().rig_mut().sensor_mut().unwrap().force(None),
        ));
        rows.push(run_row(
            "host bus-off",
            d,
            "Bus(BusOff); drive's own watchdog removes torque",
            Expect::Trips {
                reason: |r| matches!(r, FaultReason::Bus(sbw_can::bus::BusError::BusOff)),
                bound_ms: 0,
            },
            |b| {
                let bus = b.hil().virtual_bus().clone();
                bus.set_bus_off(b.hil().host_index(), true);
            },
            |b| {
                let bus = b.hil().virtual_bus().clone();
                bus.set_bus_off(b.hil().host_index(), false);
            },
        ));
    }
    for (d, bound_ms) in [(SW, 35 + 10), (OD, 350 + 100)] {
        rows.push(run_row(
            "drive status lost (0x210 / heartbeats)",
            d,
            "StatusTimeout",
            Expect::Trips {
                reason: |r| matches!(r, FaultReason::StatusTimeout),
                // The timeout counts from the last status, which is up to
                // one status period old at the injection.
                bound_ms,
            },
            |b| set_status_drop(b, 1.0),
            |b| set_status_drop(b, 0.0),
        ));
    }
    // Drive-specific rows.
    rows.push(run_row(
        "angle jump (encoder glitch +0.5 rad)",
        SW,
        "AngleJump",
        Expect::Trips {
            reason: |r| matches!(r, FaultReason::AngleJump),
            bound_ms: 0,
        },
        |b| {
            b.hil()
                .rig_mut()
                .sensowheel_mut()
                .unwrap()
                .inject_position_offset(0.5)
        },
        nothing,
    ));
    rows.push(run_row(
        "drive error bit (overtemperature)",
        SW,
        "Drive(SENSO error bits)",
        Expect::Trips {
            reason: |r| {
                matches!(r, FaultReason::Drive(DriveFault::SensoErrors(e)) if e.contains(ErrorFlags::OVERTEMPERATURE))
            },
            // The host polls the status every 10 periods.
            bound_ms: 10,
        },
        |b| {
            b.hil()
                .rig_mut()
                .sensowheel_mut()
                .unwrap()
                .inject_error(ErrorFlags::OVERTEMPERATURE, false)
        },
        nothing,
    ));
    rows.push(run_row(
        "non-finite value (NaN position estimate)",
        OD,
        "NonFinite(theta_mot)",
        Expect::Trips {
            reason: |r| matches!(r, FaultReason::NonFinite(Signal::ThetaMot)),
            bound_ms: 0,
        },
        |b| {
            b.hil()
                .rig_mut()
                .odrive_mut()
                .unwrap()
                .inject_nan_estimates(1)
        },
        nothing,
    ));
    rows.push(run_row(
        "drive error bit (motor failed)",
        OD,
        "Drive(ODrive axis error)",
        Expect::Trips {
            reason: |r| {
                matches!(r, FaultReason::Drive(DriveFault::AxisErrors(e)) if e.contains(AxisError::MOTOR_FAILED))
            },
            // Reported by the next 100 ms heartbeat; the axis itself drops
            // to IDLE (torque off) at once.
            bound_ms: 100,
        },
        |b| {
            b.hil()
                .rig_mut()
                .odrive_mut()
                .unwrap()
                .inject_error(AxisError::MOTOR_FAILED)
        },
        nothing,
    ));
    rows
}

/// A drive that never answers: bring-up fails with the node named, after
/// the stated timeout.
fn silent_rows() -> Vec<Row> {
    let mut rows = Vec::new();
    for (d, bound) in [
        (
            DriveKind::SensoWheel,
            SensoWheelConfig::default().answer_timeout,
        ),
        (DriveKind::ODrive, ODriveConfig::new(node()).answer_timeout),
    ] {
        let mut b = Bench::build(d);
        match b.hil().rig_mut().drive_mut() {
            VirtualDrive::SensoWheel(w) => w.set_silent(true),
            VirtualDrive::ODrive(o) => o.set_silent(true),
        }
        let t0 = b.clock.now();
        let res = b.s.start(&b.clock);
        let took = b.clock.now() - t0;
        let mut errs = Vec::new();
        let detected = match res {
            Err(e @ DriveError::NoAnswer { .. }) => {
                let text = e.to_string();
                let named = match d {
                    DriveKind::SensoWheel => text.contains("0x210"),
                    DriveKind::ODrive => text.contains(&format!("node {NODE}")),
                };
                if !named {
                    errs.push(format!("error does not name the node: {text}"));
                }
                format!("{} ms: {text}", took.as_millis())
            }
            other => {
                errs.push(format!("expected NoAnswer, got {other:?}"));
                String::new()
            }
        };
        if took != bound {
            errs.push(format!("took {took:?}, stated {bound:?}"));
        }
        if b.s.is_running() {
            errs.push("session running".into());
        }
        rows.push(Row {
            fault: "drive never answers bring-up",
            drive: d,
            expected: "NoAnswer naming the node",
            bound: format!("= {} ms (answer timeout)", bound.as_millis()),
            detected,
            torque_zero: "never enabled".into(),
            latched: "start() fails; no torque".into(),
            end: format!("not started, drive {}", b.drive_state()),
            ok: if errs.is_empty() {
                Ok(())
            } else {
                Err(errs.join("; "))
            },
        });
    }
    rows
}

/// The host stops sending (crash): the drive's own CAN watchdog removes the
/// torque.
fn watchdog_rows() -> Vec<Row> {
    let mut rows = Vec::new();
    for (d, bound) in [
        (DriveKind::SensoWheel, 10 + 1),
        (DriveKind::ODrive, 200 + 1),
    ] {
        let mut b = Bench::running(d);
        let t0 = b.s.bus().rig().next_tick();
        let mut zero = None;
        let mut tripped = None;
        for _ in 0..400 {
            // The rig keeps running; the host does not.
            let t = b.s.bus().rig().next_tick();
            b.clock.advance_to(t);
            b.hil().rig_mut().run_until(t);
            let last = b.s.bus().rig().last();
            let err = match b.s.bus().rig().drive() {
                VirtualDrive::SensoWheel(w) => w.errors().contains(ErrorFlags::CAN_WATCHDOG),
                VirtualDrive::ODrive(o) => o.error().contains(AxisError::WATCHDOG_TIMER_EXPIRED),
            };
            if err && tripped.is_none() {
                tripped = Some(last.at);
            }
            if err && zero.is_none() && last.m_mot_applied == 0.0 {
                zero = Some(last.at);
            }
        }
        let ms = |x: Duration| x.saturating_sub(t0).as_millis() as u64;
        let mut errs = Vec::new();
        match tripped {
            Some(t) if ms(t) <= bound => {}
            other => errs.push(format!("watchdog tripped at {other:?}, bound {bound} ms")),
        }
        if zero.is_none() {
            errs.push("torque not removed".into());
        }
        rows.push(Row {
            fault: "host stops commanding",
            drive: d,
            expected: match d {
                DriveKind::SensoWheel => "drive CAN watchdog 0x0080",
                DriveKind::ODrive => "axis watchdog expired",
            },
            bound: format!("≤ {bound} ms"),
            detected: tripped.map_or("—".into(), |t| format!("{} ms (drive)", ms(t))),
            torque_zero: zero.map_or("—".into(), |t| format!("{} ms", ms(t))),
            latched: "in the drive until quit-error / bring-up".into(),
            end: format!("drive {}", b.drive_state()),
            ok: if errs.is_empty() {
                Ok(())
            } else {
                Err(errs.join("; "))
            },
        });
    }
    rows
}

#[test]
fn fault_injection_matrix() {
    let mut rows = matrix();
    rows.extend(watchdog_rows());
    rows.extend(silent_rows());

    let mut md = String::new();
    let _ = writeln!(
        md,
        "| fault | drive | expected | bound | detected (latched reason) | motor torque 0 | latched until reset | state after the fault | result |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|");
    for r in &rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.fault,
            r.drive,
            r.expected,
            r.bound,
            r.detected,
            r.torque_zero,
            r.latched,
            r.end,
            match &r.ok {
                Ok(()) => "ok".to_string(),
                Err(e) => format!("**FAIL**: {e}"),
            }
        );
    }
    println!("{md}");
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("fault_reactions.md");
    std::fs::write(&path, &md).unwrap();
    println!("written to {}", path.display());
    let failed: Vec<_> = rows
        .iter()
        .filter_map(|r| {
            r.ok.as_ref()
                .err()
                .map(|e| format!("{} / {}: {e}", r.fault, r.drive))
        })
        .collect();
    assert!(failed.is_empty(), "{failed:#?}");
}
