//! The data of the paper's Figs. 4b, 4c, 5 and 6 as arrays, on any grid;
//! [`defaults`] holds the figures' grids. `sbw analyze --sweep` writes
//! these arrays on the default grids as CSV, and the Python functions
//! `sbw.fig4b` … `sbw.fig6` return them.
//!
//! ```
//! use sbw_analysis::sweeps::{defaults, fig4b, linspace};
//! use sbw_core::params::Params;
//!
//! let (a, b, n) = defaults::J_ARM;
//! let j_arm = linspace(a, b, n);
//! let [torque, position] = fig4b(&Params::chugh2018(), &j_arm).unwrap();
//! assert_eq!((torque.len(), position.len()), (31, 31));
//! ```

use nalgebra::Complex;

use sbw_core::control::Kind;
use sbw_core::params::Params;

use crate::bandwidth::loop_bandwidth_hz;
use crate::closedloop::{contact_margins, haptic_loop};
use crate::loops::{Loop, LoopSpec};
use crate::margins::loop_margins;
use crate::{blocks, AnalysisError, Arm, Domain};

/// `n` evenly spaced values from `a` to `b` (numpy's `linspace`).
#[must_use]
pub fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    match n {
        0 => Vec::new(),
        1 => vec![a],
        _ => (0..n)
            .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
            .collect(),
    }
}

/// `n` values from `a` to `b` evenly spaced in `log10` (numpy's
/// `logspace(log10(a), log10(b), n)`), `a, b > 0`.
#[must_use]
pub fn logspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    linspace(a.log10(), b.log10(), n)
        .into_iter()
        .map(|e| 10f64.powf(e))
        .collect()
}

/// The figures' grids, `(first, last, points)`: [`linspace`] for Figs. 4b,
/// 4c and 5, [`logspace`] for Fig. 6.
pub mod defaults {
    /// Fig. 4b: `J_arm` \[kg m²\] from 0 to 0.15 (SPEC §7 range), 31 points.
    pub const J_ARM: (f64, f64, usize) = (0.0, 0.15, 31);
    /// Fig. 4c: `c_arm` \[Nm/rad\] from 0 to 100, 21 points.
    pub const C_ARM: (f64, f64, usize) = (0.0, 100.0, 21);
    /// Fig. 5: `K_p,θ` 10..100 and `K_d,θ` 0.5..5, 10 × 10.
    pub const KP: (f64, f64, usize) = (10.0, 100.0, 10);
    /// See [`KP`].
    pub const KD: (f64, f64, usize) = (0.5, 5.0, 10);
    /// Fig. 6: 0.1 Hz to 100 Hz, 121 log-spaced points.
    pub const HZ: (f64, f64, usize) = (0.1, 100.0, 121);
}

/// A bandwidth that does not exist is NaN in the arrays.
fn or_nan(v: Option<f64>) -> f64 {
    v.unwrap_or(f64::NAN)
}

/// A phase margin without a crossover is infinite (python-control's ∞).
fn or_inf(v: Option<f64>) -> f64 {
    v.unwrap_or(f64::INFINITY)
}

/// Fig. 4b: bandwidth of `L_in,M` and `L_in,θ` closed (continuous, arm
/// rigid) at each `J_arm` \[Hz\].
pub fn fig4b(p: &Params, j_arm: &[f64]) -> Result<[Vec<f64>; 2], AnalysisError> {
    let mut out: [Vec<f64>; 2] = Default::default();
    for &j in j_arm {
        let mut q = *p;
        q.arm.j_arm = j;
        for (i, l) in [Loop::InM, Loop::InTheta].into_iter().enumerate() {
            let spec = LoopSpec::new(l, Arm::Rigid, Domain::Continuous, 0);
            out[i].push(or_nan(loop_bandwidth_hz(&q, &spec)?));
        }
    }
    Ok(out)
}

/// Fig. 4c: phase margin of `L_d` (24) \[deg\] at each `c_arm`, indexed
/// `[kind][arm]` over [`Kind::ALL`] × [`Arm::ALL`].
pub fn fig4c(p: &Params, c_arm: &[f64]) -> Result<Vec<Vec<Vec<f64>>>, AnalysisError> {
    let mut out: Vec<Vec<Vec<f64>>> = (0..3)
        .map(|_| (0..2).map(|_| Vec::with_capacity(c_arm.len())).collect())
        .collect();
    for &c in c_arm {
        let mut q = *p;
        q.arm.c_arm = c;
        for (i, k) in Kind::ALL.into_iter().enumerate() {
            for (j, arm) in Arm::ALL.into_iter().enumerate() {
                out[i][j].push(or_inf(contact_margins(&q, k, arm)?.pm_deg));
            }
        }
    }
    Ok(out)
}

/// Fig. 5 on a `kp × kd` grid (row-major, `kp` the row), `K_i,θ = K_d2,θ = 0`:
/// bandwidth \[Hz\] and phase margin \[deg\] of `L_in,θ`, each `[none, rigid]`.
pub struct Fig5 {
    /// Bandwidth per arm setting.
    pub bw_hz: [Vec<f64>; 2],
    /// Phase margin per arm setting.
    pub pm_deg: [Vec<f64>; 2],
}

/// See [`Fig5`].
pub fn fig5(p: &Params, kp: &[f64], kd: &[f64]) -> Result<Fig5, AnalysisError> {
    let mut f = Fig5 {
        bw_hz: Default::default(),
        pm_deg: Default::default(),
    };
    for &a in kp {
        for &b in kd {
            let mut q = *p;
            q.gains.position.kp = a;
            q.gains.position.kd = b;
            q.gains.position.ki = 0.0;
            q.gains.position.kd2 = 0.0;
            for (i, arm) in Arm::ALL.into_iter().enumerate() {
                let spec = LoopSpec::new(Loop::InTheta, arm, Domain::Continuous, 0);
                f.bw_hz[i].push(or_nan(loop_bandwidth_hz(&q, &spec)?));
                f.pm_deg[i].push(or_inf(loop_margins(&q, &spec)?.pm_deg));
            }
        }
    }
    Ok(f)
}

/// Fig. 6 at `hz`: per controller ([`Kind::ALL`]) the tracking functions
/// `[haptic, θ_mot/M_tb, ω_mot/M_tb]`, and the references `G_ref`,
/// `s G_ref` (continuous, `arm`).
pub struct Fig6 {
    /// `[kind][function][frequency]`.
    pub tracking: Vec<[Vec<Complex<f64>>; 3]>,
    /// `G_ref(j 2π f)`.
    pub g_ref: Vec<Complex<f64>>,
    /// `j 2π f G_ref(j 2π f)`.
    pub s_g_ref: Vec<Complex<f64>>,
}

/// See [`Fig6`].
pub fn fig6(p: &Params, arm: Arm, hz: &[f64]) -> Result<Fig6, AnalysisError> {
    let gref = blocks::g_ref(p, Domain::Continuous)?;
    let mut f = Fig6 {
        tracking: Vec::new(),
        g_ref: Vec::new(),
        s_g_ref: Vec::new(),
    };
    for &h in hz {
        let w = 2.0 * core::f64::consts::PI * h;
        let g = gref.freqresp_siso(w)?;
        f.g_ref.push(g);
        f.s_g_ref.push(g * Complex::new(0.0, w));
    }
    for k in Kind::ALL {
        let hl = haptic_loop(p, k, arm, Domain::Continuous, 0)?;
        let mut t: [Vec<Complex<f64>>; 3] = Default::default();
        for &h in hz {
            let r = hl.tracking(2.0 * core::f64::consts::PI * h)?;
            t[0].push(r.haptic);
            t[1].push(r.theta_per_m_tb);
            t[2].push(r.omega_per_m_tb);
        }
        f.tracking.push(t);
    }
    Ok(f)
}

/// Fig. 5 in the form of (32): the position inner loop of a stiff torsion
/// bar, `θ_mot/M_mot = −1/(J_sys s² + b_sys s)` with `J_sys = J_s + J_arm +
/// J_mot`, `b_sys = b_s + b_mot`, and `G_Fb,θ = −(K_d,θ s/(1 + T_f s) +
/// K_p,θ)` at the paper's `T_f` = 5 ms:
///
/// `L = (K_p + s (K_p T_f + K_d)) / ((1 + T_f s)(J_sys s² + b_sys s))` (32).
///
/// Returns `[(bandwidth Hz, PM deg); [J_arm = 0, J_arm = p.arm.j_arm]]`
/// (continuous; bandwidth of `L/(1 + L)` by SPEC §5's rule). The judged R5
/// uses the implementation's second-order F on the finite-stiffness plant
/// instead ([`crate::reproduce::metrics`]); this is the paper's own model,
/// reported beside it.
pub fn fig5_eq32(p: &Params, kp: f64, kd: f64) -> Result<[(f64, f64); 2], AnalysisError> {
    use nalgebra::DMatrix;
    p.validate()?;
    let tf = 5e-3;
    let b_sys = p.plant.b_s + p.plant.b_mot;
    let mut out = [(0.0, 0.0); 2];
    for (i, j_arm) in [0.0, p.arm.j_arm].into_iter().enumerate() {
        let j_sys = p.plant.j_s + j_arm + p.plant.j_mot;
        // Controller K_p + K_d s/(1 + T_f s) = (K_p + K_d/T_f) − (K_d/T_f)/(1 + T_f s):
        // ẋ = (u − x)/T_f, y = (K_p + K_d/T_f) u − (K_d/T_f) x.
        let c = crate::lti::Lti::new(
            DMatrix::from_element(1, 1, -1.0 / tf),
            DMatrix::from_element(1, 1, 1.0 / tf),
            DMatrix::from_element(1, 1, -kd / tf),
            DMatrix::from_element(1, 1, kp + kd / tf),
            None,
        )?;
        // Stiff plant (with the two minus signs folded): 1/(J_sys s² + b_sys s).
        let plant = crate::lti::Lti::new(
            DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, -b_sys / j_sys]),
            DMatrix::from_row_slice(2, 1, &[0.0, 1.0 / j_sys]),
            DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
            DMatrix::zeros(1, 1),
            None,
        )?;
        let l = plant.series(&c)?;
        let m = crate::margins::margins(&l)?;
        let bw = crate::bandwidth::bandwidth_of(&l.unity_feedback()?)?;
        let hz = bw.map_or(f64::NAN, |w| w / (2.0 * core::f64::consts::PI));
        out[i] = (hz, m.pm_deg.unwrap_or(f64::NAN));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linspace_is_numpys() {
        assert_eq!(linspace(0.0, 1.0, 3), vec![0.0, 0.5, 1.0]);
        assert_eq!(linspace(2.0, 5.0, 1), vec![2.0]);
        assert!(linspace(0.0, 1.0, 0).is_empty());
    }

    #[test]
    fn logspace_of_the_fig6_grid_is_exact_decades() {
        let (a, b, n) = defaults::HZ;
        let hz = logspace(a, b, n);
        for (i, h) in hz.iter().enumerate() {
            assert_eq!(*h, 10f64.powf(-1.0 + 3.0 * i as f64 / 120.0), "{i}");
        }
    }

    #[test]
    fn fig4b_at_the_preset_arm_is_the_controller_bandwidth() {
        let p = Params::start();
        let [t, q] = fig4b(&p, &[p.arm.j_arm]).unwrap();
        let bt = crate::bandwidth::controller_bandwidth(
            &p,
            crate::bandwidth::Controller::Torque,
            Arm::Rigid,
            Domain::Continuous,
            0,
        )
        .unwrap();
        assert_eq!(t[0], bt.hz.unwrap());
        assert!(q[0] > 0.0);
    }

    /// (32) evaluated from its formula: the crossover by bisection on
    /// `|L(jω)| = 1`, the PM `180° + ∠L`, the bandwidth where
    /// `|L/(1 + L)| = 1/√2` — a second realisation of `fig5_eq32`.
    #[test]
    fn fig5_eq32_matches_the_formula_of_32() {
        use nalgebra::Complex;
        let p = Params::chugh2018();
        let (kp, kd, tf) = (30.0, 2.0, 5e-3);
        let got = fig5_eq32(&p, kp, kd).unwrap();
        for (i, j_arm) in [0.0, p.arm.j_arm].into_iter().enumerate() {
            let j = p.plant.j_s + j_arm + p.plant.j_mot;
            let b = p.plant.b_s + p.plant.b_mot;
            let l = |w: f64| {
                Complex::new(kp, w * (kp * tf + kd))
                    / Complex::new(-(b * tf + j) * w * w, w * (b - j * tf * w * w))
            };
            let bisect = |f: &dyn Fn(f64) -> f64| {
                let (mut lo, mut hi) = (1.0f64, 1e4f64);
                for _ in 0..200 {
                    let mid = (lo * hi).sqrt();
                    if f(mid) > 0.0 {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                lo
            };
            let wc = bisect(&|w| l(w).norm() - 1.0);
            let pm = 180.0 + l(wc).arg().to_degrees();
            let wb = bisect(&|w| {
                let t = l(w) / (Complex::new(1.0, 0.0) + l(w));
                t.norm() - core::f64::consts::FRAC_1_SQRT_2
            });
            assert!((got[i].1 - pm).abs() < 1e-6, "{i}: PM {} vs {pm}", got[i].1);
            let bw = wb / (2.0 * core::f64::consts::PI);
            assert!(
                (got[i].0 / bw - 1.0).abs() < 1e-6,
                "{i}: bandwidth {} vs {bw}",
                got[i].0
            );
        }
    }
}
