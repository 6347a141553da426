//! The full haptic closed loop — plant, higher-level reference and
//! lower-level law of one controller — with the driver's torque as input:
//! tracking functions, the steering admittance and the contact-stability
//! loop `L_d` (24).
//!
//! ## The closed loop
//!
//! The plant of an [`Arm`] setting with inputs `[M_arm, M_mot]` (hands off:
//! the external wheel torque in place of `M_arm`) is closed with the
//! controller of a [`Kind`], which reads `[M_tb, θ_mot]`:
//!
//! | kind | reference signal `r` | `M_mot` |
//! |---|---|---|
//! | open loop | `M_tb,ref = G_ref⁻¹F θ_mot` (9) | `M_tb,ref` |
//! | torque | `M_tb,ref = G_ref⁻¹F θ_mot` | `C_M (M_tb,ref − M_tb)` (13) |
//! | position | `θ_mot,ref = G_ref M_tb` | `C_θ (θ_mot − θ_mot,ref)` (25), (29) |
//!
//! (and the command delay `z⁻ⁿ` in the discrete domain). Input `M_arm`,
//! outputs `[M_tb, θ_mot, ω_mot, θ_s, ω_s, r]` ([`HapticLoop`]).
//!
//! ## Tracking functions: what is computed
//!
//! The paper writes (10), (11), (14), (15), (26), (27) from the motor-side
//! equation (2) alone, with `M_tb` as if it were the input. Here they are
//! the ratios of two closed-loop responses to the driver's torque `M_arm`
//! — what the H1 estimate `S_uy/S_uu` of a driver-excited test measures:
//!
//! * reference haptic function: `M_tb/M_tb,ref` (open loop (10), torque
//!   (14)) or `θ_mot/θ_mot,ref` (position (26));
//! * tracking: `θ_mot/M_tb` ((11), (15), (27)) and `ω_mot/M_tb` (Fig. 6b).
//!
//! Because the controller only reads `θ_mot` and `M_tb` and (2) is the only
//! equation between them on the motor side, in the continuous domain these
//! ratios *equal* the paper's motor-side forms with `G_ref⁻¹` read as the
//! filtered `G_ref⁻¹F` that is actually implemented, for any wheel side and
//! any arm ([`motor_side`] evaluates those forms; the tests check the
//! equality). In the discrete domain the ZOH couples the two sides, so the
//! ratios are computed from the sampled-data loop with `M_arm` sampled and
//! held like the command (exact for a piecewise-constant driver torque, an
//! approximation well below the Nyquist frequency otherwise).
//!
//! ## Contact stability
//!
//! `L_d = (c_arm + k_arm s) · θ_s/M_arm|closed` (24), realised as the
//! closed loop with output `c_arm θ_s + k_arm ω_s` (no differentiator
//! needed). `1 + L_d = 0` is the characteristic equation of the loop with
//! the arm's spring-damper coupled to the wheel (`θ_s,req = 0`). Continuous
//! only: in the sampled-data loop the arm is continuous, so a loop broken
//! at `M_arm` has no z-domain transfer function.

use nalgebra::{Complex, DMatrix};

use super::blocks;
use super::grid;
use super::lti::Lti;
use super::margins::{self, LoopMargins};
use super::{AnalysisError, Arm, Domain};
use sbw_core::control::Kind;
use sbw_core::params::Params;
use sbw_core::plant::out;

/// Output index of the reference signal `r` of a [`HapticLoop`].
pub const REF: usize = 5;

/// The closed haptic loop of one controller (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct HapticLoop {
    /// Input `M_arm`; outputs `[M_tb, θ_mot, ω_mot, θ_s, ω_s, r]`.
    pub system: Lti,
    /// Controller.
    pub kind: Kind,
    /// Arm setting.
    pub arm: Arm,
    /// Stability from the closed-loop eigenvalues.
    pub stable: bool,
}

fn pick(rows: &[[f64; 2]], dt: Option<f64>) -> Lti {
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    Lti::gain_matrix(DMatrix::from_row_slice(rows.len(), 2, &flat), dt)
}

/// The controller of `kind` as one block: inputs `[M_tb, θ_mot]`, outputs
/// `[M_mot, r]` (module docs), the command delayed by `delay_samples`
/// (discrete).
pub fn controller(
    p: &Params,
    kind: Kind,
    domain: Domain,
    delay_samples: u32,
) -> Result<Lti, AnalysisError> {
    let dt = blocks::sample_time(p, domain);
    let one = Lti::gain(1.0, dt);
    let k = match kind {
        Kind::OpenLoop => pick(&[[0.0, 1.0]], dt)
            .series(&blocks::g_ref_inv_f(p, domain)?)?
            .series(&Lti::gain_matrix(DMatrix::from_element(2, 1, 1.0), dt))?,
        Kind::Torque => blocks::torque_feedback(p, domain)?
            .append(&blocks::g_ref_inv_f(p, domain)?)? // [H M_tb, M_tb,ref]
            .series(&pick(&[[-1.0, 1.0], [0.0, 1.0]], dt))? // [e, M_tb,ref]
            .series(&blocks::torque_law(p, domain)?.append(&one)?)?,
        Kind::Position => blocks::g_ref(p, domain)?
            .append(&one)? // [θ_ref, θ_mot]
            .series(&pick(&[[-1.0, 1.0], [1.0, 0.0]], dt))? // [e, θ_ref]
            .series(&blocks::position_law(p, domain)?.append(&one)?)?,
    };
    match domain {
        Domain::Continuous if delay_samples != 0 => Err(AnalysisError::Unsupported {
            what: "a sample delay in the continuous domain",
        }),
        Domain::Continuous => Ok(k),
        Domain::Discrete => k.series(&blocks::delay(delay_samples, p.ts)?.append(&one)?),
    }
}

/// Close the controller of `kind` around the plant of `arm` (module docs).
/// Validates `p`.
pub fn haptic_loop(
    p: &Params,
    kind: Kind,
    arm: Arm,
    domain: Domain,
    delay_samples: u32,
) -> Result<HapticLoop, AnalysisError> {
    p.validate()?;
    let plant = blocks::plant_full(p, arm, domain)?;
    let k = controller(p, kind, domain, delay_samples)?;
    let system = plant.close_with(&k, &[out::M_TB, out::THETA_MOT], 1)?;
    let stable = system.is_stable()?;
    Ok(HapticLoop {
        system,
        kind,
        arm,
        stable,
    })
}

/// The tracking functions at one frequency (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tracking {
    /// Frequency [rad/s].
    pub omega: f64,
    /// Reference haptic function: `M_tb/M_tb,ref` ((10), (14)) or
    /// `θ_mot/θ_mot,ref` ((26)).
    pub haptic: Complex<f64>,
    /// `θ_mot/M_tb` ((11), (15), (27)), Fig. 6(a) [rad/Nm].
    pub theta_per_m_tb: Complex<f64>,
    /// `ω_mot/M_tb`, Fig. 6(b) [rad/(s Nm)].
    pub omega_per_m_tb: Complex<f64>,
}

impl HapticLoop {
    /// The tracking functions at `omega` rad/s.
    pub fn tracking(&self, omega: f64) -> Result<Tracking, AnalysisError> {
        let h = self.system.freqresp(omega)?;
        let (m_tb, th, om, r) = (
            h[(out::M_TB, 0)],
            h[(out::THETA_MOT, 0)],
            h[(out::OMEGA_MOT, 0)],
            h[(REF, 0)],
        );
        let haptic = match self.kind {
            Kind::OpenLoop | Kind::Torque => m_tb / r,
            Kind::Position => th / r,
        };
        Ok(Tracking {
            omega,
            haptic,
            theta_per_m_tb: th / m_tb,
            omega_per_m_tb: om / m_tb,
        })
    }
}

/// The tracking functions of `kind` at `omegas` rad/s (see
/// [`HapticLoop::tracking`]).
pub fn tracking(
    p: &Params,
    kind: Kind,
    arm: Arm,
    domain: Domain,
    delay_samples: u32,
    omegas: &[f64],
) -> Result<Vec<Tracking>, AnalysisError> {
    let hl = haptic_loop(p, kind, arm, domain, delay_samples)?;
    omegas.iter().map(|&w| hl.tracking(w)).collect()
}

/// The paper's motor-side forms at `s = jω` (continuous), with `G_ref⁻¹`
/// read as the implemented `G_ref⁻¹F`, `Z = J_mot s² + b_mot s`:
///
/// | kind | haptic | `θ_mot/M_tb` |
/// |---|---|---|
/// | open loop | (10) `1 + Z/(G_ref⁻¹F)` | (11) `1/(Z + G_ref⁻¹F)` |
/// | torque | (14) `(Z + G_ref⁻¹F G_Fb,M)/(G_ref⁻¹F (1 + G_Fb,M))` | (15) `(1 + G_Fb,M)/(Z + G_ref⁻¹F G_Fb,M)` |
/// | position | (26) `(1 − G_ref G_Fb,θ)/(G_ref (Z − G_Fb,θ))` | (27) `(1 − G_ref G_Fb,θ)/(Z − G_Fb,θ)` |
pub fn motor_side(p: &Params, kind: Kind, omega: f64) -> Result<Tracking, AnalysisError> {
    p.validate()?;
    let c = Domain::Continuous;
    let s = Complex::new(0.0, omega);
    let z = s * s * p.plant.j_mot + s * p.plant.b_mot;
    let one = Complex::new(1.0, 0.0);
    let (haptic, th) = match kind {
        Kind::OpenLoop => {
            let gi = blocks::g_ref_inv_f(p, c)?.freqresp_siso(omega)?;
            (one + z / gi, one / (z + gi))
        }
        Kind::Torque => {
            // With the feedback filter H (beyond the paper; H = 1 gives
            // (14), (15)): Z θ = M_tb − G (G_ref⁻¹F θ − H M_tb).
            let gi = blocks::g_ref_inv_f(p, c)?.freqresp_siso(omega)?;
            let g = blocks::torque_law(p, c)?.freqresp_siso(omega)?;
            let gh = g * blocks::torque_feedback(p, c)?.freqresp_siso(omega)?;
            ((z + gi * g) / (gi * (one + gh)), (one + gh) / (z + gi * g))
        }
        Kind::Position => {
            let gr = blocks::g_ref(p, c)?.freqresp_siso(omega)?;
            let g = -blocks::position_law(p, c)?.freqresp_siso(omega)?;
            let num = one - gr * g;
            (num / (gr * (z - g)), num / (z - g))
        }
    };
    Ok(Tracking {
        omega,
        haptic,
        theta_per_m_tb: th,
        omega_per_m_tb: th * s,
    })
}

/// The name of the contact loop of a controller: `L_d_open_loop`,
/// `L_d_torque`, `L_d_position`.
#[must_use]
pub const fn contact_loop_name(kind: Kind) -> &'static str {
    match kind {
        Kind::OpenLoop => "L_d_open_loop",
        Kind::Torque => "L_d_torque",
        Kind::Position => "L_d_position",
    }
}

/// `L_d` (24) of `kind` (continuous; module docs). `arm` selects `J_arm`
/// (none: `J_arm = 0`); `c_arm`, `k_arm` from `p.arm`.
pub fn contact_loop(p: &Params, kind: Kind, arm: Arm) -> Result<Lti, AnalysisError> {
    let hl = haptic_loop(p, kind, arm, Domain::Continuous, 0)?;
    let mut w = DMatrix::zeros(1, hl.system.n_outputs());
    w[(0, out::THETA_S)] = p.arm.c_arm;
    w[(0, out::OMEGA_S)] = p.arm.k_arm;
    hl.system.series(&Lti::gain_matrix(w, None))
}

/// Margins of `L_d` (24) of `kind` (see [`contact_loop`]).
pub fn contact_margins(p: &Params, kind: Kind, arm: Arm) -> Result<LoopMargins, AnalysisError> {
    let l = contact_loop(p, kind, arm)?;
    let m = margins::margins(&l)?;
    Ok(LoopMargins::new(
        contact_loop_name(kind),
        arm,
        Domain::Continuous,
        0,
        m,
    ))
}

/// Contact stability (24) in the sampled-data loop: the hands-on plant
/// with the arm's spring-damper (4) (`θ_s,req = 0`), ZOH at `T_s`, closed
/// with the discrete controller of `kind` and `delay_samples` of command
/// delay; stable when every eigenvalue lies inside the unit circle. `arm`
/// selects `J_arm` (none: `J_arm = 0`); `c_arm`, `k_arm` from `p.arm`.
///
/// Exact for the sampled loop (the arm is part of the continuous plant the
/// ZOH samples); there is no `L_d` margin here, because a loop broken at the
/// continuous `M_arm` has no z-domain transfer function (module docs).
pub fn contact_stable_sampled(
    p: &Params,
    kind: Kind,
    arm: Arm,
    delay_samples: u32,
) -> Result<bool, AnalysisError> {
    p.validate()?;
    let mut q = *p;
    if arm == Arm::None {
        q.arm.j_arm = 0.0;
    }
    let plant = blocks::discretise(
        blocks::state_space_lti(&sbw_core::plant::impedance(&q)),
        Some(p.ts),
    )?;
    let k = controller(p, kind, Domain::Discrete, delay_samples)?;
    plant
        .close_with(&k, &[out::M_TB, out::THETA_MOT], 1)?
        .is_stable()
}

/// The closed-loop velocity admittance `Y(s) = ω_s/M_arm` and its
/// passivity: positive real ⇔ stable and `Re Y(jω) ≥ 0` for all `ω`
/// (Colgate & Hogan; checked on the grid of [`super::grid`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Admittance {
    /// The closed loop is stable (eigenvalues).
    pub stable: bool,
    /// `min Re Y(jω)` over the grid [rad/(s Nm)].
    pub min_re: f64,
    /// Where that minimum is \[Hz\].
    pub at_hz: f64,
    /// `stable` and `min_re ≥ −10⁻¹² max |Y|`.
    pub passive: bool,
}

/// Passivity of the steering admittance of `kind` (continuous).
pub fn admittance(p: &Params, kind: Kind, arm: Arm) -> Result<Admittance, AnalysisError> {
    let hl = haptic_loop(p, kind, arm, Domain::Continuous, 0)?;
    let y = hl.system.select(&[out::OMEGA_S], &[0])?.balanced();
    let s = grid::sample(&y, &y.poles()?)?;
    let (mut min_re, mut at, mut max_abs) = (f64::INFINITY, 0.0, 0.0f64);
    for (w, g) in s.omega.iter().zip(&s.value) {
        max_abs = max_abs.max(g.norm());
        if g.re < min_re {
            min_re = g.re;
            at = *w;
        }
    }
    Ok(Admittance {
        stable: hl.stable,
        min_re,
        at_hz: at / (2.0 * core::f64::consts::PI),
        passive: hl.stable && min_re >= -1e-12 * max_abs,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::loops::{self, Loop, LoopSpec};

    #[test]
    fn full_plant_ratios_equal_the_motor_side_forms() {
        let p = Params::start();
        for kind in Kind::ALL {
            for arm in Arm::ALL {
                let hl = haptic_loop(&p, kind, arm, Domain::Continuous, 0).unwrap();
                for &w in &[0.6, 6.0, 25.0, 120.0, 700.0] {
                    let a = hl.tracking(w).unwrap();
                    let b = motor_side(&p, kind, w).unwrap();
                    let e = |x: Complex<f64>, y: Complex<f64>| (x - y).norm() / y.norm();
                    assert!(e(a.haptic, b.haptic) < 1e-9, "{kind} {arm} {w}");
                    assert!(
                        e(a.theta_per_m_tb, b.theta_per_m_tb) < 1e-9,
                        "{kind} {arm} {w}"
                    );
                    assert!(
                        e(a.omega_per_m_tb, b.omega_per_m_tb) < 1e-9,
                        "{kind} {arm} {w}"
                    );
                }
            }
        }
    }

    #[test]
    fn closed_loop_stability_is_that_of_the_outer_loop() {
        // The haptic loop with M_arm as input has the same modes as
        // L_O / L_o,M / L_o,θ closed: same stability, and the same spectrum.
        let p = Params::start();
        for (kind, name) in [
            (Kind::OpenLoop, Loop::O),
            (Kind::Torque, Loop::OM),
            (Kind::Position, Loop::OTheta),
        ] {
            for arm in Arm::ALL {
                for (dom, d) in [
                    (Domain::Continuous, 0),
                    (Domain::Discrete, 0),
                    (Domain::Discrete, 1),
                ] {
                    let hl = haptic_loop(&p, kind, arm, dom, d).unwrap();
                    let t = loops::closed_loop(&p, &LoopSpec::new(name, arm, dom, d)).unwrap();
                    assert_eq!(hl.stable, t.is_stable().unwrap(), "{kind} {arm} {dom} {d}");
                    let mut a: Vec<f64> = hl
                        .system
                        .poles()
                        .unwrap()
                        .iter()
                        .map(|l| l.norm())
                        .collect();
                    let mut b: Vec<f64> = t.poles().unwrap().iter().map(|l| l.norm()).collect();
                    a.sort_by(f64::total_cmp);
                    b.sort_by(f64::total_cmp);
                    assert_eq!(a.len(), b.len());
                    for (x, y) in a.iter().zip(&b) {
                        assert!(
                            (x - y).abs() <= 1e-6 * y.max(1.0),
                            "{kind} {arm} {dom}: {x} {y}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn contact_loop_closes_to_the_impedance_plant() {
        // 1 + L_d = 0 ⇔ the arm's spring-damper on the wheel: compare with
        // the `Impedance` plant closed by the same controller.
        let p = Params::start();
        let imp = sbw_core::plant::impedance(&p);
        let plant = Lti {
            a: DMatrix::from_column_slice(4, 4, imp.a.as_slice()),
            b: DMatrix::from_column_slice(4, 3, imp.b.as_slice()),
            c: DMatrix::from_column_slice(6, 4, imp.c.as_slice()),
            d: DMatrix::from_column_slice(6, 3, imp.d.as_slice()),
            dt: None,
        };
        for kind in Kind::ALL {
            let k = controller(&p, kind, Domain::Continuous, 0).unwrap();
            let cl = plant
                .close_with(&k, &[out::M_TB, out::THETA_MOT], 1)
                .unwrap();
            let ld = contact_loop(&p, kind, Arm::Rigid)
                .unwrap()
                .unity_feedback()
                .unwrap();
            let mut a: Vec<f64> = cl.poles().unwrap().iter().map(|l| l.norm()).collect();
            let mut b: Vec<f64> = ld.poles().unwrap().iter().map(|l| l.norm()).collect();
            a.sort_by(f64::total_cmp);
            b.sort_by(f64::total_cmp);
            for (x, y) in a.iter().zip(&b) {
                assert!((x - y).abs() <= 1e-6 * y.max(1.0), "{kind}: {x} {y}");
            }
        }
    }
}
