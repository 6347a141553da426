//! System identification of the feedback motor (paper §II.C–D, Fig. 2;
//! SPEC §6): Welch spectra, the H1 estimate with its coherence gate, and the
//! weighted least-squares fit of `J_mot`, `b_mot` for the paper's three tests.
//! Host-side (`std`): it allocates.
//!
//! | module | concept |
//! |---|---|
//! | [`window`] | the periodic Hann (and boxcar) window, per-segment detrending |
//! | [`welch`](mod@welch) | `csd` / `welch` / `coherence` exactly as `scipy.signal` computes them |
//! | [`frf`] | `H1 = S_uy / S_uu`, `γ² = |S_uy|² / (S_uu S_yy)`, the coherence gate |
//! | [`models`] | the models (5), (6) and the hands-off motor test, the held-input factor |
//! | [`fit`](mod@fit) | weighted least squares on gain and phase, standard errors, 95 % intervals |
//! | [`stats`] | Student-t quantiles for the intervals |
//! | [`plan`] | the three tests as plans over logged channels (`sbw identify`) |
//!
//! ## Conventions
//!
//! * Cross-spectrum: `S_xy = mean_segments(conj(X) · Y)` — scipy's
//!   `csd(x, y)`, conjugate on the **first** argument — so
//!   `H1 = csd(u, y) / welch(u)` is the response from `u` to `y`.
//! * Spectra are one-sided, scaled as scipy does (`density` by default), on
//!   Hann-windowed (periodic, `sym=False`), detrended segments with 50 %
//!   overlap unless configured ([`Welch`]); they agree with scipy to
//!   ~1e-15 relative (the tests demand 1e-10).
//! * The fit uses only bins with `γ² ≥ 0.95` (configurable) and weights each
//!   by `γ̄² / (1 − γ̄²)` (coherence averaged over the 9 neighbouring bins) on
//!   log gain and phase; standard errors from the residual variance and the
//!   normal-equation covariance, corrected for the window's bin-to-bin error
//!   correlation; 95 % intervals with Student-t quantiles ([`fit`](mod@fit)).
//! * Sign convention of SPEC §1: `J_mot θ̈_mot + b_mot θ̇_mot = M_tb − M_mot`,
//!   so `θ_mot / M_mot` of test (c) carries the `−1`.
//!
//! ## The three tests
//!
//! | test | data (input → output) | model | identifies |
//! |---|---|---|---|
//! | (a) passive, `M_mot = 0`, driver excites | `M_tb → θ_mot` | `1/(J s² + b s)` (5) | `J_mot`, `b_mot` |
//! | (b) `M_mot = c_ref θ_mot + k_ref ω_mot`, driver excites | `M_mot → M_tb` | `Z + (J s² + b s)/(k_ref s + c_ref)` (6) | `J_mot`, `b_mot` |
//! | (c) hands off, motor excites | `M_mot → θ_mot` | `−Z/(J s² + b s)` | `J_mot + J_s`, `b_mot + b_s` |
//! | (c) with the wheel side known | `M_mot → θ_mot` | `−Z/(J s² + b s + Q(s))` | `J_mot`, `b_mot` |
//!
//! `Z` accounts for the drive holding the commanded torque for one period;
//! the sampled reference law of (b) needs two further `O(T²)` corrections,
//! for how `ω_mot` was obtained and for the bar damping in the sampled
//! `M_tb` ([`ReferenceLaw`], derivation in [`models`]).
//! The derivation of what (c) identifies is in [`models`]: hands off, the
//! wheel follows the motor below the torsion mode, so the paper's form
//! measures the *total* inertia and damping.
//!
//! ```
//! use sbw_analysis::sysid::{self, FitOptions, Model, Welch};
//! # use sbw_core::rng::SplitMix64;
//! # let (j, b, fs): (f64, f64, f64) = (0.0045, 0.09, 1000.0);
//! # let mut rng = SplitMix64::new(1);
//! # // θ of J θ̈ + b θ̇ = M_tb, by exact ZOH of the input held per sample.
//! # let (ad11, ad12, ad22) = (1.0, (1.0 - (-b / j / fs).exp()) * j / b, (-b / j / fs).exp());
//! # let (bd1, bd2) = ((1.0 / fs - ad12) / b, (1.0 - ad22) / b);
//! # let (mut th, mut om) = (0.0, 0.0);
//! # let (mut m_tb, mut theta) = (vec![], vec![]);
//! # for _ in 0..60_000 {
//! #     let u = rng.normal();
//! #     m_tb.push(u); theta.push(th);
//! #     let th1 = ad11 * th + ad12 * om + bd1 * u;
//! #     om = ad22 * om + bd2 * u; th = th1;
//! # }
//! // Test (a): input M_tb, output θ_mot, 1 kHz. (Here M_tb was held per
//! // sample, so the model takes the hold factor.)
//! let frf = sysid::h1(&m_tb, &theta, &Welch::new(fs, 4096))?;
//! let model = Model::passive().with_hold(sysid::InputHold::Zoh { delay_samples: 0 });
//! let fit = sysid::fit(&frf, &model, &FitOptions::default().with_band(5.0, 50.0))?;
//! assert!((fit.j.value / j - 1.0).abs() < 0.01 && fit.j.contains(j));
//! println!("J = {:.5} [{:.5}, {:.5}], bins {}", fit.j.value, fit.j.ci95[0], fit.j.ci95[1], fit.bins_used);
//! # Ok::<(), sysid::SysIdError>(())
//! ```

use core::fmt;

pub mod fit;
pub mod frf;
pub mod models;
pub mod plan;
pub mod stats;
pub mod welch;
pub mod window;

pub use fit::{fit, BinFit, Criterion, Estimate, Fit, FitOptions};
pub use frf::{h1, Frf};
pub use models::{lumped_band_limit, InputHold, Model, Rate, ReferenceLaw, Test, WheelSide};
pub use welch::{coherence, csd, spectra, welch, Scaling, Spectra, Welch};
pub use window::{Detrend, Window};

/// Why an identification step refused to produce a result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SysIdError {
    /// Fewer samples than one Welch segment.
    TooShort {
        /// Samples given.
        len: usize,
        /// Segment length required.
        nperseg: usize,
    },
    /// Input and output have different lengths.
    LengthMismatch {
        /// Input length.
        input: usize,
        /// Output length.
        output: usize,
    },
    /// A sample is NaN or infinite.
    NonFinite {
        /// `"input"` or `"output"`.
        signal: &'static str,
        /// Index of the first bad sample.
        index: usize,
    },
    /// An option or known model parameter is out of range.
    InvalidOption {
        /// The option.
        field: &'static str,
        /// What it must satisfy.
        reason: &'static str,
    },
    /// Fewer bins than required pass the coherence gate in the band: the
    /// excitation is too weak (or too narrow-band) to identify.
    TooFewBins {
        /// Bins that passed.
        passed: usize,
        /// Bins required.
        required: usize,
        /// The coherence threshold.
        threshold: f64,
    },
    /// The normal equations are singular: the bins used cannot separate
    /// inertia from damping.
    Singular,
    /// Gauss–Newton did not converge.
    NoConvergence {
        /// Iterations run.
        iterations: usize,
    },
    /// The fit produced a non-positive inertia or a non-finite result: the
    /// data do not follow the model.
    NonPhysical {
        /// Fitted inertia.
        j: f64,
        /// Fitted damping.
        b: f64,
    },
}

impl fmt::Display for SysIdError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            SysIdError::TooShort { len, nperseg } => write!(
                f,
                "too few samples: {len} given, one Welch segment needs nperseg = {nperseg}"
            ),
            SysIdError::LengthMismatch { input, output } => write!(
                f,
                "input and output lengths differ ({input} vs {output} samples)"
            ),
            SysIdError::NonFinite { signal, index } => {
                write!(f, "{signal} sample {index} is not finite")
            }
            SysIdError::InvalidOption { field, reason } => {
                write!(f, "invalid option `{field}`: {reason}")
            }
            SysIdError::TooFewBins {
                passed,
                required,
                threshold,
            } => write!(
                f,
                "excitation too weak to identify: only {passed} frequency bins have \
                 coherence >= {threshold} in the band (need {required})"
            ),
            SysIdError::Singular => f.write_str(
                "normal equations are singular: the frequency bins used cannot separate \
                 inertia from damping (widen the excitation band)",
            ),
            SysIdError::NoConvergence { iterations } => write!(
                f,
                "gain/phase fit did not converge in {iterations} iterations"
            ),
            SysIdError::NonPhysical { j, b } => write!(
                f,
                "fit is not physical (J = {j:e}, b = {b:e}): the data do not follow the model"
            ),
        }
    }
}

impl std::error::Error for SysIdError {}

/// H1 of `(u, y)` and the fit of `model` in one call.
pub fn identify(
    u: &[f64],
    y: &[f64],
    welch: &Welch,
    model: &Model,
    opts: &FitOptions,
) -> Result<(Frf, Fit), SysIdError> {
    let frf = h1(u, y, welch)?;
    let fit = fit(&frf, model, opts)?;
    Ok((frf, fit))
}
