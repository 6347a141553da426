//! The three haptic controllers of the paper's §III — the lower-level
//! control that makes the force-feedback motor render the steering-feel
//! reference (SPEC §4).
//!
//! | controller | higher level | lower level | type |
//! |---|---|---|---|
//! | open loop, Fig. 3(a) | `M_tb,ref = G_ref⁻¹F θ_mot` (9) | `M_mot = M_tb,ref` | [`OpenLoop`] |
//! | torque, Fig. 3(b) | `M_tb,ref = G_ref⁻¹F θ_mot` (9) | `M_mot = (K_p,M + K_i,M/s)(M_tb,ref − M_tb)` (13) | [`TorqueControl`] |
//! | position, Fig. 3(c) | `θ_mot,ref = G_ref M_tb` | `M_mot = (K_p,θ + K_i,θ/s + F(s)(K_d,θ s + K_d2,θ s²))(θ_mot − θ_mot,ref)` (25), (29) | [`PositionControl`] |
//!
//! All three implement [`Controller`]: given a [`Measurement`] (θ_mot,
//! M_tb; SI units) return the saturated motor torque command `M_mot`.
//! [`Haptic`] holds all three and switches among them bumplessly.
//!
//! ## Layout
//!
//! Each file imports only files listed above it:
//!
//! | module | holds |
//! |---|---|
//! | `error` | [`ControlError`], the error of every `try_new` |
//! | [`limits`] | [`Limits`], [`Saturation`], the clamp |
//! | [`transfer`] | [`TransferOffset`], the decaying offsets of a switch |
//! | [`measurement`] | [`Measurement`], [`Plausibility`], [`Fault`], [`Signals`] |
//! | [`integrator`] | [`Integrator`], the anti-windup integral term |
//! | [`actuator`] | [`Actuator`], the output stage and the fault ramp |
//! | `controller` | the [`Controller`] trait |
//! | `stage` | what the three laws share: output stage, transfer offset, PI part |
//! | `tracking` | the filters in front of a law, tracked while it is inactive |
//! | [`open_loop`], [`torque`], [`position`] | the three laws |
//! | [`switch`] | [`Haptic`] and [`Kind`] |
//! | [`limit_cycle`] | [`LimitCycleMonitor`]: a sustained high-frequency oscillation of `M_mot` or `M_tb` |
//! | [`soft_start`] | [`SoftStart`]: the ramp-in gain after a start or reset |
//! | [`guard`] | [`Guarded`]: any controller with the soft start and the monitor ([`SafetyConfig`]) |
//!
//! ## Sign conventions
//!
//! From eq. (2), `J_mot θ̈_mot + b_mot θ̇_mot = M_tb − M_mot`: a positive
//! `M_mot` *resists* a positive wheel motion, and in steady hands-on holding
//! `M_tb = M_mot`. Hence
//! - open loop: `M_mot = +G_ref⁻¹F θ_mot`, a virtual spring (`+c_ref θ_mot`
//!   at rest) that pushes the motor back;
//! - torque: `M_mot` grows when the torsion bar carries *less* torque than
//!   the reference (`e = M_tb,ref − M_tb > 0`), since `M_tb/M_mot > 0` at low
//!   frequency;
//! - position: `θ_mot/M_mot < 0` at low frequency, so (29) carries a leading
//!   minus; written with `e = θ_mot − θ_mot,ref` all gains are positive and
//!   a motor ahead of its reference gets a positive, restoring command.
//!
//! Each sign is repeated as a comment at the line that implements it.
//!
//! ## One period
//!
//! 1. If a fault is latched: one step of the ramp to zero, nothing else.
//! 2. Plausibility check of the measurement ([`Plausibility`]); a failure
//!    latches a [`Fault`] and starts the ramp (the sample goes nowhere).
//! 3. Reference filter, control error, feedback law (+ transfer offset).
//! 4. Output stage ([`Actuator`]): saturation at `±M_max`, optional rate
//!    limit, optional quantisation.
//! 5. Integrator update with anti-windup, transfer-offset decay.
//!
//! Every `step` is allocation-free, panic-free and O(1) (a fixed number of
//! multiply-adds: two biquad sections per reference filter, one for the
//! position controller's derivatives; [`Haptic`] also steps the two
//! inactive controllers' filters). Gains and coefficients are computed once
//! in `try_new` (an `f64` design from [`Params`](crate::params::Params) and
//! [`Limits`], rounded once to `T`) which returns a [`ControlError`]; `step`
//! never re-validates.
//!
//! ## Discretisation
//!
//! - `G_ref` and `G_ref⁻¹F`: bilinear transform (F pre-warped at ω_f),
//!   realised by [`crate::reference`] as two-section cascades of
//!   trapezoidal state-variable filters — robust in `f32` for the 1–3 Hz
//!   reference poles near `z = 1` at 1 kHz.
//! - `F(s)(K_d s + K_d2 s²)`: one section, also a state-variable filter; its
//!   zeros at `z = 1` are structural there (see [`position`]).
//! - Integrals: forward Euler, `i[k+1] = clamp(i[k] + K_i T_s e[k], ±M_max)`
//!   (`K_i T_s z⁻¹/(1 − z⁻¹)`), with conditional-integration anti-windup
//!   ([`Integrator`]).
//!
//! **Discrete stability with the start parameters.** The torque loop with
//! the start gains `K_p,M = 1, K_i,M = 110` is *marginally unstable* at
//! `T_s` = 1 ms (a ~150 Hz mode at |z| = 1.00005 hands-on); `K_p,M` ≈ 0.7 is
//! stable. With a one-sample transport delay the torque loop and the open
//! loop are both unstable. See [`torque`] for the numbers.
//!
//! ## Anti-windup and its bound
//!
//! The integrator does not integrate in a period whose command was limited
//! (saturation or rate limit) when the increment would push further into the
//! limit, and it is clamped to `±M_max`. So during a forced saturation the
//! integral term never grows towards the limit: after the saturation it is at
//! most its value at the first saturated period (plus the one increment
//! `K_i T_s |e|` of the period before), and `|i| ≤ M_max` always. The
//! integrator adds no overshoot on recovery; the command leaves the limit as
//! soon as the proportional (and derivative) terms do.
//!
//! ## Faults
//!
//! A measurement that is non-finite or outside `|θ_mot| ≤ theta_max`,
//! `|M_tb| ≤ m_tb_max` (defaults 8π rad, 30 Nm) never produces a non-finite
//! or out-of-limit command: the controller latches a [`Fault`] naming the
//! signal and the reason ([`FaultReason::NonFinite`] or
//! [`FaultReason::OutOfRange`]; θ_mot is checked first), ramps the command
//! from its last value to zero at [`Limits::fault_ramp_slope`] (default
//! 100 Nm/s; zero is reached after at most `|M_mot|/slope + T_s`) and then
//! outputs exactly 0. The bad sample never reaches the filters or the
//! integrators; nothing is updated while the fault is latched, and later
//! good samples do not clear it — only `reset()` does (a supervisor decides
//! when the sensors are trusted again).
//!
//! Runtime safety around any controller ([`Guarded`]) adds one more latched
//! reason, [`FaultReason::LimitCycle`] (a sustained oscillation of `M_mot`
//! or `M_tb` above 60 Hz, [`limit_cycle`]), with the same ramp, and the soft
//! start after a start or reset ([`soft_start`]).
//!
//! ## Bumpless switching
//!
//! [`Haptic`] keeps the inactive controllers' filters tracking the
//! measurements ([`Controller::track`]); [`Controller::prepare_switch`]
//! then initialises the incoming controller from the current measurement
//! and the command currently applied: tracked filters are kept (untracked
//! ones are settled on the current input,
//! [`crate::filter::Section::settle`]), the present control error is faded
//! in, an integrator is loaded with the applied command, and whatever no
//! integrator can hold (open loop; `K_i = 0`, the default position gains;
//! beyond `±M_max`) becomes a command offset, both decaying with
//! `τ = Limits::transfer_tau` (default 50 ms; [`TransferOffset`]). The
//! first command after a switch equals the applied one; in steady steering
//! the per-period change stays within one 0.03 Nm quantisation step (see
//! [`switch`] for the measured values and why settling alone is not
//! enough).
//!
//! ## Trait and struct: why both
//!
//! The [`Controller`] trait is the common interface (SPEC §4): firmware that
//! needs one law links only that type; simulators, benchmarks and the Python
//! bindings are generic over `C: Controller<T>` and monomorphised (no
//! virtual calls in the loop). Switching is over a *closed* set, so
//! [`Haptic`] is a plain struct holding all three controllers, built once
//! outside the loop, plus a [`Kind`] selector: a switch is O(1), infallible
//! and allocation-free (an enum holding one variant would have to *build*
//! the incoming controller — factor the reference, design the filters —
//! inside the loop, and `Box<dyn Controller>` would need a heap).
//!
//! ## Numeric type
//!
//! Generic over [`Real`](crate::Real) (`f32` / `f64`). Over a 60 s
//! closed-loop chirp the `f32` and `f64` commands agree to better than
//! 1e-4, RMS-normalised
//! (measured 3.5e-6 to 3.5e-5 over the three controllers and two drives;
//! the tests in this module).
//!
//! ```
//! use sbw_core::control::{Controller, Haptic, Kind, Limits, Measurement};
//! use sbw_core::params::Params;
//!
//! let p = Params::start();
//! let l = Limits { quantum: Some(Limits::SENSO_QUANTUM), ..Limits::default() };
//! let mut h = Haptic::<f32>::try_new(&p, &l, Kind::OpenLoop).unwrap();
//! let u = h.step(&Measurement::new(0.02, 0.0));
//! assert!(u.abs() <= 7.5);
//! // A broken torque sensor: the command ramps to zero and stays there.
//! h.step(&Measurement::new(0.02, f32::NAN));
//! assert!(h.signals().fault.is_some());
//! for _ in 0..100 {
//!     assert!(h.step(&Measurement::new(0.02, 0.0)).is_finite());
//! }
//! assert_eq!(h.step(&Measurement::new(0.02, 0.0)), 0.0);
//! ```

#[cfg(test)]
use crate::params::Params;
#[cfg(test)]
use crate::Real;

pub mod actuator;
mod controller;
mod error;
pub mod feedback;
pub mod guard;
pub mod integrator;
pub mod limit_cycle;
pub mod limits;
pub mod measurement;
pub mod open_loop;
pub mod position;
pub mod soft_start;
mod stage;
pub mod switch;
pub mod torque;
mod tracking;
pub mod transfer;

#[cfg(test)]
mod tests;

pub use actuator::Actuator;
pub use controller::Controller;
pub use error::ControlError;
pub use guard::{Guard, Guarded, SafetyConfig};
pub use integrator::Integrator;
pub use limit_cycle::{LimitCycleConfig, LimitCycleMonitor};
pub use limits::{Limits, Saturation};
pub use measurement::{Fault, FaultReason, Measurement, Plausibility, Signal, Signals};
pub use open_loop::OpenLoop;
pub use position::PositionControl;
pub use soft_start::SoftStart;
pub use switch::{Haptic, Kind, UnknownKind};
pub use torque::TorqueControl;
pub use transfer::TransferOffset;
