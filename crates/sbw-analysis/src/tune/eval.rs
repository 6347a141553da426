//! The fast loop evaluator the search runs on.
//!
//! Every loop of SPEC §5 is *linear in the controller gains*: the law
//! multiplies the whole plant path, `C_M = K_p,M·1 + K_i,M·(1/s)` (13) and
//! `C_θ = K_p,θ·1 + K_d,θ·F s + K_i,θ·(1/s) + K_d2,θ·F s²` (29) (and in the
//! discrete domain the forward-Euler integrator and the pre-warped
//! derivative biquads are linear in the gains too, see
//! [`blocks`](crate::blocks)). So
//! `L(g) = Σ_k g_k L_k` with `L_k` the loop built by
//! [`loops::loop_system`] with the unit gain vector `e_k`. The `L_k` are
//! sampled once per plant on a grid (the grid of [`grid::frequencies`] for
//! their poles, doubled in density); a candidate's `L(jω)` on the grid is
//! then a weighted sum, and crossings are refined by Brent's method on
//! `L(jω)` evaluated directly from the `L_k` (no grid error).
//!
//! The definitions are SPEC §5's (as [`margins`](crate::margins)
//! and [`bandwidth`](crate::bandwidth) implement them): phase
//! margin `180° − |∠L|` at each gain crossover, the smallest over all
//! crossovers; bandwidth the first frequency where `|T| = |L/(1 + L)|`
//! drops below `|T(0)|/√2`. This evaluator only *steers* the search:
//! stability is decided by closed-loop eigenvalues and every reported
//! number comes from the independent analysis code.

use core::f64::consts::{FRAC_1_SQRT_2, PI};

use nalgebra::Complex;

use crate::bandwidth::Controller;
use crate::grid;
use crate::loops::{self, LoopSpec};
use crate::lti::Lti;
use crate::roots::brent;
use crate::AnalysisError;
use sbw_core::params::Params;

/// Tolerance of refined crossing frequencies, in `ln ω`.
const LN_TOL: f64 = 1e-11;

/// `p` with the gains of `controller` set to `g` (`[K_p, K_i]` torque,
/// `[K_p, K_d, K_i, K_d2]` position); the other controller's untouched.
pub(crate) fn with_gains(p: &Params, controller: Controller, g: &[f64; 4]) -> Params {
    let mut q = *p;
    match controller {
        Controller::Torque => {
            q.gains.torque.kp = g[0];
            q.gains.torque.ki = g[1];
        }
        Controller::Position => {
            q.gains.position.kp = g[0];
            q.gains.position.kd = g[1];
            q.gains.position.ki = g[2];
            q.gains.position.kd2 = g[3];
        }
    }
    q
}

/// Number of gains of a controller.
pub(crate) const fn n_gains(controller: Controller) -> usize {
    match controller {
        Controller::Torque => 2,
        Controller::Position => 4,
    }
}

/// One loop, in one setting, as a sum of unit-gain loops.
#[derive(Clone, Debug)]
pub(crate) struct LoopBasis {
    terms: Vec<(usize, Lti)>,
    omega: Vec<f64>,
    /// `values[t][i]`: term `t` at `omega[i]`.
    values: Vec<Vec<Complex<f64>>>,
    /// `L_k(0)` (`z = 1`), `None` at a pole there (an integrator).
    dc: Vec<Option<Complex<f64>>>,
    discrete: bool,
}

impl LoopBasis {
    /// Build the basis of `spec` for the plant of `p` (gains ignored).
    pub(crate) fn new(
        p: &Params,
        controller: Controller,
        spec: &LoopSpec,
    ) -> Result<Self, AnalysisError> {
        let mut terms = Vec::new();
        let mut poles = Vec::new();
        for k in 0..n_gains(controller) {
            let mut e = [0.0; 4];
            e[k] = 1.0;
            let l = loops::loop_system(&with_gains(p, controller, &e), spec)?.balanced();
            poles.extend(l.poles()?);
            terms.push((k, l));
        }
        let base = grid::frequencies(&terms[0].1, &poles);
        // Double the density: geometric midpoints.
        let mut omega = Vec::with_capacity(2 * base.len());
        for w in base.windows(2) {
            omega.push(w[0]);
            omega.push((w[0] * w[1]).sqrt());
        }
        if let Some(last) = base.last() {
            omega.push(*last);
        }
        let values = terms
            .iter()
            .map(|(_, l)| {
                omega
                    .iter()
                    .map(|&w| grid::eval_siso(l, w))
                    .collect::<Result<Vec<_>, _>>()
            })
            .collect::<Result<Vec<_>, _>>()?;
        let dc = terms
            .iter()
            .map(|(_, l)| match l.dc_gain() {
                Ok(m) if m[(0, 0)].norm().is_finite() => Ok(Some(m[(0, 0)])),
                Ok(_) | Err(AnalysisError::AtPole) => Ok(None),
                Err(e) => Err(e),
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(LoopBasis {
            terms,
            omega,
            values,
            dc,
            discrete: spec.domain == crate::Domain::Discrete,
        })
    }

    /// `L(jω)` (or `L(e^{jωT})`) of gains `g`, evaluated directly.
    fn at(&self, g: &[f64; 4], w: f64) -> Complex<f64> {
        let mut s = Complex::new(0.0, 0.0);
        for (k, l) in &self.terms {
            if g[*k] != 0.0 {
                match grid::eval_siso(l, w) {
                    Ok(v) => s += v * g[*k],
                    Err(_) => return Complex::new(f64::NAN, f64::NAN),
                }
            }
        }
        s
    }

    fn sampled(&self, g: &[f64; 4]) -> Vec<Complex<f64>> {
        let mut out = vec![Complex::new(0.0, 0.0); self.omega.len()];
        for (t, (k, _)) in self.terms.iter().enumerate() {
            let gk = g[*k];
            if gk != 0.0 {
                for (o, v) in out.iter_mut().zip(&self.values[t]) {
                    *o += v * gk;
                }
            }
        }
        out
    }

    /// Smallest phase margin over all gain crossovers \[deg\] (SPEC §5);
    /// `+∞` without a crossover.
    pub(crate) fn pm_min(&self, g: &[f64; 4]) -> f64 {
        let v = self.sampled(g);
        let lg: Vec<f64> = v.iter().map(|x| x.norm().ln()).collect();
        let f = |u: f64| self.at(g, u.exp()).norm().ln();
        let mut best = f64::INFINITY;
        for i in 0..v.len() - 1 {
            let (a, b) = (lg[i], lg[i + 1]);
            if !(a.is_finite() && b.is_finite()) || (a < 0.0) == (b < 0.0) {
                continue;
            }
            let (ua, ub) = (self.omega[i].ln(), self.omega[i + 1].ln());
            let Some(u) = brent(f, ua, ub, LN_TOL) else {
                continue;
            };
            let l = self.at(g, u.exp());
            let pm = 180.0 - l.arg().abs().to_degrees();
            best = best.min(pm);
        }
        best
    }

    /// Upper (> 0) and lower (< 0) gain margins \[dB\] over all phase
    /// crossovers (SPEC §5), `None` where infinite.
    pub(crate) fn gain_margins(&self, g: &[f64; 4]) -> (Option<f64>, Option<f64>) {
        let v = self.sampled(g);
        let f = |u: f64| {
            let l = self.at(g, u.exp());
            l.im / l.norm()
        };
        let mut gms = Vec::new();
        for i in 0..v.len() - 1 {
            let (a, b) = (v[i], v[i + 1]);
            if (a.im < 0.0) == (b.im < 0.0) || (a.re >= 0.0 && b.re >= 0.0) {
                continue;
            }
            let last = i + 1 == v.len() - 1;
            if last && self.discrete {
                continue; // the Nyquist point is handled below
            }
            let (ua, ub) = (self.omega[i].ln(), self.omega[i + 1].ln());
            if let Some(u) = brent(f, ua, ub, LN_TOL) {
                let l = self.at(g, u.exp());
                if l.re < 0.0 {
                    gms.push(-20.0 * l.norm().log10());
                }
            }
        }
        if self.discrete {
            let l = v[v.len() - 1];
            if l.re < 0.0 {
                gms.push(-20.0 * l.re.abs().log10());
            }
        }
        let upper = gms
            .iter()
            .copied()
            .filter(|x| *x > 0.0)
            .min_by(f64::total_cmp);
        let lower = gms
            .iter()
            .copied()
            .filter(|x| *x < 0.0)
            .max_by(f64::total_cmp);
        (upper, lower)
    }

    /// Bandwidth of `T = L/(1 + L)` \[Hz\] (SPEC §5); `None` when `|T|`
    /// never drops below `|T(0)|/√2` on the grid or `T(0) = 0`.
    pub(crate) fn bandwidth_hz(&self, g: &[f64; 4]) -> Option<f64> {
        let v = self.sampled(g);
        let t = |l: Complex<f64>| (l / (l + 1.0)).norm();
        // T(0) exactly: 1 when a term with a non-zero gain has a pole at
        // s = 0 (z = 1), as `bandwidth_of` takes it from the DC gain.
        let mut l0 = Complex::new(0.0, 0.0);
        let mut infinite = false;
        for ((k, _), d) in self.terms.iter().zip(&self.dc) {
            if g[*k] != 0.0 {
                match d {
                    Some(d) => l0 += d * g[*k],
                    None => infinite = true,
                }
            }
        }
        let t0 = if infinite { 1.0 } else { t(l0) };
        if !(t0 > 0.0 && t0.is_finite()) {
            return None;
        }
        let level = (t0 * FRAC_1_SQRT_2).ln();
        let i = v.iter().position(|l| t(*l).ln() < level)?;
        if i == 0 {
            return Some(self.omega[0] / (2.0 * PI));
        }
        let f = |u: f64| t(self.at(g, u.exp())).ln() - level;
        brent(f, self.omega[i - 1].ln(), self.omega[i].ln(), LN_TOL).map(|u| u.exp() / (2.0 * PI))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bandwidth::loop_bandwidth_hz;
    use crate::loops::Loop;
    use crate::margins::loop_margins;
    use crate::{Arm, Domain};

    /// The basis sum is the loop, and its margins and bandwidth are the
    /// independent code's.
    #[test]
    fn basis_agrees_with_the_analysis_code() {
        for p in [Params::start(), Params::chugh2018()] {
            for (c, inner, outer) in [
                (Controller::Torque, Loop::InM, Loop::OM),
                (Controller::Position, Loop::InTheta, Loop::OTheta),
            ] {
                let g = match c {
                    Controller::Torque => [p.gains.torque.kp, p.gains.torque.ki, 0.0, 0.0],
                    Controller::Position => {
                        let q = p.gains.position;
                        [q.kp, q.kd, q.ki, q.kd2]
                    }
                };
                for (dom, d) in [(Domain::Continuous, 0), (Domain::Discrete, 1)] {
                    for arm in Arm::ALL {
                        for name in [inner, outer] {
                            let spec = LoopSpec::new(name, arm, dom, d);
                            let b = LoopBasis::new(&p, c, &spec).unwrap();
                            let l = loops::loop_system(&p, &spec).unwrap();
                            // Discrete: the reference's poles within 0.01 of
                            // z = 1 fix the response to ~1e-9 only (blocks).
                            let tol = if dom == Domain::Discrete { 1e-7 } else { 1e-9 };
                            for &w in &[0.9, 31.0, 700.0] {
                                let (x, y) = (b.at(&g, w), l.freqresp_siso(w).unwrap());
                                let e = (x - y).norm() / y.norm();
                                assert!(e < tol, "{name} {w} {dom} {d}: {e}");
                            }
                            let m = loop_margins(&p, &spec).unwrap();
                            if let Some(pm) = m.pm_deg {
                                assert!((b.pm_min(&g) - pm).abs() < 1e-6, "{name} {dom} {d}");
                            }
                            let (up, lo) = b.gain_margins(&g);
                            for (x, y) in [(up, m.gm_upper_db), (lo, m.gm_lower_db)] {
                                match (x, y) {
                                    (Some(x), Some(y)) => assert!((x - y).abs() < 1e-6),
                                    (None, None) => {}
                                    other => panic!("{name} {dom} {d}: {other:?}"),
                                }
                            }
                            if name == inner {
                                let want = loop_bandwidth_hz(&p, &spec).unwrap().unwrap();
                                let got = b.bandwidth_hz(&g).unwrap();
                                assert!((got - want).abs() < 1e-6 * want, "{got} {want}");
                            }
                        }
                    }
                }
            }
        }
    }
}
