//! The host's loop body: one period of controller + motor driver + torque
//! sensor + supervisor against a bus. `sbw run` calls [`Session::tick`]
//! once per period from its real-time loop; tests call it in simulated
//! time.
//!
//! # One period
//!
//! 1. Drain the bus without waiting (at most [`MAX_FRAMES_PER_TICK`]):
//!    each frame goes to the driver, or, with the sensor's id, through
//!    the E2E receiver ([`SensorCycle`]); a bus error is kept.
//! 2. The supervisor checks feedback, status, sensor, bus and the
//!    controller's own fault ([`Supervisor::observe`]).
//! 3. While running, the controller steps on the supervisor's measurement
//!    (`θ_mot` from the drive, `M_tb` from the sensor; held over a stale
//!    period); a fault it latches trips the supervisor too. A controller
//!    switch goes just before this step, on the same measurement
//!    ([`Session::tick_with`]).
//! 4. [`Supervisor::limit`] gives the torque to send (the ramp after a
//!    fault), the driver queues it; once the ramp is at zero the drive is
//!    disabled.
//!
//! No heap, no blocking, no panics in `tick` (a counting-allocator test
//! checks the first claim).

use std::time::Duration;

use sbw_core::control::{Controller, Measurement};

use crate::bus::{BusError, CanBus};
use crate::clock::Clock;
use crate::codec::torque_sensor::{TorqueSensorConfig, TorqueSensorReceiver};
use crate::driver::{DriveError, Feedback, MotorDriver};
use crate::e2e::{E2eError, E2eStatus};
use crate::latency::LatencyMeter;
use crate::supervisor::{
    ConfigError, Observation, SafeState, SensorCycle, Supervisor, SupervisorConfig, Trip,
    TripReason,
};

/// The most frames one period reads (a flooded bus cannot stall the loop;
/// what is left is read next period).
pub const MAX_FRAMES_PER_TICK: usize = 64;

/// Why a session could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SessionError {
    /// A supervisor setting.
    Supervisor(ConfigError),
    /// The torque-sensor configuration.
    Sensor(E2eError),
}

impl core::fmt::Display for SessionError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            SessionError::Supervisor(e) => e.fmt(f),
            SessionError::Sensor(e) => write!(f, "torque sensor: {e}"),
        }
    }
}

impl std::error::Error for SessionError {}

/// What a session received since it was built, by where each frame went.
/// A frame for nobody is counted, not an error (a shared bus carries other
/// nodes' traffic); a frame for the driver or the sensor that does not
/// decode or fails E2E reaches the supervisor, which trips on it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameCounts {
    /// Every frame read.
    pub received: u64,
    /// Taken by the motor driver (its ids, decodable or not).
    pub driver: u64,
    /// Torque-sensor frames classified `OK`.
    pub sensor_ok: u64,
    /// Torque-sensor frames classified `REPEATED` (same alive counter).
    pub sensor_repeated: u64,
    /// Torque-sensor frames classified `WRONGSEQUENCE` (counter jumped).
    pub sensor_wrong_sequence: u64,
    /// Torque-sensor frames classified `ERROR` (length, CRC, Data ID).
    pub sensor_error: u64,
    /// Frames for neither (another node's ids, unknown ids).
    pub unknown: u64,
    /// The last unknown frame's raw id.
    pub last_unknown_id: Option<u32>,
    /// Bus errors read (error frames, I/O errors).
    pub bus_errors: u64,
}

impl FrameCounts {
    fn sensor(&mut self, status: E2eStatus) {
        match status {
            E2eStatus::Ok => self.sensor_ok += 1,
            E2eStatus::Repeated => self.sensor_repeated += 1,
            E2eStatus::WrongSequence => self.sensor_wrong_sequence += 1,
            E2eStatus::Error => self.sensor_error += 1,
            E2eStatus::NoData => {}
        }
    }
}

impl core::fmt::Display for FrameCounts {
    /// `N frames: driver a, sensor OK b / REPEATED c / WRONGSEQUENCE d /
    /// ERROR e, unknown f (last 0x123), bus errors g`.
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "{} frames: driver {}, sensor OK {} / REPEATED {} / WRONGSEQUENCE {} / ERROR {}, unknown {}",
            self.received,
            self.driver,
            self.sensor_ok,
            self.sensor_repeated,
            self.sensor_wrong_sequence,
            self.sensor_error,
            self.unknown
        )?;
        if let Some(id) = self.last_unknown_id {
            write!(f, " (last 0x{id:03X})")?;
        }
        write!(f, ", bus errors {}", self.bus_errors)
    }
}

/// What happened in one period, for logging.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickReport {
    /// The period's time.
    pub at: Duration,
    /// The measurement `(θ_mot, M_tb)` the controller used (`None`: it did
    /// not step).
    pub measurement: Option<(f64, f64)>,
    /// The driver's newest feedback.
    pub feedback: Option<Feedback>,
    /// The controller's command (0 when it did not step).
    pub controller: f64,
    /// The torque sent to the drive (`None`: nothing sent).
    pub sent: Option<f64>,
    /// The torque sensor's classification this period.
    pub sensor: E2eStatus,
    /// The supervisor's state after the period.
    pub state: SafeState,
    /// The latched trip.
    pub fault: Option<Trip>,
    /// Frames read this period.
    pub frames: u32,
}

/// Controller + driver + sensor + supervisor on one bus; see the
/// [module docs](self).
#[derive(Debug)]
pub struct Session<B: CanBus, D: MotorDriver, C: Controller<f64>> {
    bus: B,
    driver: D,
    controller: C,
    supervisor: Supervisor,
    sensor: Option<TorqueSensorReceiver>,
    running: bool,
    counts: FrameCounts,
    /// Command-to-effect latency of the drive ([`crate::latency`]).
    latency: LatencyMeter,
}

impl<B: CanBus, D: MotorDriver, C: Controller<f64>> Session<B, D, C> {
    /// Assemble; `sensor: None` runs without a torque sensor (`M_tb` reads
    /// 0: for the open-loop controller on a drive without one).
    pub fn new(
        bus: B,
        driver: D,
        controller: C,
        supervisor: SupervisorConfig,
        sensor: Option<TorqueSensorConfig>,
    ) -> Result<Self, SessionError> {
        let sensor = match sensor {
            Some(cfg) => Some(TorqueSensorReceiver::new(cfg).map_err(SessionError::Sensor)?),
            None => None,
        };
        Ok(Session {
            bus,
            driver,
            controller,
            supervisor: Supervisor::new(supervisor).map_err(SessionError::Supervisor)?,
            sensor,
            running: false,
            counts: FrameCounts::default(),
            latency: LatencyMeter::new(),
        })
    }

    /// Bring the drive up and enable it (blocking, timed on `clock`), with
    /// controller, supervisor and E2E receiver reset. This is also how a
    /// latched fault is cleared: [`reset`](Self::reset) then `start`.
    pub fn start(&mut self, clock: &dyn Clock) -> Result<(), DriveError> {
        self.running = false;
        self.driver.bring_up(&mut self.bus, clock)?;
        self.driver.enable(&mut self.bus, clock)?;
        self.controller.reset();
        self.supervisor.reset();
        if let Some(s) = &mut self.sensor {
            s.reset();
        }
        self.running = true;
        Ok(())
    }

    /// Clear the latched fault (the explicit reset): supervisor and
    /// controller back to rest. The drive stays disabled until
    /// [`start`](Self::start).
    pub fn reset(&mut self) {
        self.supervisor.reset();
        self.controller.reset();
        self.running = false;
    }

    /// Disable the drive (zero torque, power stage off) and stop sending.
    pub fn stop(&mut self) -> Result<(), DriveError> {
        self.running = false;
        self.driver.disable(&mut self.bus)
    }

    /// One period at `now`; see the [module docs](self).
    pub fn tick(&mut self, now: Duration) -> TickReport {
        self.tick_with(now, |_, _| {})
    }

    /// [`tick`](Self::tick), calling `before_step` with the controller and
    /// this period's measurement just before the controller steps on it
    /// (only in a period in which it steps: running, no fault, a
    /// measurement). This is where a [`Haptic`](sbw_core::control::Haptic)
    /// switches bumplessly: `switch_to` wants the measurement of the
    /// period whose `step` follows, which is known only inside the period.
    /// A fault the switch latches in the incoming controller trips the
    /// supervisor as any controller fault does.
    ///
    /// ```
    /// # use std::time::Duration;
    /// # use sbw_can::bus::VirtualBus;
    /// # use sbw_can::clock::{Clock, SimClock};
    /// # use sbw_can::driver::{SensoWheel, SensoWheelConfig};
    /// # use sbw_can::hil::{HilBus, PlantSim, PlantStart, VirtualDrive, VirtualSensoWheel};
    /// # use sbw_can::session::Session;
    /// # use sbw_can::supervisor::{SafeState, SupervisorConfig};
    /// # use sbw_core::control::{Haptic, Kind, Limits};
    /// # use sbw_core::excitation::Excitation;
    /// # use sbw_core::params::Params;
    /// # use sbw_core::plant::Config;
    /// # use sbw_core::sim::Options;
    /// # let p = Params::chugh2018();
    /// # let ex = Excitation::Sine { amplitude: 0.1, hz: 1.0 };
    /// # let plant = PlantSim::new(&p, Config::Impedance, ex, 7, &Options::default()).unwrap();
    /// # let clock = SimClock::new();
    /// # let bus = VirtualBus::new(clock.clone(), 7);
    /// # let wheel = VirtualDrive::SensoWheel(VirtualSensoWheel::new(Default::default()));
    /// # let hil = HilBus::new(&bus, plant, wheel, None, PlantStart::OnEnable).unwrap();
    /// # let h = Haptic::<f64>::try_new(&p, &Limits::default(), Kind::Position).unwrap();
    /// # let driver = SensoWheel::new(SensoWheelConfig::default());
    /// # let mut s = Session::new(hil, driver, h, SupervisorConfig::default(), None).unwrap();
    /// # s.start(&clock).unwrap();
    /// # for _ in 0..100 {
    /// #     clock.advance(Duration::from_millis(1));
    /// #     s.tick(clock.now());
    /// # }
    /// clock.advance(Duration::from_millis(1));
    /// let r = s.tick_with(clock.now(), |h, m| {
    ///     let _ = h.switch_to(Kind::Torque, m);
    /// });
    /// assert_eq!(s.controller().active(), Kind::Torque);
    /// assert_eq!(r.state, SafeState::Running);
    /// ```
    pub fn tick_with<F>(&mut self, now: Duration, before_step: F) -> TickReport
    where
        F: FnOnce(&mut C, &Measurement<f64>),
    {
        let mut cycle = SensorCycle::NONE;
        let mut bus_error: Option<BusError> = None;
        let mut frames = 0u32;
        let sensor_id = self.sensor.map(|s| u32::from(s.config().id.as_raw()));
        let mut seen_seq = self.driver.feedback().map(|fb| fb.seq);
        for _ in 0..MAX_FRAMES_PER_TICK {
            match self.bus.try_receive() {
                Ok(Some(f)) => {
                    frames += 1;
                    self.counts.received += 1;
                    if self.driver.handle_frame(&f, now) {
                        self.counts.driver += 1;
                        // Every feedback frame is checked for plausibility
                        // as it comes: the period's observation sees only
                        // the latest, which would hide an implausible frame
                        // followed by a good one.
                        if let Some(fb) = self.driver.feedback() {
                            if Some(fb.seq) != seen_seq {
                                seen_seq = Some(fb.seq);
                                self.supervisor.feedback_frame(&fb);
                            }
                        }
                        continue;
                    }
                    match (&mut self.sensor, sensor_id) {
                        (Some(rx), Some(id)) if !f.is_extended() && f.raw_id() == id => {
                            let r = rx.receive(Some(&f));
                            self.counts.sensor(r.status);
                            cycle.add(&r);
                        }
                        _ => {
                            self.counts.unknown += 1;
                            self.counts.last_unknown_id = Some(f.raw_id());
                        }
                    }
                }
                Ok(None) => break,
                Err(e) if e.is_timeout() => break,
                Err(e) => {
                    self.counts.bus_errors += 1;
                    // Keep the most severe: a fatal error ends the reading.
                    if bus_error.is_none_or(|b| !b.is_fatal()) {
                        bus_error = Some(e);
                    }
                    if e.is_fatal() {
                        break;
                    }
                }
            }
        }
        if !self.running {
            return self.report(now, None, 0.0, None, cycle.status, frames);
        }

        let obs = Observation {
            now,
            feedback: self.driver.feedback(),
            status: Some((self.driver.status(), self.driver.status_timeout())),
            sensor: self.sensor.map(|_| cycle),
            bus_error,
            controller_fault: self.controller.signals().fault,
        };
        self.supervisor.observe(&obs);
        if let Some(fb) = &obs.feedback {
            self.latency.feedback(fb);
        }

        let mut measurement = None;
        let mut u = 0.0;
        if self.supervisor.state() == SafeState::Running {
            if let Some((theta, m_tb)) = self.supervisor.measurement() {
                let m = Measurement::new(theta, m_tb);
                before_step(&mut self.controller, &m);
                u = self.controller.step(&m);
                measurement = Some((theta, m_tb));
                if let Some(f) = self.controller.signals().fault {
                    self.supervisor.trip(TripReason::Controller(f), now);
                }
            }
        }
        let out = self.supervisor.limit(u);
        let bus_dead = bus_error.is_some_and(|e| e.is_fatal());
        let mut sent = None;
        if out.send && !bus_dead {
            match self.driver.command(&mut self.bus, out.m_mot) {
                Ok(()) => {
                    sent = Some(out.m_mot);
                    self.latency.sent(now, out.m_mot);
                }
                Err(e) => {
                    let reason = match e {
                        DriveError::Bus(b) if b.is_fatal() => TripReason::Bus(b),
                        _ => TripReason::SendFailed,
                    };
                    self.supervisor.trip(reason, now);
                }
            }
        }
        if out.disable {
            // Best effort: on a dead bus the drive's own watchdog takes over.
            let _ = self.driver.disable(&mut self.bus);
            self.running = false;
        }
        self.report(now, measurement, u, sent, cycle.status, frames)
    }

    fn report(
        &self,
        at: Duration,
        measurement: Option<(f64, f64)>,
        controller: f64,
        sent: Option<f64>,
        sensor: E2eStatus,
        frames: u32,
    ) -> TickReport {
        TickReport {
            at,
            measurement,
            feedback: self.driver.feedback(),
            controller,
            sent,
            sensor,
            state: self.supervisor.state(),
            fault: self.supervisor.fault(),
            frames,
        }
    }

    /// What the session received since it was built ([`FrameCounts`]).
    #[must_use]
    pub fn frame_counts(&self) -> FrameCounts {
        self.counts
    }

    /// Is the loop commanding the drive (started, not yet disabled)?
    #[must_use]
    pub fn is_running(&self) -> bool {
        self.running
    }

    /// The bus.
    #[must_use]
    pub fn bus(&self) -> &B {
        &self.bus
    }

    /// The bus (e.g. a [`HilBus`](crate::hil::HilBus)'s rig, to inject faults).
    pub fn bus_mut(&mut self) -> &mut B {
        &mut self.bus
    }

    /// The driver.
    #[must_use]
    pub fn driver(&self) -> &D {
        &self.driver
    }

    /// The controller.
    #[must_use]
    pub fn controller(&self) -> &C {
        &self.controller
    }

    /// The controller (e.g. to switch a `Haptic` bumplessly).
    pub fn controller_mut(&mut self) -> &mut C {
        &mut self.controller
    }

    /// The supervisor.
    #[must_use]
    pub fn supervisor(&self) -> &Supervisor {
        &self.supervisor
    }

    /// The drive's measured command-to-effect latency since the session
    /// was built ([`crate::latency`]).
    #[must_use]
    pub fn latency(&self) -> &LatencyMeter {
        &self.latency
    }
}
