//! Gain design: tune the torque gains `(K_p,M, K_i,M)` (13)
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
//!   independent code ([`margins::loop_margins`](crate::margins::loop_margins),
//!   [`bandwidth::loop_bandwidth_hz`](crate::bandwidth::loop_bandwidth_hz));
//! * every inner and outer loop (`L_o,M` (22), `L_o,θ` (37)) stable for
//!   every `J_arm` (closed-loop eigenvalues), optionally with an outer PM
//!   and an inner gain margin of at least a given value;
//! * the contact loop `L_d` (24) stable with PM ≥ `min_contact_pm_deg` over
//!   the `J_arm × c_arm` grid (default `c_arm ∈ {0, 25, …, 100}` Nm/rad,
//!   SPEC §7; continuous, as [`closedloop`](crate::closedloop) defines
//!   `L_d`);
//! * the analytic bounds respected ([`BoundPolicy`]): (21)
//!   `K_i,M < (α + J_mot/J_w)² k_tb/J_mot + α b_mot/J_mot + J_mot b_s/J_w²`,
//!   (36) `K_i,θ < K_p,θ (b_s + b_mot + K_d,θ)/(J_sys + K_d2,θ)`, (38)
//!   `K_d,θ² + B K_d,θ + C > 0`, each at every `J_arm` (see [`bounds`](crate::bounds));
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
//! ## Layout
//!
//! | module | holds |
//! |---|---|
//! | `request` | [`Request`], its rules ([`BoundPolicy`], [`PositionStructure`]) and validation, [`TuneError`] |
//! | `report` | the verification: [`evaluate`] into a [`Report`], [`Design`], [`Outcome`] |
//! | `search` | the nested root-find of steps 1–2 on the fast evaluator |
//! | [`eval`] | the fast evaluator (loops as sums of unit-gain loops) |
//! | this module | [`tune`]: search, verify, correct the targets |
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

use sbw_core::control::Kind;
use sbw_core::params::Params;

use crate::bandwidth::Controller;
use crate::loops::Loop;

pub mod eval;
mod report;
mod request;
mod search;

pub use report::{evaluate, BoundCheck, CaseReport, ContactCase, Design, Outcome, Report};
pub use request::{BoundPolicy, Kd2Rule, KiRule, PositionStructure, Request, TuneError};

use report::meets;
use search::{Problem, Solve};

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
/// Default `c_arm` grid of the contact check \[Nm/rad\] (SPEC §7 range);
/// also the grid of the R7 reproduction target.
pub const C_ARM_GRID: [f64; 5] = [0.0, 25.0, 50.0, 75.0, 100.0];
/// Default number of `J_arm` points, `0 … J_arm,max`.
pub const J_ARM_POINTS: usize = 4;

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
/// aid: `cargo test -p sbw-analysis --lib tune::probe -- --ignored --nocapture`).
#[cfg(test)]
mod probe {
    use super::*;
    use sbw_core::params::PRESETS;

    #[test]
    #[ignore]
    fn probe_presets() {
        for name in PRESETS {
            let p = Params::preset(name).unwrap();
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
