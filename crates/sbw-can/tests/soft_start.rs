//! The soft start over the virtual bus (issue 16 §2): on both virtual
//! drives and for every controller, whatever the initial encoder angle
//! (random offsets in ±π, injected into the drive's reported position) and
//! with a driver already pushing on the wheel, the torque commanded in the
//! first 50 ms stays within 1 Nm; without the guard the same starts jolt.
//!
//! The bound holds by construction (the ramp-in gain `(t/T_ramp)²` is
//! 0.0625 at 50 ms with the default 200 ms, times `M_max` = 7.5 Nm: at most
//! 0.47 Nm); the test checks the wiring (priming, ramp, supervisor, codecs)
//! and prints the peaks per drive × controller.

use sbw_can::bus::VirtualBus;
use sbw_can::clock::{Clock, SimClock};
use sbw_can::codec::odrive::NodeId;
use sbw_can::codec::torque_sensor::TorqueSensorConfig;
use sbw_can::driver::{DriveKind, MotorDriver, ODrive, ODriveConfig, SensoWheel, SensoWheelConfig};
use sbw_can::hil::{
    HilBus, PlantSim, PlantStart, VirtualDrive, VirtualODrive, VirtualODriveConfig,
    VirtualSensoWheel,
};
use sbw_can::session::Session;
use sbw_can::supervisor::{SafeState, SupervisorConfig};
use sbw_core::control::{Guarded, Haptic, Kind, Limits, SafetyConfig};
use sbw_core::excitation::Excitation;
use sbw_core::params::Params;
use sbw_core::plant::Config;
use sbw_core::rng::SplitMix64;
use sbw_core::sim::Options;

/// The driver's hand: the rig's multisine with the arm impedance, or the
/// arm rigid on the wheel pushing a constant 2 Nm from the first period.
const STARTS: [(Config, Excitation); 2] = [
    (
        Config::Impedance,
        Excitation::Multisine {
            rms: 0.05,
            f0: 0.2,
            f1: 10.0,
            tones: 40,
        },
    ),
    (
        Config::Rigid,
        Excitation::Step {
            amplitude: 2.0,
            t0: 0.0,
        },
    ),
];

/// Peak |M_mot| sent in the first `n` periods, and whether the loop was
/// still running after `after` periods.
fn start(
    drive: DriveKind,
    kind: Kind,
    offset: f64,
    (config, ex): (Config, Excitation),
    safety: &SafetyConfig,
    n: usize,
    after: usize,
) -> (f64, bool) {
    let p = Params::chugh2018();
    let plant = PlantSim::new(&p, config, ex, 5, &Options::default()).unwrap();
    let clock = SimClock::new();
    let bus = VirtualBus::new(clock.clone(), 5);
    let node = NodeId::new(1).unwrap();
    let (mut virt, driver): (VirtualDrive, Box<dyn MotorDriver>) = match drive {
        DriveKind::SensoWheel => (
            VirtualDrive::SensoWheel(VirtualSensoWheel::new(Default::default())),
            Box::new(SensoWheel::new(SensoWheelConfig::default())),
        ),
        DriveKind::ODrive => (
            VirtualDrive::ODrive(VirtualODrive::new(VirtualODriveConfig::new(node))),
            Box::new(ODrive::new(ODriveConfig::new(node))),
        ),
    };
    match &mut virt {
        VirtualDrive::SensoWheel(w) => w.inject_position_offset(offset),
        VirtualDrive::ODrive(o) => o.inject_position_offset(offset),
    }
    let sensor = TorqueSensorConfig::DEFAULT;
    let hil = HilBus::new(&bus, plant, virt, Some(sensor), PlantStart::OnEnable).unwrap();
    let l = Limits::default();
    let h = Haptic::<f64>::try_new(&p, &l, kind).unwrap();
    let c = Guarded::new(h, safety, &l, p.ts).unwrap();
    let mut s = Session::new(hil, driver, c, SupervisorConfig::default(), Some(sensor)).unwrap();
    s.start(&clock).unwrap();
    let mut peak = 0.0f64;
    let mut running = true;
    for k in 0..n.max(after) {
        let t = s.bus().rig().next_tick();
        clock.advance_to(t);
        let r = s.tick(clock.now());
        if k < n {
            peak = peak.max(r.sent.unwrap_or(0.0).abs());
        }
        running = r.state == SafeState::Running;
    }
    (peak, running)
}

#[test]
fn the_first_50_ms_stay_within_1_nm_whatever_the_encoder_angle() {
    let mut rng = SplitMix64::new(16);
    let offsets: Vec<f64> = (0..6)
        .map(|_| std::f64::consts::PI * (2.0 * rng.uniform() - 1.0))
        .chain([0.0, std::f64::consts::PI, -std::f64::consts::PI])
        .collect();
    let mut json = format!("{{\"offsets\": {}, \"runs\": [", offsets.len() - 3);
    let mut table = String::from(
        "| drive | controller | guarded peak, first 50 ms [Nm] | unguarded [Nm] | no offset, guarded / unguarded [Nm] |\n|---|---|---|---|---|\n",
    );
    for drive in [DriveKind::SensoWheel, DriveKind::ODrive] {
        for kind in Kind::ALL {
            let (mut guarded, mut bare) = (0.0f64, 0.0f64);
            for &off in &offsets {
                for st in STARTS {
                    let (pk, running) =
                        start(drive, kind, off, st, &SafetyConfig::DEFAULT, 50, 400);
                    assert!(
                        pk <= 1.0,
                        "{drive} {kind} offset {off:.3} {:?}: {pk} Nm",
                        st.0
                    );
                    assert!(
                        running,
                        "{drive} {kind} offset {off:.3} {:?}: tripped",
                        st.0
                    );
                    guarded = guarded.max(pk);
                    let (pk, _) = start(drive, kind, off, st, &SafetyConfig::OFF, 50, 50);
                    bare = bare.max(pk);
                }
            }
            // The rig's own start (no offset, the multisine driver).
            let (g0, _) = start(drive, kind, 0.0, STARTS[0], &SafetyConfig::DEFAULT, 50, 50);
            let (b0, _) = start(drive, kind, 0.0, STARTS[0], &SafetyConfig::OFF, 50, 50);
            table.push_str(&format!(
                "| {drive} | {kind} | {guarded:.3} | {bare:.3} | {g0:.3} / {b0:.3} |\n"
            ));
            if !json.ends_with('[') {
                json.push_str(", ");
            }
            json.push_str(&format!(
                "{{\"drive\": \"{drive}\", \"controller\": \"{kind}\", \"peak_nm\": {guarded}, \"unguarded_nm\": {bare}, \"zero_offset_nm\": {g0}, \"zero_offset_unguarded_nm\": {b0}}}"
            ));
        }
    }
    println!("{table}");
    json.push_str("]}\n");
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .parent()
        .unwrap()
        .join("reliability");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("soft_start.json"), json).unwrap();
}

#[test]
fn a_reset_and_a_new_start_ramp_in_again() {
    let p = Params::chugh2018();
    let (config, ex) = STARTS[1];
    let plant = PlantSim::new(&p, config, ex, 5, &Options::default()).unwrap();
    let clock = SimClock::new();
    let bus = VirtualBus::new(clock.clone(), 5);
    let mut virt = VirtualDrive::SensoWheel(VirtualSensoWheel::new(Default::default()));
    if let VirtualDrive::SensoWheel(w) = &mut virt {
        // Far from the encoder's zero: every law wants full torque.
        w.inject_position_offset(3.0);
    }
    let sensor = TorqueSensorConfig::DEFAULT;
    let hil = HilBus::new(&bus, plant, virt, Some(sensor), PlantStart::OnEnable).unwrap();
    let l = Limits::default();
    let h = Haptic::<f64>::try_new(&p, &l, Kind::OpenLoop).unwrap();
    let c = Guarded::new(h, &SafetyConfig::DEFAULT, &l, p.ts).unwrap();
    let driver: Box<dyn MotorDriver> = Box::new(SensoWheel::new(SensoWheelConfig::default()));
    let mut s = Session::new(hil, driver, c, SupervisorConfig::default(), Some(sensor)).unwrap();
    type Host = Session<HilBus, Box<dyn MotorDriver>, Guarded<f64, Haptic<f64>>>;
    let run = |s: &mut Host, n: usize| {
        (0..n)
            .map(|_| {
                let t = s.bus().rig().next_tick();
                clock.advance_to(t);
                s.tick(clock.now()).sent.unwrap_or(0.0).abs()
            })
            .fold(0.0f64, f64::max)
    };
    s.start(&clock).unwrap();
    assert!(run(&mut s, 50) <= 1.0);
    // Ramped in: full torque (the open loop at 3 rad wants c_ref · 3 ≫ 7.5).
    assert!(run(&mut s, 300) > 7.0);
    s.reset();
    s.start(&clock).unwrap();
    let again = run(&mut s, 50);
    assert!(again <= 1.0, "{again}");
}
