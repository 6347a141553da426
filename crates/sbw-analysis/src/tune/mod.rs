//! Gain design (issue 4 §3): tune the torque gains `(K_p,M, K_i,M)` (13)
//! or the position gains `(K_p,θ, K_d,θ, K_i,θ, K_d2,θ)` (29) to a
//! requested inner-loop phase margin and bandwidth, robustly over the
//! driver's arm, inside the paper's stability bounds.
//!
//! ## What is met
//!
//! A [`Request`] names the controller, the phase margin `φ*` of its inner
//! loop (`L_in,M` (20) or `L_in,θ` (35)) and its bandwidth `B*` (SPEC §5:
//! the PM is the smallest `180° − |∠L|` over *all* gain crossovers; the
//! bandwidth the first frequency where `|T| = |L/(1 + L)|` falls below
//! `|T(0)|/√2`), in the continuous design or the discrete implementation
//! (ZOH plant at `T_s`, 0 or more samples of command delay). Both are
//! **worst cases over the arm grid** `J_arm ∈ {0, …, J_arm,max}` (default 4
//! points up to the parameters' `j_arm`, the maximum co-contraction of
//! SPEC §7): the tuned design has
//!
//! * `min_J PM_in(J) = φ*` (within [`PM_TOL_DEG`]) and
//!   `min_J B(J) = B*` (within [`BW_RTOL`]), both measured by the
//!   independent code ([`margins::loop_margins`],
//!   [`bandwidth::loop_bandwidth_hz`]);
//! * every inner and outer loop (`L_o,M` (22), `L_o,θ` (37)) stable for
//!   every `J_arm` (closed-loop eigenvalues), optionally with an outer PM
//!   and an inner gain margin of at least a given value;
//! * the contact loop `L_d` (24) stable with PM ≥ `min_contact_pm_deg` over
//!   the `J_arm × c_arm` grid (default `c_arm ∈ {0, 25, …, 100}` Nm/rad,
//!   SPEC §7; continuous, as [`closedloop`] defines
//!   `L_d`);
//! * the analytic bounds respected ([`BoundPolicy`]): (21)
//!   `K_i,M < (α + J_mot/J_w)² k_tb/J_mot + α b_mot/J_mot + J_mot b_s/J_w²`,
//!   (36) `K_i,θ < K_p,θ (b_s + b_mot + K_d,θ)/(J_sys + K_d2,θ)`, (38)
//!   `K_d,θ² + B K_d,θ + C > 0`, each at every `J_arm` (see [`bounds`]);
//!   (23) `ω_in > c_ref/b_s − b_s/J_w` is only a *sufficient* condition
//!   (derived for `J_ref = b_ref = k_tb = 0` and a stiff bar) and is
//!   reported but enforced only with [`BoundPolicy::EnforceAll`]: for the
//!   `start` plant (`b_s = 0.015`) it asks for `ω_in > 800 rad/s`, while
//!   the true outer-loop condition — always enforced — is eigenvalue
//!   stability of `L_o,M`.
//!
//! When no design meets all of it, the answer is
//! [`Outcome::Infeasible`] with the reason and the closest reachable
//! design, itself verified: the maximum- (or minimum-) bandwidth design
//! that meets the PM when the bandwidth is out of reach, or, when no
//! admissible design has the PM at all, the design at the requested
//! bandwidth whose PM is nearest to it. A design that misses
//! the target is never returned as [`Outcome::Tuned`].
//!
//! ## Method
//!
//! Two gains are searched, the others follow from rules: torque
//! `u = ω_i = K_i,M/K_p,M` (the PI corner) and `v = K_p,M`; position
//! `u = K_p,θ`, `v = K_d,θ`, with `K_i,θ` a fraction of the (36) bound at
//! the largest `J_arm` and `K_d2,θ` a fraction of
//! `J_sys = J_s + J_arm + J_mot` ((34): the initial tracking is
//! `K_d2/(K_d2 + J_sys)`), [`PositionStructure`]. The trade-off this
//! encodes is the paper's: `v` mainly sets the damping / phase margin
//! (`K_p,M` against the torsion-bar resonance, `K_d,θ` against the wheel
//! inertia, Fig. 5), `u` mainly the speed. The search is a nested
//! 1-D root-find:
//!
//! 1. *inner*: for fixed `u`, the first `v` (log scan from below,
//!    [`SCAN_PER_DECADE`] points per decade, then Brent on `ln v`) where
//!    the worst-case PM equals `φ*`; a root where the PM jumps (a new
//!    crossover appearing below `φ*`) is rejected;
//! 2. *outer*: a log scan of `u` over four decades around the plant's
//!    natural value, each point admissible or not (inner root exists,
//!    gains ≥ 0, bounds, eigenvalue stability of every loop, optional
//!    outer PM and GM), then Brent on `ln u` for the worst-case bandwidth
//!    `= B*` between the first two admissible neighbours that bracket it;
//! 3. *verification*: the independent analysis code evaluates the design
//!    on every `J_arm` (and `L_d` on the `J_arm × c_arm` grid); if its PM
//!    or bandwidth deviate from the request beyond the tolerances the
//!    targets of steps 1–2 are offset by the deviation and the search is
//!    repeated (at most [`MAX_CORRECTIONS`] times).
//!
//! Steps 1–2 run on a fast evaluator ([`eval`]: the loops are linear in
//! the gains, so each is a fixed sum of unit-gain loops sampled once).
//! Every loop is bounded: scans of fixed length, Brent ≤ 200 iterations,
//! bisections of [`REFINE_STEPS`] steps.
//!
//! ```
//! use sbw_analysis::tune::{tune, Outcome, Request};
//! use sbw_core::params::Params;
//!
//! let p = Params::chugh2018();
//! let Outcome::Tuned(d) = tune(&p, &Request::torque(40.0, 12.0)).unwrap() else {
//!     panic!("feasible");
//! };
//! let (pm, _) = d.report.worst_pm().unwrap();
//! let (bw, _) = d.report.worst_bandwidth().unwrap();
//! assert!((pm - 40.0).abs() < 0.5 && (bw / 12.0 - 1.0).abs() < 0.01);
//! assert!(d.report.all_stable());
//! // One line for a retune of identified parameters:
//! let (tuned, _report) = sbw_analysis::tune::tune_params(&p, &Request::torque(40.0, 12.0)).unwrap();
//! assert_eq!(tuned.gains.torque, d.params.gains.torque);
//! ```

use core::cell::Cell;
use core::fmt;

use super::bandwidth::{self, Controller};
use super::bounds;
use super::closedloop::{self, contact_margins};
use super::loops::{self, Loop, LoopSpec, MAX_DELAY_SAMPLES};
use super::margins::{self, LoopMargins};
use super::{AnalysisError, Arm, Domain};
use sbw_core::control::Kind;
use sbw_core::params::Params;

pub mod eval;

use eval::{with_gains, LoopBasis};

/// Accepted deviation of the verified worst-case PM from the request \[deg\].
pub const PM_TOL_DEG: f64 = 0.25;
/// Accepted relative deviation of the verified worst-case bandwidth.
pub const BW_RTOL: f64 = 0.005;
/// Log-scan density of the searches (points per decade).
pub const SCAN_PER_DECADE: usize = 4;
/// Verification-driven re-solves at most.
pub const MAX_CORRECTIONS: usize = 3;
/// Bisection steps when refining a feasibility boundary.
pub const REFINE_STEPS: usize = 14;
/// Default `c_arm` grid of the contact check \[Nm/rad\] (SPEC §7 range).
pub const C_ARM_GRID: [f64; 5] = [0.0, 25.0, 50.0, 75.0, 100.0];
/// Default number of `J_arm` points, `0 … J_arm,max`.
pub const J_ARM_POINTS: usize = 4;

/// Internal precision of the search targets (the fast evaluator).
const PM_SOLVE_TOL: f64 = 0.02;
const BW_SOLVE_RTOL: f64 = 2e-4;

/// Which analytic bounds a candidate must satisfy (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum BoundPolicy {
    /// Enforce (21) (torque), (36) and (38) (position) at every `J_arm`;
    /// report (23).
    #[default]
    Enforce,
    /// Also enforce the sufficient condition (23).
    EnforceAll,
    /// Report all, enforce none (stability is still required).
    Report,
}

/// How `K_i,θ` follows `K_p,θ`, `K_d,θ`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum KiRule {
    /// A fixed value \[Nm/(rad s)\].
    Fixed(f64),
    /// `f` times the (36) bound at the largest `J_arm`, `0 ≤ f < 1`:
    /// `K_i = f K_p (b_s + b_mot + K_d)/(J_s + J_arm,max + J_mot + K_d2)`.
    Bound36Fraction(f64),
}

/// How `K_d2,θ` is set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kd2Rule {
    /// A fixed value \[Nms²/rad\].
    Fixed(f64),
    /// `f` times `J_sys = J_s + J_arm,max + J_mot` ((34)), `f ≥ 0`.
    InertiaFraction(f64),
}

/// The rules for the two position gains that are not searched. The
/// default (`K_i` = 0.25 × (36), `K_d2` = 0.1 `J_sys`) is the structure
/// of the calibrated `chugh2018` preset (0.28 and 0.097).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PositionStructure {
    /// `K_i,θ`.
    pub ki: KiRule,
    /// `K_d2,θ`.
    pub kd2: Kd2Rule,
}

impl Default for PositionStructure {
    fn default() -> Self {
        PositionStructure {
            ki: KiRule::Bound36Fraction(0.25),
            kd2: Kd2Rule::InertiaFraction(0.1),
        }
    }
}

/// A tuning request (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Request {
    /// Torque or position control.
    pub controller: Controller,
    /// Worst-case inner-loop phase margin \[deg\], `0 < φ* < 90`.
    pub pm_deg: f64,
    /// Worst-case inner-loop bandwidth \[Hz\], `> 0` (below `1/(2T_s)`
    /// for a discrete design).
    pub bandwidth_hz: f64,
    /// Continuous design or discrete implementation.
    pub domain: Domain,
    /// Samples of command delay (discrete only).
    pub delay_samples: u32,
    /// `J_arm` grid \[kg m²\]; `None`: [`J_ARM_POINTS`] points from 0 to
    /// the parameters' `j_arm`.
    pub j_arm: Option<Vec<f64>>,
    /// `c_arm` grid of the contact check \[Nm/rad\]; empty: no contact
    /// check.
    pub c_arm: Vec<f64>,
    /// Analytic bounds.
    pub bounds: BoundPolicy,
    /// Minimum outer-loop PM \[deg\] over the grid, if any.
    pub min_outer_pm_deg: Option<f64>,
    /// Minimum inner-loop gain margins \[dB\] (upper ≥ g, lower ≤ −g), if
    /// any.
    pub min_gm_db: Option<f64>,
    /// Minimum contact PM of `L_d` \[deg\] (0: stability only).
    pub min_contact_pm_deg: f64,
    /// Rules of the position gains not searched.
    pub position: PositionStructure,
}

impl Request {
    /// A continuous request with the defaults of the module docs.
    #[must_use]
    pub fn new(controller: Controller, pm_deg: f64, bandwidth_hz: f64) -> Self {
        Request {
            controller,
            pm_deg,
            bandwidth_hz,
            domain: Domain::Continuous,
            delay_samples: 0,
            j_arm: None,
            c_arm: C_ARM_GRID.to_vec(),
            bounds: BoundPolicy::Enforce,
            min_outer_pm_deg: None,
            min_gm_db: None,
            min_contact_pm_deg: 0.0,
            position: PositionStructure::default(),
        }
    }

    /// Torque control.
    #[must_use]
    pub fn torque(pm_deg: f64, bandwidth_hz: f64) -> Self {
        Self::new(Controller::Torque, pm_deg, bandwidth_hz)
    }

    /// Position control.
    #[must_use]
    pub fn position(pm_deg: f64, bandwidth_hz: f64) -> Self {
        Self::new(Controller::Position, pm_deg, bandwidth_hz)
    }

    /// The paper's targets: torque PM 35°, 12 Hz (R3); position PM 42°,
    /// 5 Hz with the arm (R6).
    #[must_use]
    pub fn paper(controller: Controller) -> Self {
        match controller {
            Controller::Torque => Self::torque(35.0, 12.0),
            Controller::Position => Self::position(42.0, 5.0),
        }
    }

    /// The discrete implementation with `delay_samples` of command delay.
    #[must_use]
    pub fn discrete(mut self, delay_samples: u32) -> Self {
        self.domain = Domain::Discrete;
        self.delay_samples = delay_samples;
        self
    }

    /// The `J_arm` grid actually used for `p`.
    #[must_use]
    pub fn j_arm_grid(&self, p: &Params) -> Vec<f64> {
        match &self.j_arm {
            Some(g) => g.clone(),
            None => {
                let jm = p.arm.j_arm;
                if jm > 0.0 {
                    let last = J_ARM_POINTS - 1;
                    (0..J_ARM_POINTS)
                        .map(|i| {
                            if i == last {
                                jm
                            } else {
                                jm * i as f64 / last as f64
                            }
                        })
                        .collect()
                } else {
                    vec![0.0]
                }
            }
        }
    }

    /// Check the request against `p` (module docs).
    pub fn validate(&self, p: &Params) -> Result<(), TuneError> {
        let bad = |field, reason| Err(TuneError::BadRequest { field, reason });
        if !self.pm_deg.is_finite() {
            return bad("pm_deg", "is not finite");
        }
        if !(self.pm_deg > 0.0 && self.pm_deg < 90.0) {
            return bad("pm_deg", "must lie in (0, 90) degrees");
        }
        if !self.bandwidth_hz.is_finite() {
            return bad("bandwidth_hz", "is not finite");
        }
        if !(self.bandwidth_hz > 0.0) {
            return bad("bandwidth_hz", "must be > 0");
        }
        if self.domain == Domain::Continuous && self.delay_samples != 0 {
            return bad("delay_samples", "a command delay needs the discrete domain");
        }
        if self.delay_samples > MAX_DELAY_SAMPLES {
            return bad("delay_samples", "at most 16 samples");
        }
        if self.domain == Domain::Discrete && self.bandwidth_hz >= 0.5 / p.ts {
            return bad(
                "bandwidth_hz",
                "must lie below the Nyquist frequency 1/(2 ts)",
            );
        }
        let grid = self.j_arm_grid(p);
        if grid.is_empty() {
            return bad("j_arm", "the grid is empty");
        }
        if grid.iter().any(|j| !(j.is_finite() && *j >= 0.0)) {
            return bad("j_arm", "grid values must be finite and >= 0");
        }
        if self.c_arm.iter().any(|c| !(c.is_finite() && *c >= 0.0)) {
            return bad("c_arm", "grid values must be finite and >= 0");
        }
        for (field, v) in [
            ("min_outer_pm_deg", self.min_outer_pm_deg),
            ("min_gm_db", self.min_gm_db),
            ("min_contact_pm_deg", Some(self.min_contact_pm_deg)),
        ] {
            if let Some(v) = v {
                if !(v.is_finite() && v >= 0.0) {
                    return bad(field, "must be finite and >= 0");
                }
            }
        }
        match self.position.ki {
            KiRule::Fixed(x) if !(x.is_finite() && x >= 0.0) => {
                return bad("position.ki", "must be finite and >= 0")
            }
            KiRule::Bound36Fraction(f) if !(f.is_finite() && (0.0..1.0).contains(&f)) => {
                return bad("position.ki", "the (36) fraction must lie in [0, 1)")
            }
            _ => {}
        }
        match self.position.kd2 {
            Kd2Rule::Fixed(x) | Kd2Rule::InertiaFraction(x) if !(x.is_finite() && x >= 0.0) => {
                return bad("position.kd2", "must be finite and >= 0")
            }
            _ => {}
        }
        Ok(())
    }
}

/// Why a tuning could not be carried out.
#[derive(Clone, Debug, PartialEq)]
pub enum TuneError {
    /// The request is malformed.
    BadRequest {
        /// The offending field of [`Request`].
        field: &'static str,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// The parameters are invalid or an analysis failed.
    Analysis(AnalysisError),
    /// No design meets the request ([`tune_params`] only; [`tune`]
    /// returns [`Outcome::Infeasible`]).
    Infeasible {
        /// The closest reachable design, verified.
        closest: Option<Box<Design>>,
        /// Why.
        reason: String,
    },
}

impl fmt::Display for TuneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TuneError::BadRequest { field, reason } => {
                write!(f, "tuning request: `{field}` {reason}")
            }
            TuneError::Analysis(e) => e.fmt(f),
            TuneError::Infeasible { reason, .. } => write!(f, "infeasible: {reason}"),
        }
    }
}

impl std::error::Error for TuneError {}

impl From<AnalysisError> for TuneError {
    fn from(e: AnalysisError) -> Self {
        TuneError::Analysis(e)
    }
}

impl From<sbw_core::params::ParamError> for TuneError {
    fn from(e: sbw_core::params::ParamError) -> Self {
        TuneError::Analysis(AnalysisError::Param(e))
    }
}

/// `L_d` (24) at one `c_arm`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactCase {
    /// `c_arm` \[Nm/rad\].
    pub c_arm: f64,
    /// PM of `L_d` \[deg\] (`None`: no crossover).
    pub pm_deg: Option<f64>,
    /// `1 + L_d = 0` has only stable roots.
    pub stable: bool,
}

/// One `J_arm` of the grid, evaluated by the independent analysis code.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseReport {
    /// `J_arm` \[kg m²\] (the loops use the rigid-arm plant with it).
    pub j_arm: f64,
    /// The inner loop (`L_in_M` or `L_in_theta`).
    pub inner: LoopMargins,
    /// The inner loop's bandwidth \[Hz\].
    pub bandwidth_hz: Option<f64>,
    /// The outer loop (`L_o_M` or `L_o_theta`).
    pub outer: LoopMargins,
    /// `L_d` over the `c_arm` grid (continuous design).
    pub contact: Vec<ContactCase>,
}

/// One analytic bound at one `J_arm`.
#[derive(Clone, Debug, PartialEq)]
pub struct BoundCheck {
    /// 21, 23, 36 or 38.
    pub equation: u8,
    /// `J_arm` \[kg m²\].
    pub j_arm: f64,
    /// `K_i,M`, `omega_in` \[rad/s\], `K_i,theta`, `K_d,theta`.
    pub parameter: &'static str,
    /// The design's value.
    pub value: f64,
    /// The bound's boundary values (see [`bounds::Bound::analytic`]).
    pub limits: Vec<f64>,
    /// The condition holds.
    pub holds: bool,
    /// The request enforces it.
    pub enforced: bool,
}

/// The verified properties of a design (independent analysis code).
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// Controller.
    pub controller: Controller,
    /// Domain of the loops.
    pub domain: Domain,
    /// Samples of command delay.
    pub delay_samples: u32,
    /// One entry per `J_arm`.
    pub cases: Vec<CaseReport>,
    /// The bounds at every `J_arm`.
    pub bounds: Vec<BoundCheck>,
    /// Fast-evaluator calls spent by the search (0 for [`evaluate`]).
    pub evaluations: usize,
}

impl Report {
    /// Worst inner-loop PM and the `J_arm` where it occurs (`None` when no
    /// case has a crossover).
    #[must_use]
    pub fn worst_pm(&self) -> Option<(f64, f64)> {
        self.cases
            .iter()
            .filter_map(|c| c.inner.pm_deg.map(|pm| (pm, c.j_arm)))
            .min_by(|a, b| a.0.total_cmp(&b.0))
    }

    /// Worst (lowest) inner-loop bandwidth \[Hz\] and its `J_arm`.
    #[must_use]
    pub fn worst_bandwidth(&self) -> Option<(f64, f64)> {
        let mut out: Option<(f64, f64)> = None;
        for c in &self.cases {
            let b = c.bandwidth_hz?;
            if out.is_none_or(|o| b < o.0) {
                out = Some((b, c.j_arm));
            }
        }
        out
    }

    /// Worst outer-loop PM \[deg\] and its `J_arm`.
    #[must_use]
    pub fn worst_outer_pm(&self) -> Option<(f64, f64)> {
        self.cases
            .iter()
            .filter_map(|c| c.outer.pm_deg.map(|pm| (pm, c.j_arm)))
            .min_by(|a, b| a.0.total_cmp(&b.0))
    }

    /// Worst contact PM \[deg\] with its `(J_arm, c_arm)`.
    #[must_use]
    pub fn worst_contact_pm(&self) -> Option<(f64, f64, f64)> {
        self.cases
            .iter()
            .flat_map(|c| {
                c.contact
                    .iter()
                    .filter_map(move |k| k.pm_deg.map(|pm| (pm, c.j_arm, k.c_arm)))
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))
    }

    /// Every inner, outer and contact loop is stable.
    #[must_use]
    pub fn all_stable(&self) -> bool {
        self.cases
            .iter()
            .all(|c| c.inner.stable && c.outer.stable && c.contact.iter().all(|k| k.stable))
    }

    /// Every enforced bound holds.
    #[must_use]
    pub fn bounds_hold(&self) -> bool {
        self.bounds.iter().all(|b| b.holds || !b.enforced)
    }
}

/// A verified design.
#[derive(Clone, Debug, PartialEq)]
pub struct Design {
    /// The input parameters with the tuned controller's gains replaced.
    pub params: Params,
    /// Its verification.
    pub report: Report,
}

/// The answer of [`tune`].
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// The request is met (module docs).
    Tuned(Box<Design>),
    /// It cannot be met.
    Infeasible {
        /// The closest reachable design, verified (`None`: no admissible
        /// design in the searched family at all).
        closest: Option<Box<Design>>,
        /// Why, with the numbers.
        reason: String,
    },
}

fn kind(c: Controller) -> Kind {
    match c {
        Controller::Torque => Kind::Torque,
        Controller::Position => Kind::Position,
    }
}

fn outer_loop(c: Controller) -> Loop {
    match c {
        Controller::Torque => Loop::OM,
        Controller::Position => Loop::OTheta,
    }
}

fn gains_of(p: &Params, c: Controller) -> [f64; 4] {
    match c {
        Controller::Torque => [p.gains.torque.kp, p.gains.torque.ki, 0.0, 0.0],
        Controller::Position => {
            let g = p.gains.position;
            [g.kp, g.kd, g.ki, g.kd2]
        }
    }
}

fn with_j_arm(p: &Params, j: f64) -> Params {
    let mut q = *p;
    q.arm.j_arm = j;
    q
}

/// The analytic bounds of `p`'s `controller` gains at `J_arm = j`.
fn bound_checks(
    p: &Params,
    controller: Controller,
    j: f64,
    bandwidth_hz: Option<f64>,
    policy: BoundPolicy,
) -> Vec<BoundCheck> {
    let q = with_j_arm(p, j);
    let enforce = policy != BoundPolicy::Report;
    match controller {
        Controller::Torque => {
            let a21 = bounds::ki_m_upper(&q, Arm::Rigid);
            let ki = q.gains.torque.ki;
            let a23 = bounds::omega_in_lower(&q, Arm::Rigid);
            let w = bandwidth_hz.map_or(f64::NAN, |b| 2.0 * core::f64::consts::PI * b);
            vec![
                BoundCheck {
                    equation: 21,
                    j_arm: j,
                    parameter: "K_i,M",
                    value: ki,
                    limits: vec![a21],
                    holds: ki < a21,
                    enforced: enforce,
                },
                BoundCheck {
                    equation: 23,
                    j_arm: j,
                    parameter: "omega_in",
                    value: w,
                    limits: a23.into_iter().collect(),
                    holds: a23.is_some_and(|a| w > a),
                    enforced: policy == BoundPolicy::EnforceAll,
                },
            ]
        }
        Controller::Position => {
            let a36 = bounds::ki_theta_upper(&q, Arm::Rigid);
            let g = q.gains.position;
            let holds38 = match bounds::kd_theta_quadratic(&q, Arm::Rigid) {
                Some((b, c)) => g.kd * g.kd + b * g.kd + c > 0.0,
                None => q.reference.j_ref() > q.plant.j_mot,
            };
            vec![
                BoundCheck {
                    equation: 36,
                    j_arm: j,
                    parameter: "K_i,theta",
                    value: g.ki,
                    limits: vec![a36],
                    // K_i = 0 with a zero bound (K_p = 0) is no violation.
                    holds: g.ki < a36 || g.ki == 0.0,
                    enforced: enforce,
                },
                BoundCheck {
                    equation: 38,
                    j_arm: j,
                    parameter: "K_d,theta",
                    value: g.kd,
                    limits: bounds::kd_theta_roots(&q, Arm::Rigid),
                    holds: holds38,
                    enforced: enforce,
                },
            ]
        }
    }
}

/// Verify the `controller` gains of `p` as the request describes: every
/// `J_arm` of the grid with the independent analysis code (module docs).
pub fn evaluate(p: &Params, req: &Request) -> Result<Report, TuneError> {
    p.validate()?;
    req.validate(p)?;
    let c = req.controller;
    let mut cases = Vec::new();
    let mut checks = Vec::new();
    for j in req.j_arm_grid(p) {
        let q = with_j_arm(p, j);
        let spec = |l| LoopSpec::new(l, Arm::Rigid, req.domain, req.delay_samples);
        let inner_spec = spec(c.inner_loop());
        let inner = margins::loop_margins(&q, &inner_spec)?;
        let bw = bandwidth::loop_bandwidth_hz(&q, &inner_spec)?;
        let outer = margins::loop_margins(&q, &spec(outer_loop(c)))?;
        let mut contact = Vec::new();
        for &ca in &req.c_arm {
            let mut r = q;
            r.arm.c_arm = ca;
            let m = contact_margins(&r, kind(c), Arm::Rigid)?;
            contact.push(ContactCase {
                c_arm: ca,
                pm_deg: m.pm_deg,
                stable: m.stable,
            });
        }
        checks.extend(bound_checks(p, c, j, bw, req.bounds));
        cases.push(CaseReport {
            j_arm: j,
            inner,
            bandwidth_hz: bw,
            outer,
            contact,
        });
    }
    Ok(Report {
        controller: c,
        domain: req.domain,
        delay_samples: req.delay_samples,
        cases,
        bounds: checks,
        evaluations: 0,
    })
}

/// One `J_arm` for the search.
struct Case {
    j_arm: f64,
    inner: LoopBasis,
    outer: LoopBasis,
    inner_spec: LoopSpec,
    outer_spec: LoopSpec,
}

/// What the inner root-find matches.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Metric {
    Pm,
    Bandwidth,
}

/// A scanned point of the outer search.
#[derive(Clone, Debug)]
struct Node {
    u: f64,
    g: Option<[f64; 4]>,
    bw: f64,
    pm: f64,
    /// `Ok` when admissible, else why not.
    why_not: Result<(), String>,
}

impl Node {
    fn ok(&self) -> bool {
        self.why_not.is_ok() && self.g.is_some()
    }
}

struct Problem<'a> {
    p: Params,
    req: &'a Request,
    cases: Vec<Case>,
    j_arm_max: f64,
    evals: Cell<usize>,
}

enum Solve {
    Found([f64; 4]),
    Infeasible {
        closest: Option<[f64; 4]>,
        reason: String,
    },
}

impl<'a> Problem<'a> {
    fn new(p: &Params, req: &'a Request) -> Result<Self, TuneError> {
        let c = req.controller;
        let grid = req.j_arm_grid(p);
        let mut cases = Vec::new();
        for &j in &grid {
            let q = with_j_arm(p, j);
            let inner_spec =
                LoopSpec::new(c.inner_loop(), Arm::Rigid, req.domain, req.delay_samples);
            let outer_spec =
                LoopSpec::new(outer_loop(c), Arm::Rigid, req.domain, req.delay_samples);
            cases.push(Case {
                inner: LoopBasis::new(&q, c, &inner_spec)?,
                outer: LoopBasis::new(&q, c, &outer_spec)?,
                j_arm: j,
                inner_spec,
                outer_spec,
            });
        }
        Ok(Problem {
            p: *p,
            req,
            cases,
            j_arm_max: grid.iter().copied().fold(0.0, f64::max),
            evals: Cell::new(0),
        })
    }

    fn j_sys_max(&self) -> f64 {
        self.p.plant.j_s + self.j_arm_max + self.p.plant.j_mot
    }

    /// The gains of the searched family at `(u, v)` (module docs).
    fn gains(&self, u: f64, v: f64) -> [f64; 4] {
        match self.req.controller {
            Controller::Torque => [v, u * v, 0.0, 0.0],
            Controller::Position => {
                let (kp, kd) = (u, v);
                let kd2 = match self.req.position.kd2 {
                    Kd2Rule::Fixed(x) => x,
                    Kd2Rule::InertiaFraction(f) => f * self.j_sys_max(),
                };
                let pl = &self.p.plant;
                let ki = match self.req.position.ki {
                    KiRule::Fixed(x) => x,
                    KiRule::Bound36Fraction(f) => {
                        f * kp * (pl.b_s + pl.b_mot + kd) / (self.j_sys_max() + kd2)
                    }
                };
                [kp, kd, ki, kd2]
            }
        }
    }

    /// The outer variable's scan range: the frequencies
    /// `f ∈ [0.1 min(B*, 1 Hz), 10 max(B*, 100 Hz)]` mapped to the PI corner
    /// `ω_i = 2πf` (torque) or to `K_p,θ = J_sys (2πf)²` (position: the
    /// stiff-bar loop (30) has `ω_in = √(K_p/J_sys)`). Wide on purpose, so
    /// that an unreachable request still finds the reachable designs.
    fn u_range(&self, bw_hz: f64) -> (f64, f64) {
        let tau = 2.0 * core::f64::consts::PI;
        let (f_lo, f_hi) = (0.1 * bw_hz.min(1.0), 10.0 * bw_hz.max(100.0));
        match self.req.controller {
            Controller::Torque => (tau * f_lo, tau * f_hi),
            Controller::Position => {
                let j = self.j_sys_max();
                (j * (tau * f_lo).powi(2), j * (tau * f_hi).powi(2))
            }
        }
    }

    /// The inner variable's scan range at `u`.
    fn v_range(&self, u: f64) -> (f64, f64) {
        match self.req.controller {
            Controller::Torque => (1e-3, 1e3),
            // K_d ≈ 2ζ √(K_p J_sys).
            Controller::Position => {
                let s = (u * self.j_sys_max()).sqrt();
                (s * 1e-3, s * 1e2)
            }
        }
    }

    fn pm(&self, g: &[f64; 4]) -> f64 {
        self.evals.set(self.evals.get() + 1);
        self.cases
            .iter()
            .map(|c| c.inner.pm_min(g))
            .fold(f64::INFINITY, f64::min)
    }

    fn bw(&self, g: &[f64; 4]) -> f64 {
        self.evals.set(self.evals.get() + 1);
        let mut out = f64::INFINITY;
        for c in &self.cases {
            match c.inner.bandwidth_hz(g) {
                Some(b) => out = out.min(b),
                None => return f64::NAN,
            }
        }
        out
    }

    fn metric(&self, m: Metric, g: &[f64; 4]) -> f64 {
        match m {
            Metric::Pm => self.pm(g),
            Metric::Bandwidth => self.bw(g),
        }
    }

    /// The first `v` (scanning up) where `metric(u, v) = target`, rejecting
    /// jumps; `None` without one.
    fn solve_v(&self, u: f64, m: Metric, target: f64) -> Option<f64> {
        let (lo, hi) = self.v_range(u);
        let n = ((hi / lo).log10() * SCAN_PER_DECADE as f64).ceil() as usize;
        let vs: Vec<f64> = (0..=n)
            .map(|i| lo * (hi / lo).powf(i as f64 / n as f64))
            .collect();
        // +∞ (no crossover: an unbounded PM) counts as "above".
        let f = |v: f64| {
            let x = self.metric(m, &self.gains(u, v)) - target;
            if x == f64::INFINITY {
                1e6
            } else {
                x
            }
        };
        let tol = match m {
            Metric::Pm => PM_SOLVE_TOL,
            Metric::Bandwidth => BW_SOLVE_RTOL * target,
        };
        let fs: Vec<f64> = vs.iter().map(|&v| f(v)).collect();
        for i in 0..n {
            let (a, b) = (fs[i], fs[i + 1]);
            if !(a.is_finite() && b.is_finite()) || (a < 0.0) == (b < 0.0) {
                continue;
            }
            let r = super::roots::brent(|x| f(x.exp()), vs[i].ln(), vs[i + 1].ln(), 1e-12)
                .map(f64::exp);
            if let Some(v) = r {
                if f(v).abs() <= tol {
                    return Some(v);
                }
            }
        }
        None
    }

    /// Why `g` is not admissible (module docs), cheapest checks first.
    fn admissible(&self, g: &[f64; 4]) -> Result<Result<(), String>, TuneError> {
        if g.iter().any(|x| !(x.is_finite() && *x >= 0.0)) {
            return Ok(Err("a gain is negative or not finite".into()));
        }
        let q = with_gains(&self.p, self.req.controller, g);
        if self.req.bounds != BoundPolicy::Report {
            for c in &self.cases {
                let bw = if self.req.bounds == BoundPolicy::EnforceAll {
                    c.inner.bandwidth_hz(g)
                } else {
                    None
                };
                for b in bound_checks(&q, self.req.controller, c.j_arm, bw, self.req.bounds) {
                    if b.enforced && !b.holds {
                        return Ok(Err(format!(
                            "bound ({}) fails at J_arm = {:.4}: {} = {:.4} vs {:?}",
                            b.equation, c.j_arm, b.parameter, b.value, b.limits
                        )));
                    }
                }
            }
        }
        for c in &self.cases {
            if let Some(min) = self.req.min_outer_pm_deg {
                let pm = c.outer.pm_min(g);
                if pm < min {
                    return Ok(Err(format!(
                        "outer-loop PM {pm:.1} deg < {min} at J_arm = {:.4}",
                        c.j_arm
                    )));
                }
            }
            if let Some(min) = self.req.min_gm_db {
                let (up, lo) = c.inner.gain_margins(g);
                if up.is_some_and(|x| x < min) || lo.is_some_and(|x| x > -min) {
                    return Ok(Err(format!(
                        "inner gain margin below {min} dB at J_arm = {:.4}",
                        c.j_arm
                    )));
                }
            }
        }
        for c in &self.cases {
            let mut r = q;
            r.arm.j_arm = c.j_arm;
            for (spec, what) in [(&c.inner_spec, "inner"), (&c.outer_spec, "outer")] {
                if !loops::closed_loop(&r, spec)?.is_stable()? {
                    return Ok(Err(format!(
                        "{what} loop {} unstable at J_arm = {:.4}",
                        spec.name, c.j_arm
                    )));
                }
            }
        }
        // Contact stability (24) over J_arm × c_arm: 1 + L_d = 0 from
        // eigenvalues (its PM is checked by the verification).
        for c in &self.cases {
            for &ca in &self.req.c_arm {
                let mut r = q;
                r.arm.j_arm = c.j_arm;
                r.arm.c_arm = ca;
                let ld = closedloop::contact_loop(&r, kind(self.req.controller), Arm::Rigid)?;
                if !ld.unity_feedback()?.is_stable()? {
                    return Ok(Err(format!(
                        "contact loop L_d unstable at J_arm = {:.4}, c_arm = {ca}",
                        c.j_arm
                    )));
                }
            }
        }
        Ok(Ok(()))
    }

    fn node(&self, u: f64, m: Metric, target: f64, bw_target: f64) -> Result<Node, TuneError> {
        let Some(v) = self.solve_v(u, m, target) else {
            let what = match m {
                Metric::Pm => format!("no gain reaches PM {target:.2} deg"),
                Metric::Bandwidth => format!("no gain reaches bandwidth {target:.3} Hz"),
            };
            return Ok(Node {
                u,
                g: None,
                bw: f64::NAN,
                pm: f64::NAN,
                why_not: Err(what),
            });
        };
        let g = self.gains(u, v);
        let (bw, pm) = match m {
            Metric::Pm => (self.bw(&g), target),
            Metric::Bandwidth => (bw_target, self.pm(&g)),
        };
        Ok(Node {
            u,
            g: Some(g),
            bw,
            pm,
            why_not: self.admissible(&g)?,
        })
    }

    fn scan_u(&self, m: Metric, target: f64, bw_target: f64) -> Result<Vec<Node>, TuneError> {
        let (lo, hi) = self.u_range(self.req.bandwidth_hz);
        let n = ((hi / lo).log10() * SCAN_PER_DECADE as f64).ceil() as usize;
        (0..=n)
            .map(|i| {
                self.node(
                    lo * (hi / lo).powf(i as f64 / n as f64),
                    m,
                    target,
                    bw_target,
                )
            })
            .collect()
    }

    /// Bisect between an admissible node `good` and a worse one `bad` for
    /// the last admissible point (the feasibility boundary).
    fn refine(
        &self,
        good: &Node,
        bad: &Node,
        m: Metric,
        target: f64,
        pm_target: f64,
        bw_target: f64,
    ) -> Result<Node, TuneError> {
        let (mut g, mut b) = (good.clone(), bad.u);
        for _ in 0..REFINE_STEPS {
            let mid = (g.u * b).sqrt();
            let nd = self.node(mid, m, target, bw_target)?;
            let better = match m {
                Metric::Pm => (nd.bw - bw_target).abs() < (g.bw - bw_target).abs(),
                Metric::Bandwidth => (nd.pm - pm_target).abs() < (g.pm - pm_target).abs(),
            };
            if nd.ok() && better {
                g = nd;
            } else {
                b = mid;
            }
        }
        Ok(g)
    }

    /// Brent on `ln u` for the worst-case bandwidth `bw` along the PM curve
    /// between two admissible nodes whose bandwidths bracket it.
    fn bracket(&self, a: &Node, b: &Node, pm: f64, bw: f64) -> Result<Option<[f64; 4]>, TuneError> {
        if !(a.ok() && b.ok()) || (a.bw < bw) == (b.bw < bw) {
            return Ok(None);
        }
        let f = |x: f64| match self.solve_v(x.exp(), Metric::Pm, pm) {
            Some(v) => self.bw(&self.gains(x.exp(), v)) - bw,
            None => f64::NAN,
        };
        let Some(lu) = super::roots::brent(f, a.u.ln(), b.u.ln(), 1e-12) else {
            return Ok(None);
        };
        let u = lu.exp();
        let Some(v) = self.solve_v(u, Metric::Pm, pm) else {
            return Ok(None);
        };
        let g = self.gains(u, v);
        if (self.bw(&g) / bw - 1.0).abs() > BW_SOLVE_RTOL {
            return Ok(None); // a jump of the bandwidth inside the bracket
        }
        Ok(self.admissible(&g)?.is_ok().then_some(g))
    }

    /// Steps 1–2 of the module docs for targets `(pm, bw)`.
    fn solve(&self, pm: f64, bw: f64) -> Result<Solve, TuneError> {
        let nodes = self.scan_u(Metric::Pm, pm, bw)?;
        // A bracket of the bandwidth between admissible neighbours.
        for w in nodes.windows(2) {
            if let Some(g) = self.bracket(&w[0], &w[1], pm, bw)? {
                return Ok(Solve::Found(g));
            }
        }
        let ok: Vec<&Node> = nodes.iter().filter(|n| n.ok()).collect();
        if !ok.is_empty() {
            // The PM is reachable but not at this bandwidth: the admissible
            // design nearest to it, refined towards the limit.
            let (i_best, best) = nodes
                .iter()
                .enumerate()
                .filter(|(_, n)| n.ok())
                .min_by(|x, y| (x.1.bw - bw).abs().total_cmp(&(y.1.bw - bw).abs()))
                .expect("non-empty");
            let too_high = best.bw < bw;
            // The neighbour on the side the bandwidth grows (or falls).
            let nb = [i_best.wrapping_sub(1), i_best + 1]
                .into_iter()
                .filter_map(|i| nodes.get(i))
                .find(|n| !n.ok() || ((n.bw > best.bw) == too_high));
            let (refined, limit) = match nb {
                Some(n) => (
                    self.refine(best, n, Metric::Pm, pm, pm, bw)?,
                    n.why_not.clone().err().unwrap_or_default(),
                ),
                None => (best.clone(), String::new()),
            };
            // The admissible region may reach past the target between two
            // scan points: bracket again with the refined boundary.
            if let Some(g) = self.bracket(best, &refined, pm, bw)? {
                return Ok(Solve::Found(g));
            }
            let reason = format!(
                "bandwidth {bw:.3} Hz with PM {pm:.2} deg is out of reach: the {} bandwidth meeting the PM is {:.3} Hz{}",
                if too_high { "highest" } else { "lowest" },
                refined.bw,
                if limit.is_empty() { String::new() } else { format!(" (beyond it: {limit})") }
            );
            return Ok(Solve::Infeasible {
                closest: refined.g,
                reason,
            });
        }
        // No admissible design has the PM: at the bandwidth, the admissible
        // design whose PM is nearest to it.
        let first_why = nodes
            .iter()
            .find_map(|n| n.why_not.clone().err())
            .unwrap_or_default();
        let dual = self.scan_u(Metric::Bandwidth, bw, bw)?;
        let best = dual
            .iter()
            .enumerate()
            .filter(|(_, n)| n.ok() && n.pm.is_finite())
            .min_by(|x, y| (x.1.pm - pm).abs().total_cmp(&(y.1.pm - pm).abs()));
        let Some((i, best)) = best else {
            return Ok(Solve::Infeasible {
                closest: None,
                reason: format!(
                    "no admissible design reaches PM {pm:.2} deg or bandwidth {bw:.3} Hz in the searched family ({first_why})"
                ),
            });
        };
        let mut best = best.clone();
        for j in [i.wrapping_sub(1), i + 1] {
            if let Some(n) = dual.get(j) {
                best = self.refine(&best, n, Metric::Bandwidth, bw, pm, bw)?;
            }
        }
        Ok(Solve::Infeasible {
            closest: best.g,
            reason: format!(
                "no admissible design has PM {pm:.2} deg ({first_why}); at {bw:.3} Hz the admissible worst-case PM nearest to it is {:.2} deg",
                best.pm
            ),
        })
    }

    fn design(&self, g: &[f64; 4]) -> Result<Design, TuneError> {
        let params = with_gains(&self.p, self.req.controller, g);
        let mut report = evaluate(&params, self.req)?;
        report.evaluations = self.evals.get();
        Ok(Design { params, report })
    }
}

/// Whether a verified report meets the request; `Err(reason)` otherwise.
fn meets(r: &Report, req: &Request) -> Result<(), String> {
    let Some((pm, j_pm)) = r.worst_pm() else {
        return Err("the inner loop has no gain crossover".into());
    };
    let Some((bw, j_bw)) = r.worst_bandwidth() else {
        return Err("the inner loop has no bandwidth".into());
    };
    if !r.all_stable() {
        return Err("a loop is unstable in the verification".into());
    }
    if !r.bounds_hold() {
        let b = r
            .bounds
            .iter()
            .find(|b| b.enforced && !b.holds)
            .expect("one fails");
        return Err(format!(
            "bound ({}) fails at J_arm = {:.4}",
            b.equation, b.j_arm
        ));
    }
    if let (Some(min), Some((opm, j))) = (req.min_outer_pm_deg, r.worst_outer_pm()) {
        if opm < min - PM_TOL_DEG {
            return Err(format!(
                "verified outer PM {opm:.2} deg < {min} at J_arm = {j:.4}"
            ));
        }
    }
    if let Some((cpm, j, c)) = r.worst_contact_pm() {
        if cpm < req.min_contact_pm_deg {
            return Err(format!(
                "contact PM of L_d {cpm:.2} deg < {} at J_arm = {j:.4}, c_arm = {c}",
                req.min_contact_pm_deg
            ));
        }
    }
    if (pm - req.pm_deg).abs() > PM_TOL_DEG {
        return Err(format!(
            "verified worst PM {pm:.3} deg at J_arm = {j_pm:.4}"
        ));
    }
    if (bw / req.bandwidth_hz - 1.0).abs() > BW_RTOL {
        return Err(format!(
            "verified worst bandwidth {bw:.4} Hz at J_arm = {j_bw:.4}"
        ));
    }
    Ok(())
}

/// Tune the request's controller on the plant, arm and reference of `p`
/// (module docs). The other controller's gains are left as they are.
pub fn tune(p: &Params, req: &Request) -> Result<Outcome, TuneError> {
    p.validate()?;
    req.validate(p)?;
    let prob = Problem::new(p, req)?;
    let (mut pm_t, mut bw_t) = (req.pm_deg, req.bandwidth_hz);
    let mut last = String::new();
    for _ in 0..=MAX_CORRECTIONS {
        match prob.solve(pm_t, bw_t)? {
            Solve::Found(g) => {
                let d = prob.design(&g)?;
                match meets(&d.report, req) {
                    Ok(()) => return Ok(Outcome::Tuned(Box::new(d))),
                    Err(why) => {
                        let r = &d.report;
                        let (Some((pm, _)), Some((bw, _))) = (r.worst_pm(), r.worst_bandwidth())
                        else {
                            return Ok(Outcome::Infeasible {
                                closest: None,
                                reason: why,
                            });
                        };
                        let target_miss = (pm - req.pm_deg).abs() > PM_TOL_DEG
                            || (bw / req.bandwidth_hz - 1.0).abs() > BW_RTOL;
                        if !target_miss || !r.all_stable() || !r.bounds_hold() {
                            // A constraint only the verification sees
                            // (contact stability): not a matter of offsets.
                            return Ok(Outcome::Infeasible {
                                closest: None,
                                reason: format!("the design meeting the targets fails: {why}"),
                            });
                        }
                        // Offset the search targets by the verified error.
                        pm_t += req.pm_deg - pm;
                        bw_t *= req.bandwidth_hz / bw;
                        last = why;
                    }
                }
            }
            Solve::Infeasible { closest, reason } => {
                let closest = match closest {
                    Some(g) => Some(Box::new(prob.design(&g)?)),
                    None => None,
                };
                return Ok(Outcome::Infeasible { closest, reason });
            }
        }
    }
    Ok(Outcome::Infeasible {
        closest: None,
        reason: format!(
            "the search and its verification disagree after {MAX_CORRECTIONS} corrections: {last}"
        ),
    })
}

/// [`tune`] in one line for a retune: the tuned parameters and their
/// report, or [`TuneError::Infeasible`].
///
/// ```
/// # use sbw_analysis::tune::{tune_params, Request};
/// # use sbw_core::params::Params;
/// let (p, report) = tune_params(&Params::chugh2018(), &Request::paper(
///     sbw_analysis::bandwidth::Controller::Torque)).unwrap();
/// assert!(report.all_stable() && p.validate().is_ok());
/// ```
pub fn tune_params(p: &Params, req: &Request) -> Result<(Params, Report), TuneError> {
    match tune(p, req)? {
        Outcome::Tuned(d) => {
            let d = *d;
            Ok((d.params, d.report))
        }
        Outcome::Infeasible { closest, reason } => Err(TuneError::Infeasible { closest, reason }),
    }
}

/// The gains of the request's controller in a design, `[K_p, K_i]`
/// (torque) or `[K_p, K_d, K_i, K_d2]` (position).
#[must_use]
pub fn gains(p: &Params, controller: Controller) -> Vec<f64> {
    gains_of(p, controller)[..eval::n_gains(controller)].to_vec()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_requests_are_named() {
        let p = Params::start();
        let cases: [(Request, &str); 7] = [
            (Request::torque(f64::NAN, 12.0), "pm_deg"),
            (Request::torque(0.0, 12.0), "pm_deg"),
            (Request::torque(90.0, 12.0), "pm_deg"),
            (Request::torque(35.0, -1.0), "bandwidth_hz"),
            (Request::torque(35.0, f64::INFINITY), "bandwidth_hz"),
            (
                Request {
                    delay_samples: 1,
                    ..Request::torque(35.0, 12.0)
                },
                "delay_samples",
            ),
            (Request::torque(35.0, 600.0).discrete(0), "bandwidth_hz"),
        ];
        for (r, field) in cases {
            match tune(&p, &r) {
                Err(TuneError::BadRequest { field: f, .. }) => assert_eq!(f, field),
                other => panic!("{field}: {other:?}"),
            }
        }
    }

    #[test]
    fn torque_on_chugh2018_meets_the_paper_targets() {
        let p = Params::chugh2018();
        let Outcome::Tuned(d) = tune(&p, &Request::paper(Controller::Torque)).unwrap() else {
            panic!()
        };
        let (pm, _) = d.report.worst_pm().unwrap();
        let (bw, _) = d.report.worst_bandwidth().unwrap();
        assert!((pm - 35.0).abs() <= PM_TOL_DEG, "{pm}");
        assert!((bw / 12.0 - 1.0).abs() <= BW_RTOL, "{bw}");
    }
}

/// Prints the designs of a set of requests on both presets (a developer
/// aid: `cargo test -p sbw-core --lib tune::probe -- --ignored --nocapture`).
#[cfg(test)]
mod probe {
    use super::*;

    #[test]
    #[ignore]
    fn probe_presets() {
        for (name, p) in [
            ("start", Params::start()),
            ("chugh2018", Params::chugh2018()),
        ] {
            for req in [
                Request::paper(Controller::Torque),
                Request::paper(Controller::Position),
                Request::torque(45.0, 20.0),
                Request::position(50.0, 4.0),
                Request::torque(35.0, 200.0),
                Request::paper(Controller::Torque).discrete(0),
                Request::paper(Controller::Position).discrete(1),
            ] {
                let t = std::time::Instant::now();
                let o = tune(&p, &req);
                let dt = t.elapsed().as_secs_f64();
                match o {
                    Ok(Outcome::Tuned(d)) => println!(
                        "{name} {:?} {} {}/{}: TUNED {:?} pm {:?} bw {:?} contact {:?} evals {} ({dt:.2}s)",
                        req.controller, req.domain, req.pm_deg, req.bandwidth_hz,
                        gains(&d.params, req.controller), d.report.worst_pm(), d.report.worst_bandwidth(),
                        d.report.worst_contact_pm(), d.report.evaluations
                    ),
                    Ok(Outcome::Infeasible { closest, reason }) => println!(
                        "{name} {:?} {} {}/{}: INFEASIBLE {reason}; closest {:?} ({dt:.2}s)",
                        req.controller, req.domain, req.pm_deg, req.bandwidth_hz,
                        closest.map(|d| (gains(&d.params, req.controller), d.report.worst_pm(), d.report.worst_bandwidth(), d.report.all_stable()))
                    ),
                    Err(e) => println!("{name}: ERROR {e}"),
                }
            }
        }
    }
}
