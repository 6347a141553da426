//! Biquad design by the bilinear transform of second-order s-sections.
//!
//! The bilinear transform substitutes `s = K (1 − z⁻¹)/(1 + z⁻¹)` with
//! `K = 2/T` (plain Tustin) or `K = ω₀ / tan(ω₀T/2)` (pre-warped at ω₀: the
//! discrete response equals the continuous one at ω₀). Multiplying a
//! polynomial factor `p2 s² + p1 s + p0` by `(1 + z⁻¹)²` gives
//!
//! ```text
//! P(z⁻¹) = p2 K² (1 − z⁻¹)² + p1 K (1 − z⁻¹)(1 + z⁻¹) + p0 (1 + z⁻¹)²
//! ```
//!
//! For a section `N(s)/D(s)` with both degrees ≤ 2 the `(1 + z⁻¹)²` factors
//! cancel, so numerator and denominator may each be mapped with **their
//! own** `K` ([`BiquadCoeffs::from_factors`]). sbw uses that to pre-warp
//! only the filter F at ω_f (SPEC §4) while the reference's own 1–3 Hz
//! factors keep `K = 2/T` (their warping at 1 kHz is below 3e-5 relative).

use core::fmt;

use nalgebra::Complex;

/// A biquad design `(b0 + b1 z⁻¹ + b2 z⁻²)/(1 + a1 z⁻¹ + a2 z⁻²)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BiquadCoeffs {
    /// Numerator `[b0, b1, b2]`.
    pub b: [f64; 3],
    /// Denominator `[a1, a2]` (`a0 = 1`).
    pub a: [f64; 2],
}

/// Why a filter could not be designed or realised.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FilterError {
    /// A coefficient, frequency or sample time is not finite.
    NonFinite,
    /// The sample time is not positive.
    BadStep,
    /// The pre-warp frequency is not in `(0, π/T)`.
    BadPrewarp,
    /// The denominator vanishes at `z = −1` (`K`-mapped leading term zero).
    Degenerate,
    /// The section is not stable (poles on or outside the unit circle); the
    /// state-variable realisation needs `|a2| < 1`, `|a1| < 1 + a2`.
    Unstable,
}

impl fmt::Display for FilterError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            FilterError::NonFinite => "filter coefficients must be finite",
            FilterError::BadStep => "sample time must be finite and > 0",
            FilterError::BadPrewarp => "pre-warp frequency must be finite and in (0, pi/T)",
            FilterError::Degenerate => "denominator is degenerate after the bilinear transform",
            FilterError::Unstable => "section is not stable (poles on or outside the unit circle)",
        })
    }
}

#[cfg(feature = "std")]
impl std::error::Error for FilterError {}

/// The bilinear-transform constant `K`: `2/T`, or `ω₀/tan(ω₀T/2)` when
/// pre-warped at `ω₀`.
pub fn bilinear_k(ts: f64, prewarp: Option<f64>) -> Result<f64, FilterError> {
    if !ts.is_finite() {
        return Err(FilterError::NonFinite);
    }
    if ts <= 0.0 {
        return Err(FilterError::BadStep);
    }
    match prewarp {
        None => Ok(2.0 / ts),
        Some(w) => {
            if !w.is_finite() || w <= 0.0 || w * ts >= core::f64::consts::PI {
                return Err(FilterError::BadPrewarp);
            }
            Ok(w / libm::tan(w * ts / 2.0))
        }
    }
}

/// Map `p = [p2, p1, p0]` (highest power first) to the z⁻¹ polynomial
/// `[c0, c1, c2]` of `p(s)·(1 + z⁻¹)²` at `s = K(1 − z⁻¹)/(1 + z⁻¹)`.
#[must_use]
pub fn tustin_poly(p: [f64; 3], k: f64) -> [f64; 3] {
    let (p2, p1, p0) = (p[0] * k * k, p[1] * k, p[2]);
    [p2 + p1 + p0, 2.0 * (p0 - p2), p2 - p1 + p0]
}

impl BiquadCoeffs {
    /// The identity section.
    pub const IDENTITY: BiquadCoeffs = BiquadCoeffs {
        b: [1.0, 0.0, 0.0],
        a: [0.0, 0.0],
    };

    /// Bilinear transform of `N(s)/D(s)` (`[s², s¹, s⁰]` each, `D` of degree
    /// 2) with numerator and denominator mapped with their own `K`
    /// (see [`bilinear_k`]).
    pub fn from_factors(
        num: [f64; 3],
        k_num: f64,
        den: [f64; 3],
        k_den: f64,
    ) -> Result<Self, FilterError> {
        if num.iter().chain(den.iter()).any(|v| !v.is_finite())
            || !k_num.is_finite()
            || !k_den.is_finite()
        {
            return Err(FilterError::NonFinite);
        }
        let n = tustin_poly(num, k_num);
        let d = tustin_poly(den, k_den);
        if d[0] == 0.0 {
            return Err(FilterError::Degenerate);
        }
        Ok(BiquadCoeffs {
            b: [n[0] / d[0], n[1] / d[0], n[2] / d[0]],
            a: [d[1] / d[0], d[2] / d[0]],
        })
    }

    /// Bilinear transform of `N(s)/D(s)` at sample time `ts`, optionally
    /// pre-warped at `prewarp` rad/s: the same result as
    /// `scipy.signal.bilinear(num, den, fs)` with `fs = K/2`.
    pub fn bilinear(
        num: [f64; 3],
        den: [f64; 3],
        ts: f64,
        prewarp: Option<f64>,
    ) -> Result<Self, FilterError> {
        let k = bilinear_k(ts, prewarp)?;
        Self::from_factors(num, k, den, k)
    }

    /// The filter F(s) = ω_f² / (s² + 2 D_f ω_f s + ω_f²) of (8), pre-warped
    /// at ω_f.
    pub fn lowpass(omega_f: f64, d_f: f64, ts: f64) -> Result<Self, FilterError> {
        let k = bilinear_k(ts, Some(omega_f))?;
        Self::from_factors(
            [0.0, 0.0, omega_f * omega_f],
            k,
            lowpass_den(omega_f, d_f),
            k,
        )
    }

    /// `F(s)·s`, the filtered derivative of (29): numerator `s` mapped with
    /// `K = 2/T` (exact low-frequency slope), denominator pre-warped at ω_f.
    pub fn lowpass_derivative(omega_f: f64, d_f: f64, ts: f64) -> Result<Self, FilterError> {
        let kd = bilinear_k(ts, Some(omega_f))?;
        let kn = bilinear_k(ts, None)?;
        Self::from_factors(
            [0.0, omega_f * omega_f, 0.0],
            kn,
            lowpass_den(omega_f, d_f),
            kd,
        )
    }

    /// `F(s)·s²`, the filtered second derivative of (29), mapped like
    /// [`Self::lowpass_derivative`].
    pub fn lowpass_second_derivative(omega_f: f64, d_f: f64, ts: f64) -> Result<Self, FilterError> {
        let kd = bilinear_k(ts, Some(omega_f))?;
        let kn = bilinear_k(ts, None)?;
        Self::from_factors(
            [omega_f * omega_f, 0.0, 0.0],
            kn,
            lowpass_den(omega_f, d_f),
            kd,
        )
    }

    /// Frequency response at `z = e^{jθ}`, `θ = ω T` \[rad/sample\].
    #[must_use]
    pub fn response(&self, theta: f64) -> Complex<f64> {
        let z1 = Complex::new(libm::cos(theta), -libm::sin(theta)); // z⁻¹
        let z2 = z1 * z1;
        let n = Complex::new(self.b[0], 0.0) + z1 * self.b[1] + z2 * self.b[2];
        let d = Complex::new(1.0, 0.0) + z1 * self.a[0] + z2 * self.a[1];
        n / d
    }

    /// Gain at DC, `(b0 + b1 + b2)/(1 + a1 + a2)`.
    #[must_use]
    pub fn dc_gain(&self) -> f64 {
        (self.b[0] + self.b[1] + self.b[2]) / (1.0 + self.a[0] + self.a[1])
    }

    /// `true` when both poles lie strictly inside the unit circle (Jury).
    #[must_use]
    pub fn is_stable(&self) -> bool {
        let [a1, a2] = self.a;
        a2.abs() < 1.0 && a1.abs() < 1.0 + a2
    }

    /// Multiply the numerator by `g`.
    #[must_use]
    pub fn scaled(mut self, g: f64) -> Self {
        for b in &mut self.b {
            *b *= g;
        }
        self
    }

    /// As one row of scipy's `sos` array: `[b0, b1, b2, 1, a1, a2]`.
    #[must_use]
    pub fn sos_row(&self) -> [f64; 6] {
        [self.b[0], self.b[1], self.b[2], 1.0, self.a[0], self.a[1]]
    }
}

/// `s² + 2 D_f ω_f s + ω_f²`.
#[must_use]
pub fn lowpass_den(omega_f: f64, d_f: f64) -> [f64; 3] {
    [1.0, 2.0 * d_f * omega_f, omega_f * omega_f]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prewarped_lowpass_is_exact_at_omega_f() {
        let (w, d, ts) = (200.0, 1.0, 1e-3);
        let f = BiquadCoeffs::lowpass(w, d, ts).unwrap();
        // Continuous F(jω_f) = ω_f²/(2 j D_f ω_f²) = −j/(2 D_f)
        let h = f.response(w * ts);
        assert!(
            (h.re).abs() < 1e-12 && (h.im + 0.5 / d).abs() < 1e-12,
            "{h}"
        );
        assert!((f.dc_gain() - 1.0).abs() < 1e-13);
        assert!(f.is_stable());
    }

    #[test]
    fn derivative_has_exact_low_frequency_slope() {
        let (w, d, ts) = (200.0, 1.0, 1e-3);
        let fd = BiquadCoeffs::lowpass_derivative(w, d, ts).unwrap();
        assert!(fd.dc_gain().abs() < 1e-12);
        let th = 1e-4; // ω = 0.1 rad/s
        let h = fd.response(th);
        assert!((h.im / (th / ts) - 1.0).abs() < 1e-5, "{h}");
    }

    #[test]
    fn rejects_bad_prewarp_and_step() {
        assert_eq!(bilinear_k(0.0, None), Err(FilterError::BadStep));
        assert_eq!(bilinear_k(1e-3, Some(4000.0)), Err(FilterError::BadPrewarp));
        assert_eq!(bilinear_k(f64::NAN, None), Err(FilterError::NonFinite));
    }
}
