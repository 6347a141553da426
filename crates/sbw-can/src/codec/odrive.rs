//! ODrive CANSimple: the messages a torque-controlled feedback motor needs.
//! Layouts follow the vendor's DBC (`dbc/odrive-cansimple.dbc`, node 0)
//! signal for signal; the cantools cross-check compares them byte for byte.
//!
//! Identifier: `node_id << 5 | cmd` (11 bits: node 0..=63, cmd 0..=31).
//! Every message is DLC 8, little-endian; unused bytes are zero.
//!
//! | cmd | message | dir | bytes 0–3 | bytes 4–7 |
//! |---|---|---|---|---|
//! | 0x01 | [`Heartbeat`] | drive → host | Axis_Error u32 ([`AxisError`]) | Axis_State u32 ([`AxisState`]) |
//! | 0x07 | [`SetAxisState`] | host → drive | Axis_Requested_State u32 | 0 |
//! | 0x09 | [`EncoderEstimates`] | drive → host | Pos_Estimate f32 \[rev\] | Vel_Estimate f32 \[rev/s\] |
//! | 0x0B | [`SetControllerMode`] | host → drive | Control_Mode u32 | Input_Mode u32 |
//! | 0x0E | [`SetInputTorque`] | host → drive | Input_Torque f32 \[Nm\] | 0 |
//!
//! Revolutions become radians here and nowhere else (`rad = 2π · rev`,
//! computed in `f64`, so `f32 → rad → f32` is exact).
//!
//! ```
//! use sbw_can::codec::odrive::{EncoderEstimates, NodeId, SetInputTorque};
//!
//! let node = NodeId::new(3).unwrap();
//! let f = SetInputTorque { torque: -0.5 }.encode(node).unwrap();
//! assert_eq!(f.raw_id(), 3 << 5 | 0x0E);
//! assert_eq!(f.data_padded()[..4], (-0.5f32).to_le_bytes());
//!
//! let mut d = [0u8; 8];
//! d[..4].copy_from_slice(&0.25f32.to_le_bytes()); // a quarter turn
//! let e = EncoderEstimates::decode(node, 3 << 5 | 0x09, &d).unwrap();
//! assert_eq!(e.position, core::f64::consts::FRAC_PI_2);
//! assert!(NodeId::new(64).is_none());
//! ```

use core::f64::consts::TAU;

use embedded_can::{Frame, StandardId};

use super::{check, le_f32, le_u32, DecodeError, EncodeError};
use crate::CanFrame;

/// Every CANSimple message of the vendor DBC has DLC 8.
pub const DLC: usize = 8;

/// Command ids (the low 5 bits of the CAN id).
pub mod cmd {
    /// Drive → host, cyclic: axis error and state.
    pub const HEARTBEAT: u8 = 0x01;
    /// Host → drive: request an axis state.
    pub const SET_AXIS_STATE: u8 = 0x07;
    /// Drive → host (cyclic or on RTR): position and velocity estimates.
    pub const GET_ENCODER_ESTIMATES: u8 = 0x09;
    /// Host → drive: control mode and input mode.
    pub const SET_CONTROLLER_MODE: u8 = 0x0B;
    /// Host → drive: torque setpoint.
    pub const SET_INPUT_TORQUE: u8 = 0x0E;
}

/// An ODrive CAN node id, 0..=63 (6 bits of the 11-bit identifier).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct NodeId(u8);

impl NodeId {
    /// The largest node id.
    pub const MAX: u8 = 63;

    /// A node id, or `None` above 63.
    #[must_use]
    pub const fn new(raw: u8) -> Option<Self> {
        if raw <= Self::MAX {
            Some(NodeId(raw))
        } else {
            None
        }
    }

    /// The number.
    #[must_use]
    pub const fn get(self) -> u8 {
        self.0
    }

    /// The 11-bit identifier of `cmd` (only its low 5 bits are used) on
    /// this node.
    #[must_use]
    pub const fn can_id(self, cmd: u8) -> u16 {
        ((self.0 as u16) << 5) | (cmd as u16 & 0x1F)
    }

    fn sid(self, cmd: u8) -> StandardId {
        match StandardId::new(self.can_id(cmd)) {
            Some(id) => id,
            // Unreachable: node <= 63 and cmd <= 31 give at most 0x7FF.
            None => StandardId::MAX,
        }
    }
}

/// Split an 11-bit identifier into node id and command id.
///
/// ```
/// use sbw_can::codec::odrive::{split_id, NodeId};
/// assert_eq!(split_id(0x069), Some((NodeId::new(3).unwrap(), 0x09)));
/// assert_eq!(split_id(0x800), None);
/// ```
#[must_use]
pub const fn split_id(id: u32) -> Option<(NodeId, u8)> {
    if id > 0x7FF {
        return None;
    }
    Some((NodeId((id >> 5) as u8), (id & 0x1F) as u8))
}

fn u32_field(value: u32) -> [u8; 4] {
    value.to_le_bytes()
}

fn f32_field(x: f64, field: &'static str) -> Result<[u8; 4], EncodeError> {
    if !x.is_finite() {
        return Err(EncodeError::NonFinite { field });
    }
    let v = x as f32;
    // `as f32` rounds to the nearest f32 and overflows to ±inf above
    // f32::MAX: that is out of range, not infinite input.
    if !v.is_finite() {
        return Err(EncodeError::OutOfRange { field });
    }
    Ok(v.to_le_bytes())
}

fn finite(v: f32, field: &'static str) -> Result<f64, DecodeError> {
    if v.is_finite() {
        Ok(f64::from(v))
    } else {
        Err(DecodeError::OutOfRange { field })
    }
}

fn frame8(node: NodeId, cmd: u8, lo: [u8; 4], hi: [u8; 4]) -> CanFrame {
    CanFrame::from_array(
        node.sid(cmd),
        [lo[0], lo[1], lo[2], lo[3], hi[0], hi[1], hi[2], hi[3]],
    )
}

/// The RTR frame that asks `node` for its encoder estimates (for drives
/// whose cyclic `encoder_rate_ms` is 0).
#[must_use]
pub fn encoder_estimates_request(node: NodeId) -> CanFrame {
    match CanFrame::new_remote(node.sid(cmd::GET_ENCODER_ESTIMATES), DLC) {
        Some(f) => f,
        // Unreachable: DLC 8 is a valid remote-frame length.
        None => CanFrame::from_array(node.sid(cmd::GET_ENCODER_ESTIMATES), []),
    }
}

/// Axis states (ODrive firmware 0.5.x `AxisState`, the generation of the
/// vendor DBC; 14 is from later firmware). 5 (sensorless control in 0.4)
/// is no longer defined and is decoded as out of range.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[allow(missing_docs)]
pub enum AxisState {
    Undefined,
    Idle,
    StartupSequence,
    FullCalibrationSequence,
    MotorCalibration,
    EncoderIndexSearch,
    EncoderOffsetCalibration,
    ClosedLoopControl,
    LockinSpin,
    EncoderDirFind,
    Homing,
    EncoderHallPolarityCalibration,
    EncoderHallPhaseCalibration,
    AnticoggingCalibration,
}

impl AxisState {
    /// Every state, in numeric order.
    pub const ALL: [AxisState; 14] = [
        AxisState::Undefined,
        AxisState::Idle,
        AxisState::StartupSequence,
        AxisState::FullCalibrationSequence,
        AxisState::MotorCalibration,
        AxisState::EncoderIndexSearch,
        AxisState::EncoderOffsetCalibration,
        AxisState::ClosedLoopControl,
        AxisState::LockinSpin,
        AxisState::EncoderDirFind,
        AxisState::Homing,
        AxisState::EncoderHallPolarityCalibration,
        AxisState::EncoderHallPhaseCalibration,
        AxisState::AnticoggingCalibration,
    ];

    /// The number on the wire.
    #[must_use]
    pub const fn raw(self) -> u32 {
        match self {
            AxisState::Undefined => 0,
            AxisState::Idle => 1,
            AxisState::StartupSequence => 2,
            AxisState::FullCalibrationSequence => 3,
            AxisState::MotorCalibration => 4,
            AxisState::EncoderIndexSearch => 6,
            AxisState::EncoderOffsetCalibration => 7,
            AxisState::ClosedLoopControl => 8,
            AxisState::LockinSpin => 9,
            AxisState::EncoderDirFind => 10,
            AxisState::Homing => 11,
            AxisState::EncoderHallPolarityCalibration => 12,
            AxisState::EncoderHallPhaseCalibration => 13,
            AxisState::AnticoggingCalibration => 14,
        }
    }

    /// The state for a number, if it is one.
    #[must_use]
    pub fn from_raw(raw: u32) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.raw() == raw)
    }
}

/// The heartbeat's axis error word (ODrive 0.5.x `AxisError`). Unknown bits
/// are kept: any set bit is an error.
#[derive(Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct AxisError(pub u32);

impl AxisError {
    /// No error.
    pub const NONE: Self = AxisError(0);
    /// A state was requested that the axis cannot enter now.
    pub const INVALID_STATE: Self = AxisError(0x0000_0001);
    /// The motor reported an error.
    pub const MOTOR_FAILED: Self = AxisError(0x0000_0040);
    /// The sensorless estimator reported an error.
    pub const SENSORLESS_ESTIMATOR_FAILED: Self = AxisError(0x0000_0080);
    /// The encoder reported an error.
    pub const ENCODER_FAILED: Self = AxisError(0x0000_0100);
    /// The controller reported an error.
    pub const CONTROLLER_FAILED: Self = AxisError(0x0000_0200);
    /// The axis watchdog expired (commands stopped arriving).
    pub const WATCHDOG_TIMER_EXPIRED: Self = AxisError(0x0000_0800);
    /// The minimum end stop was hit.
    pub const MIN_ENDSTOP_PRESSED: Self = AxisError(0x0000_1000);
    /// The maximum end stop was hit.
    pub const MAX_ENDSTOP_PRESSED: Self = AxisError(0x0000_2000);
    /// An emergency stop was requested.
    pub const ESTOP_REQUESTED: Self = AxisError(0x0000_4000);
    /// Homing was requested without an end stop configured.
    pub const HOMING_WITHOUT_ENDSTOP: Self = AxisError(0x0002_0000);
    /// Motor or FET overtemperature.
    pub const OVER_TEMP: Self = AxisError(0x0004_0000);
    /// Position control was requested without a known position.
    pub const UNKNOWN_POSITION: Self = AxisError(0x0008_0000);

    /// The named flags with their names, in bit order.
    pub const NAMED: [(AxisError, &'static str); 12] = [
        (Self::INVALID_STATE, "invalid state"),
        (Self::MOTOR_FAILED, "motor failed"),
        (
            Self::SENSORLESS_ESTIMATOR_FAILED,
            "sensorless estimator failed",
        ),
        (Self::ENCODER_FAILED, "encoder failed"),
        (Self::CONTROLLER_FAILED, "controller failed"),
        (Self::WATCHDOG_TIMER_EXPIRED, "watchdog timer expired"),
        (Self::MIN_ENDSTOP_PRESSED, "min endstop pressed"),
        (Self::MAX_ENDSTOP_PRESSED, "max endstop pressed"),
        (Self::ESTOP_REQUESTED, "estop requested"),
        (Self::HOMING_WITHOUT_ENDSTOP, "homing without endstop"),
        (Self::OVER_TEMP, "over temperature"),
        (Self::UNKNOWN_POSITION, "unknown position"),
    ];

    /// The set bits that have no name here.
    #[must_use]
    pub fn unknown(self) -> u32 {
        let named = Self::NAMED.iter().fold(0, |m, (f, _)| m | f.0);
        self.0 & !named
    }
}

flag_word!(
    /// `motor failed | watchdog timer expired | 0x00000002`, or `none`.
    AxisError(u32),
    8
);

/// A CANSimple mode enumeration numbered from 0 in declaration order, with
/// `ALL` (`$n` modes), `raw` and `from_raw`.
macro_rules! numbered_modes {
    ($(#[$doc:meta])* $name:ident[$n:literal] { $($mode:ident),+ $(,)? }) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        #[allow(missing_docs)]
        pub enum $name {
            $($mode),+
        }

        impl $name {
            /// Every mode, in numeric order.
            pub const ALL: [$name; $n] = [$($name::$mode),+];

            /// The number on the wire.
            #[must_use]
            pub const fn raw(self) -> u32 {
                self as u32
            }

            /// The mode for a number, if it is one.
            #[must_use]
            pub fn from_raw(raw: u32) -> Option<Self> {
                Self::ALL.into_iter().find(|m| m.raw() == raw)
            }
        }
    };
}

numbered_modes! {
    /// Controller modes (`ControlMode`).
    ControlMode[4] {
        Voltage,
        Torque,
        Velocity,
        Position,
    }
}

numbered_modes! {
    /// Input modes (`InputMode`).
    InputMode[9] {
        Inactive,
        Passthrough,
        VelRamp,
        PosFilter,
        MixChannels,
        TrapTraj,
        TorqueRamp,
        Mirror,
        Tuning,
    }
}

/// Cmd 0x01, drive → host: axis error and state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Heartbeat {
    /// Axis error word.
    pub axis_error: AxisError,
    /// Current axis state.
    pub axis_state: AxisState,
}

impl Heartbeat {
    /// Encode (the virtual drive's side).
    pub fn encode(&self, node: NodeId) -> Result<CanFrame, EncodeError> {
        Ok(frame8(
            node,
            cmd::HEARTBEAT,
            u32_field(self.axis_error.0),
            u32_field(self.axis_state.raw()),
        ))
    }

    /// Decode; an undefined axis state is out of range.
    ///
    /// The vendor DBC makes `Axis_State` a 32-bit signal, so this decoder
    /// does too; firmware that packs extra flags into bytes 5–7 is reported
    /// as `OutOfRange { field: "Axis_State" }` rather than misread.
    pub fn decode(node: NodeId, id: u32, data: &[u8]) -> Result<Self, DecodeError> {
        check(id, data, node.can_id(cmd::HEARTBEAT).into(), DLC)?;
        let axis_state = AxisState::from_raw(le_u32(data, 4)).ok_or(DecodeError::OutOfRange {
            field: "Axis_State",
        })?;
        Ok(Heartbeat {
            axis_error: AxisError(le_u32(data, 0)),
            axis_state,
        })
    }

    decode_frame!(node: NodeId);
}

/// Cmd 0x07, host → drive: request an axis state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SetAxisState {
    /// The requested state (`Undefined` cannot be requested).
    pub requested: AxisState,
}

impl SetAxisState {
    /// Encode; refuses `Undefined`, which the drive would flag as
    /// `INVALID_STATE`.
    pub fn encode(&self, node: NodeId) -> Result<CanFrame, EncodeError> {
        if self.requested == AxisState::Undefined {
            return Err(EncodeError::OutOfRange {
                field: "Axis_Requested_State",
            });
        }
        Ok(frame8(
            node,
            cmd::SET_AXIS_STATE,
            u32_field(self.requested.raw()),
            [0; 4],
        ))
    }

    /// Decode (the virtual drive's side).
    pub fn decode(node: NodeId, id: u32, data: &[u8]) -> Result<Self, DecodeError> {
        check(id, data, node.can_id(cmd::SET_AXIS_STATE).into(), DLC)?;
        match AxisState::from_raw(le_u32(data, 0)) {
            Some(AxisState::Undefined) | None => Err(DecodeError::OutOfRange {
                field: "Axis_Requested_State",
            }),
            Some(requested) => Ok(SetAxisState { requested }),
        }
    }

    decode_frame!(node: NodeId);
}

/// Cmd 0x0B, host → drive: control and input mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SetControllerMode {
    /// Control mode.
    pub control_mode: ControlMode,
    /// Input mode.
    pub input_mode: InputMode,
}

impl SetControllerMode {
    /// Torque control with the setpoint applied as sent: the haptic loop
    /// does its own filtering and must not have a ramp in its path.
    pub const TORQUE_PASSTHROUGH: SetControllerMode = SetControllerMode {
        control_mode: ControlMode::Torque,
        input_mode: InputMode::Passthrough,
    };

    /// Encode.
    pub fn encode(&self, node: NodeId) -> Result<CanFrame, EncodeError> {
        Ok(frame8(
            node,
            cmd::SET_CONTROLLER_MODE,
            u32_field(self.control_mode.raw()),
            u32_field(self.input_mode.raw()),
        ))
    }

    /// Decode (the virtual drive's side).
    pub fn decode(node: NodeId, id: u32, data: &[u8]) -> Result<Self, DecodeError> {
        check(id, data, node.can_id(cmd::SET_CONTROLLER_MODE).into(), DLC)?;
        let control_mode =
            ControlMode::from_raw(le_u32(data, 0)).ok_or(DecodeError::OutOfRange {
                field: "Control_Mode",
            })?;
        let input_mode = InputMode::from_raw(le_u32(data, 4)).ok_or(DecodeError::OutOfRange {
            field: "Input_Mode",
        })?;
        Ok(SetControllerMode {
            control_mode,
            input_mode,
        })
    }

    decode_frame!(node: NodeId);
}

/// Cmd 0x09, drive → host: position and velocity estimates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EncoderEstimates {
    /// Position θ_mot \[rad\] (sent as f32 revolutions).
    pub position: f64,
    /// Velocity ω_mot \[rad/s\] (sent as f32 rev/s).
    pub velocity: f64,
}

impl EncoderEstimates {
    /// Encode (the virtual drive's side); rad → rev rounds to the nearest
    /// `f32`.
    pub fn encode(&self, node: NodeId) -> Result<CanFrame, EncodeError> {
        Ok(frame8(
            node,
            cmd::GET_ENCODER_ESTIMATES,
            f32_field(self.position / TAU, "Pos_Estimate")?,
            f32_field(self.velocity / TAU, "Vel_Estimate")?,
        ))
    }

    /// Decode; NaN or infinite estimates are out of range.
    pub fn decode(node: NodeId, id: u32, data: &[u8]) -> Result<Self, DecodeError> {
        check(
            id,
            data,
            node.can_id(cmd::GET_ENCODER_ESTIMATES).into(),
            DLC,
        )?;
        Ok(EncoderEstimates {
            position: finite(le_f32(data, 0), "Pos_Estimate")? * TAU,
            velocity: finite(le_f32(data, 4), "Vel_Estimate")? * TAU,
        })
    }

    decode_frame!(node: NodeId);
}

/// Cmd 0x0E, host → drive: torque setpoint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SetInputTorque {
    /// Torque \[Nm\] (sent as f32).
    pub torque: f64,
}

impl SetInputTorque {
    /// Encode; refuses non-finite torque and values beyond `f32`.
    pub fn encode(&self, node: NodeId) -> Result<CanFrame, EncodeError> {
        Ok(frame8(
            node,
            cmd::SET_INPUT_TORQUE,
            f32_field(self.torque, "Input_Torque")?,
            [0; 4],
        ))
    }

    /// Decode (the virtual drive's side); non-finite torque is out of range.
    pub fn decode(node: NodeId, id: u32, data: &[u8]) -> Result<Self, DecodeError> {
        check(id, data, node.can_id(cmd::SET_INPUT_TORQUE).into(), DLC)?;
        Ok(SetInputTorque {
            torque: finite(le_f32(data, 0), "Input_Torque")?,
        })
    }

    decode_frame!(node: NodeId);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn node(n: u8) -> NodeId {
        NodeId::new(n).unwrap()
    }

    #[test]
    fn ids_cover_the_11_bit_space_without_overlap() {
        for n in 0..=63 {
            for c in 0..32 {
                let id = node(n).can_id(c);
                assert!(id <= 0x7FF);
                assert_eq!(split_id(id.into()), Some((node(n), c)));
            }
        }
    }

    #[test]
    fn heartbeat_layout_matches_the_dbc() {
        let hb = Heartbeat {
            axis_error: AxisError::WATCHDOG_TIMER_EXPIRED,
            axis_state: AxisState::ClosedLoopControl,
        };
        let f = hb.encode(node(1)).unwrap();
        assert_eq!(f.raw_id(), 0x21);
        assert_eq!(f.data(), &[0x00, 0x08, 0, 0, 8, 0, 0, 0]);
        assert_eq!(Heartbeat::decode_frame(node(1), &f), Ok(hb));
        // Another node's heartbeat is not ours.
        assert_eq!(
            Heartbeat::decode_frame(node(2), &f),
            Err(DecodeError::WrongId {
                expected: 0x41,
                found: 0x21
            })
        );
        let mut d = *f.data_padded();
        d[4] = 5;
        assert_eq!(
            Heartbeat::decode(node(1), 0x21, &d),
            Err(DecodeError::OutOfRange {
                field: "Axis_State"
            })
        );
    }

    #[test]
    fn unknown_axis_error_bits_are_kept() {
        let e = AxisError(0x0000_0802);
        assert!(e.contains(AxisError::WATCHDOG_TIMER_EXPIRED));
        assert_eq!(e.unknown(), 0x2);
        extern crate std;
        use std::string::ToString;
        assert_eq!(e.to_string(), "watchdog timer expired | 0x00000002");
    }

    #[test]
    fn torque_encoding_refuses_what_f32_cannot_carry() {
        let n = node(0);
        assert_eq!(
            SetInputTorque { torque: f64::NAN }.encode(n),
            Err(EncodeError::NonFinite {
                field: "Input_Torque"
            })
        );
        assert_eq!(
            SetInputTorque { torque: 1e39 }.encode(n),
            Err(EncodeError::OutOfRange {
                field: "Input_Torque"
            })
        );
        let mut d = [0u8; 8];
        d[..4].copy_from_slice(&f32::INFINITY.to_le_bytes());
        assert!(SetInputTorque::decode(n, 0x0E, &d).is_err());
    }

    #[test]
    fn controller_mode_and_axis_state_requests() {
        let n = node(5);
        let f = SetControllerMode::TORQUE_PASSTHROUGH.encode(n).unwrap();
        assert_eq!(f.raw_id(), 5 << 5 | 0x0B);
        assert_eq!(f.data(), &[1, 0, 0, 0, 1, 0, 0, 0]);
        assert_eq!(
            SetControllerMode::decode_frame(n, &f),
            Ok(SetControllerMode::TORQUE_PASSTHROUGH)
        );
        let f = SetAxisState {
            requested: AxisState::ClosedLoopControl,
        }
        .encode(n)
        .unwrap();
        assert_eq!(f.data(), &[8, 0, 0, 0, 0, 0, 0, 0]);
        assert!(SetAxisState {
            requested: AxisState::Undefined
        }
        .encode(n)
        .is_err());
        let r = encoder_estimates_request(n);
        assert!(r.is_remote_frame());
        assert_eq!(r.raw_id(), 5 << 5 | 0x09);
    }
}
