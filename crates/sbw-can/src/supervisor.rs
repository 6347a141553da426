//! The safety supervisor: decides every period whether the loop may run,
//! and if not, takes the motor to a safe state.
//!
//! # What it watches (one [`Observation`] per period)
//!
//! | check | trips when | reason |
//! |---|---|---|
//! | drive feedback | no fresh sample (unchanged [`Feedback::seq`]) for [`feedback_timeout_cycles`](SupervisorConfig::feedback_timeout_cycles) consecutive periods (default 3) | [`TripReason::FeedbackTimeout`] |
//! | drive status | the last status (SENSO 0x210, ODrive heartbeat) older than the driver's [`status_timeout`](crate::driver::MotorDriver::status_timeout) | [`TripReason::StatusTimeout`] |
//! | drive state | the drive reports an error word, another mode, left ON, or sent an undecodable frame | [`TripReason::Drive`] |
//! | torque sensor E2E | a corrupted frame (`ERROR`) in [`e2e_error_limit`](SupervisorConfig::e2e_error_limit) consecutive periods (default 1: at once) | [`TripReason::TorqueSensor`] |
//! | torque sensor freshness | no `OK` sample (`NODATA`, `REPEATED`, `WRONGSEQUENCE`) for [`sensor_timeout_cycles`](SupervisorConfig::sensor_timeout_cycles) periods (default 3) | [`TripReason::TorqueSensor`] with the last status |
//! | torque sensor diagnosis | the sensor flags itself faulty or saturated, or sends the invalid marker | [`TripReason::SensorDiagnosis`] |
//! | plausibility | a non-finite value; \|M_tb\| beyond the sensor range; an angle step faster than [`max_rate`](SupervisorConfig::max_rate) (each feedback frame as it arrives, [`feedback_frame`](SupervisorOf::feedback_frame), and the period's latest) | [`TripReason::NonFinite`], [`TripReason::OutOfRange`], [`TripReason::AngleJump`] |
//! | torque sensor stuck | every fresh `M_tb` bit-for-bit the same while the motor turned 0.05 rad and the command spanned 1 Nm ([`frozen_m_tb`](SupervisorConfig::frozen_m_tb)) | [`TripReason::Frozen`] |
//! | controller | the controller latched its own plausibility fault | [`TripReason::Controller`] |
//! | bus | bus-off or an operating-system error ([`BusFaultOf::is_fatal`]) | [`TripReason::Bus`] |
//!
//! Stale periods that have not timed out yet reuse the last good value
//! (the controller keeps running on a held measurement for at most
//! `timeout − 1` periods). A lost sensor frame costs two stale periods:
//! the one without a frame (`NODATA`) and the next, whose counter jumped
//! (`WRONGSEQUENCE`, not used, see
//! [`TorqueSensorConfig::DEFAULT`](crate::codec::torque_sensor::TorqueSensorConfig::DEFAULT));
//! with the default of 3 one lost frame is tolerated, two are not.
//!
//! # The frozen-`M_tb` check
//!
//! A torque sensor can fail to a constant, plausible value while its alive
//! counter and CRC stay valid (a frozen converter, a stale buffer in its
//! firmware): E2E cannot see it, and the value is in range. Under position
//! control the loop then holds the reference angle the frozen value gives,
//! and the motor torque rises against the driver towards `M_max` (the fault
//! matrix measures it). The check ([`FrozenCheck`]) trips when every fresh
//! sample since a value first came has had exactly its bits while the
//! motor angle moved 0.05 rad from where it was then **and** the command
//! spanned 1 Nm.
//!
//! Why a working loop cannot do both: the torsion bar is stiff (c_tb ≈
//! 900–1000 Nm/rad; one 0.01 Nm step of the rig's sensor is 10 µrad of
//! twist), so wheel and motor turn together and `M_tb` is what the motor
//! side, `J_mot θ̈ + b_mot ω + M_mot`, and the wheel side (the wheel's
//! inertia and damping, and the driver's hand) both balance. A change of
//! the command by ΔM with `M_tb` constant must be taken up by the motor
//! alone: an acceleration change ΔM / J_mot (≈ 210 rad/s² per Nm), which
//! the wheel side, turning with it, could only follow with a change of the
//! hand's torque of `(J_s + J_arm) / J_mot` ≈ 27 times ΔM, or a speed
//! change ΔM / b_mot (5–11 rad/s per Nm). The command condition is what
//! makes the check sound: a driver turning the wheel against a saturated
//! motor does hold `M_tb` within one step over a long travel (motor torque
//! and speed constant), and travel alone would trip there. The travel
//! condition keeps a stuck sensor on a motor at rest (the stuck value is
//! then the true one) from counting. A sensor with noise dithers its
//! reading and never freezes; a stuck sensor that still adds noise is not
//! seen.
//!
//! # Safe state
//!
//! The first failing check latches a [`Trip`] (reason, period, time).
//! From then on [`limit`](SupervisorOf::limit) ignores the controller
//! and ramps the torque from the last command to zero at
//! [`ramp_slope`](SupervisorConfig::ramp_slope) (default 100 Nm/s, 75 ms
//! from the rated 7.5 Nm), then asks once for the drive to be disabled
//! ([`SafeState::Disabled`]). The trip stays latched, whatever later
//! periods look like, until [`reset`](SupervisorOf::reset); only the
//! first reason is kept (later ones are consequences).
//!
//! Everything here is `Copy` data and per-period O(1) arithmetic: no heap,
//! no panics, no std.
//!
//! # Host and firmware
//!
//! The types that carry a bus fault are generic over its operating-system
//! detail `Os` ([`BusFaultOf`]): [`SupervisorOf`], [`ObservationOf`],
//! [`TripOf`], [`TripReasonOf`]. With std, [`Supervisor`], [`Observation`],
//! [`Trip`] and [`TripReason`] are these with `std::io::ErrorKind`, the
//! detail of the host's [`BusError`](crate::bus::BusError). Firmware
//! without an operating system uses `SupervisorOf<Infallible>`
//! ([`BareBusFault`](crate::status::BareBusFault)).
//!
//! ```
//! use core::time::Duration;
//! use sbw_can::supervisor::{Observation, SafeState, Supervisor, SupervisorConfig, TripReason};
//!
//! let mut s = Supervisor::new(SupervisorConfig::default()).unwrap();
//! // Three periods without drive feedback: latched on the third.
//! for k in 0..3 {
//!     let obs = Observation::at(Duration::from_millis(k));
//!     s.observe(&obs);
//! }
//! assert!(matches!(s.fault().unwrap().reason, TripReason::FeedbackTimeout { .. }));
//! let out = s.limit(0.0);
//! assert_eq!(s.state(), SafeState::Disabled); // nothing to ramp from 0
//! assert!(out.disable);
//! s.reset();
//! assert_eq!(s.state(), SafeState::Running);
//! ```

use core::fmt;
use core::time::Duration;

use sbw_core::control::Signal;

use crate::codec::torque_sensor::{Reception, TorqueSample};
use crate::e2e::E2eStatus;
use crate::status::{BusFaultOf, DriveFault, DriveStatus, Feedback, OsErrorDetail};

/// The host's supervisor: bus faults carry `std::io::ErrorKind`.
#[cfg(feature = "std")]
pub type Supervisor = SupervisorOf<std::io::ErrorKind>;
/// The host's observation of one period.
#[cfg(feature = "std")]
pub type Observation = ObservationOf<std::io::ErrorKind>;
/// The host's latched trip.
#[cfg(feature = "std")]
pub type Trip = TripOf<std::io::ErrorKind>;
/// The host's trip reason.
#[cfg(feature = "std")]
pub type TripReason = TripReasonOf<std::io::ErrorKind>;

/// Why the supervisor went to the safe state. Small and `Copy`. `Os` is
/// the bus fault's operating-system detail ([`BusFaultOf`]); the host
/// names this [`TripReason`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TripReasonOf<Os> {
    /// No fresh drive feedback for this many consecutive periods.
    FeedbackTimeout {
        /// Periods without a fresh sample.
        cycles: u32,
    },
    /// The drive's status (SENSO 0x210, ODrive heartbeat) stopped.
    StatusTimeout,
    /// The drive reports a fault.
    Drive(DriveFault),
    /// The torque-sensor frame failed its E2E check (`Error`) or no fresh
    /// sample came for too long (the last status: `NoData`, `Repeated`,
    /// `WrongSequence`).
    TorqueSensor {
        /// The E2E classification that tripped.
        status: E2eStatus,
        /// Consecutive periods with that problem.
        cycles: u32,
    },
    /// The torque sensor flagged its own measurement (fault, saturated, or
    /// the invalid marker).
    SensorDiagnosis,
    /// A value is NaN or infinite.
    NonFinite(Signal),
    /// A value beyond its physical range (M_tb beyond the sensor range).
    OutOfRange(Signal),
    /// The motor angle moved faster than any motor can.
    AngleJump,
    /// A signal stayed bit-for-bit the same while the motor turned further
    /// than the signal can stay constant over (a sensor stuck at a
    /// plausible value, its frames still valid).
    Frozen(Signal),
    /// The controller latched its own plausibility fault.
    Controller(sbw_core::control::Fault),
    /// The bus is unusable (bus-off, interface gone).
    Bus(BusFaultOf<Os>),
    /// A command could not be sent or encoded (the drive error's text is
    /// logged by the caller; this keeps the fault `Copy`).
    SendFailed,
}

impl<Os> TripReasonOf<Os> {
    /// The reason as a number for logs and the live view (`/supervisor`'s
    /// `fault`; 0 is "no fault" there, never a reason). Stable: a new
    /// reason gets the next free number, none is reused.
    ///
    /// | code | reason |
    /// |---|---|
    /// | 1 | [`FeedbackTimeout`](Self::FeedbackTimeout) |
    /// | 2 | [`StatusTimeout`](Self::StatusTimeout) |
    /// | 3 | [`Drive`](Self::Drive) |
    /// | 4 | [`TorqueSensor`](Self::TorqueSensor) |
    /// | 5 | [`SensorDiagnosis`](Self::SensorDiagnosis) |
    /// | 6 | [`NonFinite`](Self::NonFinite) |
    /// | 7 | [`OutOfRange`](Self::OutOfRange) |
    /// | 8 | [`AngleJump`](Self::AngleJump) |
    /// | 9 | [`Frozen`](Self::Frozen) |
    /// | 10 | [`Controller`](Self::Controller) |
    /// | 11 | [`Bus`](Self::Bus) |
    /// | 12 | [`SendFailed`](Self::SendFailed) |
    #[must_use]
    pub const fn code(&self) -> u8 {
        match self {
            TripReasonOf::FeedbackTimeout { .. } => 1,
            TripReasonOf::StatusTimeout => 2,
            TripReasonOf::Drive(_) => 3,
            TripReasonOf::TorqueSensor { .. } => 4,
            TripReasonOf::SensorDiagnosis => 5,
            TripReasonOf::NonFinite(_) => 6,
            TripReasonOf::OutOfRange(_) => 7,
            TripReasonOf::AngleJump => 8,
            TripReasonOf::Frozen(_) => 9,
            TripReasonOf::Controller(_) => 10,
            TripReasonOf::Bus(_) => 11,
            TripReasonOf::SendFailed => 12,
        }
    }
}

impl<Os: OsErrorDetail> fmt::Display for TripReasonOf<Os> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TripReasonOf::FeedbackTimeout { cycles } => {
                write!(f, "no drive feedback for {cycles} periods")
            }
            TripReasonOf::StatusTimeout => f.write_str("drive status (heartbeat) timed out"),
            TripReasonOf::Drive(d) => write!(f, "drive fault: {d}"),
            TripReasonOf::TorqueSensor { status, cycles } => {
                write!(f, "torque sensor E2E {status} for {cycles} periods")
            }
            TripReasonOf::SensorDiagnosis => {
                f.write_str("torque sensor reports its measurement invalid or saturated")
            }
            TripReasonOf::NonFinite(s) => write!(f, "{} is not finite", s.name()),
            TripReasonOf::OutOfRange(s) => write!(f, "{} beyond its range", s.name()),
            TripReasonOf::AngleJump => f.write_str("implausible motor angle jump"),
            TripReasonOf::Frozen(s) => write!(f, "{} frozen while the motor turned", s.name()),
            TripReasonOf::Controller(c) => write!(f, "controller fault: {c}"),
            TripReasonOf::Bus(e) => write!(f, "CAN bus: {e}"),
            TripReasonOf::SendFailed => f.write_str("a drive command could not be sent"),
        }
    }
}

/// A latched trip: why, and when it was detected. The host names this
/// [`Trip`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TripOf<Os> {
    /// Why.
    pub reason: TripReasonOf<Os>,
    /// The period (counted from the last reset, 0-based) it was detected in.
    pub tick: u64,
    /// The time of that period's observation.
    pub at: Duration,
}

impl<Os: OsErrorDetail> fmt::Display for TripOf<Os> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} (period {}, t = {:.3} s)",
            self.reason,
            self.tick,
            self.at.as_secs_f64()
        )
    }
}

/// Supervisor settings (checked once by [`SupervisorConfig::validate`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SupervisorConfig {
    /// The loop period (default 1 ms).
    pub ts: Duration,
    /// Periods without fresh drive feedback before the fault (default 3).
    pub feedback_timeout_cycles: u32,
    /// Periods without a fresh `OK` torque sample before the fault
    /// (default 3).
    pub sensor_timeout_cycles: u32,
    /// Consecutive periods with a corrupted (`ERROR`) sensor frame before
    /// the fault (default 1).
    pub e2e_error_limit: u32,
    /// The torque sensor's measuring range \[Nm\] (default 20): |M_tb| above
    /// is implausible.
    pub m_tb_range: f64,
    /// The fastest plausible motor rate \[rad/s\] (default 50, ≈ 2900°/s,
    /// beyond any hand on a wheel): an angle step larger than `max_rate`
    /// times the time since the last sample plus
    /// [`angle_tolerance`](Self::angle_tolerance) is a glitch.
    pub max_rate: f64,
    /// Slack for the angle-step check \[rad\] (default 0.001: a few encoder
    /// increments).
    pub angle_tolerance: f64,
    /// The frozen-`M_tb` check (default
    /// [`FrozenCheck::DEFAULT`]: 0.05 rad and 1 Nm; `None`: off): every
    /// fresh torque sample bit-for-bit equal while the motor turned and the
    /// command changed that much is a sensor stuck at a plausible value
    /// ([`TripReason::Frozen`]). See the
    /// [module docs](self#the-frozen-m_tb-check) for why a working loop
    /// cannot do that.
    pub frozen_m_tb: Option<FrozenCheck>,
    /// The slope of the ramp to zero \[Nm/s\] (default 100).
    pub ramp_slope: f64,
}

impl Default for SupervisorConfig {
    fn default() -> Self {
        SupervisorConfig {
            ts: Duration::from_millis(1),
            feedback_timeout_cycles: 3,
            sensor_timeout_cycles: 3,
            e2e_error_limit: 1,
            m_tb_range: 20.0,
            max_rate: 50.0,
            angle_tolerance: 1e-3,
            frozen_m_tb: Some(FrozenCheck::DEFAULT),
            ramp_slope: 100.0,
        }
    }
}

/// The thresholds of the frozen-`M_tb` check
/// ([module docs](self#the-frozen-m_tb-check)): a fresh torque sample with
/// the same bits as every one since that value first came, while the motor
/// angle is `travel` from where it was then and the command has spanned
/// `command` since, trips [`TripReason::Frozen`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrozenCheck {
    /// Motor travel \[rad\], > 0.
    pub travel: f64,
    /// Span of the torque command (max − min) \[Nm\], > 0.
    pub command: f64,
}

impl FrozenCheck {
    /// 0.05 rad (2.9°) and 1 Nm.
    pub const DEFAULT: FrozenCheck = FrozenCheck {
        travel: 0.05,
        command: 1.0,
    };
}

/// A setting out of range.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ConfigError {
    /// The field.
    pub field: &'static str,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "supervisor setting `{}` out of range", self.field)
    }
}

#[cfg(feature = "std")]
impl std::error::Error for ConfigError {}

impl SupervisorConfig {
    /// Every count ≥ 1, every value finite and > 0 (tolerance ≥ 0; the
    /// frozen-`M_tb` thresholds, when set, > 0).
    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = |field| Err(ConfigError { field });
        if self.ts.is_zero() {
            return bad("ts");
        }
        if self.feedback_timeout_cycles == 0 {
            return bad("feedback_timeout_cycles");
        }
        if self.sensor_timeout_cycles == 0 {
            return bad("sensor_timeout_cycles");
        }
        if self.e2e_error_limit == 0 {
            return bad("e2e_error_limit");
        }
        for (field, v) in [
            ("m_tb_range", self.m_tb_range),
            ("max_rate", self.max_rate),
            ("ramp_slope", self.ramp_slope),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(field);
            }
        }
        if !(self.angle_tolerance.is_finite() && self.angle_tolerance >= 0.0) {
            return bad("angle_tolerance");
        }
        if let Some(f) = self.frozen_m_tb {
            if !(f.travel.is_finite() && f.travel > 0.0) {
                return bad("frozen_m_tb.travel");
            }
            if !(f.command.is_finite() && f.command > 0.0) {
                return bad("frozen_m_tb.command");
            }
        }
        Ok(())
    }
}

/// This period's torque-sensor outcome, folded from every frame received
/// in the period (usually one).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorCycle {
    /// The worst classification seen: `Error` > `WrongSequence` >
    /// `Repeated` > `Ok`; `NoData` when no frame came.
    pub status: E2eStatus,
    /// The last fresh `OK` sample, or the decode problem of an intact frame
    /// (the invalid marker).
    pub sample: Option<Result<TorqueSample, crate::DecodeError>>,
}

impl SensorCycle {
    /// Nothing received yet this period.
    pub const NONE: SensorCycle = SensorCycle {
        status: E2eStatus::NoData,
        sample: None,
    };

    fn rank(s: E2eStatus) -> u8 {
        match s {
            E2eStatus::NoData => 0,
            E2eStatus::Ok => 1,
            E2eStatus::Repeated => 2,
            E2eStatus::WrongSequence => 3,
            E2eStatus::Error => 4,
        }
    }

    /// Fold in one received frame's classification.
    pub fn add(&mut self, r: &Reception) {
        if Self::rank(r.status) > Self::rank(self.status) {
            self.status = r.status;
        }
        if r.sample.is_some() {
            self.sample = r.sample;
        }
    }
}

/// What the supervisor sees in one period. The host names this
/// [`Observation`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObservationOf<Os> {
    /// The time of this period.
    pub now: Duration,
    /// The driver's newest feedback ([`crate::driver::MotorDriver::feedback`]).
    pub feedback: Option<Feedback>,
    /// The driver's status, and how old it may be.
    pub status: Option<(DriveStatus, Duration)>,
    /// The torque sensor this period (`None`: no sensor is supervised).
    pub sensor: Option<SensorCycle>,
    /// A bus error met while receiving this period.
    pub bus_error: Option<BusFaultOf<Os>>,
    /// The controller's latched fault, if any.
    pub controller_fault: Option<sbw_core::control::Fault>,
}

impl<Os> ObservationOf<Os> {
    /// Nothing observed at `now` (fill in the fields that apply).
    #[must_use]
    pub const fn at(now: Duration) -> Self {
        ObservationOf {
            now,
            feedback: None,
            status: None,
            sensor: None,
            bus_error: None,
            controller_fault: None,
        }
    }
}

/// Where the supervisor is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SafeState {
    /// No fault: the controller's command goes to the drive.
    Running,
    /// Fault latched: the torque ramps to zero.
    Ramping,
    /// Fault latched, torque zero, drive disabled (or asked to be).
    Disabled,
}

impl fmt::Display for SafeState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            SafeState::Running => "running",
            SafeState::Ramping => "ramping",
            SafeState::Disabled => "disabled",
        })
    }
}

/// What to do with the drive this period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Output {
    /// The torque to command `M_mot` \[Nm\].
    pub m_mot: f64,
    /// Send `m_mot` (false once disabled).
    pub send: bool,
    /// Disable the drive now (true in exactly one period per fault).
    pub disable: bool,
}

/// The supervisor's staleness counters after a period: how close each
/// timeout is to tripping (each resets on a fresh value; the trip comes
/// when it reaches its limit in [`SupervisorConfig`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counters {
    /// Consecutive periods without fresh drive feedback.
    pub missed_feedback: u32,
    /// Consecutive periods without an `OK` torque-sensor sample.
    pub stale_sensor: u32,
    /// Consecutive periods with a corrupted torque-sensor frame.
    pub e2e_errors: u32,
}

/// A run of equal `M_tb` samples (the frozen-`M_tb` check).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Frozen {
    m_tb: f64,
    theta: f64,
    command: (f64, f64),
}

/// The supervisor's state; see the [module docs](self). `Os` is the bus
/// fault's operating-system detail ([`BusFaultOf`]); the host names this
/// [`Supervisor`].
#[derive(Clone, Copy, Debug)]
pub struct SupervisorOf<Os> {
    cfg: SupervisorConfig,
    ramp_step: f64,
    tick: u64,
    fault: Option<TripOf<Os>>,
    state: SafeState,
    last_command: f64,
    last_seq: Option<u32>,
    missed_feedback: u32,
    stale_sensor: u32,
    e2e_errors: u32,
    good_theta: Option<(f64, Duration)>,
    /// The `M_tb` value the fresh samples have all had since it first
    /// came, the motor angle then, and the least and greatest command
    /// since.
    frozen: Option<Frozen>,
    measurement: Option<(f64, f64)>,
    m_tb: Option<f64>,
    now: Duration,
}

impl<Os: Copy> SupervisorOf<Os> {
    /// A supervisor in [`SafeState::Running`], nothing seen yet.
    pub fn new(cfg: SupervisorConfig) -> Result<Self, ConfigError> {
        cfg.validate()?;
        Ok(Self::fresh(cfg))
    }

    /// Running, nothing seen, for an already validated `cfg`.
    fn fresh(cfg: SupervisorConfig) -> Self {
        SupervisorOf {
            cfg,
            ramp_step: cfg.ramp_slope * cfg.ts.as_secs_f64(),
            tick: 0,
            fault: None,
            state: SafeState::Running,
            last_command: 0.0,
            last_seq: None,
            missed_feedback: 0,
            stale_sensor: 0,
            e2e_errors: 0,
            good_theta: None,
            frozen: None,
            measurement: None,
            m_tb: None,
            now: Duration::ZERO,
        }
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &SupervisorConfig {
        &self.cfg
    }

    /// The latched fault.
    #[must_use]
    pub fn fault(&self) -> Option<TripOf<Os>> {
        self.fault
    }

    /// Where the supervisor is.
    #[must_use]
    pub fn state(&self) -> SafeState {
        self.state
    }

    /// The staleness counters ([`Counters`]).
    #[must_use]
    pub fn counters(&self) -> Counters {
        Counters {
            missed_feedback: self.missed_feedback,
            stale_sensor: self.stale_sensor,
            e2e_errors: self.e2e_errors,
        }
    }

    /// Periods observed since the last reset.
    #[must_use]
    pub fn ticks(&self) -> u64 {
        self.tick
    }

    /// The measurement `(θ_mot, M_tb)` to control with this period: the
    /// freshest good values, held over stale periods; `None` until both
    /// arrived once (or when no sensor is supervised and no feedback came:
    /// then `M_tb` reads 0).
    #[must_use]
    pub fn measurement(&self) -> Option<(f64, f64)> {
        self.measurement
    }

    /// Clear the latched fault and every counter: back to
    /// [`SafeState::Running`] with a zero last command. The caller brings
    /// the drive up again before commanding torque.
    pub fn reset(&mut self) {
        // `new` validated the same configuration already.
        *self = Self::fresh(self.cfg);
    }

    /// Latch `reason` at this period unless a fault is latched already.
    pub fn trip(&mut self, reason: TripReasonOf<Os>, now: Duration) {
        if self.fault.is_none() {
            self.fault = Some(TripOf {
                reason,
                tick: self.tick,
                at: now,
            });
            self.state = SafeState::Ramping;
        }
    }

    /// Check one period; returns the latched fault (new or old).
    pub fn observe(&mut self, o: &ObservationOf<Os>) -> Option<TripOf<Os>> {
        self.now = o.now;
        if let Some(reason) = self.first_failure(o) {
            self.trip(reason, o.now);
        }
        self.tick += 1;
        self.fault
    }

    /// Check one drive feedback sample as its frame arrives, before the
    /// period's [`observe`](Self::observe): the plausibility checks of the
    /// module table (finite values, the angle step against
    /// [`max_rate`](SupervisorConfig::max_rate)) against the last good
    /// sample, latching the trip at once. [`observe`](Self::observe) sees
    /// only the period's latest sample, so a loop that reads several
    /// feedback frames in one period (a drive answering twice, a stale or
    /// corrupted frame from another node, a backlog after a stall) calls
    /// this for each: an implausible frame followed by a plausible one
    /// within the period is then still caught, not overwritten unseen.
    ///
    /// Each frame is judged against the last period's good sample, with
    /// the time since it, exactly as `observe` judges the latest: frames
    /// stamped with the time they were read (a backlog read at once after
    /// a stall carries one time) cannot be judged against each other, and
    /// the good sample moves only in `observe`. Before the first period
    /// nothing is judged. The freshness count stays with `observe`.
    pub fn feedback_frame(&mut self, fb: &Feedback) -> Option<TripOf<Os>> {
        if self.fault.is_none() {
            if let Some(reason) = self.implausible(fb) {
                self.trip(reason, fb.at);
            }
        }
        self.fault
    }

    /// The plausibility of the feedback sample `fb` against the last good
    /// one.
    fn implausible(&self, fb: &Feedback) -> Option<TripReasonOf<Os>> {
        for (s, v) in [
            (Signal::ThetaMot, fb.theta_mot),
            (Signal::OmegaMot, fb.omega_mot),
            (Signal::Command, fb.m_mot.unwrap_or(0.0)),
        ] {
            if !v.is_finite() {
                return Some(TripReasonOf::NonFinite(s));
            }
        }
        if let Some((prev, at)) = self.good_theta {
            let dt = fb.at.saturating_sub(at).as_secs_f64();
            let allowed = self.cfg.max_rate * dt + self.cfg.angle_tolerance;
            if (fb.theta_mot - prev).abs() > allowed {
                return Some(TripReasonOf::AngleJump);
            }
        }
        None
    }

    fn first_failure(&mut self, o: &ObservationOf<Os>) -> Option<TripReasonOf<Os>> {
        if let Some(e) = o.bus_error {
            if e.is_fatal() {
                return Some(TripReasonOf::Bus(e));
            }
        }
        if let Some((status, timeout)) = o.status {
            if let Some(d) = status.fault {
                return Some(TripReasonOf::Drive(d));
            }
            match status.updated_at {
                Some(t) if o.now.saturating_sub(t) <= timeout => {}
                _ => return Some(TripReasonOf::StatusTimeout),
            }
        }
        if let Some(c) = o.controller_fault {
            return Some(TripReasonOf::Controller(c));
        }

        // Drive feedback: freshness, then plausibility of a fresh sample.
        let mut theta = self.measurement.map(|m| m.0);
        match o.feedback {
            Some(fb) if Some(fb.seq) != self.last_seq => {
                self.last_seq = Some(fb.seq);
                self.missed_feedback = 0;
                if let Some(reason) = self.implausible(&fb) {
                    return Some(reason);
                }
                self.good_theta = Some((fb.theta_mot, fb.at));
                theta = Some(fb.theta_mot);
            }
            _ => {
                self.missed_feedback += 1;
                if self.missed_feedback >= self.cfg.feedback_timeout_cycles {
                    return Some(TripReasonOf::FeedbackTimeout {
                        cycles: self.missed_feedback,
                    });
                }
            }
        }

        // Torque sensor: corruption, freshness, diagnosis, range.
        let mut m_tb = self.m_tb;
        match o.sensor {
            None => m_tb = Some(0.0),
            Some(c) => {
                if c.status == E2eStatus::Error {
                    self.e2e_errors += 1;
                    if self.e2e_errors >= self.cfg.e2e_error_limit {
                        return Some(TripReasonOf::TorqueSensor {
                            status: E2eStatus::Error,
                            cycles: self.e2e_errors,
                        });
                    }
                } else {
                    self.e2e_errors = 0;
                }
                match c.sample {
                    Some(Ok(s)) => {
                        self.stale_sensor = 0;
                        if s.fault || s.saturated {
                            return Some(TripReasonOf::SensorDiagnosis);
                        }
                        if !s.m_tb.is_finite() {
                            return Some(TripReasonOf::NonFinite(Signal::MTb));
                        }
                        if s.m_tb.abs() > self.cfg.m_tb_range {
                            return Some(TripReasonOf::OutOfRange(Signal::MTb));
                        }
                        if self.frozen_while_turning(s.m_tb, theta) {
                            return Some(TripReasonOf::Frozen(Signal::MTb));
                        }
                        m_tb = Some(s.m_tb);
                    }
                    Some(Err(_)) => return Some(TripReasonOf::SensorDiagnosis),
                    None => {
                        self.stale_sensor += 1;
                        if self.stale_sensor >= self.cfg.sensor_timeout_cycles {
                            return Some(TripReasonOf::TorqueSensor {
                                status: c.status,
                                cycles: self.stale_sensor,
                            });
                        }
                    }
                }
            }
        }
        self.m_tb = m_tb;
        if let (Some(th), Some(m)) = (theta, m_tb) {
            self.measurement = Some((th, m));
        }
        None
    }

    /// The frozen-`M_tb` check on a fresh sample `m_tb` at motor angle
    /// `theta` (module docs): the same bits as every fresh sample since the
    /// run began, the motor that far from the angle then, and the command
    /// (the last one sent) spanning that much since.
    fn frozen_while_turning(&mut self, m_tb: f64, theta: Option<f64>) -> bool {
        let (Some(check), Some(theta)) = (self.cfg.frozen_m_tb, theta) else {
            return false;
        };
        let u = self.last_command;
        match &mut self.frozen {
            Some(f) if f.m_tb.to_bits() == m_tb.to_bits() => {
                f.command = (f.command.0.min(u), f.command.1.max(u));
                (theta - f.theta).abs() >= check.travel
                    && f.command.1 - f.command.0 >= check.command
            }
            _ => {
                self.frozen = Some(Frozen {
                    m_tb,
                    theta,
                    command: (u, u),
                });
                false
            }
        }
    }

    /// This period's command: the controller's `m_mot` while running (a
    /// non-finite one trips [`TripReason::NonFinite`]`(Command)` and is never
    /// passed on), else the next step of the ramp to zero, then nothing.
    pub fn limit(&mut self, m_mot: f64) -> Output {
        if self.state == SafeState::Running {
            if m_mot.is_finite() {
                self.last_command = m_mot;
                return Output {
                    m_mot,
                    send: true,
                    disable: false,
                };
            }
            self.trip(TripReasonOf::NonFinite(Signal::Command), self.now);
        }
        match self.state {
            SafeState::Ramping => {
                let m = self.last_command;
                let next = if m.abs() <= self.ramp_step {
                    0.0
                } else {
                    m - self.ramp_step.copysign(m)
                };
                self.last_command = next;
                if next == 0.0 {
                    self.state = SafeState::Disabled;
                    Output {
                        m_mot: 0.0,
                        send: true,
                        disable: true,
                    }
                } else {
                    Output {
                        m_mot: next,
                        send: true,
                        disable: false,
                    }
                }
            }
            _ => Output {
                m_mot: 0.0,
                send: false,
                disable: false,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The codes of the documented table (they are a log format: pinned).
    #[test]
    fn trip_codes_are_the_documented_ones() {
        let codes = [
            (TripReason::FeedbackTimeout { cycles: 3 }, 1),
            (TripReason::StatusTimeout, 2),
            (
                TripReason::TorqueSensor {
                    status: E2eStatus::NoData,
                    cycles: 3,
                },
                4,
            ),
            (TripReason::SensorDiagnosis, 5),
            (TripReason::NonFinite(Signal::MTb), 6),
            (TripReason::OutOfRange(Signal::MTb), 7),
            (TripReason::AngleJump, 8),
            (TripReason::Frozen(Signal::MTb), 9),
            (TripReason::Bus(crate::status::BusFaultOf::BusOff), 11),
            (TripReason::SendFailed, 12),
        ];
        for (reason, code) in codes {
            assert_eq!(reason.code(), code, "{reason}");
        }
        let mut s = Supervisor::new(SupervisorConfig::default()).unwrap();
        assert_eq!(s.counters(), Counters::default());
        s.trip(TripReason::AngleJump, Duration::ZERO);
        assert_eq!(s.fault().map(|t| t.reason.code()), Some(8));
    }

    fn fb(seq: u32, ms: u64, theta: f64) -> Feedback {
        Feedback {
            theta_mot: theta,
            omega_mot: 0.0,
            m_mot: Some(0.0),
            at: Duration::from_millis(ms),
            seq,
        }
    }

    #[test]
    fn ramp_reaches_zero_at_the_slope_then_disables_once() {
        let mut s = Supervisor::new(SupervisorConfig::default()).unwrap();
        assert_eq!(s.limit(2.0).m_mot, 2.0);
        s.trip(TripReason::StatusTimeout, Duration::ZERO);
        let mut n = 0;
        let mut disables = 0;
        loop {
            let o = s.limit(5.0); // the controller's value is ignored
            assert!(o.m_mot.abs() <= 2.0);
            disables += usize::from(o.disable);
            n += 1;
            if s.state() == SafeState::Disabled {
                break;
            }
        }
        assert_eq!(n, 20, "2 Nm at 0.1 Nm per period");
        assert!(!s.limit(1.0).send);
        assert_eq!(disables, 1);
    }

    #[test]
    fn angle_jump_scales_with_elapsed_time() {
        let mut s = Supervisor::new(SupervisorConfig::default()).unwrap();
        let mut o = Observation::at(Duration::ZERO);
        o.feedback = Some(fb(1, 0, 0.0));
        assert_eq!(s.observe(&o), None);
        // 0.04 rad in 1 ms: 40 rad/s < 50 rad/s + tolerance.
        o.feedback = Some(fb(2, 1, 0.04));
        assert_eq!(s.observe(&o), None);
        // 0.06 rad in 1 ms: a glitch.
        o.feedback = Some(fb(3, 2, 0.10));
        assert_eq!(s.observe(&o).unwrap().reason, TripReason::AngleJump);
    }

    #[test]
    fn bad_settings_are_named() {
        let bad = |c: SupervisorConfig| Supervisor::new(c).err().map(|e| e.field);
        let d = SupervisorConfig::default();
        assert_eq!(
            bad(SupervisorConfig {
                feedback_timeout_cycles: 0,
                ..d
            }),
            Some("feedback_timeout_cycles")
        );
        assert_eq!(
            bad(SupervisorConfig {
                ramp_slope: f64::NAN,
                ..d
            }),
            Some("ramp_slope")
        );
        for t in [0.0, -1.0, f64::INFINITY, f64::NAN] {
            let f = FrozenCheck::DEFAULT;
            assert_eq!(
                bad(SupervisorConfig {
                    frozen_m_tb: Some(FrozenCheck { travel: t, ..f }),
                    ..d
                }),
                Some("frozen_m_tb.travel"),
                "{t}"
            );
            assert_eq!(
                bad(SupervisorConfig {
                    frozen_m_tb: Some(FrozenCheck { command: t, ..f }),
                    ..d
                }),
                Some("frozen_m_tb.command"),
                "{t}"
            );
        }
        assert_eq!(
            bad(SupervisorConfig {
                frozen_m_tb: None,
                ..d
            }),
            None
        );
    }

    #[test]
    fn frozen_check_needs_travel_and_command_span_on_one_value() {
        let mut s = Supervisor::new(SupervisorConfig::default()).unwrap();
        // Off without a motor angle; the first sample starts the run.
        assert!(!s.frozen_while_turning(1.0, None));
        assert_eq!(s.frozen, None);
        s.last_command = 0.5;
        assert!(!s.frozen_while_turning(1.0, Some(0.0)));
        // Far enough, but the command has not moved (a saturated motor).
        assert!(!s.frozen_while_turning(1.0, Some(0.2)));
        // The command spans 1 Nm, but the motor is back near the start.
        s.last_command = 1.5;
        assert!(!s.frozen_while_turning(1.0, Some(0.049)));
        // Both.
        assert!(s.frozen_while_turning(1.0, Some(-0.05)));
        // One bit different: a new run from here, the span forgotten.
        assert!(!s.frozen_while_turning(1.0 + f64::EPSILON, Some(-0.05)));
        assert_eq!(
            s.frozen,
            Some(Frozen {
                m_tb: 1.0 + f64::EPSILON,
                theta: -0.05,
                command: (1.5, 1.5)
            })
        );
        assert!(!s.frozen_while_turning(1.0 + f64::EPSILON, Some(0.0)));
        s.last_command = 0.5;
        assert!(s.frozen_while_turning(1.0 + f64::EPSILON, Some(0.0)));
        // Switched off: never.
        let mut off = Supervisor::new(SupervisorConfig {
            frozen_m_tb: None,
            ..SupervisorConfig::default()
        })
        .unwrap();
        assert!(!off.frozen_while_turning(1.0, Some(0.0)));
        off.last_command = 5.0;
        assert!(!off.frozen_while_turning(1.0, Some(10.0)));
    }
}
