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
