//! Closed-loop simulation: the plant in any configuration (exact ZOH,
//! oversampled), sensors with quantisation and seeded noise, a control law
//! (one of the haptic controllers, or the identification laws), optional
//! one-sample transport delay, the drive's torque limit, and the virtual
//! driver of [`crate::driver`].
//!
//! [`ClosedLoop::step`] is one controller period, allocation-free and
//! `no_std`, so the same loop body serves firmware-style tests, benchmarks
//! and the hardware-in-the-loop wheel; [`run()`](fn@run) (std) collects whole time
//! series. The simulator lives in sbw-core rather than in the facade so the
//! Python bindings and the CAN crate's virtual wheel share it.
//!
//! Excitation units by configuration: `Impedance` — `θ_s,req` \[rad\] (and its
//! rate); `Rigid` — `M_arm` \[Nm\]; `HandsOff` — an external wheel torque
//! `M_ext` \[Nm\]; with [`Law::Motor`] the excitation is the motor torque
//! \[Nm\] and the wheel side is left alone.

pub mod closed_loop;
#[cfg(feature = "std")]
pub mod metrics;
#[cfg(feature = "std")]
pub mod run;
pub mod world;

pub use closed_loop::{ClosedLoop, Law, Options, Sample, SimError, CHANNELS, N_SIGNALS};
#[cfg(feature = "std")]
pub use metrics::{metrics, BandDeviation, Metrics};
#[cfg(feature = "std")]
pub use run::{run, Trace};
pub use world::{PlantState, WheelInput, World};
