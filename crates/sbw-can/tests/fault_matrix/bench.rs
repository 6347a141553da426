//! The closed loop a fault is injected into: position control over the
//! virtual bus (the rig's 0.03 Nm quantum), one of the two drives, the
//! torque sensor, the driver doing what the [`Moment`] says, brought to
//! the moment's injection period.

use sbw_can::bus::{Filter, NodeIndex, VirtualBus};
use sbw_can::clock::SimClock;
use sbw_can::codec::odrive::{cmd, AxisState, NodeId};
use sbw_can::codec::sensowheel::{DriveState, FEEDBACK_ID};
use sbw_can::codec::torque_sensor::TorqueSensorConfig;
use sbw_can::driver::{DriveKind, MotorDriver, ODrive, ODriveConfig, SensoWheel, SensoWheelConfig};
use sbw_can::hil::{
    HilBus, PlantSim, PlantStart, RigSample, VirtualDrive, VirtualODrive, VirtualODriveConfig,
    VirtualSensoWheel,
};
use sbw_can::session::{Session, TickReport};
use sbw_can::supervisor::{SafeState, SupervisorConfig};
use sbw_core::control::{Guarded, Haptic, Kind, Limits, SafetyConfig};
use sbw_core::params::Params;
use sbw_core::plant::Config;
use sbw_core::sim::Options;

use crate::moment::{Moment, MANOEUVRE_PHASE};

/// The ODrive's node id.
pub const NODE: u8 = 3;
/// Periods of fault-free running before the injection (at least).
pub const WARM_UP: u64 = 500;

pub fn node() -> NodeId {
    NodeId::new(NODE).unwrap()
}

/// The controllers as `sbw run` steps them: guarded (soft start, limit-cycle
/// monitor; the 200 ms soft start is over long before the injection).
type Host = Session<HilBus, Box<dyn MotorDriver>, Guarded<f64, Haptic<f64>>>;

pub struct Bench {
    pub s: Host,
    pub clock: SimClock,
    pub kind: DriveKind,
    /// Host periods run since the last start.
    ticks: u64,
    /// The pending controller switch: at which period, to what.
    switch: Option<(u64, Kind)>,
}

impl Bench {
    /// Built, not started.
    pub fn build(kind: DriveKind, moment: Moment) -> Bench {
        let p = Params::chugh2018();
        let limits = Limits {
            quantum: Some(Limits::SENSO_QUANTUM),
            ..Limits::default()
        };
        let opts = Options {
            delay_samples: 1,
            limits,
            ..Options::default()
        };
        let plant = PlantSim::new(&p, Config::Impedance, moment.excitation(), 11, &opts).unwrap();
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
        let h = Guarded::new(h, &SafetyConfig::DEFAULT, &limits, p.ts).unwrap();
        let s = Session::new(hil, driver, h, SupervisorConfig::default(), Some(sensor)).unwrap();
        Bench {
            s,
            clock,
            kind,
            ticks: 0,
            switch: None,
        }
    }

    /// Started and run, fault-free, up to the moment's injection period:
    /// the next [`tick`](Self::tick) is the first one the fault can touch.
    pub fn running(kind: DriveKind, moment: Moment) -> Bench {
        let mut b = Bench::build(kind, moment);
        b.s.start(&b.clock).unwrap();
        b.ticks = 0;
        // The plant starts when the drive turns torque on, a fixed number
        // of periods before the first host period.
        let plant_lead = b.s.bus().rig().plant().steps();
        let inject = match moment {
            // The sine crosses zero every 500 plant periods.
            Moment::Manoeuvre => {
                WARM_UP + (500 + MANOEUVRE_PHASE - (WARM_UP + plant_lead) % 500) % 500
            }
            _ => WARM_UP,
        };
        b.switch = moment.switch().map(|(lead, k)| (inject - lead, k));
        while b.ticks < inject {
            let r = b.tick();
            assert_eq!(
                r.state,
                SafeState::Running,
                "{kind} {moment:?} warm-up: {:?}",
                r.fault
            );
        }
        let expected = match moment {
            Moment::FadeIn => Kind::Torque,
            _ => Kind::Position,
        };
        assert_eq!(
            b.s.controller().inner().active(),
            expected,
            "{kind} {moment:?}"
        );
        b
    }

    /// One host period at the rig's next period, with the scheduled
    /// controller switch in its period (on that period's measurement, just
    /// before the controller steps; not made if the controller does not
    /// step, i.e. a fault latched first).
    pub fn tick(&mut self) -> TickReport {
        let switch = match self.switch {
            Some((at, kind)) if at == self.ticks => {
                self.switch = None;
                Some(kind)
            }
            _ => None,
        };
        self.ticks += 1;
        let t = self.s.bus().rig().next_tick();
        self.clock.advance_to(t);
        match switch {
            None => self.s.tick(t),
            Some(kind) => self.s.tick_with(t, |h, m| {
                let _ = h.inner_mut().switch_to(kind, m);
            }),
        }
    }

    pub fn last(&self) -> RigSample {
        self.s.bus().rig().last()
    }

    pub fn hil(&mut self) -> &mut HilBus {
        self.s.bus_mut()
    }

    pub fn virtual_bus(&mut self) -> VirtualBus {
        self.hil().virtual_bus().clone()
    }

    pub fn sensor_index(&mut self) -> NodeIndex {
        self.hil().sensor_index().unwrap()
    }

    pub fn feedback_filter(&self) -> Filter {
        match self.kind {
            DriveKind::SensoWheel => Filter::exact(FEEDBACK_ID),
            DriveKind::ODrive => Filter::exact(node().can_id(cmd::GET_ENCODER_ESTIMATES)),
        }
    }

    pub fn drive_state(&self) -> String {
        match self.s.bus().rig().drive() {
            VirtualDrive::SensoWheel(w) => {
                format!("{:?} ({})", w.state(), w.errors()).to_uppercase()
            }
            VirtualDrive::ODrive(o) => format!("{:?} ({})", o.state(), o.error()),
        }
    }

    pub fn drive_disabled(&self) -> bool {
        match self.s.bus().rig().drive() {
            VirtualDrive::SensoWheel(w) => w.state() != DriveState::On,
            VirtualDrive::ODrive(o) => o.state() != AxisState::ClosedLoopControl,
        }
    }
}
