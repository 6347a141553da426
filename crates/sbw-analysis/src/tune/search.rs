//! The search of steps 1–2 of the [module docs](super): the nested
//! root-find on the fast evaluator ([`eval`](super::eval)) over the two
//! searched gains `(u, v)`, the feasibility checks of a candidate, and the
//! closest reachable design when the request cannot be met.

use core::cell::Cell;

use sbw_core::params::Params;

use super::eval::{with_gains, LoopBasis};
use super::report::bound_checks;
use super::{
    evaluate, kind, outer_loop, with_j_arm, BoundPolicy, Design, Kd2Rule, KiRule, Request,
    TuneError, REFINE_STEPS, SCAN_PER_DECADE,
};
use crate::bandwidth::Controller;
use crate::closedloop;
use crate::loops::{self, LoopSpec};
use crate::roots::brent;
use crate::Arm;

/// Internal precision of the search targets (the fast evaluator).
const PM_SOLVE_TOL: f64 = 0.02;
const BW_SOLVE_RTOL: f64 = 2e-4;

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

pub(super) struct Problem<'a> {
    p: Params,
    req: &'a Request,
    cases: Vec<Case>,
    j_arm_max: f64,
    evals: Cell<usize>,
}

pub(super) enum Solve {
    Found([f64; 4]),
    Infeasible {
        closest: Option<[f64; 4]>,
        reason: String,
    },
}

impl<'a> Problem<'a> {
    pub(super) fn new(p: &Params, req: &'a Request) -> Result<Self, TuneError> {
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
            let r = brent(|x| f(x.exp()), vs[i].ln(), vs[i + 1].ln(), 1e-12).map(f64::exp);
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
        let Some(lu) = brent(f, a.u.ln(), b.u.ln(), 1e-12) else {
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
    pub(super) fn solve(&self, pm: f64, bw: f64) -> Result<Solve, TuneError> {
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

    pub(super) fn design(&self, g: &[f64; 4]) -> Result<Design, TuneError> {
        let params = with_gains(&self.p, self.req.controller, g);
        let mut report = evaluate(&params, self.req)?;
        report.evaluations = self.evals.get();
        Ok(Design { params, report })
    }
}
