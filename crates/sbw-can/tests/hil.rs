//! The closed loop over the virtual bus (controller ↔ driver ↔ codecs ↔
//! virtual drive and torque sensor ↔ plant) equals the direct simulation
//! `sbw_core::sim::ClosedLoop` with the same seed and the same command
//! latency, within the codecs' quantisation: the rig's default (the drive
//! takes a command one ZOH sub-step after the host sent it) against
//! `latency_substeps = 1`, and a drive that acts one whole period later
//! against `delay_samples = 1`.
//!
//! # The tolerance, from the frames
//!
//! Everything but the frames is the same code with the same seeds, so the
//! two loops can differ only by what a frame cannot carry exactly:
//!
//! | signal | frame | direct simulation | per-sample difference |
//! |---|---|---|---|
//! | θ_mot | SENSO 0x211: int32 × 0.009° | the encoder model's 0.009° grid | 0 (same grid; f64 rounding of `n · step`, ≤ 1e-15 rad) |
//! | θ_mot | ODrive: f32 revolutions | 0.009° grid | ≤ 2⁻²⁴ \|θ\| (f32 rounding) |
//! | M_tb | sensor: int16 × 1 mNm | the sensor model's 0.01 Nm grid | 0 (0.01 is a multiple of 0.001) |
//! | M_mot | SENSO 0x201: int16 × 1 mNm | the controller's output | ≤ 0.5 mNm; 0 when the controller quantises to the rig's 0.03 Nm (a multiple of 1 mNm) |
//! | M_mot | ODrive: f32 Nm | the controller's output | ≤ 2⁻²⁴ \|M_mot\| ≈ 4.5e-7 Nm at 7.5 Nm |
//!
//! Hence with the rig's 0.03 Nm command quantum the SENSO loop must agree
//! to f64 rounding (asserted: 1e-9), and the SENSO loop with an
//! unquantised controller must equal a direct simulation whose controller
//! quantises to the frame's 1 mNm (same bound). For the ODrive the f32
//! rounding of the command (≤ 4.5e-7 Nm) is below the 0.03 Nm quantum, so
//! the commands agree exactly unless a value lands within 4.5e-7 Nm of a
//! rounding boundary; the f32 angle error is ≤ 2⁻²⁴ · 0.5 rad ≈ 3e-8 rad
//! here. Asserted: angle and torque-sensor readings within one
//! quantisation step (0.009°, 0.01 Nm) and the plant within 1e-6 rad.
//!
//! The feedback the SENSO driver decodes is checked against the true plant
//! too: rate within half an rpm, reported torque within half a mNm of the
//! torque applied.

use std::time::Duration;

use sbw_can::bus::VirtualBus;
use sbw_can::clock::{Clock, SimClock};
use sbw_can::codec::odrive::NodeId;
use sbw_can::codec::sensowheel::{POSITION_STEP, RATE_STEP, TORQUE_STEP};
use sbw_can::codec::torque_sensor::TorqueSensorConfig;
use sbw_can::driver::{DriveKind, MotorDriver, ODrive, ODriveConfig, SensoWheel, SensoWheelConfig};
use sbw_can::hil::{
    HilBus, PlantSim, PlantStart, RigSample, VirtualDrive, VirtualODrive, VirtualODriveConfig,
    VirtualSensoWheel,
};
use sbw_can::session::{Session, TickReport};
use sbw_can::supervisor::{SafeState, SupervisorConfig};
use sbw_core::control::{Haptic, Kind, Limits, SafetyConfig};
use sbw_core::excitation::Excitation;
use sbw_core::params::Params;
use sbw_core::plant::Config;
use sbw_core::sim::{ClosedLoop, Law, Options, Sample};

const SEED: u64 = 0x5B_CA11;
const EXCITATION: Excitation = Excitation::Noise {
    rms: 0.15,
    cutoff_hz: 2.0,
};

/// The rig's command latency in sub-steps: its default, or a whole period.
const LATENCY: u32 = 1;
const FULL_PERIOD: u32 = 10;

/// The direct simulation's options for a rig with `latency` sub-steps.
fn options(limits: Limits, latency: u32) -> Options {
    let (delay_samples, latency_substeps) = if latency == FULL_PERIOD {
        (1, 0)
    } else {
        (0, latency)
    };
    // The bus-side controllers here are unguarded `Haptic`s: the direct
    // simulation without the limit-cycle monitor too (the start torque
    // gains are marginal at 1 kHz and would be latched).
    let mut o = Options {
        delay_samples,
        latency_substeps,
        limits,
        safety: SafetyConfig::OFF,
        ..Options::default()
    };
    // Sensor noise on: the noise stream must line up too.
    o.sensors.torque_noise = 0.004;
    o
}

fn direct(kind: Kind, limits: Limits, n: usize) -> Vec<Sample> {
    direct_with(kind, limits, n, LATENCY)
}

fn direct_with(kind: Kind, limits: Limits, n: usize, latency: u32) -> Vec<Sample> {
    let p = Params::start();
    let h = Haptic::<f64>::try_new(&p, &limits, kind).unwrap();
    let mut sim = ClosedLoop::new(
        &p,
        Config::Impedance,
        Law::Haptic(h),
        EXCITATION,
        SEED,
        options(limits, latency),
    )
    .unwrap();
    (0..n).map(|_| sim.step()).collect()
}

type Run = Vec<(TickReport, RigSample)>;

fn over_bus(kind: Kind, limits: Limits, drive: DriveKind, n: usize) -> Run {
    over_bus_with(kind, limits, drive, n, LATENCY)
}

fn over_bus_with(kind: Kind, limits: Limits, drive: DriveKind, n: usize, latency: u32) -> Run {
    let p = Params::start();
    let plant = PlantSim::new(
        &p,
        Config::Impedance,
        EXCITATION,
        SEED,
        &options(Limits::default(), latency),
    )
    .unwrap();
    let clock = SimClock::new();
    let bus = VirtualBus::new(clock.clone(), SEED);
    let node = NodeId::new(3).unwrap();
    let (virt, driver): (VirtualDrive, Box<dyn MotorDriver>) = match drive {
        DriveKind::SensoWheel => (
            VirtualDrive::SensoWheel(VirtualSensoWheel::new(Default::default())),
            Box::new(SensoWheel::new(SensoWheelConfig::default())),
        ),
        DriveKind::ODrive => (
            VirtualDrive::ODrive(VirtualODrive::new(VirtualODriveConfig::new(node))),
            Box::new(ODrive::new(ODriveConfig::new(node))),
        ),
    };
    let sensor = TorqueSensorConfig::DEFAULT;
    let hil = HilBus::new(&bus, plant, virt, Some(sensor), PlantStart::Manual)
        .unwrap()
        .with_latency(latency);
    let h = Haptic::<f64>::try_new(&p, &limits, kind).unwrap();
    let mut s = Session::new(hil, driver, h, SupervisorConfig::default(), Some(sensor)).unwrap();
    s.start(&clock).unwrap();
    s.bus_mut().rig_mut().start_plant();
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let t = s.bus().rig().next_tick();
        clock.advance_to(t);
        let r = s.tick(clock.now());
        assert_eq!(r.state, SafeState::Running, "{:?}", r.fault);
        out.push((r, s.bus().rig().last()));
    }
    out
}

#[derive(Debug, Default)]
struct Diff {
    theta_meas: f64,
    m_tb_meas: f64,
    command: f64,
    applied: f64,
    plant_theta: f64,
    plant_m_tb: f64,
    rms_command: f64,
}

/// The rig reports the torque a drive applies from the period's start,
/// the direct simulation the one that acts after the latency: with a
/// sub-period latency the host's command of period k appears in the rig's
/// sample k + 1, with a whole period in sample k of both.
fn compare(d: &[Sample], b: &Run) -> Diff {
    compare_with(d, b, LATENCY)
}

fn compare_with(d: &[Sample], b: &Run, latency: u32) -> Diff {
    let shift = usize::from(latency != FULL_PERIOD);
    let mut x = Diff::default();
    let mut ss = 0.0;
    for (k, (s, (r, rig))) in d.iter().zip(b).enumerate() {
        let (th, m) = r
            .measurement
            .unwrap_or_else(|| panic!("no measurement at {k}"));
        let max = |a: &mut f64, v: f64| *a = a.max(v.abs());
        max(&mut x.theta_meas, th - s.theta_mot);
        max(&mut x.m_tb_meas, m - s.m_tb);
        max(&mut x.command, r.controller - s.m_mot);
        if let Some((_, next)) = b.get(k + shift) {
            max(&mut x.applied, next.m_mot_applied - s.m_mot_applied);
        }
        max(&mut x.plant_theta, rig.plant.theta_mot - s.plant.theta_mot);
        max(&mut x.plant_m_tb, rig.plant.m_tb - s.plant.m_tb);
        ss += s.m_mot * s.m_mot;
    }
    x.rms_command = (ss / d.len() as f64).sqrt();
    x
}

fn rig_limits() -> Limits {
    Limits {
        quantum: Some(Limits::SENSO_QUANTUM),
        ..Limits::default()
    }
}

#[test]
fn sensowheel_loop_over_the_bus_equals_the_direct_simulation() {
    // 20 s of the position controller.
    let n = 20_000;
    let d = direct(Kind::Position, rig_limits(), n);
    let b = over_bus(Kind::Position, rig_limits(), DriveKind::SensoWheel, n);
    let x = compare(&d, &b);
    println!("SENSO-Wheel, position control, 0.03 Nm quantum: {x:?}");
    assert!(x.rms_command > 0.1, "the run must exercise the loop: {x:?}");
    assert!(x.theta_meas <= 1e-9, "{x:?}");
    assert!(x.m_tb_meas <= 1e-9, "{x:?}");
    assert!(x.command <= 1e-9, "{x:?}");
    assert!(x.applied <= 1e-9, "{x:?}");
    assert!(x.plant_theta <= 1e-9 && x.plant_m_tb <= 1e-9, "{x:?}");

    // The decoded feedback against the true plant.
    let (mut rate, mut torque, mut angle) = (0.0f64, 0.0f64, 0.0f64);
    for (r, rig) in &b {
        let fb = r.feedback.unwrap();
        rate = rate.max((fb.omega_mot - rig.plant.omega_mot).abs());
        angle = angle.max((fb.theta_mot - rig.plant.theta_mot).abs());
        torque = torque.max((fb.m_mot.unwrap() - rig.m_mot_applied).abs());
    }
    println!("feedback vs plant: angle {angle:e} rad, rate {rate:e} rad/s, torque {torque:e} Nm");
    assert!(angle <= 0.5 * POSITION_STEP + 1e-12, "{angle}");
    assert!(rate <= 0.5 * RATE_STEP + 1e-12, "{rate}");
    assert!(torque <= 0.5 * TORQUE_STEP + 1e-12, "{torque}");
}

#[test]
fn a_drive_acting_one_period_late_equals_the_one_sample_delay() {
    let n = 10_000;
    let d = direct_with(Kind::Position, rig_limits(), n, FULL_PERIOD);
    let b = over_bus_with(
        Kind::Position,
        rig_limits(),
        DriveKind::SensoWheel,
        n,
        FULL_PERIOD,
    );
    let x = compare_with(&d, &b, FULL_PERIOD);
    println!("SENSO-Wheel, position control, whole-period latency: {x:?}");
    assert!(x.rms_command > 0.1, "{x:?}");
    assert!(x.command <= 1e-9 && x.applied <= 1e-9, "{x:?}");
    assert!(x.plant_theta <= 1e-9 && x.plant_m_tb <= 1e-9, "{x:?}");
}

#[test]
fn all_three_controllers_over_the_bus_equal_the_direct_simulation() {
    // The start gains' torque loop is only marginally stable at 1 kHz
    // (sbw-core's control docs): short runs for open loop and torque
    // control, still long enough to drive the loop; position for longer.
    for (kind, n) in [
        (Kind::OpenLoop, 1000),
        (Kind::Torque, 1000),
        (Kind::Position, 5000),
    ] {
        let d = direct(kind, rig_limits(), n);
        let b = over_bus(kind, rig_limits(), DriveKind::SensoWheel, n);
        let x = compare(&d, &b);
        println!("SENSO-Wheel, {kind}: {x:?}");
        assert!(x.rms_command > 0.01, "{kind}: {x:?}");
        assert!(x.command <= 1e-9 && x.plant_theta <= 1e-9, "{kind}: {x:?}");
    }
}

#[test]
fn unquantised_controller_over_senso_equals_a_direct_simulation_quantised_to_one_mnm() {
    // The bus's only effect on the command is the frame's 1 mNm: a direct
    // simulation whose controller rounds to 1 mNm is the same loop.
    let n = 10_000;
    let d = direct(
        Kind::Position,
        Limits {
            quantum: Some(1e-3),
            ..Limits::default()
        },
        n,
    );
    let b = over_bus(Kind::Position, Limits::default(), DriveKind::SensoWheel, n);
    let x = compare(&d, &b);
    println!("SENSO-Wheel, unquantised controller vs 1 mNm direct: {x:?}");
    assert!(x.applied <= 1e-9 && x.plant_theta <= 1e-9, "{x:?}");
    // The host's own command is unquantised: within half a step of the
    // quantised direct one.
    assert!(x.command <= 0.5e-3 + 1e-12, "{x:?}");
}

#[test]
fn odrive_loop_over_the_bus_equals_the_direct_simulation_to_f32() {
    let n = 10_000;
    let d = direct(Kind::Position, rig_limits(), n);
    let b = over_bus(Kind::Position, rig_limits(), DriveKind::ODrive, n);
    let x = compare(&d, &b);
    println!("ODrive, position control, 0.03 Nm quantum: {x:?}");
    assert!(x.rms_command > 0.1, "{x:?}");
    assert!(x.theta_meas <= POSITION_STEP, "{x:?}");
    assert!(x.m_tb_meas <= 0.01 + 1e-12, "{x:?}");
    assert!(x.plant_theta <= 1e-6, "{x:?}");
}

#[test]
fn the_rig_is_deterministic() {
    let a = over_bus(Kind::Torque, rig_limits(), DriveKind::SensoWheel, 500);
    let b = over_bus(Kind::Torque, rig_limits(), DriveKind::SensoWheel, 500);
    assert_eq!(a, b);
}

#[test]
fn bring_up_takes_the_stated_time_in_simulated_time() {
    let clock = SimClock::new();
    let bus = VirtualBus::new(clock.clone(), 1);
    let p = Params::start();
    let plant = PlantSim::new(&p, Config::Impedance, EXCITATION, 1, &Options::default()).unwrap();
    let node = NodeId::new(1).unwrap();
    let virt = VirtualDrive::ODrive(VirtualODrive::new(VirtualODriveConfig::new(node)));
    let mut hil = HilBus::new(&bus, plant, virt, None, PlantStart::OnEnable).unwrap();
    let mut d = ODrive::new(ODriveConfig::new(node));
    d.bring_up(&mut hil, &clock).unwrap();
    assert_eq!(
        clock.now(),
        Duration::ZERO,
        "the first heartbeat is at t = 0"
    );
    d.enable(&mut hil, &clock).unwrap();
    // Closed loop from the next rig period; confirmed by the 100 ms
    // heartbeat.
    assert_eq!(clock.now(), Duration::from_millis(100));
    assert!(hil.rig().drive().is_on());
}
