//! Dense linear algebra the design code needs, generic over nalgebra's
//! dimensions so the same routine serves fixed-size (`no_std`, stack) and
//! dynamic (host, Python bindings) matrices.

use nalgebra::{allocator::Allocator, ComplexField, DefaultAllocator, Dim, OMatrix};
use num_traits::Zero;

/// The matrix was singular to working precision.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Singular;

/// Solve `A X = B` in place by Gaussian elimination with partial pivoting
/// (pivot of largest modulus): on return `b` holds `X`, `a` is destroyed.
/// O(n³), no allocation. Real or complex (`(jωI − A) X = B` in the
/// frequency-response code).
pub fn solve_in_place<T, N, M>(
    a: &mut OMatrix<T, N, N>,
    b: &mut OMatrix<T, N, M>,
) -> Result<(), Singular>
where
    T: ComplexField + Copy,
    T::RealField: Copy,
    N: Dim,
    M: Dim,
    DefaultAllocator: Allocator<N, N> + Allocator<N, M>,
{
    let n = a.nrows();
    let m = b.ncols();
    let scale = norm1(a);
    if !(scale > T::RealField::zero()) || !scale.is_finite() {
        return Err(Singular);
    }
    let tiny = scale * nalgebra::convert::<f64, T::RealField>(f64::EPSILON);
    for k in 0..n {
        // Pivot: the largest magnitude in column k at or below the diagonal.
        let mut p = k;
        let mut best = a[(k, k)].abs();
        for i in (k + 1)..n {
            let v = a[(i, k)].abs();
            if v > best {
                best = v;
                p = i;
            }
        }
        if !(best > tiny) {
            return Err(Singular);
        }
        if p != k {
            a.swap_rows(p, k);
            b.swap_rows(p, k);
        }
        let piv = a[(k, k)];
        for i in (k + 1)..n {
            let f = a[(i, k)] / piv;
            if f == T::zero() {
                continue;
            }
            for j in k..n {
                let v = a[(k, j)];
                a[(i, j)] -= f * v;
            }
            for j in 0..m {
                let v = b[(k, j)];
                b[(i, j)] -= f * v;
            }
        }
    }
    // Back substitution.
    for k in (0..n).rev() {
        let piv = a[(k, k)];
        for j in 0..m {
            let mut s = b[(k, j)];
            for i in (k + 1)..n {
                s -= a[(k, i)] * b[(i, j)];
            }
            b[(k, j)] = s / piv;
        }
    }
    Ok(())
}

/// The induced 1-norm (largest absolute column sum).
pub fn norm1<T, R, C>(a: &OMatrix<T, R, C>) -> T::RealField
where
    T: ComplexField + Copy,
    T::RealField: Copy,
    R: Dim,
    C: Dim,
    DefaultAllocator: Allocator<R, C>,
{
    let mut best = T::RealField::zero();
    for j in 0..a.ncols() {
        let mut s = T::RealField::zero();
        for i in 0..a.nrows() {
            s += a[(i, j)].abs();
        }
        if s > best || !s.is_finite() {
            best = s;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Matrix3x2};

    #[test]
    fn solves_against_a_known_product() {
        let a = Matrix3::new(2.0, 1.0, -1.0, -3.0, -1.0, 2.0, -2.0, 1.0, 2.0);
        let x = Matrix3x2::new(1.0, -2.0, 3.0, 0.5, -4.0, 7.0);
        let mut b = a * x;
        let mut aa = a;
        solve_in_place(&mut aa, &mut b).unwrap();
        assert!((b - x).abs().max() < 1e-14);
    }

    #[test]
    fn detects_singular() {
        let mut a = Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 1.0, 1.0);
        let mut b = Matrix3x2::<f64>::zeros();
        assert_eq!(solve_in_place(&mut a, &mut b), Err(Singular));
    }
}
