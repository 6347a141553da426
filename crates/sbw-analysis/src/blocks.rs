//! The parts every loop is assembled from, continuous and discrete: the
//! plant channels from the motor torque, the reference factors, the filter F
//! and the two feedback laws.
//!
//! ## Plant
//!
//! From the continuous state space of [`sbw_core::plant`] (SPEC §2), with the
//! arm as an exogenous torque (`M_arm = 0` in the loops):
//! [`Arm::None`] is the hands-off plant (`J_w = J_s`), [`Arm::Rigid`] the
//! hands-on plant with `J_arm` rigidly on the wheel (`J_w = J_s + J_arm`).
//! Discrete: exact ZOH at `T_s` ([`sbw_core::discretize::zoh`]): the drive holds
//! `M_mot` for one period, the sensors sample `M_tb`, `θ_mot` at `k T_s`.
//!
//! `P_tb = M_tb/M_mot` alone ([`plant_tb`]) is realised on the three states
//! `[θ_s − θ_mot, ω_s, ω_mot]`: the absolute angle does not act on the
//! torsion bar, so in the 4-state model it is an unobservable mode at
//! `s = 0` (`z = 1`) of `P_tb` — a pole–zero cancellation of the transfer
//! function, not a root of `1 + L_in,M`. Leaving it out is what the paper's
//! characteristic equation `1 + L_in,M = 0` means; the absolute angle is
//! held only by the outer (reference) loop.
//!
//! ## Controller parts and how the firmware realises them
//!
//! | part | continuous | discrete (as [`sbw_core::control`] steps it) |
//! |---|---|---|
//! | `G_ref` (7) | two sections `[z/q_yaw]·[ω_pin²/q_pin]/c_ref` | [`Reference::g_ref_sos`]: bilinear, `K = 2/T_s` |
//! | `G_ref⁻¹F` (8) | `c_ref [q_yaw/z]·[q_pin ω_f²/(ω_pin² (s² + 2D_fω_f s + ω_f²))]` | [`Reference::g_ref_inv_f_sos`]: reference factors `K = 2/T_s`, F's denominator pre-warped at ω_f |
//! | `K_p + K_i/s` | one integrator state | forward Euler `K_i T_s z⁻¹/(1 − z⁻¹)` ([`DISCRETE_INTEGRATOR`], as [`Integrator`](sbw_core::control::Integrator) steps it) |
//! | `F(s)(K_d s + K_d2 s²)` | one biquad | `K_d [F·s]_d + K_d2 [F·s²]_d`, numerators `K = 2/T_s`, denominator pre-warped at ω_f ([`BiquadCoeffs::lowpass_derivative`]) |
//!
//! The discrete blocks are state-space realisations (controllable canonical
//! form) of exactly the z-domain coefficients the controllers step; the
//! firmware's state-variable realisation has the same transfer function,
//! hence the same frequency response and closed-loop eigenvalues. A term
//! whose gain is zero contributes no state (an integrator with `K_i = 0`
//! would otherwise be an uncontrollable mode at `s = 0` and make every loop
//! read as marginally unstable).

use nalgebra::DMatrix;

use super::lti::Lti;
use super::{AnalysisError, Arm, Domain};
use sbw_core::filter::design::lowpass_den;
use sbw_core::filter::sos::SosDesign;
use sbw_core::filter::BiquadCoeffs;
use sbw_core::params::Params;
use sbw_core::plant::{self, out};
use sbw_core::reference::Reference;
use sbw_core::statespace::StateSpace;

/// The sample time of a domain: `None` continuous, `Some(T_s)` discrete.
#[must_use]
pub fn sample_time(p: &Params, domain: Domain) -> Option<f64> {
    match domain {
        Domain::Continuous => None,
        Domain::Discrete => Some(p.ts),
    }
}

/// A continuous [`StateSpace`] of `sbw_core` as an [`Lti`].
pub fn state_space_lti<const N: usize, const M: usize, const P: usize>(
    ss: &StateSpace<N, M, P>,
) -> Lti {
    to_lti(ss)
}

fn to_lti<const N: usize, const M: usize, const P: usize>(ss: &StateSpace<N, M, P>) -> Lti {
    Lti {
        a: DMatrix::from_column_slice(N, N, ss.a.as_slice()),
        b: DMatrix::from_column_slice(N, M, ss.b.as_slice()),
        c: DMatrix::from_column_slice(P, N, ss.c.as_slice()),
        d: DMatrix::from_column_slice(P, M, ss.d.as_slice()),
        dt: None,
    }
}

/// The coordinate change `z = T x`, `x = [θ_s, ω_s, θ_mot, ω_mot]` →
/// `z = [θ_s − θ_mot, ω_s, ω_mot, θ_mot]` (module docs).
fn relative_coordinates() -> DMatrix<f64> {
    #[rustfmt::skip]
    let t = DMatrix::from_row_slice(4, 4, &[
        1.0, 0.0, -1.0, 0.0,
        0.0, 1.0, 0.0, 0.0,
        0.0, 0.0, 0.0, 1.0,
        0.0, 0.0, 1.0, 0.0,
    ]);
    t
}

/// The full plant of an arm setting, inputs `[M_arm (or M_ext), M_mot]`,
/// outputs `[M_tb, θ_mot, ω_mot, θ_s, ω_s]` ([`sbw_core::plant::out`]),
/// continuous or ZOH at `T_s`.
///
/// Realised on the relative coordinates `z = [θ_s − θ_mot, ω_s, ω_mot,
/// θ_mot]` (an exact similarity of [`sbw_core::plant`]'s model, entries
/// permuted and differenced, no rounding): the torsion-bar torque is then
/// read from the deflection directly instead of as the difference of two
/// absolute angles that both grow like `1/ω` at low frequency (which costs
/// ~1e-10 relative at 0.3 rad/s), and the plant's pole at the origin is the
/// last state alone.
pub fn plant_full(p: &Params, arm: Arm, domain: Domain) -> Result<Lti, AnalysisError> {
    let ss = match arm {
        Arm::None => plant::hands_off(p),
        Arm::Rigid => plant::rigid(p),
    };
    let x = to_lti(&ss);
    let t = relative_coordinates();
    // T is a signed permutation plus one difference: T⁻¹ is exact.
    #[rustfmt::skip]
    let t_inv = DMatrix::from_row_slice(4, 4, &[
        1.0, 0.0, 0.0, 1.0,
        0.0, 1.0, 0.0, 0.0,
        0.0, 0.0, 0.0, 1.0,
        0.0, 0.0, 1.0, 0.0,
    ]);
    debug_assert_eq!(&t * &t_inv, DMatrix::<f64>::identity(4, 4));
    let z = Lti::new(&t * &x.a * &t_inv, &t * &x.b, &x.c * &t_inv, x.d, None)?;
    discretise(z, sample_time(p, domain))
}

/// ZOH discretisation of a continuous model (identity for `None`).
pub fn discretise(l: Lti, dt: Option<f64>) -> Result<Lti, AnalysisError> {
    match dt {
        None => Ok(l),
        Some(t) => {
            let (a, b) = sbw_core::discretize::zoh(&l.a, &l.b, t)?;
            Lti::new(a, b, l.c, l.d, Some(t))
        }
    }
}

/// The plant from `M_mot` to `[M_tb, θ_mot]` (`P_tb`, `P_θ`), four states.
pub fn plant_tb_theta(p: &Params, arm: Arm, domain: Domain) -> Result<Lti, AnalysisError> {
    plant_full(p, arm, domain)?.select(&[out::M_TB, out::THETA_MOT], &[1])
}

/// `P_θ = θ_mot/M_mot`, four states.
pub fn plant_theta(p: &Params, arm: Arm, domain: Domain) -> Result<Lti, AnalysisError> {
    plant_full(p, arm, domain)?.select(&[out::THETA_MOT], &[1])
}

/// `P_tb = M_tb/M_mot` on the three states `[θ_s − θ_mot, ω_s, ω_mot]`
/// (module docs): the absolute angle `θ_mot`, the last state of
/// [`plant_full`], feeds neither the other states nor `M_tb`, so it is
/// dropped. Continuous or ZOH (the ZOH of the subsystem is the subsystem of
/// the ZOH: the dropped state does not feed back).
pub fn plant_tb(p: &Params, arm: Arm, domain: Domain) -> Result<Lti, AnalysisError> {
    let full = plant_full(p, arm, Domain::Continuous)?;
    // SPEC §2: only the deflection loads the torsion bar.
    debug_assert!((0..3).all(|i| full.a[(i, 3)] == 0.0) && full.c[(out::M_TB, 3)] == 0.0);
    let a = full.a.view((0, 0), (3, 3)).into_owned();
    let b = DMatrix::from_fn(3, 1, |i, _| full.b[(i, 1)]);
    let c = DMatrix::from_fn(1, 3, |_, j| full.c[(out::M_TB, j)]);
    let d = DMatrix::from_element(1, 1, full.d[(out::M_TB, 1)]);
    discretise(Lti::new(a, b, c, d, None)?, sample_time(p, domain))
}

fn sos_lti<const K: usize>(s: &SosDesign<K>, dt: f64) -> Result<Lti, AnalysisError> {
    let mut acc = Lti::gain(s.gain, Some(dt));
    for sec in &s.sections {
        acc = acc.series(&Lti::biquad(sec.b, sec.a, dt)?)?;
    }
    Ok(acc)
}

fn reference(p: &Params) -> Result<Reference, AnalysisError> {
    Ok(Reference::new(&p.reference)?)
}

/// `G_ref` (7): torsion-bar torque → reference motor angle.
pub fn g_ref(p: &Params, domain: Domain) -> Result<Lti, AnalysisError> {
    let r = reference(p)?;
    match domain {
        Domain::Continuous => {
            let (z, y, pin) = (r.zero, r.yaw, r.pinion);
            // (1/c_ref) · [z/q_yaw]_1 · [ω_pin²/q_pin]_1, as reference.rs
            let s1 = Lti::quadratic(z.coeffs(), y.coeffs(), None)?.scaled(y.c0 / z.c0);
            let s2 = Lti::quadratic([0.0, 0.0, pin.c0], pin.coeffs(), None)?;
            let k = r.gain * z.c0 / (y.c0 * pin.c0);
            Ok(s1.series(&s2)?.scaled(k))
        }
        Domain::Discrete => sos_lti(&r.g_ref_sos(p.ts)?, p.ts),
    }
}

/// `G_ref⁻¹F` (8): motor angle → reference torsion-bar torque.
pub fn g_ref_inv_f(p: &Params, domain: Domain) -> Result<Lti, AnalysisError> {
    let r = reference(p)?;
    match domain {
        Domain::Continuous => {
            let (z, y, pin) = (r.zero, r.yaw, r.pinion);
            let wf2 = r.omega_f * r.omega_f;
            let s1 = Lti::quadratic(y.coeffs(), z.coeffs(), None)?.scaled(z.c0 / y.c0);
            let s2 = Lti::quadratic(pin.coeffs(), lowpass_den(r.omega_f, r.d_f), None)?
                .scaled(wf2 / pin.c0);
            let k = y.c0 * pin.c0 / (r.gain * z.c0);
            Ok(s1.series(&s2)?.scaled(k))
        }
        Domain::Discrete => sos_lti(&r.g_ref_inv_f_sos(p.ts)?, p.ts),
    }
}

/// The filter `F(s) = ω_f²/(s² + 2D_f ω_f s + ω_f²)` of (8); discrete:
/// bilinear pre-warped at ω_f ([`BiquadCoeffs::lowpass`]).
pub fn filter_f(p: &Params, domain: Domain) -> Result<Lti, AnalysisError> {
    let (wf, df) = (p.reference.omega_f, p.reference.d_f);
    match domain {
        Domain::Continuous => Lti::quadratic([0.0, 0.0, wf * wf], lowpass_den(wf, df), None),
        Domain::Discrete => {
            let c = BiquadCoeffs::lowpass(wf, df, p.ts)?;
            Lti::biquad(c.b, c.a, p.ts)
        }
    }
}

/// How a discrete integral term `K_i/s` is realised.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum IntegratorRule {
    /// `K_i T z⁻¹/(1 − z⁻¹)`: `u[k] = … + i[k]`, `i[k+1] = i[k] + K_i T e[k]`
    /// — the firmware's [`Integrator`](sbw_core::control::Integrator).
    ForwardEuler,
    /// `K_i T/(1 − z⁻¹)`: the current error enters at once.
    BackwardEuler,
    /// `(K_i T/2)(1 + z⁻¹)/(1 − z⁻¹)`: the bilinear transform.
    Tustin,
}

/// The rule the discrete loops use: forward Euler, as
/// [`sbw_core::control::Integrator`] steps it (the integral acts one period
/// after the error that fed it, which keeps the anti-windup decision
/// causal).
pub const DISCRETE_INTEGRATOR: IntegratorRule = IntegratorRule::ForwardEuler;

/// The integral term `K_i/s` (continuous: one state) or its discrete
/// realisation by [`DISCRETE_INTEGRATOR`]. `None` when `K_i = 0` (no state).
pub fn integrator(ki: f64, dt: Option<f64>) -> Result<Option<Lti>, AnalysisError> {
    integrator_with(ki, dt, DISCRETE_INTEGRATOR)
}

/// [`integrator`] with an explicit discrete rule.
pub fn integrator_with(
    ki: f64,
    dt: Option<f64>,
    rule: IntegratorRule,
) -> Result<Option<Lti>, AnalysisError> {
    if ki == 0.0 {
        return Ok(None);
    }
    // x[k+1] = x[k] + K_i T e[k], y = x + d e (continuous: ẋ = K_i e, y = x).
    let (a, b, d) = match dt {
        None => (0.0, ki, 0.0),
        Some(t) => match rule {
            IntegratorRule::ForwardEuler => (1.0, ki * t, 0.0),
            IntegratorRule::BackwardEuler => (1.0, ki * t, ki * t),
            IntegratorRule::Tustin => (1.0, ki * t, 0.5 * ki * t),
        },
    };
    Lti::new(
        DMatrix::from_element(1, 1, a),
        DMatrix::from_element(1, 1, b),
        DMatrix::from_element(1, 1, 1.0),
        DMatrix::from_element(1, 1, d),
        dt,
    )
    .map(Some)
}

/// `z^{-n}` (`n` samples of transport delay); the identity for `n = 0`.
pub fn delay(n: u32, dt: f64) -> Result<Lti, AnalysisError> {
    let n = n as usize;
    if n == 0 {
        return Ok(Lti::gain(1.0, Some(dt)));
    }
    // Shift register: x₀ ← u, x_i ← x_{i−1}, y = x_{n−1}.
    let a = DMatrix::from_fn(n, n, |i, j| if i == j + 1 { 1.0 } else { 0.0 });
    let mut b = DMatrix::zeros(n, 1);
    b[(0, 0)] = 1.0;
    let mut c = DMatrix::zeros(1, n);
    c[(0, n - 1)] = 1.0;
    Lti::new(a, b, c, DMatrix::zeros(1, 1), Some(dt))
}

/// The torque law `G_Fb,M = K_p,M + K_i,M/s` (13): `M_mot` per unit error
/// `M_tb,ref − M_tb`.
pub fn torque_law(p: &Params, domain: Domain) -> Result<Lti, AnalysisError> {
    let g = p.gains.torque;
    let dt = sample_time(p, domain);
    let kp = Lti::gain(g.kp, dt);
    match integrator(g.ki, dt)? {
        Some(i) => kp.add(&i),
        None => Ok(kp),
    }
}

/// The optional filter `H` on the measured `M_tb` of torque control
/// ([`sbw_core::params::FeedbackFilter`], beyond the paper): continuous
/// `H(s)`, discrete the coefficients the firmware steps
/// ([`sbw_core::control::feedback::design`]); the unit gain (no state)
/// without a filter, the paper's (13).
pub fn torque_feedback(p: &Params, domain: Domain) -> Result<Lti, AnalysisError> {
    let dt = sample_time(p, domain);
    match (&p.gains.torque.filter, domain) {
        (None, _) => Ok(Lti::gain(1.0, dt)),
        (Some(h), Domain::Continuous) => {
            let (num, den) = h.polynomials();
            Lti::quadratic(num, den, None)
        }
        (Some(h), Domain::Discrete) => {
            let c = sbw_core::control::feedback::design(h, p.ts)?;
            Lti::biquad(c.b, c.a, p.ts)
        }
    }
}

/// The position law with its leading minus folded in,
/// `C_θ = −G_Fb,θ = K_p,θ + K_i,θ/s + F(s)(K_d,θ s + K_d2,θ s²)` (29):
/// `M_mot` per unit error `θ_mot − θ_mot,ref`.
pub fn position_law(p: &Params, domain: Domain) -> Result<Lti, AnalysisError> {
    let g = p.gains.position;
    let dt = sample_time(p, domain);
    let mut law = Lti::gain(g.kp, dt);
    if let Some(i) = integrator(g.ki, dt)? {
        law = law.add(&i)?;
    }
    if g.kd != 0.0 || g.kd2 != 0.0 {
        let (wf, df) = (p.reference.omega_f, p.reference.d_f);
        let wf2 = wf * wf;
        let d = match domain {
            // ω_f² (K_d2 s² + K_d s) / (s² + 2 D_f ω_f s + ω_f²)
            Domain::Continuous => {
                Lti::quadratic([g.kd2 * wf2, g.kd * wf2, 0.0], lowpass_den(wf, df), None)?
            }
            Domain::Discrete => {
                let c = derivative_coeffs(p)?;
                Lti::biquad(c.b, c.a, p.ts)?
            }
        };
        law = law.add(&d)?;
    }
    Ok(law)
}

/// The discrete `K_d [F·s]_d + K_d2 [F·s²]_d` section, built exactly as
/// `control::position::derivative_design` builds it (both sections share
/// the pre-warped denominator, so their numerators add).
pub fn derivative_coeffs(p: &Params) -> Result<BiquadCoeffs, AnalysisError> {
    let (wf, df) = (p.reference.omega_f, p.reference.d_f);
    let g = p.gains.position;
    let d1 = BiquadCoeffs::lowpass_derivative(wf, df, p.ts)?;
    let d2 = BiquadCoeffs::lowpass_second_derivative(wf, df, p.ts)?;
    Ok(BiquadCoeffs {
        b: [
            g.kd * d1.b[0] + g.kd2 * d2.b[0],
            g.kd * d1.b[1] + g.kd2 * d2.b[1],
            g.kd * d1.b[2] + g.kd2 * d2.b[2],
        ],
        a: d1.a,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Complex;

    #[test]
    fn reduced_torque_channel_equals_the_full_plant() {
        let p = Params::start();
        for arm in [Arm::None, Arm::Rigid] {
            for domain in [Domain::Continuous, Domain::Discrete] {
                let full = plant_tb_theta(&p, arm, domain).unwrap();
                let red = plant_tb(&p, arm, domain).unwrap();
                assert_eq!(red.n_states(), 3);
                for &w in &[0.3, 7.0, 90.0, 480.0, 2000.0] {
                    let a = full.freqresp(w).unwrap()[(0, 0)];
                    let b = red.freqresp_siso(w).unwrap();
                    assert!(
                        (a - b).norm() < 1e-11 * a.norm(),
                        "{arm:?} {domain:?} {w}: {a} {b}"
                    );
                }
            }
        }
    }

    #[test]
    fn blocks_match_the_reference_module() {
        let p = Params::start();
        let r = Reference::new(&p.reference).unwrap();
        let g = g_ref(&p, Domain::Continuous).unwrap();
        let gi = g_ref_inv_f(&p, Domain::Continuous).unwrap();
        let gd = g_ref(&p, Domain::Discrete).unwrap();
        let gid = g_ref_inv_f(&p, Domain::Discrete).unwrap();
        let (sg, sgi) = (r.g_ref_sos(p.ts).unwrap(), r.g_ref_inv_f_sos(p.ts).unwrap());
        for &w in &[0.5, 8.0, 15.7, 100.0, 1000.0] {
            let s = Complex::new(0.0, w);
            let e = |a: Complex<f64>, b: Complex<f64>| (a - b).norm() / b.norm();
            let errs = [
                e(g.freqresp_siso(w).unwrap(), r.g_ref(s)),
                e(gi.freqresp_siso(w).unwrap(), r.g_ref_inv_f(s)),
                e(gd.freqresp_siso(w).unwrap(), sg.response(w * p.ts)),
                e(gid.freqresp_siso(w).unwrap(), sgi.response(w * p.ts)),
            ];
            // Discrete: the 1–3 Hz poles sit within 0.01 of z = 1, so the
            // coefficients themselves fix the response to ~1e-12 only.
            assert!(errs[0] < 1e-13 && errs[1] < 1e-13, "{w}: {errs:?}");
            assert!(errs[2] < 1e-10 && errs[3] < 1e-10, "{w}: {errs:?}");
        }
    }

    #[test]
    fn discrete_laws_are_what_the_firmware_steps() {
        let mut p = Params::start();
        p.gains.position.ki = 5.0;
        p.gains.position.kd2 = 0.01;
        let law = position_law(&p, Domain::Discrete).unwrap();
        let fw = sbw_core::control::position::derivative_design(&p).unwrap();
        let g = p.gains.position;
        for &w in &[1.0, 60.0, 900.0, 3000.0] {
            let th = w * p.ts;
            let z1 = Complex::new(th.cos(), -th.sin());
            let integ = z1 * (g.ki * p.ts) / (Complex::new(1.0, 0.0) - z1);
            let want = Complex::new(g.kp, 0.0) + integ + fw.response(th);
            let got = law.freqresp_siso(w).unwrap();
            assert!(
                (got - want).norm() < 1e-12 * want.norm(),
                "{w}: {got} {want}"
            );
        }
        // The forward-Euler block steps exactly like the firmware's integrator.
        let blk = integrator(110.0, Some(p.ts)).unwrap().unwrap();
        let mut fw = sbw_core::control::Integrator::<f64>::new(110.0, p.ts, 1e9);
        let mut x = 0.0;
        for k in 0..50 {
            let e = (k as f64 * 0.3).sin();
            let y = blk.c[(0, 0)] * x + blk.d[(0, 0)] * e;
            assert!((y - fw.value()).abs() < 1e-15);
            x = blk.a[(0, 0)] * x + blk.b[(0, 0)] * e;
            fw.update(e, sbw_core::control::Saturation::None);
        }
        // No integral, no integrator state.
        let mut q = p;
        q.gains.torque.ki = 0.0;
        assert_eq!(torque_law(&q, Domain::Continuous).unwrap().n_states(), 0);
        q.gains.position.ki = 0.0;
        assert_eq!(position_law(&q, Domain::Discrete).unwrap().n_states(), 2);
    }
}
