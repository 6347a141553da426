//! The H1 frequency-response estimate with its coherence, and the coherence
//! gate of paper §II.C.
//!
//! `H1[k] = S_uy[k] / S_uu[k]` and `γ²[k] = |S_uy[k]|² / (S_uu[k] S_yy[k])`
//! from the Welch spectra of [`super::welch`](mod@super::welch) (`S_uy = csd(u, y)`, conjugate
//! on the input). H1 is unbiased for noise on the output `y` and biased
//! towards zero, by the factor `S_uu / (S_uu + N_uu)`, for noise `N_uu` on the
//! input `u`: the gate `γ² ≥ 0.95` bounds that bias by 5 % per bin, and the
//! experiments should keep the input's signal-to-noise ratio far higher
//! (see [`super`] for what that means for the confidence intervals).

use nalgebra::Complex;

use super::welch::{check_inputs, spectra, Welch};
use super::SysIdError;

/// An H1 estimate: per bin the frequency, `H1`, `γ²` and the spectra.
#[derive(Clone, Debug, PartialEq)]
pub struct Frf {
    /// Sampling frequency of the data \[Hz\].
    pub fs: f64,
    /// Bin frequencies \[Hz\] (`0 ..= fs/2`).
    pub freqs: Vec<f64>,
    /// `H1 = S_uy / S_uu` (NaN where `S_uu = 0`).
    pub h: Vec<Complex<f64>>,
    /// Magnitude-squared coherence `γ²` (NaN where a spectrum is zero).
    pub coherence: Vec<f64>,
    /// Input auto-spectrum `S_uu`.
    pub s_uu: Vec<f64>,
    /// Output auto-spectrum `S_yy`.
    pub s_yy: Vec<f64>,
    /// Cross-spectrum `S_uy = mean(conj(U) Y)`.
    pub s_uy: Vec<Complex<f64>>,
    /// Number of Welch segments averaged.
    pub segments: usize,
    /// The bin-to-bin correlation of the estimation errors: `ρ[q − 1]` is
    /// the correlation between the errors of `H1` at bins `k` and `k + q`,
    /// `q = 1, 2, …` while `ρ ≥ 1e-4` (at most 16 lags), for input and noise
    /// locally white. With `C_d(q) = Σ_i w[i] w[i − d] e^{−j2π q i/N}`
    /// (the window overlapping its copy `d` samples later) and `K` segments
    /// at hop `h`:
    /// `ρ(q) = Σ_d c_d |C_d(q)|² / Σ_d c_d |C_d(0)|²`, `d = 0, h, 2h, … < L`,
    /// `c_0 = K`, `c_{ih} = 2 (K − i)` (the segment pairs that overlap by
    /// `d`). One Hann segment: 4/9 and 1/36; Hann with 50 % overlap and many
    /// segments: 0.459 and 0.039; boxcar without overlap: none. Used by the
    /// fit's covariance.
    pub lag_correlation: Vec<f64>,
}

/// Most lags of [`Frf::lag_correlation`].
pub const MAX_LAGS: usize = 16;

/// `C_d(q) = Σ_i w[i] w[i − d] e^{−j2π q i/N}` (the window overlapping
/// itself shifted by `d` samples).
fn overlap_dft(w: &[f64], d: usize, q: usize, nfft: usize) -> Complex<f64> {
    let mut acc = Complex::new(0.0, 0.0);
    for i in d..w.len() {
        let ph = -2.0 * core::f64::consts::PI * ((q * i) % nfft) as f64 / nfft as f64;
        acc += Complex::new(libm::cos(ph), libm::sin(ph)) * (w[i] * w[i - d]);
    }
    acc
}

/// Correlation of the H1 errors between bins `q` apart, for `k` segments
/// with hop `hop` (see [`Frf::lag_correlation`]).
fn lag_correlation(w: &[f64], nfft: usize, hop: usize, k: usize) -> Vec<f64> {
    // Segment pairs (m, m') overlap by d = |m − m'| hop samples; there are
    // k − |m − m'| such pairs of each sign.
    let pairs: Vec<(usize, f64)> = (0..k)
        .map(|i| {
            (
                i * hop,
                if i == 0 {
                    k as f64
                } else {
                    2.0 * (k - i) as f64
                },
            )
        })
        .take_while(|&(d, _)| d < w.len())
        .collect();
    let power = |q: usize| -> f64 {
        pairs
            .iter()
            .map(|&(d, c)| c * overlap_dft(w, d, q, nfft).norm_sqr())
            .sum()
    };
    let p0 = power(0);
    let mut out = Vec::new();
    for q in 1..=MAX_LAGS.min(nfft / 2) {
        let c = power(q) / p0;
        if !(c >= 1e-4) {
            break;
        }
        out.push(c);
    }
    out
}

/// H1 and coherence of the input `u` and output `y`, sampled together at
/// `cfg.fs`.
///
/// Errors: [`SysIdError::InvalidOption`], [`SysIdError::LengthMismatch`],
/// [`SysIdError::TooShort`] (fewer samples than `nperseg`),
/// [`SysIdError::NonFinite`].
pub fn h1(u: &[f64], y: &[f64], cfg: &Welch) -> Result<Frf, SysIdError> {
    check_inputs(u, y, cfg)?;
    let s = spectra(u, y, cfg)?;
    let coherence = s.coherence();
    let h = s
        .s_xy
        .iter()
        .zip(&s.s_xx)
        .map(|(xy, xx)| xy / *xx)
        .collect();
    Ok(Frf {
        fs: cfg.fs,
        freqs: s.freqs,
        h,
        coherence,
        s_uu: s.s_xx,
        s_yy: s.s_yy,
        s_uy: s.s_xy,
        segments: s.segments,
        lag_correlation: lag_correlation(
            &cfg.window.values(cfg.nperseg),
            cfg.fft_len(),
            cfg.nperseg - cfg.overlap(),
            s.segments,
        ),
    })
}

impl Frf {
    /// Number of bins.
    #[must_use]
    pub fn len(&self) -> usize {
        self.freqs.len()
    }

    /// `true` when there are no bins.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.freqs.is_empty()
    }

    /// Whether bin `k` passes the coherence gate: `γ² ≥ threshold` (a NaN
    /// coherence never passes) and a finite `H1`.
    #[must_use]
    pub fn passes(&self, k: usize, threshold: f64) -> bool {
        self.coherence[k] >= threshold && self.h[k].re.is_finite() && self.h[k].im.is_finite()
    }

    /// Indices of the bins with `f_min ≤ f ≤ f_max`, `f > 0` (the models
    /// have a pole at `s = 0`) that pass the coherence gate.
    #[must_use]
    pub fn passing(&self, threshold: f64, f_min: f64, f_max: f64) -> Vec<usize> {
        (0..self.len())
            .filter(|&k| {
                let f = self.freqs[k];
                f > 0.0 && f >= f_min && f <= f_max && self.passes(k, threshold)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sysid::Window;
    use sbw_core::rng::SplitMix64;

    #[test]
    fn hann_lag_correlation() {
        // One segment: |DFT of w²|² ratios, 4/9 and 1/36.
        let c = lag_correlation(&Window::Hann.values(256), 256, 128, 1);
        assert_eq!(c.len(), 2);
        assert!((c[0] - 4.0 / 9.0).abs() < 1e-12);
        assert!((c[1] - 1.0 / 36.0).abs() < 1e-12);
        // 57 segments at 50 % overlap (numpy: 0.458732, 0.039279).
        let c = lag_correlation(&Window::Hann.values(1024), 1024, 512, 57);
        assert!((c[0] - 0.458_732).abs() < 1e-6, "{c:?}");
        assert!((c[1] - 0.039_279).abs() < 1e-6, "{c:?}");
        assert!(lag_correlation(&Window::Boxcar.values(256), 256, 256, 9).is_empty());
    }

    #[test]
    fn h1_of_a_gain_and_delay_is_exact_and_coherent() {
        let mut r = SplitMix64::new(5);
        let u: Vec<f64> = (0..8192).map(|_| r.normal()).collect();
        // y[i] = 2 u[i]: H1 = 2 and γ² = 1 at every bin.
        let y: Vec<f64> = u.iter().map(|v| 2.0 * v).collect();
        let frf = h1(&u, &y, &Welch::new(1000.0, 512)).unwrap();
        for k in 0..frf.len() {
            assert!((frf.h[k] - Complex::new(2.0, 0.0)).norm() < 1e-12);
            assert!((frf.coherence[k] - 1.0).abs() < 1e-12);
        }
        assert_eq!(frf.passing(0.95, 0.0, f64::INFINITY).len(), frf.len() - 1);
        // Δf = 1000/512 Hz: bins 52 ..= 102 lie in [100, 200] Hz.
        assert_eq!(frf.passing(0.95, 100.0, 200.0).len(), 51);
    }
}
