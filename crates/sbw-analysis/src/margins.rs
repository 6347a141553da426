//! Stability margins of a loop, exactly as SPEC §5 defines them.
//!
//! For a SISO return ratio `L` with characteristic equation `1 + L = 0`:
//!
//! * **Gain crossover** `ω_c`: `|L(jω_c)| = 1`. Its **phase margin** is the
//!   angle between `L(jω_c)` and `−1`, `PM = 180° − |∠L(jω_c)|` with `∠L`
//!   wrapped to `(−180°, 180°]`, so `0 ≤ PM ≤ 180°` (this equals the
//!   magnitude of python-control's `(∠L mod 360°) − 180°`). Every crossover
//!   is reported ([`Crossing`]); the loop's **phase margin** is the smallest,
//!   and its **crossover frequency** is that crossover's.
//! * **Delay margin** of a crossover: the extra pure delay `τ` that rotates
//!   `L(jω_c)` onto `−1`, `τ = (∠L + 180°)·π/180 / ω_c` (the phase lag
//!   `ω_c τ` needed, in `(0°, 360°]`); the loop's delay margin is the smallest
//!   over crossovers, reported only for a stable loop.
//! * **Phase crossover** `ω_p`: `∠L(jω_p) = 180°`, i.e. `Im L = 0` with
//!   `Re L < 0` (for a discrete loop including `ω = π/T`, where `L` is real).
//!   Its gain margin is `−20 log₁₀ |L(jω_p)|` dB: positive where the gain may
//!   be *raised* by that much before `−1` is reached, negative where it may
//!   be *lowered*. The **upper gain margin** is the smallest positive one,
//!   the **lower gain margin** the negative one closest to 0 dB
//!   (conditionally stable loops have both); `None` (infinite) where there
//!   is no such crossover. python-control's single `gm` is whichever of the
//!   two is closer to 0 dB.
//! * **Stability**: closed-loop eigenvalues of the interconnection
//!   ([`Lti::is_stable`] of `L` under unity negative feedback), never
//!   inferred from margins.
//! * **Nyquist count** (a cross-check): the clockwise encirclements `N` of
//!   `−1` counted from the phase crossovers left of `−1` (each twice, for
//!   `±ω`, signed by the direction of `Im L`), the arc of `n₀` poles at
//!   `s = 0` (`z = 1`) and, discrete, the point `ω = π/T` once; then the
//!   predicted number of unstable closed-loop poles is `Z = P + N` with `P`
//!   the unstable open-loop poles. Not formed when `L` has other poles on
//!   the stability boundary.
//!
//! Crossings are bracketed on the grid of [`super::grid`] and refined by
//! Brent's method on `ln |L|` (gain crossovers) and on `Im L / |L|` (phase
//! crossovers) over `ln ω`, to ~1e-13 relative in frequency.

use core::f64::consts::PI;

use nalgebra::Complex;

use super::grid::{self, Sampled};
use super::loops::{self, LoopSpec};
use super::lti::{Lti, Spectrum};
use super::roots::brent;
use super::{AnalysisError, Arm, Domain};
use sbw_core::params::Params;

/// Tolerance of the crossing frequencies, in `ln ω`.
const LN_OMEGA_TOL: f64 = 1e-13;

/// One gain crossover `|L| = 1`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    /// Frequency \[Hz\].
    pub hz: f64,
    /// Phase margin of this crossover, `180° − |∠L|` \[deg\], in `[0, 180]`.
    pub pm_deg: f64,
    /// `∠L` at the crossover, wrapped to `(−180°, 180°]` \[deg\].
    pub phase_deg: f64,
    /// Delay margin of this crossover \[s\] (module docs).
    pub delay_margin_s: f64,
}

/// One phase crossover `∠L = 180°`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhaseCrossing {
    /// Frequency \[Hz\].
    pub hz: f64,
    /// `−20 log₁₀ |L|` \[dB\]: > 0 the gain may rise, < 0 it may fall by this.
    pub gm_db: f64,
    /// `+1` when `Im L` goes from − to + with rising frequency (a clockwise
    /// pass around `−1` if left of it), `−1` otherwise.
    pub direction: i8,
}

/// The Nyquist-criterion cross-check (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Nyquist {
    /// Clockwise encirclements of `−1` by the whole Nyquist contour.
    pub encirclements: i32,
    /// Unstable open-loop poles `P`.
    pub open_loop_unstable: usize,
    /// Open-loop poles at `s = 0` (`z = 1`), bypassed to the right.
    pub poles_at_origin: usize,
    /// `Z = P + N`, the predicted unstable closed-loop poles.
    pub predicted_unstable: i32,
}

/// The margins of one SISO loop (module docs for every definition).
#[derive(Clone, Debug, PartialEq)]
pub struct Margins {
    /// Phase margin: the smallest over all gain crossovers \[deg\]; `None`
    /// without a crossover (python-control: ∞).
    pub pm_deg: Option<f64>,
    /// Frequency of the crossover that sets `pm_deg` \[Hz\].
    pub crossover_hz: Option<f64>,
    /// Upper gain margin \[dB\] (> 0); `None`: infinite.
    pub gm_upper_db: Option<f64>,
    /// Frequency of the phase crossover that sets `gm_upper_db` \[Hz\].
    pub gm_upper_hz: Option<f64>,
    /// Lower gain margin \[dB\] (< 0); `None`: infinite.
    pub gm_lower_db: Option<f64>,
    /// Frequency of the phase crossover that sets `gm_lower_db` \[Hz\].
    pub gm_lower_hz: Option<f64>,
    /// Delay margin \[s\]: smallest over crossovers; `None` without a
    /// crossover or for an unstable loop.
    pub delay_margin_s: Option<f64>,
    /// Closed-loop stability from the eigenvalues.
    pub stable: bool,
    /// Unstable closed-loop eigenvalues (`Re λ > 0` or `|λ| > 1`, with a
    /// relative tolerance of 1e-9; boundary poles are counted as neither).
    pub closed_loop_unstable: usize,
    /// Every gain crossover, by frequency.
    pub crossings: Vec<Crossing>,
    /// Every phase crossover, by frequency.
    pub phase_crossings: Vec<PhaseCrossing>,
    /// The Nyquist count, when it can be formed.
    pub nyquist: Option<Nyquist>,
}

/// Margins of one named loop in one setting (fields of [`Margins`]).
#[derive(Clone, Debug, PartialEq)]
pub struct LoopMargins {
    /// The loop's name (`L_O`, `L_in_M`, …, `L_d_torque`, …).
    pub name: &'static str,
    /// Arm setting.
    pub arm: Arm,
    /// Domain.
    pub domain: Domain,
    /// Samples of command delay.
    pub delay_samples: u32,
    /// See [`Margins::pm_deg`].
    pub pm_deg: Option<f64>,
    /// See [`Margins::gm_upper_db`].
    pub gm_upper_db: Option<f64>,
    /// See [`Margins::gm_lower_db`].
    pub gm_lower_db: Option<f64>,
    /// See [`Margins::crossover_hz`].
    pub crossover_hz: Option<f64>,
    /// See [`Margins::delay_margin_s`].
    pub delay_margin_s: Option<f64>,
    /// See [`Margins::stable`].
    pub stable: bool,
    /// See [`Margins::crossings`].
    pub crossings: Vec<Crossing>,
    /// The full result.
    pub detail: Margins,
}

impl LoopMargins {
    /// Label a [`Margins`].
    #[must_use]
    pub fn new(
        name: &'static str,
        arm: Arm,
        domain: Domain,
        delay_samples: u32,
        m: Margins,
    ) -> Self {
        LoopMargins {
            name,
            arm,
            domain,
            delay_samples,
            pm_deg: m.pm_deg,
            gm_upper_db: m.gm_upper_db,
            gm_lower_db: m.gm_lower_db,
            crossover_hz: m.crossover_hz,
            delay_margin_s: m.delay_margin_s,
            stable: m.stable,
            crossings: m.crossings.clone(),
            detail: m,
        }
    }
}

/// Margins of the loop `spec` (validates `p`).
pub fn loop_margins(p: &Params, spec: &LoopSpec) -> Result<LoopMargins, AnalysisError> {
    let l = loops::loop_system(p, spec)?;
    let m = margins(&l)?;
    Ok(LoopMargins::new(
        spec.name.name(),
        spec.arm,
        spec.domain,
        spec.delay_samples,
        m,
    ))
}

/// Every loop in its six settings ([`LoopSpec::settings`]).
pub fn all_loop_margins(p: &Params) -> Result<Vec<LoopMargins>, AnalysisError> {
    let mut out = Vec::new();
    for name in loops::Loop::ALL {
        for spec in LoopSpec::settings(name) {
            out.push(loop_margins(p, &spec)?);
        }
    }
    Ok(out)
}

fn hz(omega: f64) -> f64 {
    omega / (2.0 * PI)
}

/// Margins of a SISO loop `L` (module docs).
pub fn margins(l: &Lti) -> Result<Margins, AnalysisError> {
    if l.n_inputs() != 1 || l.n_outputs() != 1 {
        return Err(AnalysisError::Shape);
    }
    // Same transfer function, better-conditioned solves.
    let l = &l.balanced();
    let cl = l.unity_feedback()?;
    let cl_spec = cl.spectrum()?;
    let l_spec = l.spectrum()?;
    let stable = cl_spec.is_stable();
    let (cl_unstable, _, _) = cl_spec.census();
    let mut poles = l_spec.eigenvalues.clone();
    poles.extend_from_slice(&cl_spec.eigenvalues);
    let s = grid::sample(l, &poles)?;
    let crossings = gain_crossings(l, &s)?;
    let phase_crossings = phase_crossings(l, &s)?;

    let best = crossings
        .iter()
        .min_by(|a, b| a.pm_deg.total_cmp(&b.pm_deg));
    let upper = phase_crossings
        .iter()
        .filter(|c| c.gm_db > 0.0)
        .min_by(|a, b| a.gm_db.total_cmp(&b.gm_db));
    let lower = phase_crossings
        .iter()
        .filter(|c| c.gm_db < 0.0)
        .max_by(|a, b| a.gm_db.total_cmp(&b.gm_db));
    let dm = crossings
        .iter()
        .map(|c| c.delay_margin_s)
        .min_by(f64::total_cmp)
        .filter(|_| stable);
    let nyquist = nyquist_count(l, &l_spec, &s, &phase_crossings);
    Ok(Margins {
        pm_deg: best.map(|c| c.pm_deg),
        crossover_hz: best.map(|c| c.hz),
        gm_upper_db: upper.map(|c| c.gm_db),
        gm_upper_hz: upper.map(|c| c.hz),
        gm_lower_db: lower.map(|c| c.gm_db),
        gm_lower_hz: lower.map(|c| c.hz),
        delay_margin_s: dm,
        stable,
        closed_loop_unstable: cl_unstable,
        crossings,
        phase_crossings,
        nyquist,
    })
}

fn gain_crossings(l: &Lti, s: &Sampled) -> Result<Vec<Crossing>, AnalysisError> {
    let f = |u: f64| grid::eval_siso(l, u.exp()).map_or(f64::NAN, |g| g.norm().ln());
    let lg: Vec<f64> = s.value.iter().map(|g| g.norm().ln()).collect();
    let mut out = Vec::new();
    for i in 0..s.omega.len() - 1 {
        let (a, b) = (lg[i], lg[i + 1]);
        // A root at a grid point belongs to the interval that ends there.
        if !((a < 0.0 && b >= 0.0) || (a > 0.0 && b <= 0.0)) {
            continue;
        }
        let (ua, ub) = (s.omega[i].ln(), s.omega[i + 1].ln());
        let Some(u) = brent(f, ua, ub, LN_OMEGA_TOL) else {
            continue;
        };
        let w = u.exp();
        let g = grid::eval_siso(l, w)?;
        let phi = wrapped_arg(g);
        let lag = phi + PI; // (0, 2π]
        out.push(Crossing {
            hz: hz(w),
            pm_deg: 180.0 - phi.abs().to_degrees(),
            phase_deg: phi.to_degrees(),
            delay_margin_s: if lag >= 2.0 * PI { 0.0 } else { lag / w },
        });
    }
    Ok(out)
}

/// `arg` wrapped to `(−π, π]` (`atan2` gives `[−π, π]`; `−π` → `π`).
fn wrapped_arg(g: Complex<f64>) -> f64 {
    let a = g.arg();
    if a <= -PI {
        a + 2.0 * PI
    } else {
        a
    }
}

fn phase_crossings(l: &Lti, s: &Sampled) -> Result<Vec<PhaseCrossing>, AnalysisError> {
    let f = |u: f64| {
        grid::eval_siso(l, u.exp()).map_or(f64::NAN, |g| {
            let n = g.norm();
            if n > 0.0 {
                g.im / n
            } else {
                0.0
            }
        })
    };
    // The Nyquist point ω_N = π/T of a discrete loop is handled apart (L is
    // real there, Im L = 0 up to rounding): the last interval ends just
    // below it instead, at ω_N (1 − 10⁻⁷), where the sign of Im L is
    // well defined.
    let mut omega = s.omega.clone();
    let mut value = s.value.clone();
    let n = omega.len();
    let nyquist = if l.is_discrete() && n >= 2 {
        let w_n = omega[n - 1];
        let pre = w_n * (1.0 - 1e-7);
        let g_n = value[n - 1];
        omega[n - 1] = pre;
        value[n - 1] = grid::eval_siso(l, pre)?;
        Some((w_n, g_n))
    } else {
        None
    };
    let mut out = Vec::new();
    for i in 0..n - 1 {
        let (a, b) = (value[i], value[i + 1]);
        if !((a.im < 0.0 && b.im >= 0.0) || (a.im > 0.0 && b.im <= 0.0)) {
            continue;
        }
        if a.re >= 0.0 && b.re >= 0.0 {
            continue; // a crossing of the positive real axis
        }
        let (ua, ub) = (omega[i].ln(), omega[i + 1].ln());
        let Some(u) = brent(f, ua, ub, LN_OMEGA_TOL) else {
            continue;
        };
        let w = u.exp();
        let g = grid::eval_siso(l, w)?;
        if g.re >= 0.0 {
            continue;
        }
        out.push(PhaseCrossing {
            hz: hz(w),
            gm_db: -20.0 * g.norm().log10(),
            direction: if a.im < 0.0 { 1 } else { -1 },
        });
    }
    if let Some((w_n, g_n)) = nyquist {
        if g_n.re < 0.0 {
            let before = value[n - 1].im;
            out.push(PhaseCrossing {
                hz: hz(w_n),
                gm_db: -20.0 * g_n.re.abs().log10(),
                // The contour continues into the mirror image: Im changes sign.
                direction: if before < 0.0 { 1 } else { -1 },
            });
        }
    }
    Ok(out)
}

/// Clockwise crossings of the ray `arg = π` by the arc that turns from
/// `start` by `delta` (negative: clockwise).
fn ray_passes(start: f64, delta: f64) -> i32 {
    let (lo, hi) = if delta < 0.0 {
        (start + delta, start)
    } else {
        (start, start + delta)
    };
    // Integers m with lo < π + 2πm < hi.
    let m_lo = ((lo - PI) / (2.0 * PI)).floor() as i64 + 1;
    let m_hi = ((hi - PI) / (2.0 * PI)).ceil() as i64 - 1;
    let count = (m_hi - m_lo + 1).max(0) as i32;
    if delta < 0.0 {
        count
    } else {
        -count
    }
}

fn nyquist_count(
    l: &Lti,
    spec: &Spectrum,
    s: &Sampled,
    phase: &[PhaseCrossing],
) -> Option<Nyquist> {
    let (p_unstable, boundary, origin) = spec.census();
    if boundary != origin {
        return None; // poles on the axis away from s = 0: not handled
    }
    let n = s.value.len();
    let (g_lo, g_hi) = (s.value[0], s.value[n - 1]);
    let mut enc: i32 = 0;
    // ω ∈ [−ω_lo, ω_lo], bypassing s = 0 to the right: from conj(L_lo) to L_lo,
    // turning by ≈ −n₀π.
    if g_lo.norm() > 1.0 {
        let phi = g_lo.arg();
        let target = -(origin as f64) * PI;
        let k = ((target - 2.0 * phi) / (2.0 * PI)).round();
        let delta = 2.0 * phi + 2.0 * PI * k;
        enc += ray_passes(-phi, delta);
    } else if origin > 0 {
        return None; // the grid does not reach the asymptote
    }
    for c in phase {
        if c.gm_db < 0.0 {
            let nyquist_point = l.is_discrete() && (c.hz - hz(s.omega[n - 1])).abs() == 0.0;
            let weight = if nyquist_point { 1 } else { 2 };
            enc += weight * i32::from(c.direction);
        }
    }
    if !l.is_discrete() && g_hi.norm() >= 1.0 {
        return None; // the arc at infinity does not collapse inside |L| < 1
    }
    Some(Nyquist {
        encirclements: enc,
        open_loop_unstable: p_unstable,
        poles_at_origin: origin,
        predicted_unstable: p_unstable as i32 + enc,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::loops::Loop;
    use nalgebra::DMatrix;

    fn tf2(num: [f64; 3], den: [f64; 3]) -> Lti {
        Lti::quadratic(num, den, None).unwrap()
    }

    #[test]
    fn textbook_loop_has_the_closed_form_margins() {
        // L = K / (s (s + 1)^2): phase crossover at ω = 1, |L| = K/2.
        let k = 0.5;
        let l = tf2([0.0, 0.0, k], [1.0, 2.0, 1.0])
            .series(&tf2([0.0, 0.0, 1.0], [0.0, 1.0, 0.0]))
            .unwrap();
        let m = margins(&l).unwrap();
        assert!(m.stable);
        assert_eq!(m.phase_crossings.len(), 1);
        assert!((m.gm_upper_db.unwrap() - 20.0 * (2.0 / k).log10()).abs() < 1e-10);
        assert!((m.gm_upper_hz.unwrap() - 1.0 / (2.0 * PI)).abs() < 1e-12);
        assert_eq!(m.gm_lower_db, None);
        // Gain crossover: ω (1 + ω²) = K
        let w = m.crossover_hz.unwrap() * 2.0 * PI;
        assert!((w * (1.0 + w * w) - k).abs() < 1e-12);
        let want_pm = 180.0 - 90.0 - 2.0 * w.atan().to_degrees();
        assert!((m.pm_deg.unwrap() - want_pm).abs() < 1e-9);
        assert!((m.delay_margin_s.unwrap() - want_pm.to_radians() / w).abs() < 1e-9);
        let ny = m.nyquist.unwrap();
        assert_eq!((ny.predicted_unstable, ny.poles_at_origin), (0, 1));
        // Beyond the gain margin it is unstable, and the count says so.
        let m = margins(&l.scaled(5.0)).unwrap();
        assert!(!m.stable);
        assert_eq!(
            m.nyquist.unwrap().predicted_unstable,
            m.closed_loop_unstable as i32
        );
        assert_eq!(m.closed_loop_unstable, 2);
    }

    #[test]
    fn conditionally_stable_loop_has_both_gain_margins() {
        // L = K (s + 1)^2 / s^3: unstable at low gain, stable at high gain.
        // Phase crossover at ω = 1 with |L| = 2K: stable for K > 1/2.
        let l = tf2([1.0, 2.0, 1.0], [1.0, 0.0, 0.0])
            .series(&tf2([0.0, 0.0, 1.0], [0.0, 1.0, 0.0]))
            .unwrap()
            .scaled(2.0);
        let m = margins(&l).unwrap();
        assert!(m.stable);
        assert!((m.gm_lower_db.unwrap() + 20.0 * 4f64.log10()).abs() < 1e-9);
        assert_eq!(m.gm_upper_db, None);
        assert_eq!(m.nyquist.unwrap().predicted_unstable, 0);
        let m = margins(&l.scaled(0.1)).unwrap();
        assert!(!m.stable);
        assert_eq!(
            m.nyquist.unwrap().predicted_unstable,
            m.closed_loop_unstable as i32
        );
    }

    #[test]
    fn discrete_nyquist_point_is_a_phase_crossover() {
        // L = K z⁻¹ (one-sample delay of a gain): L(−1) = −K.
        let l = Lti::new(
            DMatrix::zeros(1, 1),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::from_element(1, 1, 0.5),
            DMatrix::zeros(1, 1),
            Some(1e-3),
        )
        .unwrap();
        let m = margins(&l).unwrap();
        assert!(m.stable);
        assert!((m.gm_upper_db.unwrap() - 20.0 * 2f64.log10()).abs() < 1e-12);
        assert!((m.gm_upper_hz.unwrap() - 500.0).abs() < 1e-9);
        let m = margins(&l.scaled(4.0)).unwrap();
        assert!(!m.stable);
        assert_eq!(m.nyquist.unwrap().predicted_unstable, 1);
    }

    #[test]
    fn every_start_loop_agrees_with_its_nyquist_count() {
        let p = Params::start();
        for name in Loop::ALL {
            for spec in LoopSpec::settings(name) {
                let m = loop_margins(&p, &spec).unwrap();
                let ny = m.detail.nyquist.expect("Nyquist count formed");
                assert_eq!(
                    ny.predicted_unstable, m.detail.closed_loop_unstable as i32,
                    "{spec:?}: {m:?}"
                );
                assert_eq!(m.stable, ny.predicted_unstable == 0, "{spec:?}");
            }
        }
    }
}
