//! Motor drivers: the host side of a feedback motor's CAN protocol.
//!
//! | type | drive | protocol |
//! |---|---|---|
//! | [`MotorDriver`] | any | bring-up, enable, torque command, feedback, status, disable |
//! | [`SensoWheel`] | SENSODRIVE SENSO-Wheel | normal mode, 0x200/0x201 → 0x210/0x211 ([`crate::codec::sensowheel`]) |
//! | [`ODrive`] | ODrive (CANSimple) | Heartbeat, Set_Axis_State, Set_Controller_Mode, Set_Input_Torque, encoder estimates ([`crate::codec::odrive`]) |
//!
//! # Two halves: blocking set-up, non-blocking tick
//!
//! [`MotorDriver::bring_up`] and [`MotorDriver::enable`] run before the
//! loop. They send, wait for the drive's answer with a timeout measured on
//! the injected [`Clock`] (simulated time in tests), and fail with a
//! [`DriveError`] that says which node did not answer, or which error bits
//! it reports. Everything else is the 1 kHz tick: the caller drains the bus
//! without waiting and offers each frame to [`MotorDriver::handle_frame`];
//! [`MotorDriver::command`] queues this period's frame(s). None of these
//! blocks, allocates or fails on a bad frame — a frame that does not decode
//! is recorded as a [`DriveFault::BadFrame`] for the supervisor to judge.
//!
//! # Signs
//!
//! The API speaks the paper's quantities (SPEC §1): the motor angle θ_mot
//! and rate ω_mot in the drive's positive direction, and the motor torque
//! *command* `M_mot`, which enters the motor side with a minus sign
//! (`J_mot θ̈_mot = M_tb − M_mot − …`, eq. 2). A drive applies its torque
//! setpoint `τ` in its own positive direction, so `τ = −M_mot`, and the
//! torque a drive reports back is mapped to `M_mot = −τ` here. The
//! conversion lives in exactly one place per driver, next to the codec call.
//!
//! ```
//! use std::time::Duration;
//! use sbw_can::bus::VirtualBus;
//! use sbw_can::clock::{Clock, SimClock};
//! use sbw_can::driver::{DriveError, MotorDriver, SensoWheel, SensoWheelConfig};
//!
//! // Nobody on the bus: bring-up fails after the configured timeout.
//! let clock = SimClock::new();
//! let bus = VirtualBus::new(clock.clone(), 0);
//! let mut host = bus.add_node("host");
//! let mut drive = SensoWheel::new(SensoWheelConfig::default());
//! let err = drive.bring_up(&mut host, &clock).unwrap_err();
//! assert!(matches!(err, DriveError::NoAnswer { .. }));
//! assert!(err.to_string().contains("0x210"), "{err}");
//! // The request was repeated every answer timeout for the bring-up timeout.
//! assert_eq!(clock.now(), SensoWheelConfig::default().bring_up_timeout);
//! assert!(err.to_string().contains("(30 requests)"), "{err}");
//! # let _ = Duration::ZERO;
//! ```

use core::fmt;
use std::time::Duration;

use crate::bus::{BusError, CanBus};
use crate::clock::Clock;
use crate::codec::EncodeError;
use crate::CanFrame;

/// The [`MotorDriver`] methods a driver answers from its [`Tracked`] field
/// `tracked`.
macro_rules! tracked_accessors {
    () => {
        fn feedback(&self) -> Option<Feedback> {
            self.tracked.feedback
        }

        fn status(&self) -> DriveStatus {
            self.tracked.status
        }
    };
}

pub mod odrive;
pub mod sensowheel;

pub use crate::status::{DriveFault, DriveStatus, Feedback, PowerState};
pub use odrive::{ODrive, ODriveConfig};
pub use sensowheel::{SensoWheel, SensoWheelConfig};

/// Which protocol a driver speaks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DriveKind {
    /// SENSO-Wheel normal mode.
    SensoWheel,
    /// ODrive CANSimple.
    ODrive,
}

impl DriveKind {
    /// Every protocol, in the order the command line lists them.
    pub const ALL: [DriveKind; 2] = [DriveKind::SensoWheel, DriveKind::ODrive];

    /// The name used in logs and on the command line.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            DriveKind::SensoWheel => "sensowheel",
            DriveKind::ODrive => "odrive",
        }
    }
}

impl fmt::Display for DriveKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl core::str::FromStr for DriveKind {
    type Err = UnknownDriveKind;

    /// The [`name`](DriveKind::name): `sensowheel` or `odrive`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        DriveKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or(UnknownDriveKind)
    }
}

/// A name that is not a [`DriveKind`]'s.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UnknownDriveKind;

impl fmt::Display for UnknownDriveKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("unknown drive protocol (expected sensowheel or odrive)")
    }
}

impl std::error::Error for UnknownDriveKind {}

/// Why a set-up step failed. Names the node and, where the drive said
/// something, what it said.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DriveError {
    /// No answer from the drive within the timeout.
    NoAnswer {
        /// Which node and which frame was awaited (e.g. "SENSO-Wheel status
        /// 0x210").
        node: &'static str,
        /// The node id, where the protocol has one.
        node_id: Option<u8>,
        /// How long we waited.
        waited: Duration,
        /// How many requests were sent meanwhile (0: the protocol's answer
        /// is cyclic, nothing was asked).
        requests: u32,
    },
    /// The drive answered, but not with the state asked for in time.
    StateTimeout {
        /// Which node.
        node: &'static str,
        /// The state asked for.
        wanted: PowerState,
        /// The last state it reported.
        last: PowerState,
        /// How long we waited.
        waited: Duration,
    },
    /// The drive reports errors (bits named in the fault) and they did not
    /// clear when acknowledged.
    DriveFault {
        /// Which node.
        node: &'static str,
        /// What it reports.
        fault: DriveFault,
    },
    /// The bus failed.
    Bus(BusError),
    /// A value could not be encoded (a non-finite torque, beyond the frame).
    Encode(EncodeError),
    /// The call is not allowed in the driver's present phase (e.g.
    /// `enable` before a successful `bring_up`).
    NotReady {
        /// Which node.
        node: &'static str,
    },
}

impl fmt::Display for DriveError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DriveError::NoAnswer {
                node,
                node_id,
                waited,
                requests,
            } => {
                write!(f, "{node}")?;
                if let Some(n) = node_id {
                    write!(f, " (node {n})")?;
                }
                write!(f, " did not answer within {} ms", waited.as_millis())?;
                match requests {
                    0 => Ok(()),
                    1 => f.write_str(" (1 request)"),
                    n => write!(f, " ({n} requests)"),
                }
            }
            DriveError::StateTimeout {
                node,
                wanted,
                last,
                waited,
            } => write!(
                f,
                "{node} did not reach state {wanted} within {} ms (last reported {last})",
                waited.as_millis()
            ),
            DriveError::DriveFault { node, fault } => write!(f, "{node}: {fault}"),
            DriveError::Bus(e) => write!(f, "CAN bus: {e}"),
            DriveError::Encode(e) => write!(f, "encoding a drive frame: {e}"),
            DriveError::NotReady { node } => write!(f, "{node}: bring-up has not succeeded"),
        }
    }
}

impl std::error::Error for DriveError {}

impl From<BusError> for DriveError {
    fn from(e: BusError) -> Self {
        DriveError::Bus(e)
    }
}

impl From<EncodeError> for DriveError {
    fn from(e: EncodeError) -> Self {
        DriveError::Encode(e)
    }
}

/// A feedback motor on a CAN bus. Object safe: `sbw run --motor …` picks
/// the implementation at start-up (`Box<dyn MotorDriver>` implements the
/// trait too).
///
/// Call order: [`bring_up`](Self::bring_up) → [`enable`](Self::enable) →
/// per period { [`handle_frame`](Self::handle_frame) for each received
/// frame, [`command`](Self::command) } → [`disable`](Self::disable).
pub trait MotorDriver {
    /// The protocol.
    fn kind(&self) -> DriveKind;

    /// Find the drive, acknowledge stale errors, check its mode and put it
    /// in its powered-but-torque-free state. Blocks (sending and waiting on
    /// `bus`, timing on `clock`) at most a few answer timeouts; frames for
    /// other nodes received meanwhile are discarded.
    fn bring_up(&mut self, bus: &mut dyn CanBus, clock: &dyn Clock) -> Result<(), DriveError>;

    /// Switch torque on, with a zero setpoint, and wait until the drive
    /// confirms. Blocks at most one answer timeout.
    fn enable(&mut self, bus: &mut dyn CanBus, clock: &dyn Clock) -> Result<(), DriveError>;

    /// Offer one received frame (non-blocking, allocation-free). Returns
    /// whether it was this drive's.
    fn handle_frame(&mut self, frame: &CanFrame, now: Duration) -> bool;

    /// Queue this period's torque command `M_mot` \[Nm\] (paper sign) and
    /// whatever the protocol sends cyclically with it (non-blocking,
    /// allocation-free).
    fn command(&mut self, bus: &mut dyn CanBus, m_mot: f64) -> Result<(), DriveError>;

    /// The newest feedback sample, if any arrived since bring-up.
    fn feedback(&self) -> Option<Feedback>;

    /// What the drive last reported about itself.
    fn status(&self) -> DriveStatus;

    /// How old the last status may be before the link counts as lost
    /// (SENSO: a few control periods; ODrive: a few heartbeat periods).
    fn status_timeout(&self) -> Duration;

    /// Zero torque and power stage off (non-blocking: queues the frames).
    fn disable(&mut self, bus: &mut dyn CanBus) -> Result<(), DriveError>;
}

impl<D: MotorDriver + ?Sized> MotorDriver for Box<D> {
    fn kind(&self) -> DriveKind {
        (**self).kind()
    }
    fn bring_up(&mut self, bus: &mut dyn CanBus, clock: &dyn Clock) -> Result<(), DriveError> {
        (**self).bring_up(bus, clock)
    }
    fn enable(&mut self, bus: &mut dyn CanBus, clock: &dyn Clock) -> Result<(), DriveError> {
        (**self).enable(bus, clock)
    }
    fn handle_frame(&mut self, frame: &CanFrame, now: Duration) -> bool {
        (**self).handle_frame(frame, now)
    }
    fn command(&mut self, bus: &mut dyn CanBus, m_mot: f64) -> Result<(), DriveError> {
        (**self).command(bus, m_mot)
    }
    fn feedback(&self) -> Option<Feedback> {
        (**self).feedback()
    }
    fn status(&self) -> DriveStatus {
        (**self).status()
    }
    fn status_timeout(&self) -> Duration {
        (**self).status_timeout()
    }
    fn disable(&mut self, bus: &mut dyn CanBus) -> Result<(), DriveError> {
        (**self).disable(bus)
    }
}

/// Where a driver's set-up stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Phase {
    Down,
    Up,
    Enabled,
    Disabled,
}

/// What every driver keeps about its drive, whatever the protocol: the
/// set-up phase, the status as last reported and the last feedback sample
/// with its sequence number.
#[derive(Clone, Debug)]
pub(crate) struct Tracked {
    pub(crate) phase: Phase,
    pub(crate) status: DriveStatus,
    pub(crate) feedback: Option<Feedback>,
    pub(crate) seq: u32,
}

impl Tracked {
    /// Nothing heard from the drive yet.
    pub(crate) const fn new() -> Self {
        Tracked {
            phase: Phase::Down,
            status: DriveStatus::UNKNOWN,
            feedback: None,
            seq: 0,
        }
    }

    /// The start of a bring-up: no feedback, sequence numbers from 1 again.
    pub(crate) fn restart(&mut self) {
        self.phase = Phase::Down;
        self.feedback = None;
        self.seq = 0;
    }

    /// [`DriveError::NotReady`] unless bring-up succeeded.
    pub(crate) fn check_up(&self, node: &'static str) -> Result<(), DriveError> {
        if self.phase != Phase::Up {
            return Err(DriveError::NotReady { node });
        }
        Ok(())
    }

    /// A status report at `now`: the drive's own `fault` if it has one,
    /// else [`DriveFault::LeftOn`] if it is enabled and `state` is not on.
    pub(crate) fn report(&mut self, state: PowerState, fault: Option<DriveFault>, now: Duration) {
        let fault = if fault.is_some() {
            fault
        } else if let Some(bad @ DriveFault::BadFrame { .. }) = self.status.fault {
            // A bad frame stays reported until bring-up or enable clears
            // it: a good status frame later in the same period must not
            // hide it from the supervisor (the SocketCAN VM step found a
            // 2-byte 0x211 overwritten so by the next 0x210).
            Some(bad)
        } else if self.phase == Phase::Enabled && state != PowerState::On {
            Some(DriveFault::LeftOn { now: state })
        } else {
            None
        };
        self.status = DriveStatus {
            state,
            fault,
            updated_at: Some(now),
        };
    }

    /// A feedback sample received at `at`, numbered after the last.
    pub(crate) fn sample(
        &mut self,
        theta_mot: f64,
        omega_mot: f64,
        m_mot: Option<f64>,
        at: Duration,
    ) {
        self.seq = self.seq.wrapping_add(1);
        self.feedback = Some(Feedback {
            theta_mot,
            omega_mot,
            m_mot,
            at,
            seq: self.seq,
        });
    }
}

/// Wait on `bus` until `accept` takes a frame (returns `Some`) or `timeout`
/// passes on `clock`. Bus timeouts are retried until the deadline; other
/// bus errors end the wait.
pub(crate) fn wait_for<R>(
    bus: &mut dyn CanBus,
    clock: &dyn Clock,
    timeout: Duration,
    mut accept: impl FnMut(&CanFrame, Duration) -> Option<R>,
) -> Result<Option<R>, BusError> {
    let deadline = clock.now().saturating_add(timeout);
    loop {
        let now = clock.now();
        if now >= deadline {
            return Ok(None);
        }
        match bus.receive(deadline - now) {
            Ok(f) => {
                if let Some(r) = accept(&f, clock.now()) {
                    return Ok(Some(r));
                }
            }
            Err(e) if e.is_timeout() => {}
            Err(e) => return Err(e),
        }
    }
}
