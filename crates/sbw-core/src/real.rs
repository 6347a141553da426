//! The scalar type of everything that runs per sample.

use nalgebra::RealField;

/// A real scalar a 1 kHz step may run in: `f32` or `f64`.
///
/// Sealed: the crate's numerical claims (tolerances, robustness of the filter
/// realisations) are measured for exactly these two types.
pub trait Real: RealField + Copy + sealed::Sealed {
    /// Round a design-time `f64` value to `Self`.
    fn of(x: f64) -> Self;
    /// Widen to `f64` (exact for both implementors).
    fn to_f64(self) -> f64;
    /// `true` when the value is neither NaN nor infinite.
    fn finite(self) -> bool;
}

impl Real for f32 {
    #[inline(always)]
    fn of(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }
    #[inline(always)]
    fn finite(self) -> bool {
        self.is_finite()
    }
}

impl Real for f64 {
    #[inline(always)]
    fn of(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn finite(self) -> bool {
        self.is_finite()
    }
}

mod sealed {
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for f64 {}
}

/// `x` rounded to the nearest integer, halfway cases away from zero: the
/// same value, bit for bit (sign of zero included), as `libm::round`, which
/// on targets without a rounding instruction is a software routine several
/// times slower. For `|x| < 2⁵²` the truncation goes through `i64` (exact
/// there) and the fraction `x − trunc(x)` is exact; from `2⁵²` on every
/// finite `f64` is already an integer, and infinities and NaN pass through.
///
/// ```
/// use sbw_core::real::round;
/// assert_eq!(round(2.5), 3.0);
/// assert_eq!(round(-2.5), -3.0);
/// assert!(round(-0.3).is_sign_negative());
/// assert!(round(f64::NAN).is_nan());
/// ```
#[inline]
#[must_use]
pub fn round(x: f64) -> f64 {
    const TWO52: f64 = 4_503_599_627_370_496.0;
    if !(x.abs() < TWO52) {
        return x;
    }
    // Exact: |x| < 2⁵² fits i64, and truncation toward zero is the cast.
    let t = x as i64 as f64;
    let d = x - t;
    let r = if d >= 0.5 {
        t + 1.0
    } else if d <= -0.5 {
        t - 1.0
    } else {
        t
    };
    libm::copysign(r, x)
}

#[cfg(test)]
mod tests {
    use super::round;

    fn same(x: f64) {
        let (a, b) = (round(x), libm::round(x));
        assert!(
            a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
            "round({x:e}) = {a:e}, libm {b:e}"
        );
    }

    #[test]
    fn round_is_libm_round_bit_for_bit() {
        for x in [
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.5,
            -1.5,
            2.5,
            0.49999999999999994,
            -0.49999999999999994,
            4_503_599_627_370_495.5,
            -4_503_599_627_370_495.5,
            4_503_599_627_370_496.0,
            9.007_199_254_740_993e15,
            1e300,
            -1e300,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ] {
            same(x);
        }
        // Random bit patterns over the whole range, and values near halves
        // at the sensors' scale (x / 0.01 for torques of ±10 Nm).
        let mut s = 0x9E37_79B9_7F4A_7C15_u64;
        for k in 0..2_000_000_u64 {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            same(f64::from_bits(s));
            let h = (k as f64 - 1.0e6) * 1e-3 + 0.5;
            same(h);
            same(f64::from_bits(h.to_bits() + 1));
            same(f64::from_bits(h.to_bits().wrapping_sub(1)));
        }
    }
}
