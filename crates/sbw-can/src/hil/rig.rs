//! The simulated rig as bus nodes: plant + driver + sensors ([`PlantSim`]),
//! one virtual drive and the torque sensor, each on its own bus handle,
//! stepped every 1 ms by [`Rig::tick`]; and [`HilBus`], the host's port on
//! a virtual bus with such a rig attached, whose waiting advances the rig
//! in simulated time.
//!
//! # One rig period at `t_k`
//!
//! 1. The drive handles every frame received since the last period (the
//!    host's command of period k−1, sent right after it read `x_{k−1}`,
//!    control frames, requests) and answers.
//! 2. The plant finishes the previous period, `x_{k−1}` → `x_k`: for the
//!    first `latency` ZOH sub-steps with the torque the drive applied at
//!    its last cycle, then with the torque of the command just handled —
//!    the drive's current loop takes a CAN command at its next internal
//!    cycle, not a whole period later ([`Rig::with_latency`]; default one
//!    sub-step, 0.1 ms at the default 10 sub-steps).
//! 3. The sensors read `x_k` (one [`PlantSim::measure`]); the drive runs
//!    its watchdog and sends its cyclic frames (feedback of `x_k`), the
//!    torque sensor its E2E-protected `M_tb`.
//!
//! A host that runs after the rig in the same instant therefore reads
//! `x_k`, and its command acts from `t_k + latency·T_s/n`: `ClosedLoop`
//! with `latency_substeps = latency`. With `latency = n` (a whole period)
//! it is exactly the one-sample transport delay of `ClosedLoop` with
//! `delay_samples = 1`.
//!
//! # When the plant starts
//!
//! [`PlantStart`]: at once, when the drive first turns torque on (the
//! default: the driver's hands and the excitation start with the haptic
//! loop, so a run over the bus and a direct simulation start together), or
//! by an explicit [`Rig::start_plant`]. Before that, the plant rests and the
//! sensors report its noise-free quantised state.

use std::time::Duration;

use super::odrive::VirtualODrive;
use super::plant::PlantSim;
use super::sensowheel::VirtualSensoWheel;
use super::torque_sensor::VirtualTorqueSensor;
use crate::bus::{BusError, CanBus, Filter, NodeIndex, VirtualBus, VirtualNode};
use crate::clock::{Clock, SimClock};
use crate::codec::odrive::AxisState;
use crate::codec::sensowheel::DriveState;
use crate::CanFrame;

/// The drive a rig simulates.
#[derive(Clone, Copy, Debug)]
pub enum VirtualDrive {
    /// A SENSO-Wheel.
    SensoWheel(VirtualSensoWheel),
    /// An ODrive axis.
    ODrive(VirtualODrive),
}

impl VirtualDrive {
    fn handle(&mut self, f: &CanFrame, now: Duration, bus: &mut dyn CanBus) {
        match self {
            VirtualDrive::SensoWheel(d) => d.handle(f, now, bus),
            VirtualDrive::ODrive(d) => d.handle(f, now),
        }
    }

    fn cycle(&mut self, now: Duration, theta: f64, omega: f64, bus: &mut dyn CanBus) -> f64 {
        match self {
            VirtualDrive::SensoWheel(d) => d.cycle(now, theta, omega, bus),
            VirtualDrive::ODrive(d) => d.cycle(now, theta, omega, bus),
        }
    }

    /// The motor torque `M_mot` its current loop sets now for the command
    /// it holds, at motor angle `theta` and rate `omega`.
    #[must_use]
    pub fn torque_now(&self, theta: f64, omega: f64) -> f64 {
        match self {
            VirtualDrive::SensoWheel(d) => d.torque(theta, omega),
            VirtualDrive::ODrive(d) => d.torque_now(),
        }
    }

    /// Is torque on?
    #[must_use]
    pub fn is_on(&self) -> bool {
        match self {
            VirtualDrive::SensoWheel(d) => d.state() == DriveState::On,
            VirtualDrive::ODrive(d) => d.state() == AxisState::ClosedLoopControl,
        }
    }

    /// The motor torque `M_mot` applied in the last period.
    #[must_use]
    pub fn applied(&self) -> f64 {
        match self {
            VirtualDrive::SensoWheel(d) => d.applied(),
            VirtualDrive::ODrive(d) => d.applied(),
        }
    }
}

/// When the plant starts moving (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PlantStart {
    /// From the first period.
    Immediately,
    /// From the first period in which the drive's torque is on.
    OnEnable,
    /// When [`Rig::start_plant`] is called.
    Manual,
}

/// What the rig did in its last period.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RigSample {
    /// The period's time.
    pub at: Duration,
    /// The true plant state at the start of the period.
    pub plant: sbw_core::sim::PlantState,
    /// What the sensors read `(θ_mot, M_tb)`.
    pub reading: (f64, f64),
    /// The motor torque the drive applies from the period's start until a
    /// new command acts (after the drive limit).
    pub m_mot_applied: f64,
    /// Whether the plant stepped.
    pub stepped: bool,
}

/// The rig; see the [module docs](self).
#[derive(Debug)]
pub struct Rig<B: CanBus> {
    plant: PlantSim,
    drive: VirtualDrive,
    drive_bus: B,
    sensor: Option<(VirtualTorqueSensor, B)>,
    ts: Duration,
    next_tick: Duration,
    start: PlantStart,
    started: bool,
    last: RigSample,
    /// Sub-steps of the next period before a newly handled command acts.
    latency: u32,
    /// The plant owes the period that began at the last tick.
    owed: bool,
    /// The torque the drive applied at its last cycle, and the motor angle
    /// and rate it saw there.
    m_last: f64,
    motion_last: (f64, f64),
}

impl<B: CanBus> Rig<B> {
    /// A rig whose first period is at time zero. The sensor's bus handle
    /// gets an empty acceptance filter (a sensor listens to nothing).
    pub fn new(
        plant: PlantSim,
        drive: VirtualDrive,
        drive_bus: B,
        sensor: Option<(VirtualTorqueSensor, B)>,
        ts: Duration,
        start: PlantStart,
    ) -> Self {
        let sensor = sensor.map(|(s, mut b)| {
            let _ = b.set_filters(&[]);
            (s, b)
        });
        Rig {
            plant,
            drive,
            drive_bus,
            sensor,
            ts,
            next_tick: Duration::ZERO,
            started: start == PlantStart::Immediately,
            start,
            last: RigSample::default(),
            latency: 1,
            owed: false,
            m_last: 0.0,
            motion_last: (0.0, 0.0),
        }
    }

    /// How many ZOH sub-steps into a period a command handled at its start
    /// takes effect (module docs): 1 (the default) for a drive whose
    /// current loop picks up a CAN command at its next internal cycle, the
    /// plant's sub-step count for a drive that acts on it one whole period
    /// later; clamped to that count.
    #[must_use]
    pub fn with_latency(mut self, substeps: u32) -> Self {
        self.latency = substeps;
        self
    }

    /// The latency in sub-steps ([`Rig::with_latency`]).
    #[must_use]
    pub fn latency(&self) -> u32 {
        self.latency
    }

    /// The time of the next period.
    #[must_use]
    pub fn next_tick(&self) -> Duration {
        self.next_tick
    }

    /// Start the plant now ([`PlantStart::Manual`]; harmless otherwise).
    pub fn start_plant(&mut self) {
        self.started = true;
    }

    /// Has the plant started?
    #[must_use]
    pub fn plant_started(&self) -> bool {
        self.started
    }

    /// The plant.
    #[must_use]
    pub fn plant(&self) -> &PlantSim {
        &self.plant
    }

    /// The drive.
    #[must_use]
    pub fn drive(&self) -> &VirtualDrive {
        &self.drive
    }

    /// The drive, to inject faults.
    pub fn drive_mut(&mut self) -> &mut VirtualDrive {
        &mut self.drive
    }

    /// The SENSO-Wheel, if that is the drive.
    pub fn sensowheel_mut(&mut self) -> Option<&mut VirtualSensoWheel> {
        match &mut self.drive {
            VirtualDrive::SensoWheel(d) => Some(d),
            VirtualDrive::ODrive(_) => None,
        }
    }

    /// The ODrive, if that is the drive.
    pub fn odrive_mut(&mut self) -> Option<&mut VirtualODrive> {
        match &mut self.drive {
            VirtualDrive::ODrive(d) => Some(d),
            VirtualDrive::SensoWheel(_) => None,
        }
    }

    /// The torque sensor, to inject faults.
    pub fn sensor_mut(&mut self) -> Option<&mut VirtualTorqueSensor> {
        self.sensor.as_mut().map(|(s, _)| s)
    }

    /// The last period.
    #[must_use]
    pub fn last(&self) -> RigSample {
        self.last
    }

    /// Run one period at `now` (module docs) and schedule the next one
    /// period later.
    pub fn tick(&mut self, now: Duration) {
        // 1. Everything the drive received since the last period, at most a
        //    bounded number (a babbling host cannot stall the rig).
        for _ in 0..256 {
            match self.drive_bus.try_receive() {
                Ok(Some(f)) => self.drive.handle(&f, now, &mut self.drive_bus),
                Ok(None) => break,
                Err(BusError::Overrun) => {}
                Err(_) => break,
            }
        }
        // 2. Finish the period that began at the last tick: the drive's
        //    last-cycle torque for `latency` sub-steps, then the torque of
        //    what it just handled.
        if self.owed {
            let (theta, omega) = self.motion_last;
            let m_new = self.drive.torque_now(theta, omega);
            self.plant.step_split(self.m_last, m_new, self.latency);
        }
        if self.start == PlantStart::OnEnable && self.drive.is_on() {
            self.started = true;
        }
        // 3. Sensors and cyclic frames on x_k.
        let state = self.plant.state();
        let reading = if self.started {
            self.plant.measure()
        } else {
            self.plant.quiet_reading()
        };
        let m_mot = self
            .drive
            .cycle(now, reading.0, state.omega_mot, &mut self.drive_bus);
        if let Some((s, b)) = &mut self.sensor {
            s.cycle(reading.1, b);
        }
        // The plant steps through [t_k, t_k+1) at the next tick, when the
        // host's command of this period is known.
        self.owed = self.started;
        self.m_last = m_mot;
        self.motion_last = (reading.0, state.omega_mot);
        let lim = self.plant.drive_limit();
        let applied = if !self.started {
            0.0
        } else if m_mot.is_finite() {
            m_mot.clamp(-lim, lim)
        } else {
            0.0
        };
        self.last = RigSample {
            at: now,
            plant: state,
            reading,
            m_mot_applied: applied,
            stepped: self.started,
        };
        self.next_tick = now + self.ts;
    }

    /// Run every period due by `now` (each at its own time).
    pub fn run_until(&mut self, now: Duration) {
        while self.next_tick <= now {
            let t = self.next_tick;
            self.tick(t);
        }
    }
}

/// The host's port on a virtual bus with a [`Rig`] attached: a [`CanBus`]
/// whose reads first run every rig period due by the bus clock, and whose
/// blocking [`receive`](CanBus::receive) moves simulated time forward
/// period by period, so the rig answers while a driver waits in bring-up.
///
/// ```
/// use std::time::Duration;
/// use sbw_can::bus::VirtualBus;
/// use sbw_can::clock::{Clock, SimClock};
/// use sbw_can::driver::{MotorDriver, SensoWheel, SensoWheelConfig};
/// use sbw_can::hil::{HilBus, PlantSim, PlantStart, VirtualDrive, VirtualSensoWheel};
/// use sbw_core::excitation::Excitation;
/// use sbw_core::params::Params;
/// use sbw_core::plant::Config;
/// use sbw_core::sim::Options;
///
/// let p = Params::start();
/// let ex = Excitation::Sine { amplitude: 0.1, hz: 1.0 };
/// let plant = PlantSim::new(&p, Config::Impedance, ex, 1, &Options::default()).unwrap();
/// let clock = SimClock::new();
/// let bus = VirtualBus::new(clock.clone(), 1);
/// let drive = VirtualDrive::SensoWheel(VirtualSensoWheel::new(Default::default()));
/// let mut hil = HilBus::new(&bus, plant, drive, None, PlantStart::OnEnable).unwrap();
/// let mut d = SensoWheel::new(SensoWheelConfig::default());
/// d.bring_up(&mut hil, &clock).unwrap();
/// d.enable(&mut hil, &clock).unwrap();
/// assert!(hil.rig().drive().is_on());
/// assert!(clock.now() <= Duration::from_millis(10));
/// ```
#[derive(Debug)]
pub struct HilBus {
    host: VirtualNode,
    rig: Rig<VirtualNode>,
    clock: SimClock,
    bus: VirtualBus,
    drive_index: NodeIndex,
    sensor_index: Option<NodeIndex>,
}

impl HilBus {
    /// Attach nodes "host", "drive" and (with `sensor`) "torque-sensor" to
    /// `bus` and build the rig (1 ms period, first at time zero).
    pub fn new(
        bus: &VirtualBus,
        plant: PlantSim,
        drive: VirtualDrive,
        sensor: Option<crate::codec::torque_sensor::TorqueSensorConfig>,
        start: PlantStart,
    ) -> Result<Self, crate::e2e::E2eError> {
        let host = bus.add_node("host");
        let drive_node = bus.add_node("drive");
        let drive_index = drive_node.index();
        let (sensor, sensor_index) = match sensor {
            Some(cfg) => {
                let n = bus.add_node("torque-sensor");
                let i = n.index();
                (Some((VirtualTorqueSensor::new(cfg)?, n)), Some(i))
            }
            None => (None, None),
        };
        Ok(HilBus {
            host,
            rig: Rig::new(
                plant,
                drive,
                drive_node,
                sensor,
                Duration::from_millis(1),
                start,
            ),
            clock: bus.clock().clone(),
            bus: bus.clone(),
            drive_index,
            sensor_index,
        })
    }

    /// The rig's command latency in sub-steps ([`Rig::with_latency`]).
    #[must_use]
    pub fn with_latency(mut self, substeps: u32) -> Self {
        self.rig = self.rig.with_latency(substeps);
        self
    }

    /// The rig.
    #[must_use]
    pub fn rig(&self) -> &Rig<VirtualNode> {
        &self.rig
    }

    /// The rig, to inject faults.
    pub fn rig_mut(&mut self) -> &mut Rig<VirtualNode> {
        &mut self.rig
    }

    /// The virtual bus (fault injection, statistics).
    #[must_use]
    pub fn virtual_bus(&self) -> &VirtualBus {
        &self.bus
    }

    /// The host node's index.
    #[must_use]
    pub fn host_index(&self) -> NodeIndex {
        self.host.index()
    }

    /// The drive node's index.
    #[must_use]
    pub fn drive_index(&self) -> NodeIndex {
        self.drive_index
    }

    /// The torque-sensor node's index.
    #[must_use]
    pub fn sensor_index(&self) -> Option<NodeIndex> {
        self.sensor_index
    }

    /// The shared clock.
    #[must_use]
    pub fn clock(&self) -> &SimClock {
        &self.clock
    }
}

impl CanBus for HilBus {
    fn send(&mut self, frame: &CanFrame) -> Result<(), BusError> {
        self.host.send(frame)
    }

    fn receive(&mut self, timeout: Duration) -> Result<CanFrame, BusError> {
        let deadline = self.clock.now().saturating_add(timeout);
        loop {
            self.rig.run_until(self.clock.now());
            if let Some(f) = self.host.try_receive()? {
                return Ok(f);
            }
            let now = self.clock.now();
            if now >= deadline {
                return Err(BusError::Timeout);
            }
            // Wait for a frame, but no longer than the next rig period.
            let until = self.rig.next_tick().min(deadline);
            match self.host.receive(until.saturating_sub(now)) {
                Ok(f) => return Ok(f),
                Err(BusError::Timeout) => self.clock.advance_to(until),
                Err(e) => return Err(e),
            }
        }
    }

    fn try_receive(&mut self) -> Result<Option<CanFrame>, BusError> {
        self.rig.run_until(self.clock.now());
        self.host.try_receive()
    }

    fn set_filters(&mut self, filters: &[Filter]) -> Result<(), BusError> {
        self.host.set_filters(filters)
    }
}
