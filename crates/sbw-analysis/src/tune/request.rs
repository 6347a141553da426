//! A tuning request: the controller, the worst-case targets, the grids,
//! the bounds enforced and the rules of the position gains that are not
//! searched; its validation, and the errors of a tuning.

use core::fmt;

use sbw_core::params::{ParamError, Params};

#[cfg(doc)]
use super::{tune, tune_params, Outcome};
use super::{Design, C_ARM_GRID, J_ARM_POINTS};
use crate::bandwidth::Controller;
use crate::loops::MAX_DELAY_SAMPLES;
use crate::{AnalysisError, Domain};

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

impl From<ParamError> for TuneError {
    fn from(e: ParamError) -> Self {
        TuneError::Analysis(AnalysisError::Param(e))
    }
}
