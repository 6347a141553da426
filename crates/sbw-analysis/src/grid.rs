//! The frequency grid crossings are searched on: logarithmic, densified
//! around lightly damped poles, then refined adaptively where the response
//! turns fast. Crossings are only *bracketed* on the grid; their
//! frequencies come from root-finding ([`super::roots::brent`]).
//!
//! Range: continuous `[ω_lo, ω_hi]` with `ω_lo = min(10⁻², 10⁻² |s|_min)`
//! and `ω_hi = max(10⁴, 10² |s|_max)` over the non-zero poles `s` of the
//! model and of its closed loop (discrete poles mapped by `s = ln z / T`);
//! discrete `[ω_lo, π/T]` (the Nyquist frequency included).
//!
//! Density: [`POINTS_PER_DECADE`] log-spaced points; 25 extra points across
//! `ω_n (1 ± 3ζ)` of every pole with damping `ζ < 0.3`; then, between
//! neighbours whose response differs by more than [`MAX_PHASE_STEP_DEG`] in
//! phase or [`MAX_LOG_GAIN_STEP`] in `ln |G|`, geometric midpoints are
//! inserted (at most [`MAX_REFINE_DEPTH`] halvings). A feature narrower
//! than the final spacing that changes the response by less than those
//! steps (a zero with `ζ ≲ 10⁻³` between two poles) can still hide two
//! crossings in one interval; the Nyquist count of [`super::margins`]
//! cross-checks the result against the eigenvalues.

use nalgebra::Complex;

use super::lti::Lti;
use super::AnalysisError;

/// Base density of the log grid.
pub const POINTS_PER_DECADE: usize = 100;
/// Refinement threshold on the phase step between neighbours \[deg\].
pub const MAX_PHASE_STEP_DEG: f64 = 10.0;
/// Refinement threshold on the step of `ln |G|` between neighbours.
pub const MAX_LOG_GAIN_STEP: f64 = 0.25;
/// At most this many interval halvings.
pub const MAX_REFINE_DEPTH: u32 = 10;

/// A sampled SISO frequency response, sorted by frequency.
#[derive(Clone, Debug)]
pub struct Sampled {
    /// Frequencies [rad/s], increasing.
    pub omega: Vec<f64>,
    /// `G(jω)` or `G(e^{jωT})`.
    pub value: Vec<Complex<f64>>,
}

/// The s-plane images of the poles of a model: `s = ln z / T` for a
/// discrete model.
fn s_plane(l: &Lti, poles: &[Complex<f64>]) -> Vec<Complex<f64>> {
    match l.dt {
        None => poles.to_vec(),
        Some(t) => poles
            .iter()
            .filter(|z| z.norm() > 0.0)
            .map(|z| z.ln() / t)
            .collect(),
    }
}

/// Evaluate a SISO response, nudging off a pole that lies exactly on the
/// frequency axis.
pub fn eval_siso(l: &Lti, omega: f64) -> Result<Complex<f64>, AnalysisError> {
    match l.freqresp_siso(omega) {
        Err(AnalysisError::AtPole) => l.freqresp_siso(omega * (1.0 + 1e-9)),
        other => other,
    }
}

/// The grid's frequencies for `l`, given the poles of `l` and of its closed
/// loop (module docs), before adaptive refinement.
pub fn frequencies(l: &Lti, poles: &[Complex<f64>]) -> Vec<f64> {
    let s = s_plane(l, poles);
    let mags: Vec<f64> = s
        .iter()
        .map(|v| v.norm())
        .filter(|m| *m > 1e-9 && m.is_finite())
        .collect();
    let min = mags.iter().copied().fold(f64::INFINITY, f64::min);
    let max = mags.iter().copied().fold(0.0, f64::max);
    let lo = if min.is_finite() {
        (1e-2 * min).min(1e-2)
    } else {
        1e-2
    };
    let hi = match l.dt {
        None => (1e2 * max).clamp(1e4, 1e9),
        Some(t) => core::f64::consts::PI / t,
    };
    let decades = (hi / lo).log10();
    let n = ((decades * POINTS_PER_DECADE as f64).ceil() as usize).max(2);
    let mut w: Vec<f64> = (0..=n)
        .map(|i| lo * (hi / lo).powf(i as f64 / n as f64))
        .collect();
    for v in &s {
        let wn = v.norm();
        if !(wn > 0.0) || v.im <= 0.0 {
            continue;
        }
        let zeta = (-v.re / wn).max(1e-4);
        if zeta < 0.3 {
            for k in -12i32..=12 {
                let x = wn * (1.0 + 0.25 * zeta * f64::from(k));
                if x > lo && x < hi {
                    w.push(x);
                }
            }
        }
    }
    w.sort_by(f64::total_cmp);
    w.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs());
    // The last point is exactly hi (π/T for a discrete model).
    if let Some(last) = w.last_mut() {
        *last = hi;
    }
    w
}

fn needs_split(a: Complex<f64>, b: Complex<f64>) -> bool {
    let dphi = (b / a).arg().abs().to_degrees();
    let dlog = (b.norm().ln() - a.norm().ln()).abs();
    !(dphi <= MAX_PHASE_STEP_DEG && dlog <= MAX_LOG_GAIN_STEP)
}

/// Sample `l` on its grid ([`frequencies`]) and refine adaptively.
pub fn sample(l: &Lti, poles: &[Complex<f64>]) -> Result<Sampled, AnalysisError> {
    let w = frequencies(l, poles);
    let mut omega = Vec::with_capacity(w.len() * 2);
    let mut value = Vec::with_capacity(w.len() * 2);
    let g: Vec<Complex<f64>> = w
        .iter()
        .map(|&x| eval_siso(l, x))
        .collect::<Result<_, _>>()?;
    omega.push(w[0]);
    value.push(g[0]);
    for i in 1..w.len() {
        refine(
            l,
            (w[i - 1], g[i - 1]),
            (w[i], g[i]),
            0,
            &mut omega,
            &mut value,
        )?;
    }
    Ok(Sampled { omega, value })
}

/// Push the points strictly after `a` up to and including `b`, splitting
/// the interval while the response turns fast.
fn refine(
    l: &Lti,
    a: (f64, Complex<f64>),
    b: (f64, Complex<f64>),
    depth: u32,
    omega: &mut Vec<f64>,
    value: &mut Vec<Complex<f64>>,
) -> Result<(), AnalysisError> {
    if depth < MAX_REFINE_DEPTH && needs_split(a.1, b.1) {
        let wm = (a.0 * b.0).sqrt();
        let gm = eval_siso(l, wm)?;
        refine(l, a, (wm, gm), depth + 1, omega, value)?;
        refine(l, (wm, gm), b, depth + 1, omega, value)?;
    } else {
        omega.push(b.0);
        value.push(b.1);
    }
    Ok(())
}
