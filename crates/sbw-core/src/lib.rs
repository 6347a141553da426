//! # sbw-core
//!
//! The `no_std` core of **sbw**, the reference implementation of the haptic
//! feedback control of *Design of haptic feedback control for Steer-by-Wire*
//! (Chugh, Bruzelius, Klomp, Shyrokau, IEEE ITSC 2018). Equation numbers in
//! this crate are the paper's.
//!
//! | module | concept |
//! |---|---|
//! | [`params`] | typed plant, arm, reference and gain parameters with `validate()` |
//! | [`plant`] | the 2-DOF force-feedback plant (1)–(4) as continuous state space, discrete stepping |
//! | [`statespace`] | fixed-size and dynamic state-space models |
//! | [`discretize`] | exact ZOH (Van Loan block exponential) and Tustin with pre-warp |
//! | [`freqresp`] | frequency responses from state space (complex LU), continuous and discrete |
//! | [`filter`] | biquad design by the bilinear transform, realisations, SOS cascades |
//! | [`reference`](mod@crate::reference) | the steering-feel reference `G_ref` (7) and its filtered inverse `G_ref⁻¹F` (8) |
//! | [`control`] | the three haptic controllers: open loop (9), torque (13), position (25)/(29) |
//! | [`excitation`] | the human driver's input: step, sine, chirp, multisine, band-limited noise ([`excitation::VirtualDriver`]) |
//! | [`rng`] | SplitMix64, the seeded generator of sensor noise and driver noise |
//! | [`linalg`] | small dense solves generic over fixed and dynamic sizes |
//! | [`real`] | the per-sample scalar type (`f32` / `f64`) |
//! | [`sensor`] | encoder and torque-sensor quantisation and noise |
//! | [`sim`] | the per-step closed-loop world: plant, sensors, control law, delay, virtual driver |
//! | [`poly`] | small polynomial helpers: Routh–Hurwitz tests, quartic factorisation |
//!
//! ## Conventions
//!
//! SI units everywhere (rad, rad/s, Nm, Nms/rad, Nm/rad, kg m², s). The motor
//! torque enters the motor side with a minus sign (eq. 2):
//! `J_mot θ̈_mot + b_mot θ̇_mot = M_tb − M_mot`, so a positive `M_mot` resists a
//! positive wheel motion and in steady hands-on holding `M_tb = M_mot`.
//!
//! ## Numeric types
//!
//! Parameters and all *design* computations (discretisation, factorisation,
//! coefficient computation) are `f64`: they run once, outside the loop, and
//! small quantities such as `1 + a1 + a2` of a biquad with poles near `z = 1`
//! must be formed in double precision. Everything that runs per sample is
//! generic over [`Real`] (`f32` or `f64`), so firmware on a single-precision FPU
//! steps in `f32` with coefficients rounded once from the `f64` design.
//!
//! ## Example
//!
//! ```
//! use sbw_core::params::Params;
//! use sbw_core::plant::{Config, DiscretePlant};
//!
//! let p = Params::start();
//! p.validate().unwrap();
//! // Hands-on rigid plant, ZOH at 1 ms, stepped in f64.
//! let mut plant = DiscretePlant::<f64, 2, 5>::rigid_zoh(&p, p.ts).unwrap();
//! let y = plant.step(&[0.0, 1.0]); // M_arm = 0, M_mot = 1 Nm
//! assert_eq!(y[0], 0.0); // y = C x + D u with x = 0: M_tb is still zero
//! let y = plant.step(&[0.0, 1.0]);
//! assert!(y[2] < 0.0); // the motor accelerates negative: M_mot resists (eq. 2)
//! # let _ = Config::Rigid;
//! ```
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]
// `!(x > 0.0)` is deliberate throughout: it is true for NaN, `x <= 0.0` is not.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod control;
pub mod discretize;
pub mod excitation;
pub mod filter;
pub mod freqresp;
pub mod linalg;
pub mod params;
pub mod plant;
pub mod poly;
pub mod real;
pub mod reference;
pub mod rng;
pub mod sensor;
pub mod sim;
pub mod statespace;

/// The linear-algebra crate of the public API (`SMatrix`, `Complex`), re-exported so
/// users share one version.
pub use nalgebra;
pub use real::Real;

/// This crate's version.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
