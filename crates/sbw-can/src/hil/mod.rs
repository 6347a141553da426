//! Hardware-in-the-loop: the rig simulated as CAN nodes. The host side
//! that drives it, a real rig or this one, is [`crate::session`].
//!
//! | type | side | what |
//! |---|---|---|
//! | [`PlantSim`] | rig | plant + human driver + sensors of sbw-core, motor torque from outside |
//! | [`VirtualSensoWheel`] | rig | the SENSO-Wheel's protocol: state machine, error word, CAN watchdog (0x0080) |
//! | [`VirtualODrive`] | rig | an ODrive axis: axis states, heartbeat, cyclic estimates, axis watchdog |
//! | [`VirtualTorqueSensor`] | rig | E2E-protected `M_tb` frames, with sensor-side faults |
//! | [`Rig`] | rig | all of the above on bus handles, one 1 ms period per [`Rig::tick`] (`sbw virtual-wheel` runs this on SocketCAN) |
//! | [`HilBus`] | host | the host's port on a [`VirtualBus`](crate::bus::VirtualBus) with a rig attached; waiting advances the rig |
//!
//! Everything is deterministic under [`SimClock`](crate::clock::SimClock):
//! the same seed and the same calls give the same frames, bit for bit.
//!
//! ```
//! use std::time::Duration;
//! use sbw_can::bus::VirtualBus;
//! use sbw_can::clock::{Clock, SimClock};
//! use sbw_can::codec::torque_sensor::TorqueSensorConfig;
//! use sbw_can::driver::{SensoWheel, SensoWheelConfig};
//! use sbw_can::hil::{HilBus, PlantSim, PlantStart, VirtualDrive, VirtualSensoWheel};
//! use sbw_can::session::Session;
//! use sbw_can::supervisor::{SafeState, SupervisorConfig};
//! use sbw_core::control::{Haptic, Kind, Limits};
//! use sbw_core::excitation::Excitation;
//! use sbw_core::params::Params;
//! use sbw_core::plant::Config;
//! use sbw_core::sim::Options;
//!
//! let p = Params::start();
//! let ex = Excitation::Sine { amplitude: 0.1, hz: 1.0 };
//! let plant = PlantSim::new(&p, Config::Impedance, ex, 7, &Options::default()).unwrap();
//! let clock = SimClock::new();
//! let bus = VirtualBus::new(clock.clone(), 7);
//! let wheel = VirtualDrive::SensoWheel(VirtualSensoWheel::new(Default::default()));
//! let sensor = TorqueSensorConfig::DEFAULT;
//! let hil = HilBus::new(&bus, plant, wheel, Some(sensor), PlantStart::OnEnable).unwrap();
//! let controller = Haptic::<f64>::try_new(&p, &Limits::default(), Kind::Position).unwrap();
//! let driver = SensoWheel::new(SensoWheelConfig::default());
//! let mut s = Session::new(hil, driver, controller, SupervisorConfig::default(), Some(sensor)).unwrap();
//! s.start(&clock).unwrap();
//! let mut steered = 0.0f64;
//! for _ in 0..500 {
//!     clock.advance(Duration::from_millis(1));
//!     let r = s.tick(clock.now());
//!     assert_eq!(r.state, SafeState::Running, "{:?}", r.fault);
//!     steered = steered.max(s.bus().rig().plant().state().theta_s.abs());
//! }
//! assert!(steered > 0.01); // the driver steers
//! ```

pub mod odrive;
pub mod plant;
pub mod rig;
pub mod sensowheel;
pub mod torque_sensor;

pub use odrive::{VirtualODrive, VirtualODriveConfig};
pub use plant::PlantSim;
pub use rig::{HilBus, PlantStart, Rig, RigSample, VirtualDrive};
pub use sensowheel::{VirtualSensoWheel, VirtualSensoWheelConfig};
pub use torque_sensor::VirtualTorqueSensor;
