//! SENSO-Wheel (SENSODRIVE) normal mode: the four frames of SPEC §8 and the
//! drive's state machine. DBC: `dbc/sensowheel.dbc`.
//!
//! All frames use 11-bit ids, DLC 8, little-endian integers.
//!
//! | id | dir | bytes | content |
//! |---|---|---|---|
//! | 0x200 [`Control`] | host → wheel | 0 | state transition (bits 0–3: OFF 0x0, READY 0x2, ON 0x4, quit error 0xF) \| mode (bits 4–7: NORMAL 0x1) |
//! | | | 1 | aux flags: bit 0 = CAN watchdog off; bits 1–7 reserved (0) |
//! | | | 2–3 | end-stop position, int16 \[deg\] |
//! | | | 4–5 | reserved (0; ignored on decode) |
//! | | | 6 | torque limit between the end stops, uint8 \[%\] |
//! | | | 7 | torque limit beyond the end stops, uint8 \[%\] |
//! | 0x210 [`Status`] | wheel → host | 0 | state (bits 0–3: OFF 0, READY 2, ON 4, ERROR 8) \| mode (bits 4–7) |
//! | | | 1 | aux flags in effect (echo of 0x200 byte 1; bits 1–7 ignored on decode) |
//! | | | 2–3 | error word, uint16 ([`ErrorFlags`]) |
//! | | | 4–7 | reserved (0; ignored on decode) |
//! | 0x201 [`Command`] | host → wheel | 0–1 | torque, int16 \[mNm\] |
//! | | | 2–3 | friction, int16 \[mNm\] |
//! | | | 4–5 | damping, int16 \[mNm/rpm\] |
//! | | | 6–7 | spring stiffness, int16 \[mNm/deg\] |
//! | 0x211 [`Feedback`] | wheel → host | 0–3 | position, int32 \[0.009°\] |
//! | | | 4–5 | rate, int16 \[rpm\] |
//! | | | 6–7 | torque, int16 \[mNm\] |
//!
//! # The status frame's second half: a decision of this crate
//!
//! SPEC §8 fixes byte 0 of 0x210 and names one error bit (0x0080, the
//! drive's CAN watchdog). The rest is this crate's documented convention,
//! used by the virtual SENSO-Wheel and checked against `sensowheel.dbc`:
//!
//! * byte 1 echoes the aux flags *in effect*, so the host can verify that
//!   the watchdog is really armed rather than trust its own request;
//! * bytes 2–3 are the error word. Bits 0–7 are named ([`ErrorFlags`]);
//!   bits 8–15 are unassigned and kept, never dropped: any set bit, known
//!   or not, is an error the supervisor must see;
//! * bytes 4–7 are reserved.
//!
//! # Signs and units
//!
//! Values are the drive's own quantities in SI: position \[rad\], rate
//! \[rad/s\], torque \[Nm\], positive in the drive's positive direction. Mapping
//! to the paper's `M_mot` (which *resists* positive wheel motion, SPEC §1)
//! is the driver's job, not the codec's.
//!
//! ```
//! use sbw_can::codec::sensowheel::{Command, Feedback, FEEDBACK_ID};
//!
//! let cmd = Command { torque: 1.2345, ..Command::ZERO };
//! let frame = cmd.encode().unwrap();
//! assert_eq!(frame.data_padded()[..2], 1235i16.to_le_bytes()); // mNm, rounded
//!
//! let data = [100, 0, 0, 0, 60, 0, 0xE8, 0x03]; // 100 increments, 60 rpm, 1000 mNm
//! let fb = Feedback::decode(u32::from(FEEDBACK_ID), &data).unwrap();
//! assert!((fb.position - 0.9f64.to_radians()).abs() < 1e-15);
//! assert!((fb.rate - core::f64::consts::TAU).abs() < 1e-12);
//! assert_eq!(fb.torque, 1.0);
//! ```

use core::f64::consts::{PI, TAU};
use core::fmt;

use super::{check, le_i16, le_i32, le_u16, quantize, sid, DecodeError, EncodeError};
use crate::CanFrame;

/// Host → wheel: state transition, mode, aux flags, end stops, torque limits.
pub const CONTROL_ID: u16 = 0x200;
/// Host → wheel: torque, friction, damping, stiffness.
pub const COMMAND_ID: u16 = 0x201;
/// Wheel → host: state, mode, aux flags, error word.
pub const STATUS_ID: u16 = 0x210;
/// Wheel → host: position, rate, torque.
pub const FEEDBACK_ID: u16 = 0x211;
/// Every frame of this protocol is 8 bytes.
pub const DLC: usize = 8;

/// One position increment: 0.009° in rad.
pub const POSITION_STEP: f64 = 0.009 * PI / 180.0;
/// One rate unit: 1 rpm in rad/s.
pub const RATE_STEP: f64 = TAU / 60.0;
/// One torque unit: 1 mNm in Nm.
pub const TORQUE_STEP: f64 = 1e-3;
/// One damping unit: 1 mNm/rpm in Nms/rad (= 1e-3 · 60 / 2π).
pub const DAMPING_STEP: f64 = 1e-3 / RATE_STEP;
/// One stiffness unit: 1 mNm/deg in Nm/rad (= 1e-3 · 180 / π).
pub const STIFFNESS_STEP: f64 = 1e-3 * 180.0 / PI;
/// One end-stop unit: 1° in rad.
pub const END_STOP_STEP: f64 = PI / 180.0;
/// One torque-limit unit: 1 % as a fraction.
pub const LIMIT_STEP: f64 = 0.01;

/// The mode nibble of normal mode (0x10 in byte 0).
const MODE_NORMAL: u8 = 0x1;
/// Aux flag: the drive's CAN watchdog is off.
const AUX_WATCHDOG_OFF: u8 = 0x01;

/// The state transition requested in the control frame (byte 0, bits 0–3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Transition {
    /// Go to (or stay in) OFF: power stage off.
    Off,
    /// Go to (or stay in) READY: powered, no torque.
    Ready,
    /// Go to (or stay in) ON: torque follows the command frame.
    On,
    /// Acknowledge an error: ERROR → OFF.
    QuitError,
}

impl Transition {
    /// The nibble on the wire.
    #[must_use]
    pub const fn raw(self) -> u8 {
        match self {
            Transition::Off => 0x0,
            Transition::Ready => 0x2,
            Transition::On => 0x4,
            Transition::QuitError => 0xF,
        }
    }

    /// The transition for a nibble, if it is one.
    #[must_use]
    pub const fn from_raw(raw: u8) -> Option<Self> {
        match raw {
            0x0 => Some(Transition::Off),
            0x2 => Some(Transition::Ready),
            0x4 => Some(Transition::On),
            0xF => Some(Transition::QuitError),
            _ => None,
        }
    }
}

/// The drive's state as reported in the status frame (byte 0, bits 0–3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DriveState {
    /// Power stage off.
    Off,
    /// Powered, no torque.
    Ready,
    /// Torque follows the command frame.
    On,
    /// Latched error (see the error word); only quit-error leaves it.
    Error,
}

/// A state transition the drive would refuse.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TransitionError {
    /// The state the drive is in.
    pub from: DriveState,
    /// The transition requested.
    pub requested: Transition,
}

impl fmt::Display for TransitionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "transition {:?} not allowed from state {:?}",
            self.requested, self.from
        )
    }
}

#[cfg(feature = "std")]
impl std::error::Error for TransitionError {}

impl DriveState {
    /// The nibble on the wire.
    #[must_use]
    pub const fn raw(self) -> u8 {
        match self {
            DriveState::Off => 0,
            DriveState::Ready => 2,
            DriveState::On => 4,
            DriveState::Error => 8,
        }
    }

    /// The state for a nibble, if it is one.
    #[must_use]
    pub const fn from_raw(raw: u8) -> Option<Self> {
        match raw {
            0 => Some(DriveState::Off),
            2 => Some(DriveState::Ready),
            4 => Some(DriveState::On),
            8 => Some(DriveState::Error),
            _ => None,
        }
    }

    /// The state after `t`, or why the drive refuses it.
    ///
    /// The state machine is OFF ⇄ READY ⇄ ON, one step at a time, with two
    /// exceptions made for safety: OFF is reachable from READY *and* ON
    /// (switching the power stage off must never need an intermediate
    /// step), and ERROR is left only by quit-error, which leads to OFF (the
    /// error is acknowledged; re-enabling is a separate, deliberate step).
    /// Requesting the current state is a valid no-op, since the host sends
    /// the control frame repeatedly.
    ///
    /// ```
    /// use sbw_can::codec::sensowheel::{DriveState, Transition};
    /// assert_eq!(DriveState::Off.apply(Transition::Ready), Ok(DriveState::Ready));
    /// assert!(DriveState::Off.apply(Transition::On).is_err()); // via READY only
    /// assert_eq!(DriveState::On.apply(Transition::Off), Ok(DriveState::Off));
    /// assert!(DriveState::Error.apply(Transition::Off).is_err());
    /// assert_eq!(DriveState::Error.apply(Transition::QuitError), Ok(DriveState::Off));
    /// ```
    pub const fn apply(self, t: Transition) -> Result<DriveState, TransitionError> {
        use DriveState as S;
        use Transition as T;
        match (self, t) {
            (S::Off, T::Off) | (S::Ready, T::Off) | (S::On, T::Off) => Ok(S::Off),
            (S::Off, T::Ready) | (S::Ready, T::Ready) | (S::On, T::Ready) => Ok(S::Ready),
            (S::Ready, T::On) | (S::On, T::On) => Ok(S::On),
            (S::Error, T::QuitError) => Ok(S::Off),
            (from, requested) => Err(TransitionError { from, requested }),
        }
    }

    /// The next transition on the way from `self` to `goal` (`None` when
    /// already there). A bring-up sends these one at a time and waits for
    /// the status frame to confirm each step.
    ///
    /// ```
    /// use sbw_can::codec::sensowheel::{DriveState, Transition};
    /// assert_eq!(DriveState::Error.next_toward(DriveState::On), Some(Transition::QuitError));
    /// assert_eq!(DriveState::Off.next_toward(DriveState::On), Some(Transition::Ready));
    /// assert_eq!(DriveState::Ready.next_toward(DriveState::On), Some(Transition::On));
    /// assert_eq!(DriveState::On.next_toward(DriveState::On), None);
    /// assert_eq!(DriveState::On.next_toward(DriveState::Off), Some(Transition::Off));
    /// ```
    #[must_use]
    pub const fn next_toward(self, goal: DriveState) -> Option<Transition> {
        use DriveState as S;
        match (self, goal) {
            (S::Error, S::Error) => None,
            (S::Error, _) => Some(Transition::QuitError),
            // ERROR is not a goal one can command; stay put.
            (_, S::Error) => None,
            (S::Off, S::Off) | (S::Ready, S::Ready) | (S::On, S::On) => None,
            (_, S::Off) => Some(Transition::Off),
            (S::Off, _) => Some(Transition::Ready),
            (S::On, S::Ready) => Some(Transition::Ready),
            (S::Ready, S::On) => Some(Transition::On),
        }
    }
}

/// The mode reported in the status frame (byte 0, bits 4–7).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Mode {
    /// Normal mode (0x1): the host commands torque at up to 1 kHz.
    Normal,
    /// Another mode nibble (0x0..=0xF except 0x1): a mode this crate does
    /// not drive; the driver must refuse to enable.
    Other(u8),
}

impl Mode {
    fn from_raw(n: u8) -> Self {
        if n == MODE_NORMAL {
            Mode::Normal
        } else {
            Mode::Other(n)
        }
    }
}

/// The status frame's error word (bytes 2–3), see the module docs for why
/// this layout. Unknown bits are kept.
#[derive(Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct ErrorFlags(pub u16);

impl ErrorFlags {
    /// No error.
    pub const NONE: Self = ErrorFlags(0);
    /// Motor or power-stage overcurrent.
    pub const OVERCURRENT: Self = ErrorFlags(0x0001);
    /// DC link overvoltage (e.g. regenerated energy).
    pub const OVERVOLTAGE: Self = ErrorFlags(0x0002);
    /// DC link undervoltage (supply lost or sagging).
    pub const UNDERVOLTAGE: Self = ErrorFlags(0x0004);
    /// Motor or drive overtemperature.
    pub const OVERTEMPERATURE: Self = ErrorFlags(0x0008);
    /// Position encoder fault.
    pub const ENCODER: Self = ErrorFlags(0x0010);
    /// Emergency stop input active.
    pub const EMERGENCY_STOP: Self = ErrorFlags(0x0020);
    /// A control or command frame the drive rejected (e.g. a forbidden
    /// transition).
    pub const INVALID_COMMAND: Self = ErrorFlags(0x0040);
    /// The drive's CAN watchdog tripped: commands stopped arriving (SPEC §8).
    pub const CAN_WATCHDOG: Self = ErrorFlags(0x0080);

    /// The named flags with their names, in bit order.
    pub const NAMED: [(ErrorFlags, &'static str); 8] = [
        (Self::OVERCURRENT, "overcurrent"),
        (Self::OVERVOLTAGE, "overvoltage"),
        (Self::UNDERVOLTAGE, "undervoltage"),
        (Self::OVERTEMPERATURE, "overtemperature"),
        (Self::ENCODER, "encoder"),
        (Self::EMERGENCY_STOP, "emergency stop"),
        (Self::INVALID_COMMAND, "invalid command"),
        (Self::CAN_WATCHDOG, "CAN watchdog"),
    ];

    /// The set bits that have no name here (bits 8–15).
    #[must_use]
    pub const fn unknown(self) -> u16 {
        self.0 & 0xFF00
    }
}

impl core::ops::BitOr for ErrorFlags {
    type Output = Self;
    fn bitor(self, rhs: Self) -> Self {
        ErrorFlags(self.0 | rhs.0)
    }
}

flag_word!(
    /// `overcurrent | CAN watchdog | 0x0100`, or `none`.
    ErrorFlags(u16),
    4
);

/// 0x200, host → wheel: state transition and configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Control {
    /// The requested state transition.
    pub transition: Transition,
    /// End-stop position \[rad\], symmetric about zero (0..=32767°, sent in
    /// whole degrees).
    pub end_stop: f64,
    /// Torque limit between the end stops, a fraction of the drive's
    /// rating (0..=2.55, sent in whole percent; the drive's peak exceeds
    /// its rating, so hosts send more than 100 %).
    pub torque_limit: f64,
    /// Torque limit beyond the end stops, as `torque_limit`.
    pub torque_limit_beyond: f64,
    /// The drive's CAN watchdog is off. Never in normal operation: only
    /// [`encode_allowing_watchdog_off`](Self::encode_allowing_watchdog_off)
    /// sends it; [`encode`](Self::encode) refuses.
    pub can_watchdog_off: bool,
}

impl Control {
    /// Encode for normal operation; refuses `can_watchdog_off`.
    pub fn encode(&self) -> Result<CanFrame, EncodeError> {
        if self.can_watchdog_off {
            return Err(EncodeError::WatchdogOffRefused);
        }
        self.encode_inner()
    }

    /// Encode, switching the drive's CAN watchdog off if
    /// `can_watchdog_off` is set.
    ///
    /// **Bench use only.** With the watchdog off, a host that crashes or
    /// loses the bus leaves the drive applying its last torque command
    /// indefinitely. The name is long on purpose: it must be greppable in a
    /// review.
    pub fn encode_allowing_watchdog_off(&self) -> Result<CanFrame, EncodeError> {
        self.encode_inner()
    }

    fn encode_inner(&self) -> Result<CanFrame, EncodeError> {
        let end_stop = quantize(self.end_stop, END_STOP_STEP, 0, i16::MAX.into(), "EndStop")?;
        let limit = quantize(self.torque_limit, LIMIT_STEP, 0, 255, "TorqueLimit")?;
        let beyond = quantize(
            self.torque_limit_beyond,
            LIMIT_STEP,
            0,
            255,
            "TorqueLimitBeyond",
        )?;
        let [e0, e1] = (end_stop as i16).to_le_bytes();
        let aux = if self.can_watchdog_off {
            AUX_WATCHDOG_OFF
        } else {
            0
        };
        let byte0 = (MODE_NORMAL << 4) | self.transition.raw();
        Ok(CanFrame::from_array(
            sid(CONTROL_ID),
            [byte0, aux, e0, e1, 0, 0, limit as u8, beyond as u8],
        ))
    }

    /// Decode (the virtual wheel's side). Refuses modes other than NORMAL,
    /// unknown transitions, set reserved aux bits and negative end stops.
    pub fn decode(id: u32, data: &[u8]) -> Result<Self, DecodeError> {
        check(id, data, CONTROL_ID.into(), DLC)?;
        let transition = Transition::from_raw(data[0] & 0x0F).ok_or(DecodeError::OutOfRange {
            field: "Transition",
        })?;
        if data[0] >> 4 != MODE_NORMAL {
            return Err(DecodeError::OutOfRange { field: "Mode" });
        }
        if data[1] & !AUX_WATCHDOG_OFF != 0 {
            return Err(DecodeError::ReservedBits {
                field: "Aux_Reserved",
            });
        }
        let end_stop = le_i16(data, 2);
        if end_stop < 0 {
            return Err(DecodeError::OutOfRange { field: "EndStop" });
        }
        Ok(Control {
            transition,
            end_stop: f64::from(end_stop) * END_STOP_STEP,
            torque_limit: f64::from(data[6]) * LIMIT_STEP,
            torque_limit_beyond: f64::from(data[7]) * LIMIT_STEP,
            can_watchdog_off: data[1] & AUX_WATCHDOG_OFF != 0,
        })
    }

    decode_frame!();
}

/// 0x210, wheel → host: state, mode, aux flags in effect, errors.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Status {
    /// The drive's state.
    pub state: DriveState,
    /// The drive's mode.
    pub mode: Mode,
    /// The CAN watchdog is off (echo of the aux flags in effect).
    pub can_watchdog_off: bool,
    /// The error word.
    pub errors: ErrorFlags,
}

impl Status {
    /// Encode (the virtual wheel's side).
    pub fn encode(&self) -> Result<CanFrame, EncodeError> {
        let mode = match self.mode {
            Mode::Normal => MODE_NORMAL,
            Mode::Other(n) if n <= 0xF && n != MODE_NORMAL => n,
            Mode::Other(_) => return Err(EncodeError::OutOfRange { field: "Mode" }),
        };
        let [e0, e1] = self.errors.0.to_le_bytes();
        let aux = if self.can_watchdog_off {
            AUX_WATCHDOG_OFF
        } else {
            0
        };
        Ok(CanFrame::from_array(
            sid(STATUS_ID),
            [(mode << 4) | self.state.raw(), aux, e0, e1, 0, 0, 0, 0],
        ))
    }

    /// Decode. An undefined state nibble is an error; error bits never are
    /// (unknown ones are kept in [`ErrorFlags::unknown`]). Byte 1's
    /// reserved bits and bytes 4–7 are ignored rather than refused: that
    /// half of the frame is this crate's convention (module docs), and a
    /// real drive that fills it differently must still report its state.
    pub fn decode(id: u32, data: &[u8]) -> Result<Self, DecodeError> {
        check(id, data, STATUS_ID.into(), DLC)?;
        let state = DriveState::from_raw(data[0] & 0x0F)
            .ok_or(DecodeError::OutOfRange { field: "State" })?;
        Ok(Status {
            state,
            mode: Mode::from_raw(data[0] >> 4),
            can_watchdog_off: data[1] & AUX_WATCHDOG_OFF != 0,
            errors: ErrorFlags(le_u16(data, 2)),
        })
    }

    decode_frame!();
}

/// 0x201, host → wheel: the torque command and the drive's own passive
/// friction, damping and spring (applied inside the drive at its rate).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    /// Torque \[Nm\], ±32.767 in 1 mNm steps.
    pub torque: f64,
    /// Coulomb friction \[Nm\], 0..=32.767.
    pub friction: f64,
    /// Viscous damping \[Nms/rad\], 0..=32767 mNm/rpm (≈ 312.9 Nms/rad).
    pub damping: f64,
    /// Spring stiffness \[Nm/rad\], 0..=32767 mNm/deg (≈ 1877 Nm/rad).
    pub stiffness: f64,
}

impl Command {
    /// Zero torque, no friction, damping or spring.
    pub const ZERO: Command = Command {
        torque: 0.0,
        friction: 0.0,
        damping: 0.0,
        stiffness: 0.0,
    };

    /// Encode. Friction, damping and stiffness must be non-negative: they
    /// are passive elements inside the drive, and a negative value would
    /// make the drive inject energy behind the host controller's back (a
    /// host that wants that must command it as torque, where the supervisor
    /// sees it).
    pub fn encode(&self) -> Result<CanFrame, EncodeError> {
        let max = i64::from(i16::MAX);
        let torque = quantize(self.torque, TORQUE_STEP, i16::MIN.into(), max, "Torque")?;
        let friction = quantize(self.friction, TORQUE_STEP, 0, max, "Friction")?;
        let damping = quantize(self.damping, DAMPING_STEP, 0, max, "Damping")?;
        let stiffness = quantize(self.stiffness, STIFFNESS_STEP, 0, max, "Stiffness")?;
        let mut d = [0u8; 8];
        for (i, v) in [torque, friction, damping, stiffness]
            .into_iter()
            .enumerate()
        {
            d[2 * i..2 * i + 2].copy_from_slice(&(v as i16).to_le_bytes());
        }
        Ok(CanFrame::from_array(sid(COMMAND_ID), d))
    }

    /// Decode (the virtual wheel's side); negative friction, damping or
    /// stiffness are out of range.
    pub fn decode(id: u32, data: &[u8]) -> Result<Self, DecodeError> {
        check(id, data, COMMAND_ID.into(), DLC)?;
        let nonneg = |at, field| {
            let v = le_i16(data, at);
            if v < 0 {
                Err(DecodeError::OutOfRange { field })
            } else {
                Ok(f64::from(v))
            }
        };
        Ok(Command {
            torque: f64::from(le_i16(data, 0)) * TORQUE_STEP,
            friction: nonneg(2, "Friction")? * TORQUE_STEP,
            damping: nonneg(4, "Damping")? * DAMPING_STEP,
            stiffness: nonneg(6, "Stiffness")? * STIFFNESS_STEP,
        })
    }

    decode_frame!();
}

/// 0x211, wheel → host: the measured motion and torque.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Feedback {
    /// Motor angle θ_mot \[rad\] in 0.009° increments (int32: ±5.9 million
    /// turns, no wrap in practice).
    pub position: f64,
    /// Motor rate ω_mot \[rad/s\] in whole rpm (±32767 rpm).
    pub rate: f64,
    /// Motor torque \[Nm\] in 1 mNm steps.
    pub torque: f64,
}

impl Feedback {
    /// Encode (the virtual wheel's side).
    pub fn encode(&self) -> Result<CanFrame, EncodeError> {
        let p = quantize(
            self.position,
            POSITION_STEP,
            i32::MIN.into(),
            i32::MAX.into(),
            "Position",
        )?;
        let r = quantize(
            self.rate,
            RATE_STEP,
            i16::MIN.into(),
            i16::MAX.into(),
            "Rate",
        )?;
        let t = quantize(
            self.torque,
            TORQUE_STEP,
            i16::MIN.into(),
            i16::MAX.into(),
            "Torque",
        )?;
        let mut d = [0u8; 8];
        d[0..4].copy_from_slice(&(p as i32).to_le_bytes());
        d[4..6].copy_from_slice(&(r as i16).to_le_bytes());
        d[6..8].copy_from_slice(&(t as i16).to_le_bytes());
        Ok(CanFrame::from_array(sid(FEEDBACK_ID), d))
    }

    /// Decode. Every bit pattern is a valid feedback.
    pub fn decode(id: u32, data: &[u8]) -> Result<Self, DecodeError> {
        check(id, data, FEEDBACK_ID.into(), DLC)?;
        Ok(Feedback {
            position: f64::from(le_i32(data, 0)) * POSITION_STEP,
            rate: f64::from(le_i16(data, 4)) * RATE_STEP,
            torque: f64::from(le_i16(data, 6)) * TORQUE_STEP,
        })
    }

    decode_frame!();
}

#[cfg(test)]
mod tests {
    use super::*;

    const ALL_STATES: [DriveState; 4] = [
        DriveState::Off,
        DriveState::Ready,
        DriveState::On,
        DriveState::Error,
    ];
    const ALL_TRANSITIONS: [Transition; 4] = [
        Transition::Off,
        Transition::Ready,
        Transition::On,
        Transition::QuitError,
    ];

    #[test]
    fn transition_table() {
        use DriveState as S;
        use Transition as T;
        let allowed = [
            (S::Off, T::Off, S::Off),
            (S::Off, T::Ready, S::Ready),
            (S::Ready, T::Off, S::Off),
            (S::Ready, T::Ready, S::Ready),
            (S::Ready, T::On, S::On),
            (S::On, T::Off, S::Off),
            (S::On, T::Ready, S::Ready),
            (S::On, T::On, S::On),
            (S::Error, T::QuitError, S::Off),
        ];
        for s in ALL_STATES {
            for t in ALL_TRANSITIONS {
                let want = allowed
                    .iter()
                    .find(|(a, b, _)| *a == s && *b == t)
                    .map(|x| x.2);
                match want {
                    Some(to) => assert_eq!(s.apply(t), Ok(to), "{s:?} {t:?}"),
                    None => assert_eq!(
                        s.apply(t),
                        Err(TransitionError {
                            from: s,
                            requested: t
                        }),
                        "{s:?} {t:?}"
                    ),
                }
            }
        }
    }

    #[test]
    fn next_toward_reaches_every_commandable_goal_in_valid_steps() {
        for start in ALL_STATES {
            for goal in [DriveState::Off, DriveState::Ready, DriveState::On] {
                let mut s = start;
                for _ in 0..4 {
                    match s.next_toward(goal) {
                        Some(t) => s = s.apply(t).unwrap(),
                        None => break,
                    }
                }
                assert_eq!(s, goal, "{start:?} → {goal:?}");
            }
        }
    }

    #[test]
    fn control_byte0_is_mode_or_transition() {
        let c = Control {
            transition: Transition::On,
            end_stop: 450f64.to_radians(),
            torque_limit: 1.0,
            torque_limit_beyond: 2.0,
            can_watchdog_off: false,
        };
        let f = c.encode().unwrap();
        assert_eq!(f.raw_id(), 0x200);
        assert_eq!(f.data(), &[0x14, 0x00, 0xC2, 0x01, 0, 0, 100, 200]);
        let q = Control::decode(0x200, f.data()).unwrap();
        assert_eq!(q.transition, Transition::On);
        assert!((q.end_stop - c.end_stop).abs() < 1e-12);
        let quit = Control {
            transition: Transition::QuitError,
            ..c
        };
        assert_eq!(quit.encode().unwrap().data()[0], 0x1F);
    }

    #[test]
    fn watchdog_off_only_through_the_named_method() {
        let c = Control {
            transition: Transition::Ready,
            end_stop: 0.0,
            torque_limit: 1.0,
            torque_limit_beyond: 1.0,
            can_watchdog_off: true,
        };
        assert_eq!(c.encode(), Err(EncodeError::WatchdogOffRefused));
        let f = c.encode_allowing_watchdog_off().unwrap();
        assert_eq!(f.data()[1], 0x01);
        assert!(Control::decode(0x200, f.data()).unwrap().can_watchdog_off);
    }

    #[test]
    fn control_decode_rejects() {
        let ok = [0x12, 0, 0, 0, 0, 0, 0, 0];
        assert!(Control::decode(0x200, &ok).is_ok());
        let mut d = ok;
        d[0] = 0x13;
        assert_eq!(
            Control::decode(0x200, &d),
            Err(DecodeError::OutOfRange {
                field: "Transition"
            })
        );
        d = ok;
        d[0] = 0x22;
        assert_eq!(
            Control::decode(0x200, &d),
            Err(DecodeError::OutOfRange { field: "Mode" })
        );
        d = ok;
        d[1] = 0x02;
        assert_eq!(
            Control::decode(0x200, &d),
            Err(DecodeError::ReservedBits {
                field: "Aux_Reserved"
            })
        );
        d = ok;
        d[3] = 0x80;
        assert_eq!(
            Control::decode(0x200, &d),
            Err(DecodeError::OutOfRange { field: "EndStop" })
        );
        assert_eq!(
            Control::decode(0x201, &ok),
            Err(DecodeError::WrongId {
                expected: 0x200,
                found: 0x201
            })
        );
        assert_eq!(
            Control::decode(0x200, &ok[..7]),
            Err(DecodeError::WrongLength {
                expected: 8,
                found: 7
            })
        );
    }

    #[test]
    fn status_error_word_and_unknown_bits() {
        let d = [0x18, 0x00, 0x81, 0x01, 0, 0, 0, 0];
        let s = Status::decode(0x210, &d).unwrap();
        assert_eq!(s.state, DriveState::Error);
        assert_eq!(s.mode, Mode::Normal);
        assert!(s.errors.contains(ErrorFlags::CAN_WATCHDOG));
        assert!(s.errors.contains(ErrorFlags::OVERCURRENT));
        assert_eq!(s.errors.unknown(), 0x0100);
        extern crate std;
        use std::string::ToString;
        assert_eq!(s.errors.to_string(), "overcurrent | CAN watchdog | 0x0100");
        assert_eq!(s.encode().unwrap().data(), &d);
        let mut bad = d;
        bad[0] = 0x13;
        assert_eq!(
            Status::decode(0x210, &bad),
            Err(DecodeError::OutOfRange { field: "State" })
        );
        let other = Status::decode(0x210, &[0x24, 0xFE, 0, 0, 1, 2, 3, 4]).unwrap();
        assert_eq!(other.mode, Mode::Other(2));
        assert!(!other.can_watchdog_off, "reserved bits ignored, flag read");
    }

    #[test]
    fn command_refuses_what_the_frame_cannot_carry() {
        let c = Command {
            torque: 32.7676,
            ..Command::ZERO
        };
        assert_eq!(c.encode(), Err(EncodeError::OutOfRange { field: "Torque" }));
        let c = Command {
            torque: -32.768,
            ..Command::ZERO
        };
        assert!(c.encode().is_ok());
        let c = Command {
            damping: -0.01,
            ..Command::ZERO
        };
        assert_eq!(
            c.encode(),
            Err(EncodeError::OutOfRange { field: "Damping" })
        );
        let c = Command {
            torque: f64::NAN,
            ..Command::ZERO
        };
        assert_eq!(c.encode(), Err(EncodeError::NonFinite { field: "Torque" }));
        // Rounding to the nearest step, not truncation: -0.0006 Nm is -1 mNm.
        let c = Command {
            torque: -0.0006,
            ..Command::ZERO
        };
        assert_eq!(c.encode().unwrap().data()[..2], (-1i16).to_le_bytes());
    }

    #[test]
    fn unit_conversions_are_the_documented_ones() {
        // 1 Nms/rad = 1000 mNm / (60/2π rpm) = 104.72 mNm/rpm.
        let c = Command {
            damping: 1.0,
            stiffness: 1.0,
            ..Command::ZERO
        };
        let d = c.encode().unwrap();
        assert_eq!(le_i16(d.data(), 4), 105);
        // 1 Nm/rad = 1000 mNm / (180/π deg) = 17.45 mNm/deg.
        assert_eq!(le_i16(d.data(), 6), 17);
    }
}
