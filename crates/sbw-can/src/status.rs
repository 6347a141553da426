//! What the drive and the bus report, as small `Copy` values without std:
//! the inputs of the [`supervisor`](crate::supervisor), the same on the
//! Linux host and in firmware.
//!
//! | type | what |
//! |---|---|
//! | [`PowerState`] | the drive's power state, common to both protocols |
//! | [`DriveFault`] | a problem the drive reports, or a frame from it that made no sense |
//! | [`DriveStatus`] | what the drive last said about itself, and when |
//! | [`Feedback`] | one feedback sample: θ_mot, ω_mot, the reported `M_mot` |
//! | [`BusFaultOf`] | what went wrong on the bus; generic over the operating system's error detail ([`OsErrorDetail`]) |
//!
//! The host's [`BusError`](crate::bus::BusError) is
//! `BusFaultOf<std::io::ErrorKind>`; firmware without an operating system
//! uses [`BareBusFault`] (`BusFaultOf<Infallible>`: no I/O variant can be
//! built). The motor drivers ([`crate::driver`]) fill in the drive types.
//!
//! # Signs
//!
//! The quantities are the paper's (SPEC §1): the motor angle θ_mot and
//! rate ω_mot in the drive's positive direction, and the motor torque
//! `M_mot` as the command that enters the motor side with a minus sign
//! (`J_mot θ̈_mot = M_tb − M_mot − …`, eq. 2). A drive reports the torque
//! `τ` it applies in its own positive direction; the driver maps it to
//! `M_mot = −τ`.
//!
//! ```
//! use sbw_can::status::{BareBusFault, BusFaultOf, PowerState};
//!
//! assert!(BareBusFault::BusOff.is_fatal());
//! assert!(!BusFaultOf::<core::convert::Infallible>::ErrorPassive.is_fatal());
//! assert_eq!(PowerState::On.to_string(), "on");
//! ```

use core::convert::Infallible;
use core::fmt;
use core::time::Duration;

use crate::codec::odrive::AxisError;
use crate::codec::sensowheel::ErrorFlags;
use crate::codec::DecodeError;

/// The drive's power state, common to both protocols.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PowerState {
    /// No status received yet.
    Unknown,
    /// Power stage off (SENSO OFF; ODrive IDLE or any non-control state).
    Off,
    /// Powered, no torque (SENSO READY; ODrive has no such state).
    Ready,
    /// Torque follows the command (SENSO ON; ODrive CLOSED_LOOP_CONTROL).
    On,
    /// The drive latched an error (see [`DriveStatus::fault`]).
    Error,
}

impl fmt::Display for PowerState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            PowerState::Unknown => "unknown",
            PowerState::Off => "off",
            PowerState::Ready => "ready",
            PowerState::On => "on",
            PowerState::Error => "error",
        })
    }
}

/// A problem the drive reports, or a frame from it that made no sense.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DriveFault {
    /// The SENSO-Wheel's error word (non-empty).
    SensoErrors(ErrorFlags),
    /// The ODrive's axis error word (non-empty).
    AxisErrors(AxisError),
    /// The drive left the ON state without being asked (e.g. an ODrive
    /// axis that dropped to IDLE).
    LeftOn {
        /// The state it reported.
        now: PowerState,
    },
    /// The drive runs in a mode this driver does not control (SENSO mode
    /// nibble, or its CAN watchdog reported off).
    WrongMode,
    /// A frame with the drive's id that does not decode.
    BadFrame {
        /// Its CAN id.
        id: u16,
        /// Why it does not decode.
        error: DecodeError,
    },
}

impl fmt::Display for DriveFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DriveFault::SensoErrors(e) => write!(f, "SENSO-Wheel error bits 0x{:04X} ({e})", e.0),
            DriveFault::AxisErrors(e) => write!(f, "ODrive axis error 0x{:08X} ({e})", e.0),
            DriveFault::LeftOn { now } => write!(f, "drive left ON by itself (now {now})"),
            DriveFault::WrongMode => {
                f.write_str("drive not in normal mode with its CAN watchdog armed")
            }
            DriveFault::BadFrame { id, error } => {
                write!(f, "bad frame 0x{id:03X} from drive: {error}")
            }
        }
    }
}

/// What the drive last said about itself.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DriveStatus {
    /// The power state.
    pub state: PowerState,
    /// The fault the drive reports (or the last undecodable frame), if any.
    pub fault: Option<DriveFault>,
    /// When the last status frame (SENSO 0x210, ODrive Heartbeat) arrived.
    pub updated_at: Option<Duration>,
}

impl DriveStatus {
    /// Nothing received yet.
    pub const UNKNOWN: DriveStatus = DriveStatus {
        state: PowerState::Unknown,
        fault: None,
        updated_at: None,
    };
}

/// One feedback sample (SI units; [signs](self#signs)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Feedback {
    /// Motor angle θ_mot \[rad\].
    pub theta_mot: f64,
    /// Motor rate ω_mot \[rad/s\].
    pub omega_mot: f64,
    /// The motor torque `M_mot` the drive reports applying \[Nm\], where the
    /// protocol carries it (SENSO yes, ODrive's estimates frame no).
    pub m_mot: Option<f64>,
    /// When the frame arrived (the caller's `now`).
    pub at: Duration,
    /// Counts feedback frames since bring-up: a changed `seq` is a fresh
    /// sample.
    pub seq: u32,
}

/// How the operating system's detail of a bus I/O error
/// ([`BusFaultOf::Io`]) prints.
pub trait OsErrorDetail: Copy {
    /// Write the detail of an I/O error of this kind, with the OS error
    /// number `errno` when there is one (after `"I/O error: "`).
    fn fmt_io(&self, errno: Option<i32>, f: &mut fmt::Formatter<'_>) -> fmt::Result;
}

/// No operating system: there are no I/O errors.
impl OsErrorDetail for Infallible {
    fn fmt_io(&self, _: Option<i32>, _: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {}
    }
}

/// The OS error's message when there is an error number (many CAN socket
/// errors have no specific kind), else the kind's.
#[cfg(feature = "std")]
impl OsErrorDetail for std::io::ErrorKind {
    fn fmt_io(&self, errno: Option<i32>, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match errno {
            Some(n) => write!(f, "{}", std::io::Error::from_raw_os_error(n)),
            None => write!(f, "{self}"),
        }
    }
}

/// A bus fault on a target without an operating system.
pub type BareBusFault = BusFaultOf<Infallible>;

/// What went wrong on the bus. Small and `Copy`, so a driver can latch it
/// as a fault reason. `Os` is the operating system's error detail of
/// [`Io`](Self::Io) (`std::io::ErrorKind` on the host, see
/// [`BusError`](crate::bus::BusError); [`Infallible`] without one).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BusFaultOf<Os> {
    /// No frame within the timeout (not an error of the bus; cf.
    /// socketcan-rs's `ShouldRetry`).
    Timeout,
    /// The transmit queue is full; the frame was not sent.
    TxQueueFull,
    /// The controller is bus-off: it neither sends nor receives until
    /// restarted.
    BusOff,
    /// The controller is error-passive (an error counter ≥ 128): it still
    /// works, but the bus is seriously disturbed.
    ErrorPassive,
    /// An error counter reached the warning level (≥ 96).
    ErrorWarning,
    /// Frames were lost: the controller's or the socket's receive buffer,
    /// or the transmit buffer, overflowed.
    Overrun,
    /// A transmitted frame was not acknowledged (no other node on the bus,
    /// or all of them off).
    NoAck,
    /// A transmission did not complete in time.
    TxTimeout,
    /// Protocol violation on the bus (bit, stuff, form or CRC error).
    Protocol,
    /// Arbitration was lost (informational; the controller retries).
    LostArbitration,
    /// Transceiver fault (wiring: CANH/CANL open or shorted).
    Transceiver,
    /// The controller restarted after bus-off (informational).
    Restarted,
    /// The controller is back to error-active (informational).
    BackToErrorActive,
    /// A controller problem the driver did not specify.
    Controller,
    /// An error frame whose class bits are unknown (the bits).
    UnknownError(u32),
    /// A frame the bus cannot carry as a classic CAN frame.
    InvalidFrame,
    /// An operating-system I/O error (interface missing, down, ...).
    Io {
        /// The portable kind.
        kind: Os,
        /// The OS error number, when there is one (kept for the message:
        /// many CAN socket errors have no specific kind).
        errno: Option<i32>,
    },
}

impl<Os> BusFaultOf<Os> {
    /// A timeout: nothing is wrong, nothing came (socketcan-rs's
    /// `should_retry`).
    #[must_use]
    pub const fn is_timeout(&self) -> bool {
        matches!(self, BusFaultOf::Timeout)
    }

    /// The bus is unusable until an outside action (restart, reconnect):
    /// bus-off and operating-system I/O errors.
    #[must_use]
    pub const fn is_fatal(&self) -> bool {
        matches!(self, BusFaultOf::BusOff | BusFaultOf::Io { .. })
    }

    /// Frames may have been lost, but the bus still works.
    #[must_use]
    pub const fn frames_lost(&self) -> bool {
        matches!(
            self,
            BusFaultOf::Overrun
                | BusFaultOf::TxQueueFull
                | BusFaultOf::NoAck
                | BusFaultOf::TxTimeout
        )
    }
}

impl<Os: OsErrorDetail> fmt::Display for BusFaultOf<Os> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BusFaultOf::Timeout => f.write_str("receive timed out"),
            BusFaultOf::TxQueueFull => f.write_str("transmit queue full"),
            BusFaultOf::BusOff => f.write_str("controller is bus-off"),
            BusFaultOf::ErrorPassive => f.write_str("controller is error-passive"),
            BusFaultOf::ErrorWarning => f.write_str("controller error counters at warning level"),
            BusFaultOf::Overrun => f.write_str("buffer overflow: frames lost"),
            BusFaultOf::NoAck => f.write_str("frame not acknowledged"),
            BusFaultOf::TxTimeout => f.write_str("transmission timed out"),
            BusFaultOf::Protocol => f.write_str("protocol violation on the bus"),
            BusFaultOf::LostArbitration => f.write_str("arbitration lost"),
            BusFaultOf::Transceiver => f.write_str("transceiver (wiring) fault"),
            BusFaultOf::Restarted => f.write_str("controller restarted"),
            BusFaultOf::BackToErrorActive => f.write_str("controller back to error-active"),
            BusFaultOf::Controller => f.write_str("unspecified controller problem"),
            BusFaultOf::UnknownError(bits) => {
                write!(f, "unknown error frame (class 0x{bits:03X})")
            }
            BusFaultOf::InvalidFrame => f.write_str("not a classic CAN frame"),
            BusFaultOf::Io { kind, errno } => {
                f.write_str("I/O error: ")?;
                kind.fmt_io(*errno, f)
            }
        }
    }
}

#[cfg(feature = "std")]
impl<Os: OsErrorDetail + fmt::Debug> std::error::Error for BusFaultOf<Os> {}

impl<Os: fmt::Debug> embedded_can::Error for BusFaultOf<Os> {
    fn kind(&self) -> embedded_can::ErrorKind {
        use embedded_can::ErrorKind;
        match self {
            BusFaultOf::Overrun => ErrorKind::Overrun,
            BusFaultOf::NoAck => ErrorKind::Acknowledge,
            _ => ErrorKind::Other,
        }
    }
}
