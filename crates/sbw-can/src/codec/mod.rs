//! Frame codecs: typed SI values ⇄ CAN frames, no heap, `no_std`.
//!
//! | module | protocol | frames |
//! |---|---|---|
//! | [`sensowheel`] | SENSO-Wheel normal mode (SPEC §8) | 0x200 control, 0x210 status, 0x201 command, 0x211 feedback |
//! | [`odrive`] | ODrive CANSimple (vendor DBC) | Heartbeat, Set_Axis_State, Set_Controller_Mode, Get_Encoder_Estimates, Set_Input_Torque |
//! | [`torque_sensor`] | torsion-bar torque sensor with AUTOSAR E2E P11 | one 4-byte frame |
//!
//! Every message type has `encode(..) -> Result<CanFrame, EncodeError>` and
//! `decode(.., id, data) -> Result<Self, DecodeError>` (plus `decode_frame`
//! for any [`embedded_can::Frame`]). Values inside are SI (rad, rad/s, Nm,
//! Nms/rad, Nm/rad, fractions); protocol units (mNm, 0.009°, rpm, rev, %)
//! exist only in these modules, next to the byte layout they belong to.
//!
//! Decoders check the identifier, the frame kind (standard data frame) and
//! the exact DLC of the DBC, then every field's range, and never panic.
//! Encoders refuse non-finite and unrepresentable values instead of
//! saturating: a torque command that does not fit the frame is a bug
//! upstream (the controllers saturate long before), and silently clipping
//! it would hide that bug.
//!
//! Physical values are `f64`: every raw value of every field (an `i32`
//! position count, an `f32` ODrive estimate) maps to an `f64` exactly and
//! back, so `decode(encode(x))` is the identity up to the field's
//! quantisation only. Firmware stepping in `f32` converts once.

use core::fmt;

use embedded_can::{Frame, Id, StandardId};

/// The accessors, `Display` and `Debug` of an error-flag word `$name($raw)`
/// whose impl has `NAMED` (flag, name) pairs and `unknown()`: `Display`
/// lists the set flags' names joined by ` | `, then any unknown bits in
/// `$hex` hex digits, or `none`; `Debug` adds the raw word.
macro_rules! flag_word {
    ($(#[$display_doc:meta])* $name:ident($raw:ty), $hex:literal) => {
        impl $name {
            /// The raw word.
            #[must_use]
            pub const fn bits(self) -> $raw {
                self.0
            }

            /// No bit set.
            #[must_use]
            pub const fn is_empty(self) -> bool {
                self.0 == 0
            }

            /// All bits of `other` are set.
            #[must_use]
            pub const fn contains(self, other: $name) -> bool {
                self.0 & other.0 == other.0
            }
        }

        $(#[$display_doc])*
        impl core::fmt::Display for $name {
            fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                if self.is_empty() {
                    return f.write_str("none");
                }
                let mut sep = "";
                for (flag, name) in Self::NAMED {
                    if self.contains(flag) {
                        write!(f, "{sep}{name}")?;
                        sep = " | ";
                    }
                }
                if self.unknown() != 0 {
                    write!(f, "{sep}0x{:0w$X}", self.unknown(), w = $hex)?;
                }
                Ok(())
            }
        }

        impl core::fmt::Debug for $name {
            fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                write!(f, "{}(0x{:0w$X}: {self})", stringify!($name), self.0, w = $hex)
            }
        }
    };
}

/// `decode_frame`: the message's `decode` applied to any standard data
/// frame (`$arg`: what `decode` takes before the id and payload).
macro_rules! decode_frame {
    ($($arg:ident: $ty:ty),*) => {
        /// [`decode`](Self::decode) any standard data frame.
        pub fn decode_frame<F: embedded_can::Frame>(
            $($arg: $ty,)*
            frame: &F,
        ) -> Result<Self, crate::codec::DecodeError> {
            let (id, data) = crate::codec::standard_data(frame)?;
            Self::decode($($arg,)* id, data)
        }
    };
}

pub mod odrive;
pub mod sensowheel;
pub mod torque_sensor;

/// Why a frame could not be decoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DecodeError {
    /// The identifier is not the one this message uses.
    WrongId {
        /// The identifier this decoder reads.
        expected: u32,
        /// The identifier of the frame given.
        found: u32,
    },
    /// An extended (29-bit) identifier or a remote frame where a standard
    /// data frame is expected.
    WrongFrameKind,
    /// The payload length differs from the DBC's DLC.
    WrongLength {
        /// The DLC of the DBC.
        expected: usize,
        /// The length of the payload given.
        found: usize,
    },
    /// A field holds a value outside its documented range (an undefined
    /// enumerator, a negative damping, a non-finite float, ...).
    OutOfRange {
        /// The field's name as in the DBC.
        field: &'static str,
    },
    /// Bits this protocol reserves are set: the sender speaks a variant we
    /// do not model, so its meaning would be guessed.
    ReservedBits {
        /// The field's name as in the DBC.
        field: &'static str,
    },
}

impl fmt::Display for DecodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            DecodeError::WrongId { expected, found } => {
                write!(f, "wrong CAN id 0x{found:03X} (expected 0x{expected:03X})")
            }
            DecodeError::WrongFrameKind => {
                f.write_str("not a standard-id data frame (extended id or remote frame)")
            }
            DecodeError::WrongLength { expected, found } => {
                write!(f, "wrong DLC {found} (expected {expected})")
            }
            DecodeError::OutOfRange { field } => write!(f, "field {field} out of range"),
            DecodeError::ReservedBits { field } => write!(f, "reserved bits set in {field}"),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for DecodeError {}

/// Why a value could not be encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EncodeError {
    /// NaN or infinite.
    NonFinite {
        /// The field's name as in the DBC.
        field: &'static str,
    },
    /// Finite, but outside what the field can carry or what the protocol
    /// allows (e.g. a negative damping).
    OutOfRange {
        /// The field's name as in the DBC.
        field: &'static str,
    },
    /// The SENSO-Wheel control frame asked to switch the drive's CAN
    /// watchdog off through the normal encoder; see
    /// [`sensowheel::Control::encode_allowing_watchdog_off`].
    WatchdogOffRefused,
}

impl fmt::Display for EncodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            EncodeError::NonFinite { field } => write!(f, "field {field} is not finite"),
            EncodeError::OutOfRange { field } => {
                write!(f, "field {field} out of the range the frame can carry")
            }
            EncodeError::WatchdogOffRefused => f.write_str(
                "refusing to switch the drive's CAN watchdog off in normal operation \
                 (use encode_allowing_watchdog_off on a bench)",
            ),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for EncodeError {}

/// The standard id and payload of a data frame, or why it is not one.
pub(crate) fn standard_data<F: Frame>(frame: &F) -> Result<(u32, &[u8]), DecodeError> {
    match frame.id() {
        Id::Standard(id) if !frame.is_remote_frame() => Ok((u32::from(id.as_raw()), frame.data())),
        _ => Err(DecodeError::WrongFrameKind),
    }
}

/// Check the id and exact length of a frame.
pub(crate) fn check(id: u32, data: &[u8], expected_id: u32, len: usize) -> Result<(), DecodeError> {
    if id != expected_id {
        return Err(DecodeError::WrongId {
            expected: expected_id,
            found: id,
        });
    }
    if data.len() != len {
        return Err(DecodeError::WrongLength {
            expected: len,
            found: data.len(),
        });
    }
    Ok(())
}

/// `round(x / step)` as an integer in `[min, max]`, or why not.
///
/// Rounding to nearest (not truncation) keeps the quantisation error within
/// half a step and symmetric about zero, so a controller's small torque does
/// not acquire a bias towards zero at the frame boundary.
pub(crate) fn quantize(
    x: f64,
    step: f64,
    min: i64,
    max: i64,
    field: &'static str,
) -> Result<i64, EncodeError> {
    if !x.is_finite() {
        return Err(EncodeError::NonFinite { field });
    }
    let q = libm::round(x / step);
    // Compare in f64 before converting: `as i64` saturates, which would make
    // an out-of-range value look like the extreme in-range one.
    if q < min as f64 || q > max as f64 {
        return Err(EncodeError::OutOfRange { field });
    }
    Ok(q as i64)
}

/// Little-endian field access on a fixed payload (indices are constants at
/// every call site, so the bounds checks are resolved at compile time).
pub(crate) fn le_i16(d: &[u8], at: usize) -> i16 {
    i16::from_le_bytes([d[at], d[at + 1]])
}

pub(crate) fn le_u16(d: &[u8], at: usize) -> u16 {
    u16::from_le_bytes([d[at], d[at + 1]])
}

pub(crate) fn le_i32(d: &[u8], at: usize) -> i32 {
    i32::from_le_bytes([d[at], d[at + 1], d[at + 2], d[at + 3]])
}

pub(crate) fn le_u32(d: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([d[at], d[at + 1], d[at + 2], d[at + 3]])
}

pub(crate) fn le_f32(d: &[u8], at: usize) -> f32 {
    f32::from_le_bytes([d[at], d[at + 1], d[at + 2], d[at + 3]])
}

/// A standard id from a protocol constant, checked at compile time.
pub(crate) const fn sid(raw: u16) -> StandardId {
    match StandardId::new(raw) {
        Some(id) => id,
        None => panic!("CAN id constant above 0x7FF"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantize_rounds_to_nearest_and_checks_range() {
        assert_eq!(quantize(0.0014, 0.001, -10, 10, "x"), Ok(1));
        assert_eq!(quantize(-0.0016, 0.001, -10, 10, "x"), Ok(-2));
        assert_eq!(
            quantize(0.0111, 0.001, -10, 10, "x"),
            Err(EncodeError::OutOfRange { field: "x" })
        );
        assert_eq!(
            quantize(f64::NAN, 0.001, -10, 10, "x"),
            Err(EncodeError::NonFinite { field: "x" })
        );
        assert_eq!(
            quantize(1e300, 1e-3, i64::from(i16::MIN), i64::from(i16::MAX), "x"),
            Err(EncodeError::OutOfRange { field: "x" })
        );
    }
}
