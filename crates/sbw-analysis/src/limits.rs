//! The paper's initial- and final-value results, each as the formula and as
//! the same limit taken on the full model (continuous).
//!
//! | eq | result | formula | on the full model |
//! |---|---|---|---|
//! | (18) | static torque per motor angle of torque control | `ΔM_tb/Δθ = c_ref` (with `K_i,M > 0`) | `M_tb(0)/θ_mot(0)` of the closed torque loop driven by `M_arm`; `c_ref K_p,M/(1 + K_p,M)` without integrator |
//! | (19) | high-frequency reference haptic function of torque control | `(J_mot/J_ref + K_p,M)/(1 + K_p,M)` | (14) with the unfiltered reference (7) evaluated at `ω = 10⁷` rad/s (the implemented `G_ref⁻¹F` rolls off, so (19) describes the band below ω_f) |
//! | (33) | integrated position error after a step load torque | `∫Δθ_mot dt → −ΔM_dist/K_i,θ` | `H'(0) = −C A⁻² B` of the position inner loop (`θ_mot,ref = 0`) from a torque added to `M_mot` to `θ_mot` |
//! | (34) | initial response of the position loop to a reference step | `Δθ_mot/Δθ_mot,ref = 1/(1 + J_sys/K_d2,θ)` | with the finite bar the motor alone moves first: the filterless law on the full plant gives `1/(1 + J_mot/K_d2,θ)` at `ω → ∞` (reported), and (34) holds only between the pinion-side modes and the torsion-bar mode; the implemented law filters `K_d2 s²` by F, so its initial value is 0 |

use nalgebra::Complex;

use super::blocks;
use super::closedloop::haptic_loop;
use super::loops::{self, Loop, LoopSpec};
use super::{AnalysisError, Arm, Domain};
use sbw_core::control::Kind;
use sbw_core::params::Params;
use sbw_core::plant::out;

/// One limit result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limit {
    /// The paper's equation number: 18, 19, 33 or 34.
    pub equation: u8,
    /// What the number is.
    pub quantity: &'static str,
    /// The paper's formula (`None` where it is infinite or undefined, e.g.
    /// (33) with `K_i,θ = 0`).
    pub analytic: Option<f64>,
    /// The same limit on the full model (module docs).
    pub model: Option<f64>,
}

/// (18) for one arm setting.
pub fn limit_18(p: &Params, arm: Arm) -> Result<Limit, AnalysisError> {
    let hl = haptic_loop(p, Kind::Torque, arm, Domain::Continuous, 0)?;
    let model = if hl.stable {
        let g = hl.system.dc_gain()?;
        Some((g[(out::M_TB, 0)] / g[(out::THETA_MOT, 0)]).re)
    } else {
        None
    };
    Ok(Limit {
        equation: 18,
        quantity: "static M_tb / theta_mot of torque control [Nm/rad]",
        analytic: Some(p.reference.c_ref()),
        model,
    })
}

/// (19).
pub fn limit_19(p: &Params) -> Result<Limit, AnalysisError> {
    p.validate()?;
    let kp = p.gains.torque.kp;
    let jr = p.reference.j_ref();
    let w = 1e7;
    let s = Complex::new(0.0, w);
    let r = &p.reference;
    let g_inv = r.den.iter().fold(Complex::new(0.0, 0.0), |a, &c| a * s + c)
        / r.num.iter().fold(Complex::new(0.0, 0.0), |a, &c| a * s + c);
    let z = s * s * p.plant.j_mot + s * p.plant.b_mot;
    let g = blocks::torque_law(p, Domain::Continuous)?.freqresp_siso(w)?;
    let gh = g * blocks::torque_feedback(p, Domain::Continuous)?.freqresp_siso(w)?;
    let one = Complex::new(1.0, 0.0);
    let h = (z + g_inv * g) / (g_inv * (one + gh));
    Ok(Limit {
        equation: 19,
        quantity: "high-frequency M_tb / M_tb,ref of torque control (unfiltered reference)",
        // (19) is derived for the paper's law (H = 1); a feedback filter
        // changes the high-frequency limit, so only the model is given.
        analytic: p
            .gains
            .torque
            .filter
            .is_none()
            .then(|| (p.plant.j_mot / jr + kp) / (1.0 + kp)),
        model: Some(h.norm()),
    })
}

/// (33) for one arm setting.
pub fn limit_33(p: &Params, arm: Arm) -> Result<Limit, AnalysisError> {
    p.validate()?;
    let ki = p.gains.position.ki;
    // Position inner loop with a torque d added to M_mot: the plant input is
    // M_mot + d; closing C_θ around P_θ from d to θ_mot.
    let plant = blocks::plant_theta(p, arm, Domain::Continuous)?;
    let law = blocks::position_law(p, Domain::Continuous)?;
    let spec = LoopSpec::new(Loop::InTheta, arm, Domain::Continuous, 0);
    let stable = loops::closed_loop(p, &spec)?.is_stable()?;
    // Two inputs [d, u], u = C_θ θ_mot drives the same plant input.
    let both =
        crate::Lti::gain_matrix(nalgebra::DMatrix::from_element(1, 2, 1.0), None).series(&plant)?;
    let cl = both.close_with(&law, &[0], 1)?;
    let model = if stable && ki > 0.0 {
        // H'(0) = −C A⁻² B (+ 0): d/ds C (sI − A)⁻¹ B at s = 0.
        let inv = cl.a.clone().try_inverse().ok_or(AnalysisError::AtPole)?;
        Some(-(&cl.c * &inv * &inv * &cl.b)[(0, 0)])
    } else {
        None
    };
    Ok(Limit {
        equation: 33,
        quantity: "integral of theta_mot per unit step load torque [rad s/Nm]",
        analytic: (ki > 0.0).then(|| -1.0 / ki),
        model,
    })
}

/// (34) for one arm setting.
pub fn limit_34(p: &Params, arm: Arm) -> Result<Limit, AnalysisError> {
    p.validate()?;
    let g = p.gains.position;
    let j_sys = p.j_w(arm == Arm::Rigid) + p.plant.j_mot;
    let w = 1e7;
    let s = Complex::new(0.0, w);
    let pth = blocks::plant_theta(p, arm, Domain::Continuous)?.freqresp_siso(w)?;
    // Filterless G_Fb,θ = −(K_d2 s² + K_d s + K_p + K_i/s).
    let gfb = -(s * s * g.kd2 + s * g.kd + g.kp + Complex::new(g.ki, 0.0) / s);
    let l = gfb * pth;
    let t = l / (l + 1.0);
    Ok(Limit {
        equation: 34,
        quantity: "initial theta_mot / theta_mot,ref of position control (filterless law)",
        analytic: (g.kd2 > 0.0).then(|| 1.0 / (1.0 + j_sys / g.kd2)),
        model: (g.kd2 > 0.0).then(|| t.norm()),
    })
}

/// All four for one arm setting.
pub fn all_limits(p: &Params, arm: Arm) -> Result<Vec<Limit>, AnalysisError> {
    Ok(vec![
        limit_18(p, arm)?,
        limit_19(p)?,
        limit_33(p, arm)?,
        limit_34(p, arm)?,
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_on_the_full_model() {
        let mut p = Params::start();
        p.gains.position.ki = 20.0;
        p.gains.position.kd2 = 0.02;
        for arm in Arm::ALL {
            let l18 = limit_18(&p, arm).unwrap();
            assert!((l18.model.unwrap() - l18.analytic.unwrap()).abs() < 1e-9 * 12.0);
            let l19 = limit_19(&p).unwrap();
            assert!((l19.model.unwrap() - l19.analytic.unwrap()).abs() < 1e-5);
            let l33 = limit_33(&p, arm).unwrap();
            let (a, m) = (l33.analytic.unwrap(), l33.model.unwrap());
            assert!((m - a).abs() < 1e-9 * a.abs(), "{m} vs {a}");
            let l34 = limit_34(&p, arm).unwrap();
            let g = p.gains.position.kd2;
            let motor_only = 1.0 / (1.0 + p.plant.j_mot / g);
            assert!((l34.model.unwrap() - motor_only).abs() < 1e-4, "{l34:?}");
        }
        // Without integrator the static stiffness of torque control drops.
        p.gains.torque.ki = 0.0;
        let l18 = limit_18(&p, Arm::Rigid).unwrap();
        let kp = p.gains.torque.kp;
        let want = p.reference.c_ref() * kp / (1.0 + kp);
        assert!((l18.model.unwrap() - want).abs() < 1e-9 * want);
    }
}
