//! Batch simulation: [`run()`](fn@run) steps the per-sample closed loop of
//! [`sbw_core::sim`] for a whole run and collects the time series
//! ([`Trace`]); [`metrics()`](fn@metrics) reduces a trace to the tracking
//! figures (H1 estimates against the reference, RMS error, saturation);
//! [`scenario`] defines one run (names, defaults, ranges, checks) and builds
//! its closed loop, for the CLI and the Python bindings alike.
//!
//! The per-step items of `sbw_core::sim` are re-exported here, so a batch
//! user names one module.

pub mod metrics;
pub mod run;
pub mod scenario;

pub use metrics::{metrics, BandDeviation, Metrics};
pub use run::{record_rows, run, Trace, ROWS};
pub use sbw_core::sim::{
    closed_loop, world, ClosedLoop, Law, Options, PlantState, Sample, SimError, WheelInput, World,
    CHANNELS, N_SIGNALS,
};
pub use scenario::Scenario;
