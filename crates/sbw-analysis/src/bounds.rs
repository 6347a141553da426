//! The paper's analytic stability bounds, each next to the boundary found
//! numerically on the full model (finite torsion bar, filter F, both wheel
//! sides; bisection on the parameter, stability from closed-loop
//! eigenvalues), continuous and discrete.
//!
//! | eq | bound | model it is exact for |
//! |---|---|---|
//! | (21) | `K_i,M < (α + J_mot/J_w)² k_tb/J_mot + α b_mot/J_mot + J_mot b_s/J_w²`, `α = 1 + K_p,M` | the limit `c_tb → ∞` (k_tb finite) of the Routh–Hurwitz condition of `1 + L_in,M = 0`, a quartic; [`ki_m_routh_hurwitz`] is the exact finite-`c_tb` value |
//! | (23) | `ω_in > c_ref/b_s − b_s/J_w` | stiff bar, wheel side `J_w s² + b_s s`, reference a pure spring `c_ref`, inner torque loop `ω_in/(s + ω_in)`: a cubic ([`stiff_torque_outer_loop`]) |
//! | (36) | `K_i,θ < K_p,θ (b_s + b_mot + K_d,θ)/(J_s + J_arm + J_mot + K_d2,θ)` | stiff-bar plant `−1/(J_sys s² + b_sys s)` with the filterless PID²: a cubic ([`stiff_position_loop`]) |
//! | (38) | `K_d,θ² + B K_d,θ + C > 0` (below) | finite bar, no damping except `k_tb`, `G_ref = 1/(J_ref s²)`, `G_Fb,θ = −K_d,θ s`: a cubic ([`inertial_reference_loop`]) |
//!
//! with `J_w = J_s + J_arm` (arm rigid) or `J_s` (no arm), and for (38)
//! `B = (1 − J_mot/J_ref)(c_tb/k_tb)/(1/J_w + 1/J_ref) + k_tb (1 + J_mot/J_w)`,
//! `C = c_tb (J_mot/J_w + 1)²/(1/J_w + 1/J_ref)`, `J_ref = a4/b2`.
//!
//! ## What "numerical" means for each
//!
//! * (21), (36), (38): the stability switches of `L_in,M`, `L_in,θ`,
//!   `L_o,θ` respectively, in the parameter `K_i,M`, `K_i,θ`, `K_d,θ`
//!   (other parameters as given).
//! * (23): the inner loop's speed is scaled, `(K_p,M, K_i,M) → κ (K_p,M,
//!   K_i,M)`; at each switch of `L_o,M`'s stability in `κ` the reported value
//!   is the inner loop's bandwidth `ω_in` there [rad/s] (SPEC §5 bandwidth
//!   of `L_in,M`), so it compares with (23) directly.
//!
//! Switches are bracketed on a log scan ([`SCAN_PER_DECADE`] points per
//! decade over [`Bound::scan`]) and bisected to 1e-12 relative.

use nalgebra::DMatrix;

use super::bandwidth::bandwidth_of;
use super::loops::{self, Loop, LoopSpec};
use super::lti::Lti;
use super::roots::bisect;
use super::{AnalysisError, Arm, Domain};
use sbw_core::params::Params;
use sbw_core::poly;

/// Scan density for the numerical boundaries.
pub const SCAN_PER_DECADE: usize = 8;
/// Relative precision of a bisected boundary.
pub const BOUNDARY_RTOL: f64 = 1e-12;

/// One analytic bound next to the numerically found boundaries (module
/// docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Bound {
    /// The paper's equation number: 21, 23, 36 or 38.
    pub equation: u8,
    /// The bounded parameter: `K_i,M`, `omega_in` [rad/s], `K_i,theta`,
    /// `K_d,theta`.
    pub parameter: &'static str,
    /// Arm setting (`J_w`).
    pub arm: Arm,
    /// The design's value of the parameter (for (23): the inner loop's
    /// bandwidth [rad/s]; `NaN` when it has none).
    pub value: f64,
    /// The formula's boundary values: one for (21), (23), (36); the two
    /// positive roots of the quadratic (38) when it has them (none: (38)
    /// holds for every `K_d,θ > 0`). Empty for (23) with `b_s = 0` (no
    /// finite `ω_in` suffices).
    pub analytic: Vec<f64>,
    /// The formula's condition holds at `value`.
    pub holds: bool,
    /// (21) only: the exact Routh–Hurwitz value for the finite bar.
    pub exact: Option<f64>,
    /// Stability switches of the full continuous model in the scanned range.
    pub numerical: Vec<f64>,
    /// The same for the discrete implementation with 0 and 1 samples of
    /// command delay.
    pub numerical_discrete: [Vec<f64>; 2],
    /// `(numerical[0] − analytic[0]) / analytic[0]` when both exist.
    pub relative_gap: Option<f64>,
    /// The full continuous model is stable at the design's value.
    pub stable: bool,
    /// The scanned range of the parameter (for (23): of `κ`).
    pub scan: (f64, f64),
}

fn j_w(p: &Params, arm: Arm) -> f64 {
    p.j_w(arm == Arm::Rigid)
}

/// (21): the paper's upper bound on `K_i,M`.
#[must_use]
pub fn ki_m_upper(p: &Params, arm: Arm) -> f64 {
    let pl = &p.plant;
    let jw = j_w(p, arm);
    let alpha = 1.0 + p.gains.torque.kp;
    let t = alpha + pl.j_mot / jw;
    t * t * pl.k_tb / pl.j_mot + alpha * pl.b_mot / pl.j_mot + pl.j_mot * pl.b_s / (jw * jw)
}

/// The characteristic quartic of `1 + L_in,M = 0` for the finite torsion
/// bar, `[a4, a3, a2, a1, a0]` as affine functions `(α_i, β_i)` of `K_i,M`
/// (`a_i = α_i + β_i K_i,M`).
fn torque_inner_quartic(p: &Params, arm: Arm) -> [(f64, f64); 5] {
    let pl = &p.plant;
    let (jw, jm, bs, bm, c, k) = (j_w(p, arm), pl.j_mot, pl.b_s, pl.b_mot, pl.c_tb, pl.k_tb);
    let kp = p.gains.torque.kp;
    let (j, b) = (jw + jm, bs + bm);
    [
        (jw * jm, 0.0),
        (jw * bm + jm * bs + k * j + kp * k * jw, 0.0),
        (bs * bm + k * b + c * j + kp * (k * bs + c * jw), k * jw),
        (c * b + kp * c * bs, k * bs + c * jw),
        (0.0, c * bs),
    ]
}

/// The exact upper bound on `K_i,M` for the finite torsion bar: the first
/// positive root of the Hurwitz determinant `a3 a2 a1 − a4 a1² − a3² a0` of
/// the quartic `s D(s) + (K_p s + K_i) N(s)` with
/// `P_tb = N/D = (k_tb s + c_tb)(J_w s + b_s) / (s (J_w s + b_s)(J_mot s + b_mot) + (k_tb s + c_tb)((J_w + J_mot) s + b_s + b_mot))`.
/// (21) is its limit as `c_tb → ∞`. `None` when the determinant has no
/// positive root (no upper bound).
#[must_use]
pub fn ki_m_routh_hurwitz(p: &Params, arm: Arm) -> Option<f64> {
    let [(a4, _), (a3, _), (al2, be2), (al1, be1), (_, be0)] = torque_inner_quartic(p, arm);
    let q2 = a3 * be2 * be1 - a4 * be1 * be1;
    let q1 = a3 * (al2 * be1 + be2 * al1) - 2.0 * a4 * al1 * be1 - a3 * a3 * be0;
    let q0 = a3 * al2 * al1 - a4 * al1 * al1;
    let roots: Vec<f64> = if q2 == 0.0 {
        if q1 == 0.0 {
            vec![]
        } else {
            vec![-q0 / q1]
        }
    } else {
        poly::quadratic_roots(q2, q1, q0)
            .iter()
            .filter(|r| r.im == 0.0)
            .map(|r| r.re)
            .collect()
    };
    roots
        .into_iter()
        .filter(|r| *r > 0.0)
        .min_by(f64::total_cmp)
}

/// (23): the paper's lower bound on the inner-loop bandwidth ω_in
/// [rad/s], `c_ref/b_s − b_s/J_w`; `None` for `b_s = 0`.
#[must_use]
pub fn omega_in_lower(p: &Params, arm: Arm) -> Option<f64> {
    let bs = p.plant.b_s;
    (bs > 0.0).then(|| p.reference.c_ref() / bs - bs / j_w(p, arm))
}

/// (36): the paper's upper bound on `K_i,θ`.
#[must_use]
pub fn ki_theta_upper(p: &Params, arm: Arm) -> f64 {
    let pl = &p.plant;
    let g = p.gains.position;
    g.kp * (pl.b_s + pl.b_mot + g.kd) / (j_w(p, arm) + pl.j_mot + g.kd2)
}

/// (38): the quadratic `K_d² + B K_d + C` as `(B, C)`; `None` for
/// `k_tb = 0` (the paper's form divides by it).
#[must_use]
pub fn kd_theta_quadratic(p: &Params, arm: Arm) -> Option<(f64, f64)> {
    let pl = &p.plant;
    let (jw, jm, c, k) = (j_w(p, arm), pl.j_mot, pl.c_tb, pl.k_tb);
    let jr = p.reference.j_ref();
    if !(k > 0.0) {
        return None;
    }
    let den = 1.0 / jw + 1.0 / jr;
    let b = (1.0 - jm / jr) * (c / k) / den + k * (1.0 + jm / jw);
    let t = jm / jw + 1.0;
    Some((b, c * t * t / den))
}

/// The positive roots of (38)'s quadratic: the `K_d,θ` interval where it
/// fails (empty: it holds for all `K_d,θ > 0`).
#[must_use]
pub fn kd_theta_roots(p: &Params, arm: Arm) -> Vec<f64> {
    let Some((b, c)) = kd_theta_quadratic(p, arm) else {
        return vec![];
    };
    let mut r: Vec<f64> = poly::quadratic_roots(1.0, b, c)
        .iter()
        .filter(|r| r.im == 0.0 && r.re > 0.0)
        .map(|r| r.re)
        .collect();
    r.sort_by(f64::total_cmp);
    r
}

/// The closed loop of the stiff-bar position loop of (30)–(32) with the
/// filterless law `G_Fb,θ = −(K_p + K_i/s + K_d s + K_d2 s²)`, plant
/// `θ_mot/M_mot = −1/(J_sys s² + b_sys s)`: states `[∫θ, θ, ω]`,
/// `(J_sys + K_d2) ω̇ = −(b_sys + K_d) ω − K_p θ − K_i ∫θ`. Its
/// characteristic cubic `(J_sys + K_d2) s³ + (b_sys + K_d) s² + K_p s + K_i`
/// is Hurwitz exactly when (36) holds.
pub fn stiff_position_loop(
    j_sys: f64,
    b_sys: f64,
    kp: f64,
    ki: f64,
    kd: f64,
    kd2: f64,
) -> Result<Lti, AnalysisError> {
    let m = j_sys + kd2;
    #[rustfmt::skip]
    let a = DMatrix::from_row_slice(3, 3, &[
        0.0, 1.0, 0.0,
        0.0, 0.0, 1.0,
        -ki / m, -kp / m, -(b_sys + kd) / m,
    ]);
    Lti::new(
        a,
        DMatrix::zeros(3, 1),
        DMatrix::zeros(1, 3),
        DMatrix::zeros(1, 1),
        None,
    )
}

/// The model (23) is exact for: stiff bar, wheel side `J_w θ̈ + b_s θ̇ =
/// −M_tb`, inner torque loop `Ṁ_tb = ω_in (M_tb,ref − M_tb)`, reference
/// `M_tb,ref = c_ref θ`. States `[θ, ω, M_tb]`; characteristic cubic
/// `J_w s³ + (J_w ω_in + b_s) s² + b_s ω_in s + c_ref ω_in`.
pub fn stiff_torque_outer_loop(
    j_w: f64,
    b_s: f64,
    c_ref: f64,
    omega_in: f64,
) -> Result<Lti, AnalysisError> {
    #[rustfmt::skip]
    let a = DMatrix::from_row_slice(3, 3, &[
        0.0, 1.0, 0.0,
        0.0, -b_s / j_w, -1.0 / j_w,
        omega_in * c_ref, 0.0, -omega_in,
    ]);
    Lti::new(
        a,
        DMatrix::zeros(3, 1),
        DMatrix::zeros(1, 3),
        DMatrix::zeros(1, 1),
        None,
    )
}

/// The model (38) is exact for: finite bar (`c_tb`, `k_tb`) without other
/// damping, reference `G_ref = 1/(J_ref s²)`, law `G_Fb,θ = −K_d s`
/// (`M_mot = K_d (ω_mot − ω_ref)`). The momentum `J_w ω_s + J_ref ω_ref` is
/// conserved (an eigenvalue at 0 of any realisation that keeps it), so the
/// model is written on that invariant's level set (`ω_ref = −J_w ω_s/J_ref`):
/// states `[θ_s − θ_mot, ω_s, ω_mot]`, characteristic cubic
/// `J_ref J_w J_mot s³ + J_ref (J k_tb + K_d J_w) s² + (J_ref J c_tb + K_d (J_ref + J_w) k_tb) s + K_d (J_ref + J_w) c_tb`,
/// `J = J_w + J_mot`, Hurwitz exactly when (38) holds.
pub fn inertial_reference_loop(
    j_w: f64,
    j_mot: f64,
    c_tb: f64,
    k_tb: f64,
    j_ref: f64,
    kd: f64,
) -> Result<Lti, AnalysisError> {
    // M_tb = c δ + k (ω_s − ω_mot); M_mot = K_d (ω_mot + J_w ω_s / J_ref)
    let (c, k) = (c_tb, k_tb);
    #[rustfmt::skip]
    let a = DMatrix::from_row_slice(3, 3, &[
        0.0, 1.0, -1.0,
        -c / j_w, -k / j_w, k / j_w,
        c / j_mot, (k - kd * j_w / j_ref) / j_mot, (-k - kd) / j_mot,
    ]);
    Lti::new(
        a,
        DMatrix::zeros(3, 1),
        DMatrix::zeros(1, 3),
        DMatrix::zeros(1, 1),
        None,
    )
}

/// Stability switches of `stable(g)` over `[lo, hi]` (log scan, then
/// bisection; module docs).
pub fn switches<F>(mut stable: F, lo: f64, hi: f64) -> Result<Vec<f64>, AnalysisError>
where
    F: FnMut(f64) -> Result<bool, AnalysisError>,
{
    let decades = (hi / lo).log10().max(0.0);
    let n = ((decades * SCAN_PER_DECADE as f64).ceil() as usize).max(1);
    let g: Vec<f64> = (0..=n)
        .map(|i| lo * (hi / lo).powf(i as f64 / n as f64))
        .collect();
    let st: Vec<bool> = g.iter().map(|&x| stable(x)).collect::<Result<_, _>>()?;
    let mut out = Vec::new();
    for i in 0..n {
        if st[i] != st[i + 1] {
            let (a, b) = bisect(&mut stable, g[i], g[i + 1], BOUNDARY_RTOL)?;
            out.push(0.5 * (a + b));
        }
    }
    Ok(out)
}

fn loop_stable(p: &Params, spec: &LoopSpec) -> Result<bool, AnalysisError> {
    loops::closed_loop(p, spec)?.is_stable()
}

type Setter = fn(&mut Params, f64);

/// The numerical switches of loop `name` in the parameter set by `set`, in
/// the three settings (continuous, discrete with delay 0 and 1).
fn numerical(
    p: &Params,
    arm: Arm,
    name: Loop,
    set: Setter,
    range: (f64, f64),
) -> Result<[Vec<f64>; 3], AnalysisError> {
    let mut out: [Vec<f64>; 3] = Default::default();
    for (o, (dom, d)) in out.iter_mut().zip([
        (Domain::Continuous, 0),
        (Domain::Discrete, 0),
        (Domain::Discrete, 1),
    ]) {
        let spec = LoopSpec::new(name, arm, dom, d);
        *o = switches(
            |x| {
                let mut q = *p;
                set(&mut q, x);
                loop_stable(&q, &spec)
            },
            range.0,
            range.1,
        )?;
    }
    Ok(out)
}

fn gap(numerical: &[f64], analytic: &[f64]) -> Option<f64> {
    match (numerical.first(), analytic.first()) {
        (Some(n), Some(a)) if *a != 0.0 => Some((n - a) / a),
        _ => None,
    }
}

/// (21) for one arm setting.
pub fn bound_21(p: &Params, arm: Arm) -> Result<Bound, AnalysisError> {
    p.validate()?;
    let a = ki_m_upper(p, arm);
    let value = p.gains.torque.ki;
    let base = a.max(value).max(1e-9);
    let range = (1e-3 * base, 1e3 * base);
    let [c, d0, d1] = numerical(p, arm, Loop::InM, |q, x| q.gains.torque.ki = x, range)?;
    let spec = LoopSpec::new(Loop::InM, arm, Domain::Continuous, 0);
    Ok(Bound {
        equation: 21,
        parameter: "K_i,M",
        arm,
        value,
        analytic: vec![a],
        holds: value < a,
        exact: ki_m_routh_hurwitz(p, arm),
        relative_gap: gap(&c, &[a]),
        numerical: c,
        numerical_discrete: [d0, d1],
        stable: loop_stable(p, &spec)?,
        scan: range,
    })
}

fn scaled_torque(p: &Params, kappa: f64) -> Params {
    let mut q = *p;
    q.gains.torque.kp *= kappa;
    q.gains.torque.ki *= kappa;
    q
}

/// The inner torque loop's bandwidth [rad/s] (SPEC §5), `NaN` when it has
/// none.
fn omega_in(p: &Params, arm: Arm, domain: Domain, delay: u32) -> Result<f64, AnalysisError> {
    let t = loops::closed_loop(p, &LoopSpec::new(Loop::InM, arm, domain, delay))?;
    Ok(bandwidth_of(&t)?.unwrap_or(f64::NAN))
}

/// (23) for one arm setting (module docs: the switches are in `κ`,
/// reported as the inner bandwidth there).
pub fn bound_23(p: &Params, arm: Arm) -> Result<Bound, AnalysisError> {
    p.validate()?;
    let analytic: Vec<f64> = omega_in_lower(p, arm).into_iter().collect();
    let value = omega_in(p, arm, Domain::Continuous, 0)?;
    let range = (1e-3, 1e3);
    let mut out: [Vec<f64>; 3] = Default::default();
    for (o, (dom, d)) in out.iter_mut().zip([
        (Domain::Continuous, 0),
        (Domain::Discrete, 0),
        (Domain::Discrete, 1),
    ]) {
        let spec = LoopSpec::new(Loop::OM, arm, dom, d);
        let kappas = switches(
            |k| loop_stable(&scaled_torque(p, k), &spec),
            range.0,
            range.1,
        )?;
        *o = kappas
            .iter()
            .map(|&k| omega_in(&scaled_torque(p, k), arm, dom, d))
            .collect::<Result<_, _>>()?;
    }
    let [c, d0, d1] = out;
    let spec = LoopSpec::new(Loop::OM, arm, Domain::Continuous, 0);
    Ok(Bound {
        equation: 23,
        parameter: "omega_in",
        arm,
        value,
        holds: analytic.first().is_some_and(|a| value > *a),
        relative_gap: gap(&c, &analytic),
        analytic,
        exact: None,
        numerical: c,
        numerical_discrete: [d0, d1],
        stable: loop_stable(p, &spec)?,
        scan: range,
    })
}

/// (36) for one arm setting.
pub fn bound_36(p: &Params, arm: Arm) -> Result<Bound, AnalysisError> {
    p.validate()?;
    let a = ki_theta_upper(p, arm);
    let value = p.gains.position.ki;
    let base = a.max(value);
    let range = if base > 0.0 {
        (1e-3 * base, 1e3 * base)
    } else {
        (1e-3, 1e3)
    };
    let [c, d0, d1] = numerical(p, arm, Loop::InTheta, |q, x| q.gains.position.ki = x, range)?;
    let spec = LoopSpec::new(Loop::InTheta, arm, Domain::Continuous, 0);
    Ok(Bound {
        equation: 36,
        parameter: "K_i,theta",
        arm,
        value,
        analytic: vec![a],
        holds: value < a,
        exact: None,
        relative_gap: gap(&c, &[a]),
        numerical: c,
        numerical_discrete: [d0, d1],
        stable: loop_stable(p, &spec)?,
        scan: range,
    })
}

/// (38) for one arm setting.
pub fn bound_38(p: &Params, arm: Arm) -> Result<Bound, AnalysisError> {
    p.validate()?;
    let roots = kd_theta_roots(p, arm);
    let value = p.gains.position.kd;
    let holds = match kd_theta_quadratic(p, arm) {
        Some((b, c)) => value * value + b * value + c > 0.0,
        // k_tb = 0: the c/k term dominates; holds iff J_ref > J_mot.
        None => p.reference.j_ref() > p.plant.j_mot,
    };
    let base = value.max(1.0);
    let range = (1e-3 * base, 1e3 * base);
    let [c, d0, d1] = numerical(p, arm, Loop::OTheta, |q, x| q.gains.position.kd = x, range)?;
    let spec = LoopSpec::new(Loop::OTheta, arm, Domain::Continuous, 0);
    Ok(Bound {
        equation: 38,
        parameter: "K_d,theta",
        arm,
        value,
        relative_gap: gap(&c, &roots),
        analytic: roots,
        holds,
        exact: None,
        numerical: c,
        numerical_discrete: [d0, d1],
        stable: loop_stable(p, &spec)?,
        scan: range,
    })
}

/// All four bounds for both arm settings.
pub fn all_bounds(p: &Params) -> Result<Vec<Bound>, AnalysisError> {
    let mut out = Vec::new();
    for arm in Arm::ALL {
        out.push(bound_21(p, arm)?);
        out.push(bound_23(p, arm)?);
        out.push(bound_36(p, arm)?);
        out.push(bound_38(p, arm)?);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn boundary<F: FnMut(f64) -> bool>(mut stable: F, lo: f64, hi: f64) -> f64 {
        let (a, b) = bisect(|x| Ok::<_, ()>(stable(x)), lo, hi, 1e-14).unwrap();
        0.5 * (a + b)
    }

    /// The stability boundary of `stable` in `[lo, hi]` is `want` to 1e-9
    /// (relative).
    fn assert_boundary<F: FnMut(f64) -> bool>(
        want: f64,
        lo: f64,
        hi: f64,
        stable: F,
        what: impl core::fmt::Display,
    ) {
        let got = boundary(stable, lo, hi);
        assert!((got - want).abs() <= 1e-9 * want, "{what}: {got} vs {want}");
    }

    /// Whether the model built without error is stable.
    fn stable(model: Result<Lti, AnalysisError>) -> bool {
        model.unwrap().is_stable().unwrap()
    }

    #[test]
    fn bound_36_is_exact_for_the_stiff_bar_model() {
        let p = Params::start();
        for arm in Arm::ALL {
            for (kp, kd, kd2) in [(30.0, 2.0, 0.0), (30.0, 2.0, 0.05), (80.0, 0.5, 0.01)] {
                let mut q = p;
                q.gains.position.kp = kp;
                q.gains.position.kd = kd;
                q.gains.position.kd2 = kd2;
                let want = ki_theta_upper(&q, arm);
                let j_sys = j_w(&q, arm) + q.plant.j_mot;
                let b_sys = q.plant.b_s + q.plant.b_mot;
                assert_boundary(
                    want,
                    1e-3 * want,
                    1e3 * want,
                    |ki| stable(stiff_position_loop(j_sys, b_sys, kp, ki, kd, kd2)),
                    format_args!("{arm} {kp} {kd}"),
                );
            }
        }
    }

    #[test]
    fn bound_23_is_exact_for_the_stiff_bar_model() {
        let mut p = Params::start();
        for bs in [0.015, 0.2, 0.5] {
            p.plant.b_s = bs;
            for arm in Arm::ALL {
                let want = omega_in_lower(&p, arm).unwrap();
                let (jw, cr) = (j_w(&p, arm), p.reference.c_ref());
                // Unstable below the bound, stable above.
                assert_boundary(
                    want,
                    1e-3 * want,
                    1e3 * want,
                    |w| stable(stiff_torque_outer_loop(jw, bs, cr, w)),
                    format_args!("{bs} {arm}"),
                );
            }
        }
    }

    #[test]
    fn bound_38_is_exact_for_the_inertial_reference_model() {
        // J_ref < J_mot so the quadratic has a K_d interval of instability.
        let p = Params::start();
        for arm in Arm::ALL {
            let mut q = p;
            let jm = 0.03;
            q.plant.j_mot = jm;
            q.plant.k_tb = 0.2;
            // J_ref = a4/b2: scale the numerator up to J_ref = J_mot/3.
            q.reference.num = q
                .reference
                .num
                .map(|b| b * q.reference.j_ref() / (jm / 3.0));
            let roots = kd_theta_roots(&q, arm);
            assert_eq!(roots.len(), 2, "{arm}");
            let (jw, jr) = (j_w(&q, arm), q.reference.j_ref());
            let st = |kd: f64| {
                stable(inertial_reference_loop(
                    jw,
                    jm,
                    q.plant.c_tb,
                    q.plant.k_tb,
                    jr,
                    kd,
                ))
            };
            let mid = (roots[0] * roots[1]).sqrt();
            assert!(st(0.5 * roots[0]) && !st(mid) && st(2.0 * roots[1]));
            for (r, (lo, hi)) in roots
                .iter()
                .zip([(0.5 * roots[0], mid), (mid, 2.0 * roots[1])])
            {
                assert_boundary(*r, lo, hi, st, arm);
            }
        }
        // With the start reference J_ref ≫ J_mot it holds for every K_d > 0.
        assert!(kd_theta_roots(&p, Arm::Rigid).is_empty());
    }

    #[test]
    fn bound_21_is_the_stiff_limit_of_the_exact_routh_hurwitz_value() {
        let p = Params::start();
        for arm in Arm::ALL {
            // The exact value is the full model's boundary (eigenvalues).
            let exact = ki_m_routh_hurwitz(&p, arm).unwrap();
            let spec = LoopSpec::new(Loop::InM, arm, Domain::Continuous, 0);
            assert_boundary(
                exact,
                1e-2 * exact,
                1e2 * exact,
                |ki| {
                    let mut q = p;
                    q.gains.torque.ki = ki;
                    loop_stable(&q, &spec).unwrap()
                },
                arm,
            );
            // And it tends to (21) as the bar stiffens.
            let mut q = p;
            let mut last = f64::INFINITY;
            for c in [1e4, 1e6, 1e8, 1e10] {
                q.plant.c_tb = c;
                let e = ki_m_routh_hurwitz(&q, arm).unwrap();
                let a = ki_m_upper(&q, arm);
                let rel = ((e - a) / a).abs();
                assert!(rel < last, "{arm} c = {c}: {rel}");
                last = rel;
            }
            assert!(last < 1e-6, "{arm}: {last}");
        }
    }
}
