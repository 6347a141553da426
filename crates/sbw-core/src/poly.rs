//! Small polynomial helpers used at design time (never per sample).
//!
//! Polynomials are coefficient slices with the **highest power first**, the
//! convention of scipy, python-control and the paper's (7).

use nalgebra::{Complex, Matrix4};

/// A monic quadratic `s² + c1 s + c0`, the building block of every biquad.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quadratic {
    /// Coefficient of `s`.
    pub c1: f64,
    /// Constant coefficient.
    pub c0: f64,
}

impl Quadratic {
    /// Natural frequency `√c0` \[rad/s\] (0 for a root at the origin).
    #[must_use]
    pub fn natural_frequency(&self) -> f64 {
        libm::sqrt(self.c0.max(0.0))
    }

    /// As `[1, c1, c0]`.
    #[must_use]
    pub fn coeffs(&self) -> [f64; 3] {
        [1.0, self.c1, self.c0]
    }
}

/// Routh–Hurwitz test: `true` when every root of `p` has a strictly negative
/// real part. `p` is highest power first, at most degree 7, leading
/// coefficient non-zero. Exact in the sense that no roots are computed: the
/// first column of the Routh array must keep one sign.
#[must_use]
pub fn is_hurwitz(p: &[f64]) -> bool {
    let n = p.len();
    if n == 0 || n > 8 || p[0] == 0.0 || p.iter().any(|c| !c.is_finite()) {
        return false;
    }
    if n == 1 {
        return true;
    }
    // Normalise the sign so the leading coefficient is positive; then every
    // coefficient must be positive (necessary) and the Routh first column too.
    let sgn = if p[0] > 0.0 { 1.0 } else { -1.0 };
    if p.iter().any(|&c| c * sgn <= 0.0) {
        return false;
    }
    let mut r0 = [0.0f64; 5];
    let mut r1 = [0.0f64; 5];
    for (i, &c) in p.iter().enumerate() {
        if i % 2 == 0 {
            r0[i / 2] = c * sgn;
        } else {
            r1[i / 2] = c * sgn;
        }
    }
    // n - 1 further rows; each new row from the previous two.
    for _ in 0..n.saturating_sub(2) {
        if r1[0] <= 0.0 {
            return false;
        }
        let mut next = [0.0f64; 5];
        for j in 0..4 {
            next[j] = (r1[0] * r0[j + 1] - r0[0] * r1[j + 1]) / r1[0];
        }
        r0 = r1;
        r1 = next;
    }
    r1[0] > 0.0
}

/// Roots of a quadratic `a s² + b s + c` (`a ≠ 0`), computed without
/// cancellation (the larger-magnitude root first by the citardauq form).
#[must_use]
pub fn quadratic_roots(a: f64, b: f64, c: f64) -> [Complex<f64>; 2] {
    let disc = b * b - 4.0 * a * c;
    if disc >= 0.0 {
        let q = -0.5 * (b + libm::copysign(libm::sqrt(disc), b));
        if q == 0.0 {
            return [Complex::new(0.0, 0.0), Complex::new(0.0, 0.0)];
        }
        [Complex::new(q / a, 0.0), Complex::new(c / q, 0.0)]
    } else {
        let re = -b / (2.0 * a);
        let im = libm::sqrt(-disc) / (2.0 * libm::fabs(a));
        [Complex::new(re, im), Complex::new(re, -im)]
    }
}

/// Why a quartic could not be split into two real quadratics.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FactorError {
    /// Leading or constant coefficient is zero or a coefficient is not finite.
    Degenerate,
    /// The eigenvalue iteration did not converge (bounded at 200 sweeps).
    NoConvergence,
}

/// Factor `a4 s⁴ + a3 s³ + a2 s² + a1 s + a0` into
/// `a4 · q_lo(s) · q_hi(s)`, two monic real quadratics ordered by natural
/// frequency (`q_lo` first). Complex-conjugate roots stay together; real
/// roots are paired by magnitude.
///
/// The roots are the eigenvalues of the companion matrix of the polynomial
/// rescaled by `σ = (a0/a4)^(1/4)` (balances coefficients that span many
/// decades, e.g. 1 … 14 027 for the default reference), from nalgebra's real
/// Schur decomposition with a bounded iteration count.
pub fn factor_quartic(p: &[f64; 5]) -> Result<(Quadratic, Quadratic), FactorError> {
    if p.iter().any(|c| !c.is_finite()) || p[0] == 0.0 || p[4] == 0.0 {
        return Err(FactorError::Degenerate);
    }
    let sigma = libm::pow(libm::fabs(p[4] / p[0]), 0.25);
    // q(x) = p(σ x) / (a4 σ⁴), monic in x.
    let mut q = [0.0; 5];
    for (k, qk) in q.iter_mut().enumerate() {
        // coefficient of x^(4-k): a_{4-k} σ^(4-k) / (a4 σ⁴) = a_{4-k} σ^(-k) / a4
        *qk = p[k] / (p[0] * libm::pow(sigma, k as f64));
    }
    #[rustfmt::skip]
    let companion = Matrix4::new(
        -q[1], -q[2], -q[3], -q[4],
        1.0, 0.0, 0.0, 0.0,
        0.0, 1.0, 0.0, 0.0,
        0.0, 0.0, 1.0, 0.0,
    );
    let schur = nalgebra::linalg::Schur::try_new(companion, 1e-15, 200)
        .ok_or(FactorError::NoConvergence)?;
    let ev = schur.complex_eigenvalues();
    let mut roots = [Complex::new(0.0, 0.0); 4];
    for (r, e) in roots.iter_mut().zip(ev.iter()) {
        *r = Complex::new(e.re * sigma, e.im * sigma);
    }
    let mut quads = pair_roots(&roots);
    if quads[0].c0 > quads[1].c0 {
        quads.swap(0, 1);
    }
    Ok((quads[0], quads[1]))
}

fn pair_roots(roots: &[Complex<f64>; 4]) -> [Quadratic; 2] {
    let mut complex: [Option<Complex<f64>>; 2] = [None, None];
    let mut nc = 0;
    let mut real = [0.0f64; 4];
    let mut nr = 0;
    for r in roots {
        if r.im > 0.0 {
            if nc < 2 {
                complex[nc] = Some(*r);
            }
            nc += 1;
        } else if r.im == 0.0 {
            real[nr] = r.re;
            nr += 1;
        }
    }
    let mut out = [Quadratic { c1: 0.0, c0: 0.0 }; 2];
    let mut k = 0;
    for c in complex.iter().flatten() {
        out[k] = Quadratic {
            c1: -2.0 * c.re,
            c0: c.re * c.re + c.im * c.im,
        };
        k += 1;
    }
    let reals = &mut real[..nr];
    reals.sort_unstable_by(|a, b| libm::fabs(*a).total_cmp(&libm::fabs(*b)));
    for pair in reals.chunks_exact(2) {
        if k < 2 {
            out[k] = Quadratic {
                c1: -(pair[0] + pair[1]),
                c0: pair[0] * pair[1],
            };
            k += 1;
        }
    }
    out
}

/// Multiply two polynomials (highest power first) into `out`, which must
/// have length `a.len() + b.len() - 1`.
pub fn mul_into(a: &[f64], b: &[f64], out: &mut [f64]) {
    for o in out.iter_mut() {
        *o = 0.0;
    }
    for (i, &x) in a.iter().enumerate() {
        for (j, &y) in b.iter().enumerate() {
            out[i + j] += x * y;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hurwitz_matches_known_cases() {
        assert!(is_hurwitz(&[1.0, 3.0, 2.0])); // (s+1)(s+2)
        assert!(!is_hurwitz(&[1.0, -3.0, 2.0]));
        assert!(!is_hurwitz(&[1.0, 0.0, 1.0])); // marginal: ±j
                                                // (s+1)^4
        assert!(is_hurwitz(&[1.0, 4.0, 6.0, 4.0, 1.0]));
        // all coefficients positive but unstable: s^4 + s^3 + s^2 + 10 s + 1
        assert!(!is_hurwitz(&[1.0, 1.0, 1.0, 10.0, 1.0]));
        // third order: a2 a1 > a3 a0
        assert!(is_hurwitz(&[1.0, 2.0, 3.0, 5.0]));
        assert!(!is_hurwitz(&[1.0, 2.0, 3.0, 7.0]));
    }

    #[test]
    fn factor_reproduces_the_quartic() {
        let p = crate::params::Params::start().reference.den;
        let (lo, hi) = factor_quartic(&p).unwrap();
        let mut prod = [0.0; 5];
        mul_into(&lo.coeffs(), &hi.coeffs(), &mut prod);
        for (x, y) in prod.iter().zip(p) {
            assert!((x * p[0] - y).abs() <= 1e-12 * y.abs(), "{x} vs {y}");
        }
        let two_pi = 2.0 * core::f64::consts::PI;
        assert!((lo.natural_frequency() - two_pi * 1.2).abs() < 1e-9);
        assert!((hi.natural_frequency() - two_pi * 2.5).abs() < 1e-9);
    }

    #[test]
    fn factor_pairs_real_roots() {
        // (s+1)(s+2)(s+10)(s+20)
        let mut a = [0.0; 3];
        let mut b = [0.0; 3];
        mul_into(&[1.0, 1.0], &[1.0, 2.0], &mut a);
        mul_into(&[1.0, 10.0], &[1.0, 20.0], &mut b);
        let mut p = [0.0; 5];
        mul_into(&a, &b, &mut p);
        let (lo, hi) = factor_quartic(&p).unwrap();
        assert!((lo.c1 - 3.0).abs() < 1e-9 && (lo.c0 - 2.0).abs() < 1e-9);
        assert!((hi.c1 - 30.0).abs() < 1e-9 && (hi.c0 - 200.0).abs() < 1e-9);
    }
}
