//! # sbw-can
//!
//! The std runtime of sbw: signal logging ([`log`]: MCAP and CSV) and, in
//! progress, the CAN transport, the SENSO-Wheel and ODrive codecs, the
//! E2E-protected torque sensor and the 1 kHz Linux runtime.

pub mod log;

/// The version of the sbw-core this runtime was built against.
#[must_use]
pub fn core_version() -> &'static str {
    sbw_core::VERSION
}
