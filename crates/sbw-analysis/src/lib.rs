//! # sbw-analysis
//!
//! The host-side (`std`, it allocates) analysis of **sbw**: everything the
//! firmware does not run. Linear analysis of the haptic loops (paper §III,
//! SPEC §5) built as state-space interconnections, margins, bandwidth,
//! tracking functions, contact stability and the paper's stability bounds;
//! system identification (paper §II.C–D); the batch simulation runner and
//! its metrics; the figure sweeps; the gain tuner, the reproduction
//! targets and the calibration search. All `f64`.
//!
//! | module | concept |
//! |---|---|
//! | [`lti`] | dynamic-size state-space blocks: series, append, add, feedback, responses, eigenvalues |
//! | [`blocks`] | plant channels, `G_ref`, `G_ref⁻¹F`, `F`, the torque and position laws; continuous and as the firmware realises them |
//! | [`loops`] | the loops `L_O` (12), `L_in,M` (20), `L_o,M` (22), `L_in,θ` (35), `L_o,θ` (37) |
//! | [`closedloop`] | the full haptic closed loop: tracking functions (10), (11), (14), (15), (26), (27), admittance, `L_d` (24) |
//! | [`grid`] | the frequency grid crossings are bracketed on |
//! | [`margins`] | phase/gain/delay margins per SPEC §5, Nyquist count |
//! | [`preflight`] | the stability check of `sbw run` before the drive is enabled |
//! | [`bandwidth`] | closed-loop bandwidth per SPEC §5 |
//! | [`bounds`] | the bounds (21), (23), (36), (38) next to numerically found boundaries |
//! | [`limits`] | the initial/final-value results (18), (19), (33), (34) |
//! | [`roots`] | bracketing root finders (Brent, bisection) |
//! | [`tune`] | the gain search against stated loop targets |
//! | [`reproduce`] | the reproduction targets R1–R8 of the paper, a table of claims and their judgements |
//! | [`calibrate`] | the calibration search of the parameters to those targets |
//! | [`sweeps`] | the data of the paper's Figs. 4b, 4c, 5 and 6 on their default grids |
//! | [`sysid`] | Welch spectra, H1 with coherence gate, the weighted fit of `J_mot`, `b_mot` |
//! | [`sim`] | the batch runner over [`sbw_core::sim::ClosedLoop`], its metrics, and the [`sim::Scenario`] of one run |
//!
//! ## Conventions
//!
//! * The characteristic equation of every loop is `1 + L = 0`: `L` is the
//!   return ratio with the loop broken at the motor-torque command, so the
//!   closed loop is `L` under unity **negative** feedback.
//! * Stability is always decided by closed-loop eigenvalues
//!   ([`lti::Lti::is_stable`]), never inferred from margins.
//! * [`Domain::Continuous`] is the design (`s = jω`); [`Domain::Discrete`]
//!   the implementation: ZOH plant at `T_s`, the controller parts as the
//!   firmware realises them (see [`blocks`]), and `delay_samples` samples of
//!   transport delay `z⁻ⁿ` on the command (0: measure, compute and actuate at
//!   the same instant `k T_s`; 1: one period of latency, e.g. a CAN round
//!   trip). Frequencies are rad/s inside, Hz in the reported structs.
//!
//! ```
//! use sbw_analysis::{loops::{Loop, LoopSpec}, margins, Arm, Domain};
//! use sbw_core::params::Params;
//!
//! let p = Params::start();
//! let spec = LoopSpec::new(Loop::InM, Arm::Rigid, Domain::Continuous, 0);
//! let m = margins::loop_margins(&p, &spec).unwrap();
//! assert!(m.stable);
//! assert!(m.pm_deg.unwrap() > 0.0);
//! ```

#![forbid(unsafe_code)]
// `!(x > 0.0)` is deliberate throughout: it is true for NaN, `x <= 0.0` is not.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use core::fmt;

use sbw_core::discretize::C2dError;
use sbw_core::filter::FilterError;
use sbw_core::params::ParamError;
use sbw_core::reference::ReferenceError;

pub mod bandwidth;
pub mod blocks;
pub mod bounds;
pub mod calibrate;
pub mod closedloop;
pub mod grid;
pub mod limits;
pub mod loops;
pub mod lti;
pub mod margins;
pub mod preflight;
pub mod reproduce;
pub mod roots;
pub mod sim;
pub mod sweeps;
pub mod sysid;
pub mod tune;

pub use lti::Lti;

/// How the driver's arm sits on the wheel in a loop (the plant of SPEC §2
/// with `M_arm = 0` as the exogenous input).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Arm {
    /// Hands off: `J_arm = 0` (`J_w = J_s`).
    None,
    /// Hands on, `J_arm` rigidly on the wheel (`J_w = J_s + J_arm`), the
    /// worst case used for design.
    Rigid,
}

impl Arm {
    /// Both settings.
    pub const ALL: [Arm; 2] = [Arm::None, Arm::Rigid];

    /// `"none"` or `"rigid"` (the JSON schema's names).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Arm::None => "none",
            Arm::Rigid => "rigid",
        }
    }
}

impl fmt::Display for Arm {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Continuous design or discrete implementation (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Domain {
    /// `s = jω`, the continuous design.
    Continuous,
    /// `z = e^{jωT_s}`: ZOH plant, controller as realised by the firmware.
    Discrete,
}

impl Domain {
    /// `"continuous"` or `"discrete"`.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Domain::Continuous => "continuous",
            Domain::Discrete => "discrete",
        }
    }
}

impl fmt::Display for Domain {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Why an analysis could not be carried out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AnalysisError {
    /// The parameters are invalid ([`sbw_core::params::Params::validate`]).
    Param(ParamError),
    /// The reference could not be factored.
    Reference(ReferenceError),
    /// A controller filter could not be designed.
    Filter(FilterError),
    /// The plant could not be discretised.
    Discretize(C2dError),
    /// A matrix entry is not finite.
    NonFinite,
    /// Block dimensions do not match (an internal error).
    Shape,
    /// A continuous and a discrete block (or two sample times) were mixed.
    DomainMismatch,
    /// A rational function has a numerator of higher degree than its
    /// denominator.
    Improper,
    /// An algebraic loop is singular (`1 + D = 0`): the interconnection is
    /// not well posed.
    IllPosed,
    /// A frequency response was asked for at a pole.
    AtPole,
    /// The eigenvalue iteration did not converge.
    NoConvergence,
    /// The request has no meaning (named).
    Unsupported {
        /// What was asked for.
        what: &'static str,
    },
}

impl fmt::Display for AnalysisError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AnalysisError::Param(e) => e.fmt(f),
            AnalysisError::Reference(e) => e.fmt(f),
            AnalysisError::Filter(e) => write!(f, "controller filter: {e}"),
            AnalysisError::Discretize(e) => write!(f, "plant discretisation: {e}"),
            AnalysisError::NonFinite => f.write_str("a model matrix is not finite"),
            AnalysisError::Shape => f.write_str("block dimensions do not match"),
            AnalysisError::DomainMismatch => {
                f.write_str("continuous and discrete blocks (or two sample times) mixed")
            }
            AnalysisError::Improper => f.write_str("transfer function is improper"),
            AnalysisError::IllPosed => {
                f.write_str("interconnection is not well posed (singular algebraic loop)")
            }
            AnalysisError::AtPole => f.write_str("frequency response evaluated at a pole"),
            AnalysisError::NoConvergence => f.write_str("eigenvalue iteration did not converge"),
            AnalysisError::Unsupported { what } => write!(f, "not supported: {what}"),
        }
    }
}

impl std::error::Error for AnalysisError {}

impl From<ParamError> for AnalysisError {
    fn from(e: ParamError) -> Self {
        AnalysisError::Param(e)
    }
}

impl From<ReferenceError> for AnalysisError {
    fn from(e: ReferenceError) -> Self {
        match e {
            ReferenceError::Param(p) => AnalysisError::Param(p),
            other => AnalysisError::Reference(other),
        }
    }
}

impl From<FilterError> for AnalysisError {
    fn from(e: FilterError) -> Self {
        AnalysisError::Filter(e)
    }
}

impl From<C2dError> for AnalysisError {
    fn from(e: C2dError) -> Self {
        AnalysisError::Discretize(e)
    }
}
