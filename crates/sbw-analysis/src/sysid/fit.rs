//! Weighted least squares of `(J, b)` on the coherence-gated H1 bins, with
//! standard errors and 95 % confidence intervals.
//!
//! ## Criterion and weights
//!
//! Only bins `k ≥ 1` with `f_min ≤ f ≤ f_max`, a finite `H1` and
//! `γ² ≥ coherence_min` (default 0.95, paper §II.C) are used. Each bin has
//! the weight
//!
//! ```text
//! w_k = γ̄²_k / (1 − γ̄²_k),   1 − γ̄²_k = mean_{|i−k| ≤ m} (1 − γ²_i)   (floored at 1e-12)
//! ```
//!
//! the inverse of the normalised variance of the H1 estimate: for `n_d`
//! averages `var(ln|H1|) ≈ var(∠H1) ≈ (1 − γ²) / (2 n_d γ²)` (Bendat &
//! Piersol), so the weighted rows are equally noisy. The weight uses the
//! coherence averaged over the `2m + 1` neighbouring bins (`m = 4` by
//! default, [`FitOptions::weight_smoothing`]), the local noise level: a
//! bin's own estimated γ² is correlated with its own error (noise that
//! happens to raise `|S_uy|` raises both γ² and `|H1|`), and weighting by it
//! biases the gain upwards — on the simulated tests by about one standard
//! error. The gate still uses each bin's own γ².
//!
//! * [`Criterion::GainPhase`] (default, the paper's "weighted least squares
//!   on gain and phase"): minimise
//!   `Σ_k w_k [ (ln|H1_k| − ln|M_k(θ)|)² + (∠H1_k − ∠M_k(θ))² ] = Σ_k w_k |ln(H1_k / M_k(θ))|²`
//!   (log gain in nepers, phase in radians, principal branch of the ratio)
//!   by Gauss–Newton with step halving, started from the linear solution.
//! * [`Criterion::Linear`]: every model is linear in `θ` after
//!   rearrangement, `T_k(H1_k) = J (jω_k)² + b (jω_k)` (see
//!   [`super::models`]; the reference test's small sampled-data terms in
//!   `1/J` are evaluated at the previous iterate, five repetitions), fitted
//!   on the real and imaginary parts with
//!   weights `w_k / |H1_k T'(H1_k)|²` — to first order in the estimation
//!   error the same criterion, solved in one step.
//!
//! ## Covariance and intervals
//!
//! With `Ã` the weighted Jacobian rows (`√w_k ∂r/∂θ`, two rows per bin: real
//! and imaginary part), `G = ÃᵀÃ` and the weighted residual sum of squares
//! `S = Σ_k w_k |r_k|²` at the solution:
//!
//! ```text
//! Cov(θ) = σ̂² G⁻¹ (Ãᵀ R Ã) G⁻¹,   σ̂² = S / (n − tr(G⁻¹ Ãᵀ R Ã)),
//! SE_i = √Cov_ii,   CI95_i = θ_i ± t_{0.975, ν} SE_i,   ν = n² / tr(R²) − 2,
//! ```
//!
//! where `n` is the number of rows and `R` the correlation of the row
//! errors: the window makes the errors of neighbouring bins correlated
//! ([`super::Frf::lag_correlation`], 0.46 and 0.04 for Hann with 50 %
//! overlap between bins one and two apart; applied to like parts, real with
//! real, imaginary with imaginary). With `R = I` these are the textbook `σ̂² = S/(n − 2)`,
//! `Cov = σ̂² G⁻¹`; ignoring the correlation would make the Hann intervals
//! about √2 ≈ 1.4 times too narrow. `σ̂²` is estimated from the residuals,
//! so model misfit widens the intervals; a *bias* common to all bins (input
//! noise in H1, spectral leakage at the lowest bins, the lumped model of
//! test (c) used too high in frequency) is not covered.

use nalgebra::Complex;

use super::frf::Frf;
use super::models::{BinCtx, Model};
use super::stats::t_quantile;
use super::SysIdError;

/// The fit criterion (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Criterion {
    /// Weighted least squares on log gain and phase (Gauss–Newton).
    #[default]
    GainPhase,
    /// Weighted linear least squares on the rearranged, linear form.
    Linear,
}

/// Fit settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitOptions {
    /// Coherence gate: only bins with `γ² ≥ coherence_min` (default 0.95).
    pub coherence_min: f64,
    /// Fewest bins that must pass the gate (default 10, at least 3).
    pub min_bins: usize,
    /// Lowest frequency used \[Hz\] (default 0; DC is never used).
    pub f_min: f64,
    /// Highest frequency used \[Hz\] (default ∞).
    pub f_max: f64,
    /// Criterion (default gain and phase).
    pub criterion: Criterion,
    /// Most Gauss–Newton iterations (default 100).
    pub max_iter: usize,
    /// Half-width `m` of the coherence smoothing in the weights (default 4,
    /// i.e. 9 bins; 0 = each bin's own γ²). See the module docs.
    pub weight_smoothing: usize,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            coherence_min: 0.95,
            min_bins: 10,
            f_min: 0.0,
            f_max: f64::INFINITY,
            criterion: Criterion::GainPhase,
            max_iter: 100,
            weight_smoothing: 4,
        }
    }
}

impl FitOptions {
    /// The same options restricted to `f_min ≤ f ≤ f_max`.
    #[must_use]
    pub const fn with_band(mut self, f_min: f64, f_max: f64) -> Self {
        self.f_min = f_min;
        self.f_max = f_max;
        self
    }

    /// The same options with coherence gate `threshold`.
    #[must_use]
    pub const fn with_coherence_min(mut self, threshold: f64) -> Self {
        self.coherence_min = threshold;
        self
    }

    /// Check the options.
    pub fn validate(&self) -> Result<(), SysIdError> {
        if !(self.coherence_min >= 0.0 && self.coherence_min <= 1.0) {
            return Err(SysIdError::InvalidOption {
                field: "coherence_min",
                reason: "must be in [0, 1]",
            });
        }
        if self.min_bins < 3 {
            return Err(SysIdError::InvalidOption {
                field: "min_bins",
                reason: "must be >= 3",
            });
        }
        if !(self.f_min >= 0.0 && self.f_max >= self.f_min) || self.f_min.is_infinite() {
            return Err(SysIdError::InvalidOption {
                field: "f_min/f_max",
                reason: "need 0 <= f_min <= f_max, f_min finite",
            });
        }
        if self.max_iter == 0 {
            return Err(SysIdError::InvalidOption {
                field: "max_iter",
                reason: "must be >= 1",
            });
        }
        Ok(())
    }
}

/// One identified parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// The estimate.
    pub value: f64,
    /// Its standard error.
    pub std_err: f64,
    /// The 95 % confidence interval `[lo, hi]`.
    pub ci95: [f64; 2],
}

impl Estimate {
    /// Whether `v` lies inside the 95 % interval.
    #[must_use]
    pub fn contains(&self, v: f64) -> bool {
        v >= self.ci95[0] && v <= self.ci95[1]
    }

    /// The estimate shifted by the exactly known `delta` (e.g. `−J_s` to
    /// turn the lumped `J_mot + J_s` of test (c) into `J_mot`); the standard
    /// error is unchanged.
    #[must_use]
    pub fn offset(self, delta: f64) -> Self {
        Estimate {
            value: self.value + delta,
            std_err: self.std_err,
            ci95: [self.ci95[0] + delta, self.ci95[1] + delta],
        }
    }
}

/// Data and fit at one bin used.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BinFit {
    /// Index into the [`Frf`].
    pub index: usize,
    /// Frequency \[Hz\].
    pub freq: f64,
    /// Measured H1.
    pub h: Complex<f64>,
    /// Fitted model response.
    pub model: Complex<f64>,
    /// Coherence γ².
    pub coherence: f64,
    /// Weight `γ² / (1 − γ²)`.
    pub weight: f64,
    /// Gain residual `ln|H1 / M|` \[Np\] (× 8.686 for dB).
    pub log_gain: f64,
    /// Phase residual `∠(H1 / M)` \[rad\].
    pub phase: f64,
}

/// An identified `(J, b)` with its statistics.
///
/// What `J` and `b` mean depends on the test: `J_mot`, `b_mot` for
/// passive, reference and motor-with-wheel; `J_mot + J_s`, `b_mot + b_s`
/// for the lumped motor test (see [`super::models`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Fit {
    /// The model fitted.
    pub model: Model,
    /// The criterion used.
    pub criterion: Criterion,
    /// Inertia \[kg m²\].
    pub j: Estimate,
    /// Viscous damping \[Nms/rad\].
    pub b: Estimate,
    /// Covariance of `(J, b)`.
    pub covariance: [[f64; 2]; 2],
    /// Number of bins used (after the coherence gate and the band).
    pub bins_used: usize,
    /// The bins used, with their residuals.
    pub bins: Vec<BinFit>,
    /// Residual variance `σ̂²` of the weighted rows.
    pub sigma2: f64,
    /// Effective degrees of freedom `ν` of the intervals.
    pub dof: f64,
    /// The quantile `t_{0.975, ν}` the intervals use.
    pub t95: f64,
    /// RMS gain residual over the bins used \[Np\].
    pub rms_log_gain: f64,
    /// RMS phase residual over the bins used \[rad\].
    pub rms_phase: f64,
    /// Gauss–Newton iterations (0 for the linear criterion).
    pub iterations: usize,
}

/// Floor of `1 − γ²` in the weights.
const MIN_INCOHERENCE: f64 = 1e-12;

/// The coherence of bin `k` for its weight: `1 − mean(1 − γ²)` over the
/// finite coherences of bins `k − m ..= k + m` (`m = half_width`, DC
/// excluded).
fn smoothed_coherence(frf: &Frf, k: usize, half_width: usize) -> f64 {
    let lo = k.saturating_sub(half_width).max(1);
    let hi = (k + half_width).min(frf.len() - 1);
    let (mut sum, mut n) = (0.0, 0usize);
    for g in &frf.coherence[lo..=hi] {
        if g.is_finite() {
            sum += 1.0 - g.min(1.0);
            n += 1;
        }
    }
    if n == 0 {
        frf.coherence[k]
    } else {
        1.0 - sum / n as f64
    }
}

struct Bin {
    index: usize,
    omega: f64,
    h: Complex<f64>,
    coherence: f64,
    weight: f64,
    ctx: BinCtx,
}

/// A 2×2 symmetric positive system, solved after scaling to unit diagonal.
/// Returns the inverse.
fn invert2(g: [[f64; 2]; 2]) -> Result<[[f64; 2]; 2], SysIdError> {
    let (a, b, d) = (g[0][0], g[0][1], g[1][1]);
    if !(a > 0.0 && d > 0.0 && a.is_finite() && d.is_finite() && b.is_finite()) {
        return Err(SysIdError::Singular);
    }
    let r = b / libm::sqrt(a * d);
    let det_scaled = 1.0 - r * r;
    if !(det_scaled > 1e-12) {
        return Err(SysIdError::Singular);
    }
    let det = a * d * det_scaled;
    Ok([[d / det, -b / det], [-b / det, a / det]])
}

fn mul2(m: &[[f64; 2]; 2], v: [f64; 2]) -> [f64; 2] {
    [
        m[0][0] * v[0] + m[0][1] * v[1],
        m[1][0] * v[0] + m[1][1] * v[1],
    ]
}

/// Residuals and Jacobian rows of a bin at `θ`: complex residual `r` and
/// complex derivatives of the *model* `∂m/∂θ` (so `∂r/∂θ = −∂m/∂θ`), plus
/// the row weight.
/// For the linear criterion `prev` is the iterate at which the target's
/// small `1/J` terms are evaluated.
fn rows(
    model: &Model,
    crit: Criterion,
    bin: &Bin,
    theta: [f64; 2],
    prev: [f64; 2],
) -> (Complex<f64>, [Complex<f64>; 2], f64) {
    let s = bin.ctx.s;
    match crit {
        Criterion::Linear => {
            let p = s * s * theta[0] + s * theta[1];
            let (t, scale) = model.target(bin.h, &bin.ctx, prev);
            (t - p, [s * s, s], bin.weight / (scale * scale))
        }
        Criterion::GainPhase => {
            let (m, grad) = model.eval(theta[0], theta[1], &bin.ctx);
            let r = (bin.h / m).ln();
            (r, [grad[0] / m, grad[1] / m], bin.weight)
        }
    }
}

fn cost(model: &Model, crit: Criterion, bins: &[Bin], theta: [f64; 2]) -> f64 {
    bins.iter()
        .map(|b| {
            let (r, _, w) = rows(model, crit, b, theta, theta);
            w * r.norm_sqr()
        })
        .sum()
}

/// Normal equations `G δ = g` of the weighted rows at `θ`.
fn normal(
    model: &Model,
    crit: Criterion,
    bins: &[Bin],
    theta: [f64; 2],
    prev: [f64; 2],
) -> ([[f64; 2]; 2], [f64; 2]) {
    let mut g = [[0.0; 2]; 2];
    let mut rhs = [0.0; 2];
    for b in bins {
        let (r, a, w) = rows(model, crit, b, theta, prev);
        for part in 0..2 {
            let pick = |c: Complex<f64>| if part == 0 { c.re } else { c.im };
            let row = [pick(a[0]), pick(a[1])];
            let res = pick(r);
            for i in 0..2 {
                rhs[i] += w * row[i] * res;
                for j in 0..2 {
                    g[i][j] += w * row[i] * row[j];
                }
            }
        }
    }
    (g, rhs)
}

/// Solve the linear criterion: one step, repeated a few times when the
/// target has `1/J` terms (the reference test's sampled-data corrections,
/// ~1e-3 relative, so each repetition gains three digits).
fn solve_linear(model: &Model, bins: &[Bin]) -> Result<[f64; 2], SysIdError> {
    let repeats = match model.test {
        super::models::Test::Reference(_) => 5,
        _ => 1,
    };
    let mut theta = [0.0, 0.0];
    for _ in 0..repeats {
        let (g, rhs) = normal(model, Criterion::Linear, bins, [0.0, 0.0], theta);
        let gi = invert2(g)?;
        theta = mul2(&gi, rhs);
    }
    Ok(theta)
}

/// Gauss–Newton with step halving on the gain/phase criterion.
fn solve_gain_phase(
    model: &Model,
    bins: &[Bin],
    start: [f64; 2],
    max_iter: usize,
) -> Result<([f64; 2], usize), SysIdError> {
    let crit = Criterion::GainPhase;
    let mut theta = start;
    let mut c0 = cost(model, crit, bins, theta);
    if !c0.is_finite() {
        return Err(SysIdError::NoConvergence { iterations: 0 });
    }
    for it in 1..=max_iter {
        let (g, rhs) = normal(model, crit, bins, theta, theta);
        let gi = invert2(g)?;
        let delta = mul2(&gi, rhs);
        let mut t = 1.0;
        let mut accepted = None;
        while t > 1e-12 {
            let cand = [theta[0] + t * delta[0], theta[1] + t * delta[1]];
            let c1 = cost(model, crit, bins, cand);
            if c1 <= c0 {
                accepted = Some((cand, c1));
                break;
            }
            t *= 0.5;
        }
        let Some((cand, c1)) = accepted else {
            // No descent along the Gauss–Newton direction: at the minimum to
            // working precision.
            return Ok((theta, it));
        };
        // Size of the step in residual units (‖Ã δ‖) and relative to θ.
        let step2 = t
            * t
            * (delta[0] * (g[0][0] * delta[0] + g[0][1] * delta[1])
                + delta[1] * (g[1][0] * delta[0] + g[1][1] * delta[1]));
        let rel = (t * delta[0] / theta[0].abs().max(f64::MIN_POSITIVE))
            .abs()
            .max((t * delta[1] / theta[1].abs().max(f64::MIN_POSITIVE)).abs());
        theta = cand;
        let small = step2 <= 1e-20 * c0.max(f64::MIN_POSITIVE) || rel <= 1e-13;
        c0 = c1;
        if small {
            return Ok((theta, it));
        }
    }
    Err(SysIdError::NoConvergence {
        iterations: max_iter,
    })
}

/// Fit the model of a test to an H1 estimate (module docs for the
/// criterion, weights and intervals).
///
/// Errors: [`SysIdError::InvalidOption`] (options or model parameters),
/// [`SysIdError::TooFewBins`] when fewer than `min_bins` bins pass the
/// coherence gate in the band ("excitation too weak to identify"),
/// [`SysIdError::Singular`] when the bins cannot separate `J` from `b`,
/// [`SysIdError::NoConvergence`], and [`SysIdError::NonPhysical`] when the
/// fitted inertia is not positive or a result is not finite.
pub fn fit(frf: &Frf, model: &Model, opts: &FitOptions) -> Result<Fit, SysIdError> {
    opts.validate()?;
    model.validate()?;
    let ts = 1.0 / frf.fs;
    let idx = frf.passing(opts.coherence_min, opts.f_min, opts.f_max);
    if idx.len() < opts.min_bins {
        return Err(SysIdError::TooFewBins {
            passed: idx.len(),
            required: opts.min_bins,
            threshold: opts.coherence_min,
        });
    }
    let bins: Vec<Bin> = idx
        .iter()
        .map(|&k| {
            let omega = 2.0 * core::f64::consts::PI * frf.freqs[k];
            let g = frf.coherence[k];
            let gs = smoothed_coherence(frf, k, opts.weight_smoothing);
            Bin {
                index: k,
                omega,
                h: frf.h[k],
                coherence: g,
                weight: gs / (1.0 - gs).max(MIN_INCOHERENCE),
                ctx: model.ctx(omega, ts),
            }
        })
        .collect();

    let lin = solve_linear(model, &bins)?;
    let (theta, iterations) = match opts.criterion {
        Criterion::Linear => (lin, 0),
        Criterion::GainPhase => solve_gain_phase(model, &bins, lin, opts.max_iter)?,
    };
    let crit = opts.criterion;

    // Covariance with the window's bin-to-bin error correlation.
    let mut g = [[0.0; 2]; 2];
    let mut bmat = [[0.0; 2]; 2];
    let mut ssr = 0.0;
    let mut wrows: Vec<[[f64; 2]; 2]> = Vec::with_capacity(bins.len()); // [part][param]
    for b in &bins {
        let (r, a, w) = rows(model, crit, b, theta, theta);
        ssr += w * r.norm_sqr();
        let sw = libm::sqrt(w);
        let row = [[sw * a[0].re, sw * a[1].re], [sw * a[0].im, sw * a[1].im]];
        for part in &row {
            for i in 0..2 {
                for j in 0..2 {
                    g[i][j] += part[i] * part[j];
                }
            }
        }
        wrows.push(row);
    }
    let n = 2.0 * bins.len() as f64;
    let mut tr_r2 = n;
    for i in 0..2 {
        for j in 0..2 {
            bmat[i][j] = g[i][j];
        }
    }
    let lags = &frf.lag_correlation;
    for a in 0..bins.len() {
        for c in (a + 1)..bins.len() {
            let m = bins[c].index - bins[a].index;
            if m > lags.len() {
                break;
            }
            let rho = lags[m - 1];
            tr_r2 += 4.0 * rho * rho;
            for (x, y) in wrows[a].iter().zip(&wrows[c]) {
                for i in 0..2 {
                    for j in 0..2 {
                        bmat[i][j] += rho * (x[i] * y[j] + y[i] * x[j]);
                    }
                }
            }
        }
    }
    let gi = invert2(g)?;
    // G⁻¹ B and its trace.
    let mut gib = [[0.0; 2]; 2];
    for i in 0..2 {
        for j in 0..2 {
            gib[i][j] = gi[i][0] * bmat[0][j] + gi[i][1] * bmat[1][j];
        }
    }
    let tr_pr = gib[0][0] + gib[1][1];
    let sigma2 = ssr / (n - tr_pr).max(1.0);
    let mut cov = [[0.0; 2]; 2];
    for i in 0..2 {
        for j in 0..2 {
            cov[i][j] = sigma2 * (gib[i][0] * gi[0][j] + gib[i][1] * gi[1][j]);
        }
    }
    let dof = (n * n / tr_r2 - 2.0).max(1.0);
    let t95 = t_quantile(0.975, dof);
    let est = |v: f64, var: f64| {
        let se = libm::sqrt(var.max(0.0));
        Estimate {
            value: v,
            std_err: se,
            ci95: [v - t95 * se, v + t95 * se],
        }
    };
    let j = est(theta[0], cov[0][0]);
    let b = est(theta[1], cov[1][1]);
    if !(theta[0] > 0.0)
        || !theta[1].is_finite()
        || !j.std_err.is_finite()
        || !b.std_err.is_finite()
    {
        return Err(SysIdError::NonPhysical {
            j: theta[0],
            b: theta[1],
        });
    }

    let mut sg = 0.0;
    let mut sp = 0.0;
    let out: Vec<BinFit> = bins
        .iter()
        .map(|bin| {
            let (m, _) = model.eval(theta[0], theta[1], &bin.ctx);
            let r = (bin.h / m).ln();
            sg += r.re * r.re;
            sp += r.im * r.im;
            BinFit {
                index: bin.index,
                freq: bin.omega / (2.0 * core::f64::consts::PI),
                h: bin.h,
                model: m,
                coherence: bin.coherence,
                weight: bin.weight,
                log_gain: r.re,
                phase: r.im,
            }
        })
        .collect();
    let nb = out.len() as f64;
    Ok(Fit {
        model: *model,
        criterion: crit,
        j,
        b,
        covariance: cov,
        bins_used: out.len(),
        bins: out,
        sigma2,
        dof,
        t95,
        rms_log_gain: libm::sqrt(sg / nb),
        rms_phase: libm::sqrt(sp / nb),
        iterations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sysid::models::{Rate, ReferenceLaw, WheelSide};
    use crate::sysid::InputHold;
    use sbw_core::params::Params;

    /// An H1 estimate that is exactly `model` at (j, b), coherence `coh`.
    fn exact_frf(model: &Model, j: f64, b: f64, coh: f64) -> Frf {
        let fs = 1000.0;
        let n = 2048;
        let freqs: Vec<f64> = (0..=n / 2).map(|k| k as f64 * fs / n as f64).collect();
        let h: Vec<Complex<f64>> = freqs
            .iter()
            .map(|&f| model.response(j, b, f, 1.0 / fs))
            .collect();
        let len = freqs.len();
        Frf {
            fs,
            freqs,
            h,
            coherence: vec![coh; len],
            s_uu: vec![1.0; len],
            s_yy: vec![1.0; len],
            s_uy: vec![Complex::new(1.0, 0.0); len],
            segments: 10,
            lag_correlation: vec![4.0 / 9.0, 1.0 / 36.0],
        }
    }

    fn models() -> Vec<Model> {
        let p = Params::start();
        let wheel = WheelSide::from_plant(&p.plant);
        let law = ReferenceLaw::new(12.0, 0.2).with_bar_damping(0.5);
        vec![
            Model::passive(),
            Model::passive().with_hold(InputHold::Zoh { delay_samples: 1 }),
            Model::reference(12.0, 0.2),
            Model::reference_law(law),
            Model::reference_law(law.with_rate(Rate::BackwardDifference)),
            Model::motor(),
            Model::motor_with_wheel(wheel),
        ]
    }

    #[test]
    fn exact_data_give_the_parameters_back() {
        let (j, b) = (0.0071, 0.043);
        for model in models() {
            for crit in [Criterion::GainPhase, Criterion::Linear] {
                let frf = exact_frf(&model, j, b, 0.99);
                let mut o = FitOptions::default().with_band(2.0, 80.0);
                o.criterion = crit;
                let fit = fit(&frf, &model, &o).unwrap();
                assert!((fit.j.value / j - 1.0).abs() < 1e-9, "{model:?} {crit:?}");
                assert!((fit.b.value / b - 1.0).abs() < 1e-8, "{model:?} {crit:?}");
                assert!(fit.rms_log_gain < 1e-9 && fit.rms_phase < 1e-9);
                assert_eq!(fit.bins_used, fit.bins.len());
                // Exact data: a degenerate interval (rounding-level width).
                assert!(fit.j.std_err < 1e-9 * j && fit.b.std_err < 1e-8 * b);
            }
        }
    }

    #[test]
    fn gate_band_and_min_bins() {
        let model = Model::passive();
        let mut frf = exact_frf(&model, 0.005, 0.05, 0.99);
        // Coherence below the gate everywhere but 12 bins.
        for (k, c) in frf.coherence.iter_mut().enumerate() {
            if !(100..112).contains(&k) {
                *c = 0.9;
            }
        }
        let fit = fit(&frf, &model, &FitOptions::default()).unwrap();
        assert_eq!(fit.bins_used, 12);
        assert!(fit.bins.iter().all(|b| (100..112).contains(&b.index)));
        let o = FitOptions {
            min_bins: 13,
            ..FitOptions::default()
        };
        assert_eq!(
            super::fit(&frf, &model, &o).unwrap_err(),
            SysIdError::TooFewBins {
                passed: 12,
                required: 13,
                threshold: 0.95
            }
        );
        let o = FitOptions::default().with_coherence_min(0.8);
        assert_eq!(super::fit(&frf, &model, &o).unwrap().bins_used, 1024);
    }

    #[test]
    fn zero_weights_are_singular_and_negative_inertia_is_refused() {
        let model = Model::passive();
        let frf = exact_frf(&model, 0.005, 0.05, 0.0);
        let o = FitOptions::default().with_coherence_min(0.0);
        assert_eq!(fit(&frf, &model, &o).unwrap_err(), SysIdError::Singular);
        // Data of a "negative inertia": not physical, refused.
        let frf = exact_frf(&model, -0.005, 0.05, 0.99);
        assert!(matches!(
            fit(&frf, &model, &FitOptions::default().with_band(2.0, 80.0)),
            Err(SysIdError::NonPhysical { .. })
        ));
    }

    #[test]
    fn interval_width_follows_the_residuals() {
        // Multiplicative noise on exact data: the interval must widen with
        // it, and the standard error must scale linearly.
        let (j, b) = (0.005, 0.05);
        let model = Model::passive();
        let mut widths = Vec::new();
        for amp in [1e-4, 1e-3] {
            let mut frf = exact_frf(&model, j, b, 0.99);
            let mut r = sbw_core::rng::SplitMix64::new(3);
            for h in frf.h.iter_mut() {
                *h *= Complex::new(1.0 + amp * r.normal(), amp * r.normal());
            }
            let fit = fit(&frf, &model, &FitOptions::default().with_band(2.0, 80.0)).unwrap();
            widths.push(fit.j.std_err);
            assert!(fit.j.ci95[1] - fit.j.ci95[0] > 0.0);
            assert!((fit.t95 - 1.96).abs() < 0.05, "{}", fit.t95);
        }
        assert!((widths[1] / widths[0] - 10.0).abs() < 0.5, "{widths:?}");
        let e = Estimate {
            value: 0.02,
            std_err: 0.001,
            ci95: [0.018, 0.022],
        };
        let o = e.offset(-0.015);
        assert!((o.value - 0.005).abs() < 1e-15 && o.std_err == 0.001);
        assert!(o.contains(0.004) && !o.contains(0.008));
    }
}
