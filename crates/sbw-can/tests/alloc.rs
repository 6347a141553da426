//! Zero heap allocations in the host's per-period path
//! ([`Session::tick`]: bus reads, driver, E2E receiver, supervisor,
//! controller, command) and in the virtual rig's period, for both drives,
//! through a fault and its ramp to the disabled state, counted by the
//! global allocator of `tests/support/counting_alloc.rs` (shared with the
//! workspace's `tests/alloc.rs`).
//!
//! Its own test binary with one `#[test]`; the allocator counts only on the
//! thread inside [`count`] (a thread-local flag), so the harness's own
//! threads — which allocate, e.g. to report a slow test on a loaded
//! machine, and once did add 4 to this figure — cannot. The virtual bus's
//! queues are warmed up before counting: a `VecDeque` grows to its working
//! size once, as a socket buffer is sized once.
#![allow(unsafe_code)]

use sbw_can::bus::{Faults, Filter, VirtualBus};
use sbw_can::clock::SimClock;
use sbw_can::codec::odrive::NodeId;
use sbw_can::codec::torque_sensor::TorqueSensorConfig;
use sbw_can::driver::{MotorDriver, ODrive, ODriveConfig, SensoWheel, SensoWheelConfig};
use sbw_can::hil::{
    HilBus, PlantSim, PlantStart, VirtualDrive, VirtualODrive, VirtualODriveConfig,
    VirtualSensoWheel,
};
use sbw_can::session::Session;
use sbw_can::supervisor::{SafeState, SupervisorConfig};
use sbw_core::control::{Haptic, Kind, Limits};
use sbw_core::excitation::Excitation;
use sbw_core::params::Params;
use sbw_core::plant::Config;
use sbw_core::sim::Options;

#[path = "support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::count;

const STEPS: usize = 20_000;

#[test]
fn session_and_rig_periods_never_allocate() {
    // The counter works: a Vec allocates once on the counting thread.
    assert_eq!(
        count(|| drop(std::hint::black_box(Vec::<u8>::with_capacity(8)))),
        1
    );

    let p = Params::start();
    let limits = Limits {
        quantum: Some(Limits::SENSO_QUANTUM),
        ..Limits::default()
    };
    let ex = Excitation::Noise {
        rms: 0.1,
        cutoff_hz: 2.0,
    };
    let node = NodeId::new(2).unwrap();
    let mut report = Vec::new();
    for senso in [true, false] {
        let plant = PlantSim::new(&p, Config::Impedance, ex, 5, &Options::default()).unwrap();
        let clock = SimClock::new();
        let bus = VirtualBus::new(clock.clone(), 5);
        let (virt, driver): (VirtualDrive, Box<dyn MotorDriver>) = if senso {
            (
                VirtualDrive::SensoWheel(VirtualSensoWheel::new(Default::default())),
                Box::new(SensoWheel::new(SensoWheelConfig::default())),
            )
        } else {
            (
                VirtualDrive::ODrive(VirtualODrive::new(VirtualODriveConfig::new(node))),
                Box::new(ODrive::new(ODriveConfig::new(node))),
            )
        };
        let sensor = TorqueSensorConfig::DEFAULT;
        let hil = HilBus::new(&bus, plant, virt, Some(sensor), PlantStart::OnEnable).unwrap();
        let h = Haptic::<f64>::try_new(&p, &limits, Kind::Position).unwrap();
        let mut s =
            Session::new(hil, driver, h, SupervisorConfig::default(), Some(sensor)).unwrap();
        s.start(&clock).unwrap();
        let step = |s: &mut Session<HilBus, Box<dyn MotorDriver>, Haptic<f64>>| {
            let t = s.bus().rig().next_tick();
            clock.advance_to(t);
            let r = std::hint::black_box(s.tick(t));
            // What `sbw run`'s per-period /supervisor and /latency records
            // read from the session.
            let sup = s.supervisor();
            std::hint::black_box((
                sup.counters(),
                sup.fault().map(|f| f.reason.code()),
                s.latency().last(),
            ));
            r
        };
        for _ in 0..1000 {
            step(&mut s);
        }
        // Prepared outside the counted region: the fault that ends the run.
        let drive = s.bus().drive_index();
        let filter = if senso {
            Filter::exact(0x211)
        } else {
            Filter::exact(node.can_id(0x09))
        };
        bus.set_faults(
            drive,
            Faults {
                only: Some(filter),
                ..Faults::NONE
            },
        );
        let n = count(|| {
            for k in 0..STEPS {
                if k == STEPS - 200 {
                    bus.drop_next(drive, 5);
                }
                let r = step(&mut s);
                if k < STEPS - 200 {
                    assert_eq!(r.state, SafeState::Running);
                }
            }
        });
        assert_eq!(s.supervisor().state(), SafeState::Disabled);
        report.push((if senso { "sensowheel" } else { "odrive" }, n));
    }
    println!("allocations over {STEPS} periods (session + rig, ending in a fault): {report:?}");
    for (name, n) in report {
        assert_eq!(n, 0, "{name}: {n} allocations in the per-period path");
    }
}
