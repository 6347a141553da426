//! # sbw
//!
//! Facade over the sbw crates: [`core`] (the `no_std` plant, filters,
//! reference and controllers) and [`can`] (the CAN runtime). The `sbw`
//! command-line binary lives in this package.
pub use sbw_can as can;
pub use sbw_core as core;
