//! # sbw-can
//!
//! The std runtime of sbw: CAN transport, motor-drive codecs and logging.
//! This crate is a placeholder that builds against `sbw-core`; the SocketCAN
//! transport, the SENSO-Wheel and ODrive codecs, the E2E-protected torque
//! sensor and the 1 kHz runtime land with their own issue.

/// The version of the sbw-core this runtime was built against.
#[must_use]
pub fn core_version() -> &'static str {
    sbw_core::VERSION
}
