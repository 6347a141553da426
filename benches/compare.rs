//! One biquad, three implementations: sbw's own sections
//! (`sbw::core::filter`), the `biquad` crate and quartiq's `idsp` crate —
//! built from the *same* `f64` design rounded once to the same float type,
//! behind one [`Step`] trait so the benchmark loop is identical for all.
//!
//! Shared by the benchmark (`benches/core.rs`) and the equivalence test
//! (`tests/biquad_compare.rs`), so what is timed is what is checked.
//!
//! Sign conventions differ: sbw and `biquad` store the denominator
//! `1 + a1 z⁻¹ + a2 z⁻²` as `[a1, a2]`; `idsp` stores the recurrence
//! coefficients `y0 = … + a1' y1 + a2' y2`, i.e. `a' = −a` (exact in any
//! float type, so the three hold bit-identical coefficients).

#![allow(dead_code)] // each includer uses a different subset

use dsp_process::SplitProcess;
use sbw::core::filter::{BiquadCoeffs, Df1, Df2t, Section};
use sbw::core::params::Params;
use sbw::core::rng::SplitMix64;
use sbw::core::Real;

/// One sample in, one out.
pub trait Step<T> {
    /// Filter one sample.
    fn step(&mut self, x: T) -> T;
}

/// sbw's transposed direct form II.
impl<T: Real> Step<T> for Df2t<T> {
    #[inline(always)]
    fn step(&mut self, x: T) -> T {
        self.process(x)
    }
}

/// sbw's direct form I.
impl<T: Real> Step<T> for Df1<T> {
    #[inline(always)]
    fn step(&mut self, x: T) -> T {
        self.process(x)
    }
}

/// `idsp`'s split configuration/state pair held together (its
/// `SplitProcess::process(&config, &mut state, x)` is the hot path).
#[derive(Clone, Debug)]
pub struct Idsp<T, S> {
    /// Coefficients `[b0, b1, b2, −a1, −a2]`.
    pub coeff: idsp::iir::Biquad<T>,
    /// The filter state (DF1 or DF2T).
    pub state: S,
}

macro_rules! impl_float {
    ($t:ty) => {
        impl Step<$t> for biquad::DirectForm2Transposed<$t> {
            #[inline(always)]
            fn step(&mut self, x: $t) -> $t {
                biquad::Biquad::run(self, x)
            }
        }
        impl Step<$t> for biquad::DirectForm1<$t> {
            #[inline(always)]
            fn step(&mut self, x: $t) -> $t {
                biquad::Biquad::run(self, x)
            }
        }
        impl Step<$t> for Idsp<$t, idsp::iir::DirectForm2Transposed<$t>> {
            #[inline(always)]
            fn step(&mut self, x: $t) -> $t {
                self.coeff.process(&mut self.state, x)
            }
        }
        impl Step<$t> for Idsp<$t, idsp::iir::DirectForm1<$t>> {
            #[inline(always)]
            fn step(&mut self, x: $t) -> $t {
                self.coeff.process(&mut self.state, x)
            }
        }
    };
}
impl_float!(f32);
impl_float!(f64);

/// The design compared: the filter `F(s) = ω_f²/(s² + 2 D_f ω_f s + ω_f²)`
/// of eq. (8) at the start parameters (ω_f = 200 rad/s, D_f = 1), bilinear
/// and pre-warped at `T_s` = 1 ms — the section every controller runs.
#[must_use]
pub fn design() -> BiquadCoeffs {
    let p = Params::start();
    BiquadCoeffs::lowpass(p.reference.omega_f, p.reference.d_f, p.ts).expect("F designs")
}

/// The `biquad` crate's coefficients from the design, rounded to `T`.
#[must_use]
pub fn biquad_coeffs<T: Real>(c: &BiquadCoeffs) -> biquad::Coefficients<T> {
    biquad::Coefficients {
        a1: T::of(c.a[0]),
        a2: T::of(c.a[1]),
        b0: T::of(c.b[0]),
        b1: T::of(c.b[1]),
        b2: T::of(c.b[2]),
    }
}

/// `idsp`'s coefficients from the design, rounded to `T` (`a' = −a`).
#[must_use]
pub fn idsp_coeffs<T: Real>(c: &BiquadCoeffs) -> idsp::iir::Biquad<T> {
    idsp::iir::Biquad {
        ba: [
            T::of(c.b[0]),
            T::of(c.b[1]),
            T::of(c.b[2]),
            -T::of(c.a[0]),
            -T::of(c.a[1]),
        ],
    }
}

/// `n` seeded inputs uniform in ±0.1 (rad-sized).
#[must_use]
pub fn inputs<T: Real>(seed: u64, n: usize) -> Vec<T> {
    let mut r = SplitMix64::new(seed);
    (0..n).map(|_| T::of(0.2 * r.uniform() - 0.1)).collect()
}

macro_rules! constructors {
    ($t:ty, $df2t:ident, $df1:ident) => {
        /// The three transposed-direct-form-II sections `(sbw, biquad, idsp)`.
        #[must_use]
        pub fn $df2t(
            c: &BiquadCoeffs,
        ) -> (
            Df2t<$t>,
            biquad::DirectForm2Transposed<$t>,
            Idsp<$t, idsp::iir::DirectForm2Transposed<$t>>,
        ) {
            (
                Df2t::new(c),
                biquad::DirectForm2Transposed::new(biquad_coeffs(c)),
                Idsp {
                    coeff: idsp_coeffs(c),
                    state: Default::default(),
                },
            )
        }

        /// The three direct-form-I sections `(sbw, biquad, idsp)`.
        #[must_use]
        pub fn $df1(
            c: &BiquadCoeffs,
        ) -> (
            Df1<$t>,
            biquad::DirectForm1<$t>,
            Idsp<$t, idsp::iir::DirectForm1<$t>>,
        ) {
            (
                Df1::new(c),
                biquad::DirectForm1::new(biquad_coeffs(c)),
                Idsp {
                    coeff: idsp_coeffs(c),
                    state: Default::default(),
                },
            )
        }
    };
}
constructors!(f64, df2t_f64, df1_f64);
constructors!(f32, df2t_f32, df1_f32);

/// Run a section over `xs`.
pub fn run<T: Copy, S: Step<T>>(s: &mut S, xs: &[T]) -> Vec<T> {
    xs.iter().map(|&x| s.step(x)).collect()
}
