//! Discretisation of continuous state-space models (SPEC §2).
//!
//! * [`zoh`]: exact zero-order hold. Van Loan's block method: for
//!   `M = [[A, I], [0, 0]]`, `exp(M h) = [[E(h), Γ(h)], [0, I]]` with
//!   `E = e^{Ah}` and `Γ = ∫₀ʰ e^{Aτ} dτ`, so `A_d = E(T)`, `B_d = Γ(T) B`.
//!   The block exponential is computed by scaling and squaring without
//!   forming the `2N × 2N` block: squaring the block gives
//!   `E(2h) = E(h)²`, `Γ(2h) = Γ(h) + E(h) Γ(h)`, and at the scaled step
//!   (‖A h‖₁ ≤ ½) both blocks come from their Taylor series to degree 16
//!   (truncation below 1e-20 relative). Only `N × N` matrices are touched,
//!   so this runs on the stack in `no_std`.
//! * [`tustin`]: the bilinear (trapezoidal) transform, optionally pre-warped
//!   at `ω₀` (`T/2 → tan(ω₀T/2)/ω₀`), in the realisation of
//!   `scipy.signal.cont2discrete(method="bilinear")` (= `gbt`, α = ½):
//!   `A_d = (I − kA)⁻¹(I + kA)`, `B_d = (I − kA)⁻¹ 2k B`,
//!   `C_d = C (I − kA)⁻¹`, `D_d = D + ½ C B_d`, with `k = T/2`.
//!
//! Both are generic over nalgebra dimensions: fixed-size matrices in the
//! core, `DMatrix` in the Python bindings, one implementation.
//!
//! ```
//! use nalgebra::{Matrix1, Matrix1x2};
//! // ẋ = -x + u  ⇒  A_d = e^{-T}, B_d = 1 - e^{-T}
//! let (ad, bd) = sbw_core::discretize::zoh(
//!     &Matrix1::new(-1.0), &nalgebra::Matrix1::new(1.0), 0.1).unwrap();
//! assert!((ad[0] - (-0.1f64).exp()).abs() < 1e-15);
//! assert!((bd[0] - (1.0 - (-0.1f64).exp())).abs() < 1e-15);
//! # let _ = Matrix1x2::<f64>::zeros();
//! ```

use core::fmt;

use nalgebra::{allocator::Allocator, DefaultAllocator, Dim, OMatrix, RealField};

use crate::linalg::{norm1, solve_in_place};

/// Why a model could not be discretised.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum C2dError {
    /// The sample time is not finite and positive.
    BadStep,
    /// A matrix entry (or the pre-warp frequency) is not finite.
    NonFinite,
    /// `I − kA` is singular (Tustin): `A` has an eigenvalue at `1/k`.
    Singular,
    /// The pre-warp frequency is not in `(0, π/T)`.
    BadPrewarp,
    /// The matrices' dimensions do not match.
    Shape,
}

impl fmt::Display for C2dError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            C2dError::BadStep => "sample time must be finite and > 0",
            C2dError::NonFinite => "model matrices must be finite",
            C2dError::Singular => "I - (T/2) A is singular: A has an eigenvalue at 2/T",
            C2dError::BadPrewarp => "pre-warp frequency must be finite and in (0, pi/T)",
            C2dError::Shape => "state-space matrix dimensions do not match",
        })
    }
}

#[cfg(feature = "std")]
impl std::error::Error for C2dError {}

/// Taylor degree of the scaled exponential (‖Y‖₁ ≤ ½ ⇒ error < ½¹⁷/17! ≈ 2e-20).
const TAYLOR_DEGREE: usize = 16;
/// At most this many squarings (‖A T‖₁ up to 2⁶³): bounds the loop.
const MAX_SQUARINGS: u32 = 63;

fn all_finite<T: RealField + Copy, R: Dim, C: Dim>(m: &OMatrix<T, R, C>) -> bool
where
    DefaultAllocator: Allocator<R, C>,
{
    m.iter().all(|v| v.is_finite())
}

/// The pair of discrete matrices `(A_d, B_d)` of a ZOH discretisation.
pub type Zoh<T, N, M> = (OMatrix<T, N, N>, OMatrix<T, N, M>);

/// Exact ZOH discretisation: `(A_d, B_d) = (e^{AT}, ∫₀ᵀ e^{Aτ} dτ B)`.
pub fn zoh<T, N, M>(
    a: &OMatrix<T, N, N>,
    b: &OMatrix<T, N, M>,
    dt: T,
) -> Result<Zoh<T, N, M>, C2dError>
where
    T: RealField + Copy,
    N: Dim,
    M: Dim,
    DefaultAllocator: Allocator<N, N> + Allocator<N, M>,
{
    if !(dt > T::zero()) || !dt.is_finite() {
        return Err(C2dError::BadStep);
    }
    if !all_finite(a) || !all_finite(b) {
        return Err(C2dError::NonFinite);
    }
    if a.nrows() != a.ncols() || b.nrows() != a.nrows() {
        return Err(C2dError::Shape);
    }
    let (rows, cols) = a.shape_generic();
    let eye = OMatrix::<T, N, N>::identity_generic(rows, cols);
    let half = T::one() / (T::one() + T::one());

    // Scale: h = T / 2^s with ‖A h‖₁ ≤ ½.
    let mut h = dt;
    let mut y = a * dt;
    let mut s = 0u32;
    while norm1(&y) > half && s < MAX_SQUARINGS {
        y *= half;
        h *= half;
        s += 1;
    }
    if !all_finite(&y) {
        return Err(C2dError::NonFinite);
    }

    // Horner forms: E = Σ Yᵏ/k!,  G = Σ Yᵏ/(k+1)!,  Γ(h) = h G.
    let mut e = eye.clone();
    let mut g = eye.clone();
    for k in (1..=TAYLOR_DEGREE).rev() {
        let kf = T::from_subset(&(k as f64));
        e = &eye + &y * e / kf;
        g = &eye + &y * g / (kf + T::one());
    }
    let mut gamma = g * h;

    // Undo the scaling by squaring the (implicit) block exponential.
    for _ in 0..s {
        gamma = &gamma + &e * &gamma;
        e = &e * &e;
    }
    let bd = gamma * b;
    Ok((e, bd))
}

/// The tuple of discrete matrices `(A_d, B_d, C_d, D_d)`.
pub type Discrete<T, N, M, P> = (
    OMatrix<T, N, N>,
    OMatrix<T, N, M>,
    OMatrix<T, P, N>,
    OMatrix<T, P, M>,
);

/// Tustin (bilinear) discretisation, optionally pre-warped at `prewarp`
/// rad/s so the discrete frequency response equals the continuous one there.
pub fn tustin<T, N, M, P>(
    a: &OMatrix<T, N, N>,
    b: &OMatrix<T, N, M>,
    c: &OMatrix<T, P, N>,
    d: &OMatrix<T, P, M>,
    dt: T,
    prewarp: Option<T>,
) -> Result<Discrete<T, N, M, P>, C2dError>
where
    T: RealField + Copy,
    N: Dim,
    M: Dim,
    P: Dim,
    DefaultAllocator:
        Allocator<N, N> + Allocator<N, M> + Allocator<P, N> + Allocator<P, M> + Allocator<N, P>,
{
    if !(dt > T::zero()) || !dt.is_finite() {
        return Err(C2dError::BadStep);
    }
    if !all_finite(a) || !all_finite(b) || !all_finite(c) || !all_finite(d) {
        return Err(C2dError::NonFinite);
    }
    if a.nrows() != a.ncols()
        || b.nrows() != a.nrows()
        || c.ncols() != a.nrows()
        || d.nrows() != c.nrows()
        || d.ncols() != b.ncols()
    {
        return Err(C2dError::Shape);
    }
    let two = T::one() + T::one();
    // k plays the role of T/2.
    let k = match prewarp {
        None => dt / two,
        Some(w) => {
            if !w.is_finite() || !(w > T::zero()) || !(w * dt < T::pi()) {
                return Err(C2dError::BadPrewarp);
            }
            (w * dt / two).tan() / w
        }
    };
    let (rows, cols) = a.shape_generic();
    let eye = OMatrix::<T, N, N>::identity_generic(rows, cols);
    let ima = &eye - a * k;

    let mut ad = &eye + a * k;
    solve_in_place(&mut ima.clone(), &mut ad).map_err(|_| C2dError::Singular)?;
    let mut bd = b * (two * k);
    solve_in_place(&mut ima.clone(), &mut bd).map_err(|_| C2dError::Singular)?;
    // C_d = C (I − kA)⁻¹  ⇔  (I − kA)ᵀ C_dᵀ = Cᵀ
    let mut cdt = c.transpose();
    solve_in_place(&mut ima.transpose(), &mut cdt).map_err(|_| C2dError::Singular)?;
    let cd = cdt.transpose();
    let dd = d + c * &bd / two;
    Ok((ad, bd, cd, dd))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix1, Matrix1x2, Matrix2, Matrix2x1};

    // Double integrator: closed forms A_d = [[1, T], [0, 1]], B_d = [T²/2, T].
    #[test]
    fn zoh_double_integrator_closed_form() {
        let a = Matrix2::new(0.0, 1.0, 0.0, 0.0);
        let b = Matrix2x1::new(0.0, 1.0);
        for &t in &[1e-4f64, 1e-3, 0.7, 30.0] {
            let (ad, bd) = zoh(&a, &b, t).unwrap();
            assert!((ad - Matrix2::new(1.0, t, 0.0, 1.0)).abs().max() <= 1e-15 * t.max(1.0));
            assert!((bd[0] - t * t / 2.0).abs() <= 1e-15 * (t * t).max(1.0));
            assert!((bd[1] - t).abs() <= 1e-15 * t.max(1.0));
        }
    }

    // Harmonic oscillator: A_d is a rotation, closed form.
    #[test]
    fn zoh_oscillator_closed_form_with_squaring() {
        let w = 300.0f64;
        let a = Matrix2::new(0.0, w, -w, 0.0);
        let b = Matrix2x1::new(0.0, 1.0);
        let t = 0.05; // ‖A T‖ = 15: four squarings
        let (ad, bd) = zoh(&a, &b, t).unwrap();
        let (s, c) = ((w * t).sin(), (w * t).cos());
        let want = Matrix2::new(c, s, -s, c);
        assert!((ad - want).abs().max() < 1e-13);
        // Γ B = A⁻¹ (A_d − I) B
        let gb = a.try_inverse().unwrap() * (ad - Matrix2::identity()) * b;
        assert!((bd - gb).abs().max() < 1e-15);
    }

    #[test]
    fn tustin_first_order_closed_form() {
        // ẋ = -a x + u, y = x: H(z) = T/2 (1 + z⁻¹) / ((1 + aT/2) − (1 − aT/2) z⁻¹)
        let (aa, t) = (3.0f64, 0.01f64);
        let (ad, bd, cd, dd) = tustin(
            &Matrix1::new(-aa),
            &Matrix1::new(1.0),
            &Matrix1::new(1.0),
            &Matrix1::new(0.0),
            t,
            None,
        )
        .unwrap();
        let pole = (1.0 - aa * t / 2.0) / (1.0 + aa * t / 2.0);
        assert!((ad[0] - pole).abs() < 1e-15);
        // DC gains agree: C (I − A_d)⁻¹ B_d + D = 1/a
        let dc = cd[0] * bd[0] / (1.0 - ad[0]) + dd[0];
        assert!((dc - 1.0 / aa).abs() < 1e-13);
        let _ = Matrix1x2::<f64>::zeros();
    }

    #[test]
    fn rejects_bad_input() {
        let a = Matrix1::new(-1.0);
        let b = Matrix1::new(1.0);
        assert_eq!(zoh(&a, &b, 0.0), Err(C2dError::BadStep));
        assert_eq!(zoh(&a, &b, f64::NAN), Err(C2dError::BadStep));
        assert_eq!(
            zoh(&Matrix1::new(f64::INFINITY), &b, 0.1),
            Err(C2dError::NonFinite)
        );
        assert_eq!(
            tustin(&a, &b, &b, &b, 0.1, Some(100.0)).err(),
            Some(C2dError::BadPrewarp)
        );
        // eigenvalue exactly at 2/T
        assert_eq!(
            tustin(&Matrix1::new(20.0), &b, &b, &b, 0.1, None).err(),
            Some(C2dError::Singular)
        );
    }
}
