//! Welch auto- and cross-spectra in exactly the conventions of
//! `scipy.signal.csd`, `welch` and `coherence` (scipy ≥ 1.12, which computes
//! them with `ShortTimeFFT`; the legacy `_spectral_helper` gives the same
//! numbers).
//!
//! For real `x`, `y` of equal length `n`, segment length `L = nperseg`,
//! overlap `O`, hop `h = L − O` and FFT length `N = nfft ≥ L`:
//!
//! * segments `m = 0 .. K` with `K = (n − O) / h` (integer division) start
//!   at sample `m h`; trailing samples that do not fill a segment are unused
//!   (scipy's `csd` has no boundary extension or padding);
//! * each segment is detrended ([`Detrend`]), multiplied by the window `w`
//!   ([`Window`]), zero-padded to `N` and transformed by a real FFT,
//!   `X_m[k] = Σ_i w[i] x[mh + i] e^{−j2πki/N}`, `k = 0 ..= N/2`;
//! * **conjugation:** `S_xy[k] = c[k] · s · mean_m( conj(X_m[k]) · Y_m[k] )`,
//!   the convention of `scipy.signal.csd(x, y)` — conjugate on the *first*
//!   argument — so that `H1 = S_xy / S_xx` is the transfer function from `x`
//!   to `y` (positive phase when `y` leads);
//! * scaling `s = 1 / (fs Σ w²)` for [`Scaling::Density`] (units²/Hz, the
//!   default) or `s = 1 / (Σ w)²` for [`Scaling::Spectrum`] (units²);
//! * one-sided: `c[0] = 1`, `c[k] = 2` for `0 < k < N/2`, and the Nyquist bin
//!   `k = N/2` (even `N` only) keeps `c = 1`;
//! * averaging: the arithmetic mean over segments (`average="mean"`);
//! * frequencies `f[k] = k · 1/(N · (1/fs))` (numpy's `rfftfreq`);
//! * `S_xx = welch(x)` is the real part of `S_xx` computed the same way, and
//!   `coherence = |S_xy|² / S_xx / S_yy` (NaN where a spectrum is zero, as
//!   in scipy).
//!
//! Differences from scipy, all refusals rather than silent changes: scipy
//! shrinks `nperseg` to the signal length with a warning, zero-pads the
//! shorter of two signals and propagates NaN; here those are the errors
//! [`SysIdError::TooShort`], [`SysIdError::LengthMismatch`] and
//! [`SysIdError::NonFinite`].

use nalgebra::Complex;
use realfft::RealFftPlanner;

use super::window::{Detrend, Window};
use super::SysIdError;

/// Normalisation of the spectra (`scaling=` of scipy).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Scaling {
    /// Power spectral density, units²/Hz (`"density"`, the default).
    #[default]
    Density,
    /// Power spectrum, units² (`"spectrum"`).
    Spectrum,
}

/// Welch estimator settings (the arguments of `scipy.signal.csd` that this
/// crate supports; `average="mean"`, `return_onesided=True` for real input).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Welch {
    /// Sampling frequency \[Hz\] (`fs`).
    pub fs: f64,
    /// Segment length (`nperseg`), ≥ 1.
    pub nperseg: usize,
    /// Overlap (`noverlap`); `None` = `nperseg / 2` (integer division).
    pub noverlap: Option<usize>,
    /// FFT length (`nfft`); `None` = `nperseg`. Must be ≥ `nperseg`.
    pub nfft: Option<usize>,
    /// Segment window (`window`, default periodic Hann).
    pub window: Window,
    /// Per-segment detrending (`detrend`, default constant).
    pub detrend: Detrend,
    /// Normalisation (`scaling`, default density).
    pub scaling: Scaling,
}

impl Welch {
    /// scipy's defaults at `fs` with segment length `nperseg`: Hann, 50 %
    /// overlap, `nfft = nperseg`, constant detrend, density scaling.
    #[must_use]
    pub const fn new(fs: f64, nperseg: usize) -> Self {
        Welch {
            fs,
            nperseg,
            noverlap: None,
            nfft: None,
            window: Window::Hann,
            detrend: Detrend::Constant,
            scaling: Scaling::Density,
        }
    }

    /// The same settings with overlap `noverlap`.
    #[must_use]
    pub const fn with_overlap(mut self, noverlap: usize) -> Self {
        self.noverlap = Some(noverlap);
        self
    }

    /// The same settings with FFT length `nfft`.
    #[must_use]
    pub const fn with_nfft(mut self, nfft: usize) -> Self {
        self.nfft = Some(nfft);
        self
    }

    /// The same settings with detrending `detrend`.
    #[must_use]
    pub const fn with_detrend(mut self, detrend: Detrend) -> Self {
        self.detrend = detrend;
        self
    }

    /// The same settings with window `window`.
    #[must_use]
    pub const fn with_window(mut self, window: Window) -> Self {
        self.window = window;
        self
    }

    /// The same settings with scaling `scaling`.
    #[must_use]
    pub const fn with_scaling(mut self, scaling: Scaling) -> Self {
        self.scaling = scaling;
        self
    }

    /// The overlap in effect (`nperseg / 2` unless set).
    #[must_use]
    pub fn overlap(&self) -> usize {
        self.noverlap.unwrap_or(self.nperseg / 2)
    }

    /// The FFT length in effect (`nperseg` unless set).
    #[must_use]
    pub fn fft_len(&self) -> usize {
        self.nfft.unwrap_or(self.nperseg)
    }

    /// Number of one-sided frequency bins, `nfft / 2 + 1`.
    #[must_use]
    pub fn n_bins(&self) -> usize {
        self.fft_len() / 2 + 1
    }

    /// Number of segments a signal of `len` samples yields,
    /// `(len − noverlap) / (nperseg − noverlap)`, 0 when `len < nperseg`.
    #[must_use]
    pub fn segments(&self, len: usize) -> usize {
        if len < self.nperseg || self.overlap() >= self.nperseg {
            return 0;
        }
        (len - self.overlap()) / (self.nperseg - self.overlap())
    }

    /// The bin frequencies \[Hz\], numpy's `rfftfreq(nfft, 1/fs)`.
    #[must_use]
    pub fn frequencies(&self) -> Vec<f64> {
        let n = self.fft_len();
        let val = 1.0 / (n as f64 * (1.0 / self.fs));
        (0..self.n_bins()).map(|k| k as f64 * val).collect()
    }

    /// Check the settings (not the data).
    pub fn validate(&self) -> Result<(), SysIdError> {
        if !(self.fs.is_finite() && self.fs > 0.0) {
            return Err(SysIdError::InvalidOption {
                field: "fs",
                reason: "must be finite and > 0",
            });
        }
        if self.nperseg == 0 {
            return Err(SysIdError::InvalidOption {
                field: "nperseg",
                reason: "must be >= 1",
            });
        }
        if self.overlap() >= self.nperseg {
            return Err(SysIdError::InvalidOption {
                field: "noverlap",
                reason: "must be < nperseg",
            });
        }
        if self.fft_len() < self.nperseg {
            return Err(SysIdError::InvalidOption {
                field: "nfft",
                reason: "must be >= nperseg",
            });
        }
        Ok(())
    }
}

/// Welch spectra of a signal pair, from one pass over the segments.
#[derive(Clone, Debug, PartialEq)]
pub struct Spectra {
    /// Bin frequencies \[Hz\].
    pub freqs: Vec<f64>,
    /// Auto-spectrum of `x` (`welch(x)`).
    pub s_xx: Vec<f64>,
    /// Auto-spectrum of `y` (`welch(y)`).
    pub s_yy: Vec<f64>,
    /// Cross-spectrum `csd(x, y)`, averaged `conj(X) · Y`.
    pub s_xy: Vec<Complex<f64>>,
    /// Number of segments averaged.
    pub segments: usize,
}

impl Spectra {
    /// Magnitude-squared coherence `|S_xy|² / S_xx / S_yy` per bin
    /// (`scipy.signal.coherence`; NaN where an auto-spectrum is zero).
    #[must_use]
    pub fn coherence(&self) -> Vec<f64> {
        self.s_xy
            .iter()
            .zip(self.s_xx.iter().zip(&self.s_yy))
            .map(|(xy, (xx, yy))| xy.norm_sqr() / xx / yy)
            .collect()
    }
}

fn check_finite(signal: &'static str, v: &[f64]) -> Result<(), SysIdError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(SysIdError::NonFinite { signal, index }),
        None => Ok(()),
    }
}

/// Validate the settings and a signal pair; returns the segment count.
pub(crate) fn check_inputs(x: &[f64], y: &[f64], cfg: &Welch) -> Result<usize, SysIdError> {
    cfg.validate()?;
    if x.len() != y.len() {
        return Err(SysIdError::LengthMismatch {
            input: x.len(),
            output: y.len(),
        });
    }
    if x.len() < cfg.nperseg {
        return Err(SysIdError::TooShort {
            len: x.len(),
            nperseg: cfg.nperseg,
        });
    }
    check_finite("input", x)?;
    check_finite("output", y)?;
    Ok(cfg.segments(x.len()))
}

/// The three spectra of `(x, y)`. `y = None` computes `x`'s auto-spectrum
/// alone (then `s_yy` is `s_xx` and `s_xy` its complex form).
fn spectra_impl(x: &[f64], y: Option<&[f64]>, cfg: &Welch) -> Result<Spectra, SysIdError> {
    let segments = check_inputs(x, y.unwrap_or(x), cfg)?;
    let l = cfg.nperseg;
    let n = cfg.fft_len();
    let hop = l - cfg.overlap();
    let bins = cfg.n_bins();
    let w = cfg.window.values(l);

    let mut planner = RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(n);
    let mut scratch = fft.make_scratch_vec();
    let mut buf = fft.make_input_vec();
    let mut fx = fft.make_output_vec();
    let mut fy = fft.make_output_vec();
    let mut seg = vec![0.0; l];

    let mut transform = |src: &[f64], out: &mut [Complex<f64>]| -> Result<(), SysIdError> {
        seg.copy_from_slice(src);
        cfg.detrend.apply(&mut seg);
        for (b, (s, wi)) in buf.iter_mut().zip(seg.iter().zip(&w)) {
            *b = s * wi;
        }
        buf[l..].iter_mut().for_each(|b| *b = 0.0);
        fft.process_with_scratch(&mut buf, out, &mut scratch)
            .map_err(|_| SysIdError::InvalidOption {
                field: "nfft",
                reason: "FFT length rejected by the FFT",
            })
    };

    let mut sxx = vec![0.0; bins];
    let mut syy = vec![0.0; bins];
    let mut sxy = vec![Complex::new(0.0, 0.0); bins];
    for m in 0..segments {
        let r = m * hop..m * hop + l;
        transform(&x[r.clone()], &mut fx)?;
        match y {
            Some(y) => {
                transform(&y[r], &mut fy)?;
                for k in 0..bins {
                    sxx[k] += fx[k].norm_sqr();
                    syy[k] += fy[k].norm_sqr();
                    sxy[k] += fx[k].conj() * fy[k];
                }
            }
            None => {
                for k in 0..bins {
                    sxx[k] += fx[k].norm_sqr();
                }
            }
        }
    }

    let scale = match cfg.scaling {
        Scaling::Density => 1.0 / (cfg.fs * w.iter().map(|v| v * v).sum::<f64>()),
        Scaling::Spectrum => {
            let s: f64 = w.iter().sum();
            1.0 / (s * s)
        }
    };
    let inv_k = 1.0 / segments as f64;
    // One-sided doubling of every bin but DC and (even N) Nyquist.
    let last_doubled = if n.is_multiple_of(2) { bins - 1 } else { bins };
    for k in 0..bins {
        let c = if k >= 1 && k < last_doubled { 2.0 } else { 1.0 };
        let f = c * scale * inv_k;
        sxx[k] *= f;
        syy[k] *= f;
        sxy[k] *= f;
    }
    if y.is_none() {
        syy.clone_from(&sxx);
        sxy = sxx.iter().map(|&v| Complex::new(v, 0.0)).collect();
    }
    Ok(Spectra {
        freqs: cfg.frequencies(),
        s_xx: sxx,
        s_yy: syy,
        s_xy: sxy,
        segments,
    })
}

/// All three Welch spectra of `(x, y)` in one pass (see the module docs).
pub fn spectra(x: &[f64], y: &[f64], cfg: &Welch) -> Result<Spectra, SysIdError> {
    spectra_impl(x, Some(y), cfg)
}

/// `scipy.signal.csd(x, y, ...)`: frequencies and the cross-spectrum
/// `mean(conj(X) · Y)` (scaled, one-sided).
pub fn csd(x: &[f64], y: &[f64], cfg: &Welch) -> Result<(Vec<f64>, Vec<Complex<f64>>), SysIdError> {
    let s = spectra(x, y, cfg)?;
    Ok((s.freqs, s.s_xy))
}

/// `scipy.signal.welch(x, ...)`: frequencies and the auto-spectrum.
pub fn welch(x: &[f64], cfg: &Welch) -> Result<(Vec<f64>, Vec<f64>), SysIdError> {
    let s = spectra_impl(x, None, cfg)?;
    Ok((s.freqs, s.s_xx))
}

/// `scipy.signal.coherence(x, y, ...)`: frequencies and
/// `|S_xy|² / S_xx / S_yy`. (scipy's `coherence` has no `scaling` argument;
/// the ratio does not depend on it.)
pub fn coherence(x: &[f64], y: &[f64], cfg: &Welch) -> Result<(Vec<f64>, Vec<f64>), SysIdError> {
    let s = spectra(x, y, cfg)?;
    let c = s.coherence();
    Ok((s.freqs, c))
}

#[cfg(test)]
mod tests {
    use super::*;
    use sbw_core::rng::SplitMix64;

    fn noise(n: usize, seed: u64) -> Vec<f64> {
        let mut r = SplitMix64::new(seed);
        (0..n).map(|_| r.normal()).collect()
    }

    #[test]
    fn parseval_for_white_noise_density() {
        // The one-sided density integrates to the variance: Σ S Δf ≈ σ².
        let x = noise(1 << 16, 3);
        let cfg = Welch::new(100.0, 512);
        let (f, p) = welch(&x, &cfg).unwrap();
        let df = f[1] - f[0];
        let var = x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64;
        let total: f64 = p.iter().sum::<f64>() * df;
        assert!((total / var - 1.0).abs() < 0.02, "{total} vs {var}");
    }

    #[test]
    fn a_sine_peaks_at_its_bin_with_spectrum_scaling() {
        // Spectrum scaling: a sine of amplitude A on a bin reads A²/2.
        let fs = 64.0;
        let x: Vec<f64> = (0..4096)
            .map(|i| 3.0 * (2.0 * core::f64::consts::PI * 4.0 * i as f64 / fs).sin())
            .collect();
        let cfg = Welch::new(fs, 256).with_scaling(Scaling::Spectrum);
        let (f, p) = welch(&x, &cfg).unwrap();
        let k = f.iter().position(|&v| v == 4.0).unwrap();
        assert!((p[k] - 4.5).abs() < 1e-9, "{}", p[k]);
    }

    #[test]
    fn cross_spectrum_conjugates_the_first_argument() {
        // y = x delayed by d samples: S_xy = S_xx e^{−j2πfd/fs}, so the phase
        // of S_xy is negative (y lags x).
        let d = 3;
        let x = noise(20_000, 9);
        let y: Vec<f64> = (0..x.len())
            .map(|i| if i >= d { x[i - d] } else { 0.0 })
            .collect();
        let cfg = Welch::new(1.0, 256);
        let s = spectra(&x, &y, &cfg).unwrap();
        for k in 5..40 {
            let want = -2.0 * core::f64::consts::PI * s.freqs[k] * d as f64;
            let h = s.s_xy[k] / s.s_xx[k];
            assert!(
                (h.arg() - want).abs() < 0.05,
                "bin {k}: {} vs {want}",
                h.arg()
            );
        }
    }

    #[test]
    fn refuses_bad_data_and_settings() {
        let x = vec![0.0; 100];
        let cfg = Welch::new(1.0, 128);
        assert_eq!(
            welch(&x, &cfg).unwrap_err(),
            SysIdError::TooShort {
                len: 100,
                nperseg: 128
            }
        );
        let cfg = Welch::new(1.0, 32);
        assert_eq!(
            csd(&x, &x[..99], &cfg).unwrap_err(),
            SysIdError::LengthMismatch {
                input: 100,
                output: 99
            }
        );
        let mut y = x.clone();
        y[7] = f64::NAN;
        assert_eq!(
            csd(&x, &y, &cfg).unwrap_err(),
            SysIdError::NonFinite {
                signal: "output",
                index: 7
            }
        );
        for bad in [
            Welch::new(0.0, 32),
            Welch::new(1.0, 0),
            Welch::new(1.0, 32).with_overlap(32),
            Welch::new(1.0, 32).with_nfft(16),
        ] {
            assert!(matches!(
                welch(&x, &bad),
                Err(SysIdError::InvalidOption { .. })
            ));
        }
    }

    #[test]
    fn segment_count_follows_scipy() {
        let cfg = Welch::new(1.0, 100).with_overlap(30);
        assert_eq!(cfg.segments(99), 0);
        assert_eq!(cfg.segments(100), 1);
        assert_eq!(cfg.segments(169), 1);
        assert_eq!(cfg.segments(170), 2);
    }
}
