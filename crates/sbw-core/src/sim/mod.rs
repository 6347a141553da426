//! Closed-loop simulation: the plant in any configuration (exact ZOH,
//! oversampled), sensors with quantisation and seeded noise, a control law
//! (one of the haptic controllers, or the identification laws), optional
//! one-sample transport delay, the drive's torque limit, and the virtual
//! driver of [`crate::excitation`].
//!
//! [`ClosedLoop::step`] is one controller period, allocation-free and
//! `no_std`, so the same loop body serves firmware-style tests, benchmarks
//! and the hardware-in-the-loop wheel (`sbw_can::hil`); the batch runner that
//! collects whole time series, and its metrics, are `sbw_analysis::sim`.
//!
//! Excitation units by configuration: `Impedance` — `θ_s,req` \[rad\] (and its
//! rate); `Rigid` — `M_arm` \[Nm\]; `HandsOff` — an external wheel torque
//! `M_ext` \[Nm\]; with [`Law::Motor`] the excitation is the motor torque
//! \[Nm\] and the wheel side is left alone.

pub mod closed_loop;
pub mod world;

pub use closed_loop::{ClosedLoop, Law, Options, Sample, SimError, CHANNELS, N_SIGNALS};
pub use world::{PlantState, WheelInput, World};
