//! The frozen-`M_tb` check (`sbw_can::supervisor`) against healthy closed
//! loops over the virtual bus: it must never trip a working loop. Both
//! presets, all three controllers, hands off, hands on (rigid arm and arm
//! impedance), and steering that drives the motor into saturation — the
//! case that trips a check on motor travel alone: the driver turning the
//! wheel against a constant `M_max` holds `M_tb` within one 0.01 Nm step
//! over tens of mrad.

use sbw_can::bus::VirtualBus;
use sbw_can::clock::SimClock;
use sbw_can::codec::torque_sensor::TorqueSensorConfig;
use sbw_can::driver::{SensoWheel, SensoWheelConfig};
use sbw_can::hil::{HilBus, PlantSim, PlantStart, VirtualDrive, VirtualSensoWheel};
use sbw_can::session::Session;
use sbw_can::supervisor::{SupervisorConfig, TripReason};
use sbw_core::control::{Haptic, Kind, Limits};
use sbw_core::excitation::Excitation;
use sbw_core::params::Params;
use sbw_core::plant::Config;
use sbw_core::sim::Options;

const PERIODS: usize = 5000;

/// The largest |M_mot| applied, and the fault that latched, if any.
fn run(p: &Params, config: Config, kind: Kind, ex: Excitation) -> (f64, Option<TripReason>) {
    let limits = Limits {
        quantum: Some(Limits::SENSO_QUANTUM),
        ..Limits::default()
    };
    let opts = Options {
        limits,
        ..Options::default()
    };
    let plant = PlantSim::new(p, config, ex, 3, &opts).unwrap();
    let clock = SimClock::new();
    let bus = VirtualBus::new(clock.clone(), 3);
    let wheel = VirtualDrive::SensoWheel(VirtualSensoWheel::new(Default::default()));
    let sensor = TorqueSensorConfig::DEFAULT;
    let hil = HilBus::new(&bus, plant, wheel, Some(sensor), PlantStart::OnEnable).unwrap();
    let h = Haptic::<f64>::try_new(p, &limits, kind).unwrap();
    let driver = SensoWheel::new(SensoWheelConfig::default());
    let mut s = Session::new(hil, driver, h, SupervisorConfig::default(), Some(sensor)).unwrap();
    s.start(&clock).unwrap();
    let mut peak = 0.0f64;
    for _ in 0..PERIODS {
        let t = s.bus().rig().next_tick();
        clock.advance_to(t);
        if let Some(f) = s.tick(t).fault {
            return (peak, Some(f.reason));
        }
        peak = peak.max(s.bus().rig().last().m_mot_applied.abs());
    }
    (peak, None)
}

#[test]
fn frozen_m_tb_check_never_trips_a_working_loop() {
    // Hands on: the intended angle [rad]; hands off and rigid: a wheel or
    // arm torque [Nm].
    let excitations = [
        Excitation::Sine {
            amplitude: 2.0,
            hz: 0.2,
        },
        Excitation::Noise {
            rms: 0.5,
            cutoff_hz: 1.0,
        },
        Excitation::Step {
            amplitude: 1.0,
            t0: 0.2,
        },
    ];
    let mut saturated = 0;
    for p in [Params::chugh2018(), Params::start()] {
        for config in Config::ALL {
            for kind in Kind::ALL {
                for ex in excitations {
                    let (peak, fault) = run(&p, config, kind, ex);
                    assert!(
                        !matches!(fault, Some(TripReason::Frozen(_))),
                        "{config:?} {kind} {ex:?}: {fault:?}"
                    );
                    saturated += usize::from(peak >= Limits::default().m_max);
                }
            }
        }
    }
    // The set must contain the case the command condition is there for.
    assert!(saturated > 0, "no run drove the motor into saturation");
}
