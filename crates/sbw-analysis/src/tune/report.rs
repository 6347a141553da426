//! The verification of a design by the independent analysis code
//! ([`margins::loop_margins`], [`bandwidth::loop_bandwidth_hz`],
//! [`contact_margins`], [`bounds`]) on every `J_arm` of the grid, and
//! whether it meets the request.

use sbw_core::params::Params;

#[cfg(doc)]
use super::tune;
use super::{kind, outer_loop, with_j_arm, BoundPolicy, Request, TuneError, BW_RTOL, PM_TOL_DEG};
use crate::bandwidth::{self, Controller};
use crate::bounds;
use crate::closedloop::contact_margins;
use crate::loops::LoopSpec;
use crate::margins::{self, LoopMargins};
use crate::{Arm, Domain};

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

/// The analytic bounds of `p`'s `controller` gains at `J_arm = j`.
pub(super) fn bound_checks(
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

/// Whether a verified report meets the request; `Err(reason)` otherwise.
pub(super) fn meets(r: &Report, req: &Request) -> Result<(), String> {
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
