//! # sbw
//!
//! Facade over the sbw crates: [`core`] (the `no_std` plant, filters,
//! reference, controllers and per-step closed loop), [`analysis`] (the
//! host-side linear analysis, identification, batch simulation and tuning)
//! and [`can`] (the CAN runtime). The `sbw` command-line binary lives in
//! this package.
pub use sbw_analysis as analysis;
pub use sbw_can as can;
pub use sbw_core as core;
