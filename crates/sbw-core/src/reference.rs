//! The steering-feel reference (SPEC §3): `G_ref` (7), torsion-bar torque →
//! pinion (≡ motor) angle, and its filtered inverse `G_ref⁻¹F` (8), motor
//! angle → reference torsion-bar torque.
//!
//! ## Factorisation
//!
//! `G_ref = (b2/a4) · z(s) / (q_yaw(s) · q_pin(s))` with three monic
//! quadratics: the numerator `z` and the two denominator factors ordered by
//! natural frequency (vehicle yaw ≈ 1–2 Hz, pinion ≈ 2–3 Hz), found once by
//! [`poly::factor_quartic`]. Then
//!
//! ```text
//! G_ref      = (1/c_ref) · [z/q_yaw]_1 · [ω_pin²/q_pin]_1
//! G_ref⁻¹F   =  c_ref    · [q_yaw/z]_1 · [q_pin/(s² + 2D_f ω_f s + ω_f²) · ω_f²/ω_pin²]_1
//! ```
//!
//! where `[·]_1` marks a section scaled to unit DC gain: the numerator zeros
//! are paired with the nearest poles (yaw: ω_z ≈ 1.3 Hz against 1.2 Hz), so
//! no section has a large internal gain, and the static gain `1/c_ref` or
//! `c_ref` is applied once at the output.
//!
//! ## Discretisation
//!
//! Bilinear transform at `T_s`, factor by factor
//! ([`BiquadCoeffs::from_factors`]): the filter denominator is pre-warped at
//! ω_f (SPEC §4: F is exact at its corner), the reference's own factors use
//! `K = 2/T_s` (their frequency warping at 1 kHz is ≤ 3e-5 relative).
//!
//! The price of pre-warping F: its low-frequency axis is compressed by
//! `K_f T_s/2 = (ω_f T_s/2)/tan(ω_f T_s/2)` (0.9967 at 200 rad/s, 1 kHz),
//! so F's small phase lag in the 1–5 Hz band is 0.33 % short, which puts
//! the discrete `G_ref⁻¹F` about 1e-3 (relative) from the continuous one at
//! 5 Hz; `G_ref` itself stays within 2e-4.
//!
//! ## Realisation: why state-variable sections
//!
//! At 1 kHz the yaw poles sit at `|z − 1| ≈ ωT ≈ 0.0075`. In a direct-form
//! biquad the coefficients are then `a1 ≈ −2`, `a2 ≈ 1`; in `f32` their
//! rounding shifts the DC gain `(1 + a1 + a2)⁻¹` by ~0.2 % and the
//! recursion amplifies round-off by ~`1/(ωT)²`. sbw realises both cascades
//! with trapezoidal state-variable sections ([`Svf`]): the same transfer
//! function, coefficients `g ≈ ωT/2` held with full relative precision, and
//! round-off amplified by ~`1/(ωT)` only. The test
//! `f32_svf_tracks_f64_better_than_df2t` measures the difference on a 60 s
//! run; the direct forms remain available for comparison and for `f64`.
//!
//! ```
//! use sbw_core::params::Params;
//! use sbw_core::reference::Reference;
//!
//! let p = Params::start();
//! let r = Reference::new(&p.reference).unwrap();
//! let g = r.g_ref_sos(p.ts).unwrap();
//! assert!((g.dc_gain() - 1.0 / p.reference.c_ref()).abs() < 1e-12);
//! let mut f = r.g_ref_inv_f_sos(p.ts).unwrap().svf::<f32>().unwrap();
//! f.settle(0.1); // 0.1 rad held: M_tb,ref = c_ref · 0.1
//! assert!((f.process(0.1) - 1.2).abs() < 1e-5);
//! ```

use core::fmt;

use nalgebra::Complex;

use crate::filter::design::{bilinear_k, lowpass_den};
use crate::filter::sos::{Sos, SosDesign};
use crate::filter::{BiquadCoeffs, FilterError, Svf};
use crate::params::{ParamError, ReferenceParams};
use crate::poly::{self, FactorError, Quadratic};
use crate::Real;

/// The realisation sbw steps the reference filters in.
pub type ReferenceFilter<T> = Sos<T, Svf<T>, 2>;

/// Why a reference could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReferenceError {
    /// The parameters are invalid.
    Param(ParamError),
    /// The denominator could not be factored.
    Factor(FactorError),
    /// A section could not be designed or realised.
    Filter(FilterError),
}

impl fmt::Display for ReferenceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ReferenceError::Param(e) => e.fmt(f),
            ReferenceError::Factor(FactorError::Degenerate) => {
                f.write_str("reference denominator is degenerate")
            }
            ReferenceError::Factor(FactorError::NoConvergence) => {
                f.write_str("reference denominator could not be factored (no convergence)")
            }
            ReferenceError::Filter(e) => write!(f, "reference filter: {e}"),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for ReferenceError {}

impl From<ParamError> for ReferenceError {
    fn from(e: ParamError) -> Self {
        ReferenceError::Param(e)
    }
}
impl From<FilterError> for ReferenceError {
    fn from(e: FilterError) -> Self {
        ReferenceError::Filter(e)
    }
}

/// The factored continuous reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference {
    /// `b2 / a4 = 1/J_ref`.
    pub gain: f64,
    /// Monic numerator `s² + (b1/b2) s + b0/b2`.
    pub zero: Quadratic,
    /// Lower-frequency denominator factor (vehicle yaw).
    pub yaw: Quadratic,
    /// Higher-frequency denominator factor (pinion).
    pub pinion: Quadratic,
    /// Filter natural frequency ω_f \[rad/s\].
    pub omega_f: f64,
    /// Filter damping D_f.
    pub d_f: f64,
}

fn eval(q: [f64; 3], s: Complex<f64>) -> Complex<f64> {
    s * s * q[0] + s * q[1] + Complex::new(q[2], 0.0)
}

impl Reference {
    /// Validate and factor.
    pub fn new(r: &ReferenceParams) -> Result<Self, ReferenceError> {
        r.validate()?;
        let [b2, b1, b0] = r.num;
        let (yaw, pinion) = poly::factor_quartic(&r.den).map_err(ReferenceError::Factor)?;
        Ok(Reference {
            gain: b2 / r.den[0],
            zero: Quadratic {
                c1: b1 / b2,
                c0: b0 / b2,
            },
            yaw,
            pinion,
            omega_f: r.omega_f,
            d_f: r.d_f,
        })
    }

    /// `G_ref(s)` (7) at a complex frequency.
    #[must_use]
    pub fn g_ref(&self, s: Complex<f64>) -> Complex<f64> {
        eval(self.zero.coeffs(), s) * self.gain
            / (eval(self.yaw.coeffs(), s) * eval(self.pinion.coeffs(), s))
    }

    /// `F(s)` of (8).
    #[must_use]
    pub fn filter(&self, s: Complex<f64>) -> Complex<f64> {
        Complex::new(self.omega_f * self.omega_f, 0.0)
            / eval(lowpass_den(self.omega_f, self.d_f), s)
    }

    /// `G_ref⁻¹(s) F(s)` (8).
    #[must_use]
    pub fn g_ref_inv_f(&self, s: Complex<f64>) -> Complex<f64> {
        self.filter(s) / self.g_ref(s)
    }

    /// Discrete `G_ref` at `ts` as a two-section cascade (module docs).
    pub fn g_ref_sos(&self, ts: f64) -> Result<SosDesign<2>, FilterError> {
        let k = bilinear_k(ts, None)?;
        let (z, y, p) = (self.zero, self.yaw, self.pinion);
        let s1 = BiquadCoeffs::from_factors(z.coeffs(), k, y.coeffs(), k)?.scaled(y.c0 / z.c0);
        let s2 = BiquadCoeffs::from_factors([0.0, 0.0, p.c0], k, p.coeffs(), k)?;
        Ok(SosDesign {
            sections: [s1, s2],
            gain: self.gain * z.c0 / (y.c0 * p.c0),
        })
    }

    /// Discrete `G_ref⁻¹F` at `ts` as a two-section cascade (module docs),
    /// the filter denominator pre-warped at ω_f.
    pub fn g_ref_inv_f_sos(&self, ts: f64) -> Result<SosDesign<2>, FilterError> {
        let k = bilinear_k(ts, None)?;
        let kf = bilinear_k(ts, Some(self.omega_f))?;
        let (z, y, p) = (self.zero, self.yaw, self.pinion);
        let wf2 = self.omega_f * self.omega_f;
        let s1 = BiquadCoeffs::from_factors(y.coeffs(), k, z.coeffs(), k)?.scaled(z.c0 / y.c0);
        let s2 =
            BiquadCoeffs::from_factors(p.coeffs(), k, lowpass_den(self.omega_f, self.d_f), kf)?
                .scaled(wf2 / p.c0);
        Ok(SosDesign {
            sections: [s1, s2],
            gain: y.c0 * p.c0 / (self.gain * z.c0),
        })
    }

    /// Both cascades realised for stepping in `T` (see [`ReferenceFilter`]):
    /// `(G_ref, G_ref⁻¹F)`.
    pub fn realise<T: Real>(
        &self,
        ts: f64,
    ) -> Result<(ReferenceFilter<T>, ReferenceFilter<T>), FilterError> {
        Ok((self.g_ref_sos(ts)?.svf()?, self.g_ref_inv_f_sos(ts)?.svf()?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;

    fn chirp(k: usize, ts: f64) -> f64 {
        // 0.1 → 10 Hz logarithmic chirp over 60 s, 0.1 rad.
        let t = k as f64 * ts;
        let (f0, f1, dur) = (0.1f64, 10.0f64, 60.0);
        let beta = (f1 / f0).ln() / dur;
        0.1 * (2.0 * core::f64::consts::PI * f0 * ((beta * t).exp() - 1.0) / beta).sin()
    }

    #[test]
    fn factors_multiply_back_to_the_polynomials() {
        let p = Params::start();
        let r = Reference::new(&p.reference).unwrap();
        for &w in &[0.1, 3.0, 10.0, 40.0, 300.0] {
            let s = Complex::new(0.0, w);
            let n = eval(p.reference.num, s);
            let d = p
                .reference
                .den
                .iter()
                .fold(Complex::new(0.0, 0.0), |acc, &c| acc * s + c);
            let want = n / d;
            assert!((r.g_ref(s) - want).norm() <= 1e-12 * want.norm());
        }
    }

    #[test]
    fn discrete_cascades_match_the_continuous_response_at_low_frequency() {
        let p = Params::start();
        let r = Reference::new(&p.reference).unwrap();
        let g = r.g_ref_sos(p.ts).unwrap();
        let gi = r.g_ref_inv_f_sos(p.ts).unwrap();
        for &hz in &[0.1, 1.0, 2.5, 5.0] {
            let w = 2.0 * core::f64::consts::PI * hz;
            let s = Complex::new(0.0, w);
            let e1 = (g.response(w * p.ts) - r.g_ref(s)).norm() / r.g_ref(s).norm();
            let e2 = (gi.response(w * p.ts) - r.g_ref_inv_f(s)).norm() / r.g_ref_inv_f(s).norm();
            // Bilinear warping (ωT)²/12, amplified near the resonances, plus F.s pre-warp.
            assert!(e1 < 5e-4 && e2 < 2e-3, "{hz} Hz: {e1:e} {e2:e}");
        }
        // The inverse of the reference times the reference is F.
        let w = 2.0 * core::f64::consts::PI * 3.0;
        let prod = g.response(w * p.ts) * gi.response(w * p.ts);
        let f = BiquadCoeffs::lowpass(p.reference.omega_f, p.reference.d_f, p.ts)
            .unwrap()
            .response(w * p.ts);
        assert!((prod - f).norm() < 1e-3, "{prod} vs {f}");
    }

    #[test]
    fn f32_svf_tracks_f64_better_than_df2t() {
        let p = Params::start();
        let r = Reference::new(&p.reference).unwrap();
        let d = r.g_ref_sos(p.ts).unwrap();
        let mut exact = d.df2t::<f64>();
        let mut svf = d.svf::<f32>().unwrap();
        let mut df2t = d.df2t::<f32>();
        let n = 60_000;
        let (mut e_svf, mut e_df, mut norm) = (0.0f64, 0.0f64, 0.0f64);
        for k in 0..n {
            let x = chirp(k, p.ts);
            let y = exact.process(x);
            let ys = svf.process(x as f32) as f64;
            let yd = df2t.process(x as f32) as f64;
            e_svf += (ys - y) * (ys - y);
            e_df += (yd - y) * (yd - y);
            norm += y * y;
        }
        let (rs, rd) = ((e_svf / norm).sqrt(), (e_df / norm).sqrt());
        std::println!("f32 relative rms error over 60 s: svf {rs:e}, df2t {rd:e}");
        assert!(rs < 1e-4, "svf f32 relative rms error {rs:e}");
        assert!(rs < rd, "svf {rs:e} should beat df2t {rd:e}");
    }
}
