//! Fig. 4(a) and (16): the torque law `G_Fb,M` (13) against the paper's
//! lower and upper bounds (rigid arm, continuous):
//!
//! ```text
//! G_Fb,M|lower = −G_ref⁻¹ / (J_sys s² + b_sys s)                        (16)
//! G_Fb,M|upper = G_des / ((1 − G_des) · M_tb/M_mot|plant),  G_des = 1/(1 + T_f s)
//! ```
//!
//! with `J_sys = J_arm + J_s + J_mot`, `b_sys = b_s + b_mot` (a stiff
//! torsion bar: the lower bound replicates the open loop) and the desired
//! bandwidth `1/T_f` at the paper's `T_f` = 5 ms. The paper reads from the
//! figure that an integrator `K_i,M/s` lies between the two; the check is
//! that `|lower| ≤ |G_Fb,M| ≤ |upper|` over the driver's excitation range
//! [`FIG4A_HZ`] (the law as implemented, with `H` where the parameter set
//! has one: `G_Fb,M H`).

use nalgebra::Complex;
use sbw_core::params::Params;
use sbw_core::reference::Reference;

use crate::blocks;
use crate::{AnalysisError, Arm, Domain};

/// The band of the check: 0.2–5 Hz, log-spaced, `n` points \[Hz\].
pub const FIG4A_HZ: (f64, f64, usize) = (0.2, 5.0, 25);

/// One frequency of Fig. 4(a): magnitudes of the lower bound, the law and
/// the upper bound.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fig4aPoint {
    /// Frequency \[Hz\].
    pub hz: f64,
    /// `|G_Fb,M|lower|` (16).
    pub lower: f64,
    /// `|G_Fb,M H|` of the parameter set.
    pub law: f64,
    /// `|G_Fb,M|upper|`.
    pub upper: f64,
}

/// Fig. 4(a) on `n` log-spaced frequencies in `[lo, hi]` Hz.
pub fn fig4a(p: &Params, (lo, hi, n): (f64, f64, usize)) -> Result<Vec<Fig4aPoint>, AnalysisError> {
    p.validate()?;
    let r = Reference::new(&p.reference)?;
    let c = Domain::Continuous;
    let law = blocks::torque_law(p, c)?.series(&blocks::torque_feedback(p, c)?)?;
    let p_tb = blocks::plant_tb(p, Arm::Rigid, c)?;
    let j_sys = p.arm.j_arm + p.plant.j_s + p.plant.j_mot;
    let b_sys = p.plant.b_s + p.plant.b_mot;
    let tf = 5e-3;
    let one = Complex::new(1.0, 0.0);
    (0..n)
        .map(|i| {
            let hz = lo * (hi / lo).powf(i as f64 / (n - 1).max(1) as f64);
            let w = 2.0 * core::f64::consts::PI * hz;
            let s = Complex::new(0.0, w);
            let lower = -(one / r.g_ref(s)) / (s * s * j_sys + s * b_sys);
            let g_des = one / (one + s * tf);
            let upper = g_des / ((one - g_des) * p_tb.freqresp_siso(w)?);
            Ok(Fig4aPoint {
                hz,
                lower: lower.norm(),
                law: law.freqresp_siso(w)?.norm(),
                upper: upper.norm(),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bounds from their formulas with the reference polynomials
    /// evaluated directly, and the check can fail both ways.
    #[test]
    fn bounds_from_their_formulas_and_the_check_can_fail() {
        let p = Params::chugh2018();
        let pts = fig4a(&p, (0.5, 4.0, 3)).unwrap();
        let (num, den) = (p.reference.num, p.reference.den);
        let j_sys = p.arm.j_arm + p.plant.j_s + p.plant.j_mot;
        let b_sys = p.plant.b_s + p.plant.b_mot;
        for q in &pts {
            let s = Complex::new(0.0, 2.0 * core::f64::consts::PI * q.hz);
            let poly = |c: &[f64]| c.iter().fold(Complex::new(0.0, 0.0), |a, &k| a * s + k);
            let lower = (poly(&den) / poly(&num) / (s * s * j_sys + s * b_sys)).norm();
            assert!(
                (q.lower / lower - 1.0).abs() < 1e-12,
                "{}: {} {lower}",
                q.hz,
                q.lower
            );
            // K_p + K_i/s directly.
            let g = p.gains.torque;
            let law = (Complex::new(g.kp, 0.0) + g.ki / s).norm();
            assert!((q.law / law - 1.0).abs() < 1e-12);
            assert!(q.lower <= q.law && q.law <= q.upper);
        }
        // A tenth of the integral gain falls below (16) at low frequency,
        // ten times it rises above the upper bound.
        for (scale, below) in [(0.1, true), (10.0, false)] {
            let mut q = p;
            q.gains.torque.ki *= scale;
            q.gains.torque.kp *= scale;
            let pts = fig4a(&q, FIG4A_HZ).unwrap();
            if below {
                assert!(pts.iter().any(|x| x.law < x.lower), "{scale}");
            } else {
                assert!(pts.iter().any(|x| x.law > x.upper), "{scale}");
            }
        }
    }
}
