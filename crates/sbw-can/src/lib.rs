//! # sbw-can
//!
//! The CAN side of sbw: how the haptic controller talks to the feedback
//! motor and the torque sensor (SPEC §8).
//!
//! | module | concept | needs std |
//! |---|---|---|
//! | [`frame`] | [`CanFrame`], a `Copy` classic CAN frame implementing [`embedded_can::Frame`] | no |
//! | [`codec`] | SENSO-Wheel, ODrive CANSimple and torque-sensor frames ⇄ SI values | no |
//! | `dbc` | a small DBC reader (`BO_`/`SG_`, Intel/Motorola, signed, float): bus frames → physical values; sbw's three DBC files embedded | yes |
//! | [`e2e`] | AUTOSAR E2E Profile 11: CRC-8 SAE J1850, alive counter, receiver classification | no |
//! | [`status`] | what the drive and the bus report: power state, drive fault, feedback sample, bus fault kind | no |
//! | [`supervisor`] | timeouts, E2E, plausibility, drive errors → latched trip, torque ramp, disable | no |
//! | `bus` | the `CanBus` trait, SocketCAN, a deterministic virtual bus with faults | yes |
//! | `clock` | monotonic and simulated time for the bus and the runtime | yes |
//! | `driver` | the `MotorDriver` trait; SENSO-Wheel and ODrive drivers (bring-up, enable, torque, feedback, status) | yes |
//! | `session` | one period of controller + driver + torque sensor + supervisor against a bus (`sbw run`'s loop body) | yes |
//! | `runtime` | the 1 kHz absolute-deadline loop, jitter histogram, real-time setup | yes |
//! | `latency` | the drive's measured command-to-effect latency (torque echo or frame timing), kept by the session | yes |
//! | `log` | MCAP and CSV signal logs, the SPSC ring and logging thread, `candump -L` logs, reading and recovery | yes |
//! | `hil` | virtual SENSO-Wheel / ODrive / torque-sensor nodes simulating the rig | yes |
//!
//! The codecs, E2E, the status types and the supervisor allocate nothing
//! and build without std (`--no-default-features`, e.g. for
//! `thumbv7em-none-eabihf`), so the same code runs in a sensor's or a
//! drive's firmware, in the controller's firmware (`examples/firmware`)
//! and on the Linux host. Features: `std` (default) adds the transport,
//! clock, drivers, session, runtime and logging; `socketcan` (default,
//! Linux) the SocketCAN bus; `vcan_tests` the tests that need a `vcan0`
//! interface (`scripts/vcan.sh`).
//!
//! [`embedded_can`] is re-exported, as socketcan-rs does, so users name the
//! same `Frame`, `Id` and `StandardId` this crate implements.
//!
//! ```
//! use sbw_can::codec::sensowheel::{Command, Feedback};
//! use sbw_can::embedded_can::Frame as _;
//!
//! let frame = Command { torque: 0.75, ..Command::ZERO }.encode().unwrap();
//! assert_eq!(frame.raw_id(), 0x201);
//! assert!(Feedback::decode_frame(&frame).is_err()); // not a feedback frame
//! ```
#![cfg_attr(not(feature = "std"), no_std)]
// `!(x > 0.0)` is deliberate where used: it is true for NaN, `x <= 0.0` is not.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub use embedded_can;
pub use embedded_can::{ExtendedId, Frame as EmbeddedFrame, Id, StandardId};

pub mod codec;
#[cfg(feature = "std")]
pub mod dbc;
pub mod e2e;
pub mod frame;
pub mod status;
pub mod supervisor;

#[cfg(feature = "std")]
pub mod bus;
#[cfg(feature = "std")]
pub mod clock;
#[cfg(feature = "std")]
pub mod driver;
#[cfg(feature = "std")]
pub mod hil;
#[cfg(feature = "std")]
pub mod latency;
#[cfg(feature = "std")]
pub mod log;
#[cfg(feature = "std")]
pub mod runtime;
#[cfg(feature = "std")]
pub mod session;

pub use codec::{DecodeError, EncodeError};
pub use frame::CanFrame;

/// The version of the sbw-core this crate was built against.
#[must_use]
pub fn core_version() -> &'static str {
    sbw_core::VERSION
}
