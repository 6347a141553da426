//! Per-sample biquad realisations. Each holds its coefficients (rounded once
//! from the `f64` design) and its state; [`Section::process`] is
//! allocation-free, branch-free and O(1).

use super::design::{BiquadCoeffs, FilterError};
use crate::Real;

/// One second-order section stepped per sample.
pub trait Section<T: Real> {
    /// Filter one sample.
    fn process(&mut self, x: T) -> T;
    /// Zero the state.
    fn reset(&mut self);
    /// Set the state to the steady state of a constant input `x` (so the
    /// next outputs are the DC response `G(1)·x` with no transient). Used to
    /// start or switch filters bumplessly.
    fn settle(&mut self, x: T);
    /// The DC gain of the realised section, `G(1)`.
    fn dc_gain(&self) -> T;
}

/// Transposed direct form II.
///
/// `y = b0 x + s1;  s1 ← b1 x − a1 y + s2;  s2 ← b2 x − a2 y`.
/// Fast and accurate in `f64`; in `f32` its round-off noise gain grows like
/// `1/(ω T)²` for poles near `z = 1`, so use [`Svf`] there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Df2t<T: Real> {
    b: [T; 3],
    a: [T; 2],
    s: [T; 2],
    dc: T,
}

impl<T: Real> Df2t<T> {
    /// Realise a design.
    #[must_use]
    pub fn new(c: &BiquadCoeffs) -> Self {
        Df2t {
            b: c.b.map(T::of),
            a: c.a.map(T::of),
            s: [T::zero(); 2],
            dc: T::of(c.dc_gain()),
        }
    }
}

impl<T: Real> Section<T> for Df2t<T> {
    #[inline(always)]
    fn process(&mut self, x: T) -> T {
        let y = self.b[0] * x + self.s[0];
        // scipy's `sosfilt` order, so f64 results are bit-identical to it
        // (tested). It costs a longer dependency chain from one sample to
        // the next (`y → a·y → − → + s₁`, where `s₁ + b₁x − a₁y` would be one
        // operation shorter and about 1 ns faster, but round differently).
        self.s[0] = self.b[1] * x - self.a[0] * y + self.s[1];
        self.s[1] = self.b[2] * x - self.a[1] * y;
        y
    }
    fn reset(&mut self) {
        self.s = [T::zero(); 2];
    }
    fn settle(&mut self, x: T) {
        let y = self.dc * x;
        self.s[1] = self.b[2] * x - self.a[1] * y;
        self.s[0] = self.b[1] * x - self.a[0] * y + self.s[1];
    }
    fn dc_gain(&self) -> T {
        self.dc
    }
}

/// Direct form I: states are the last two inputs and outputs.
///
/// Use it where the coefficients are retuned while running
/// ([`Df1::set_coeffs`]): the state does not depend on the coefficients, so
/// a swap changes the dynamics from the next sample on without a jump in
/// the stored signals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Df1<T: Real> {
    b: [T; 3],
    a: [T; 2],
    x: [T; 2],
    y: [T; 2],
    dc: T,
}

impl<T: Real> Df1<T> {
    /// Realise a design.
    #[must_use]
    pub fn new(c: &BiquadCoeffs) -> Self {
        Df1 {
            b: c.b.map(T::of),
            a: c.a.map(T::of),
            x: [T::zero(); 2],
            y: [T::zero(); 2],
            dc: T::of(c.dc_gain()),
        }
    }

    /// Swap in new coefficients, keeping the signal history.
    pub fn set_coeffs(&mut self, c: &BiquadCoeffs) {
        self.b = c.b.map(T::of);
        self.a = c.a.map(T::of);
        self.dc = T::of(c.dc_gain());
    }
}

impl<T: Real> Section<T> for Df1<T> {
    #[inline(always)]
    fn process(&mut self, x: T) -> T {
        let y = self.b[0] * x + self.b[1] * self.x[0] + self.b[2] * self.x[1]
            - self.a[0] * self.y[0]
            - self.a[1] * self.y[1];
        self.x = [x, self.x[0]];
        self.y = [y, self.y[0]];
        y
    }
    fn reset(&mut self) {
        self.x = [T::zero(); 2];
        self.y = [T::zero(); 2];
    }
    fn settle(&mut self, x: T) {
        let y = self.dc * x;
        self.x = [x; 2];
        self.y = [y; 2];
    }
    fn dc_gain(&self) -> T {
        self.dc
    }
}

/// Trapezoidal (topology-preserving) state-variable filter.
///
/// The section is written as the normalised analog prototype
/// `(m-mix of high, band, low) / (s'² + k s' + 1)` whose two integrators
/// are discretised by the trapezoidal rule with gain `g` (Zavalishin's TPT /
/// Simper's linear SVF). Any stable [`BiquadCoeffs`] maps to it exactly:
/// with `D(z⁻¹) = 1 + a1 z⁻¹ + a2 z⁻²`, the inverse bilinear transform gives
/// `g = √((1 + a1 + a2)/(1 − a1 + a2))`, `k = 2(1 − a2)/((1 − a1 + a2) g)`
/// — both formed in `f64` from the design, where the small `1 + a1 + a2`
/// of a pole near `z = 1` is exact to ~1e-12.
///
/// **Why this realisation for `f32`:** the states are integrator states of
/// signal size and the coefficients `g`, `g²` are small numbers held with
/// full relative precision, instead of `a1 ≈ −2`, `a2 ≈ 1` whose rounding
/// moves the poles and whose round-off noise the recursion amplifies by
/// about `1/(ωT)²` (≈ 2·10⁴ for the 1.2 Hz yaw mode at 1 kHz). The SVF's
/// amplification is of order `1/(ωT)` instead.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Svf<T: Real> {
    a1: T,
    a2: T,
    a3: T,
    /// High-frequency gain `c2`, applied to `x − LP`.
    m0: T,
    /// Band-pass weight.
    m1: T,
    /// DC gain: weight of the low-pass output.
    mdc: T,
    ic1: T,
    ic2: T,
}

impl<T: Real> Svf<T> {
    /// Realise a design; fails for sections that are not strictly stable.
    pub fn new(c: &BiquadCoeffs) -> Result<Self, FilterError> {
        if c.b.iter().chain(c.a.iter()).any(|v| !v.is_finite()) {
            return Err(FilterError::NonFinite);
        }
        if !c.is_stable() {
            return Err(FilterError::Unstable);
        }
        let [a1, a2] = c.a;
        let [b0, b1, b2] = c.b;
        // Inverse bilinear with K = 1 (K cancels from every SVF coefficient).
        let lead = 1.0 - a1 + a2; // s² coefficient of the analog denominator
        let d0 = 1.0 + a1 + a2; // s⁰ coefficient: D(z = 1)
        let d1 = 2.0 * (1.0 - a2);
        let g = libm::sqrt(d0 / lead);
        let k = d1 / (lead * g);
        // Analog numerator, normalised by the denominator's lead.
        let c2 = (b0 - b1 + b2) / lead;
        let c1 = 2.0 * (b0 - b2) / lead;
        let c0 = (b0 + b1 + b2) / lead;
        // y = c2·HP + (c1/g)·BP + (c0/g²)·LP with HP = x − k BP − LP, i.e.
        // y = c2 (x − LP) + (c1/g − k c2) BP + (c0/g²) LP. Weighting `x − LP`
        // rather than `x` and `LP` separately avoids the cancellation
        // c2 x + (c0/g² − c2) LP at low frequency when the section's
        // high-frequency gain is large (G_ref⁻¹F: ≈ 160): the DC gain is then
        // one coefficient, exact to the f32 rounding of a single number.
        let m0 = c2;
        let m1 = c1 / g - k * c2;
        let mdc = c0 / (g * g);
        let ga1 = 1.0 / (1.0 + g * (g + k));
        let ga2 = g * ga1;
        let ga3 = g * ga2;
        Ok(Svf {
            a1: T::of(ga1),
            a2: T::of(ga2),
            a3: T::of(ga3),
            m0: T::of(m0),
            m1: T::of(m1),
            mdc: T::of(mdc),
            ic1: T::zero(),
            ic2: T::zero(),
        })
    }
}

impl<T: Real> Svf<T> {
    /// The identity section `y = x`.
    #[must_use]
    pub fn passthrough() -> Self {
        Svf {
            a1: T::one(),
            a2: T::zero(),
            a3: T::zero(),
            m0: T::one(),
            m1: T::zero(),
            mdc: T::one(),
            ic1: T::zero(),
            ic2: T::zero(),
        }
    }
}

impl<T: Real> Section<T> for Svf<T> {
    #[inline(always)]
    fn process(&mut self, x: T) -> T {
        let v3 = x - self.ic2;
        let v1 = self.a1 * self.ic1 + self.a2 * v3; // band-pass
        let v2 = self.ic2 + self.a2 * self.ic1 + self.a3 * v3; // low-pass
        let two = T::one() + T::one();
        self.ic1 = two * v1 - self.ic1;
        self.ic2 = two * v2 - self.ic2;
        self.m0 * (x - v2) + self.m1 * v1 + self.mdc * v2
    }
    fn reset(&mut self) {
        self.ic1 = T::zero();
        self.ic2 = T::zero();
    }
    fn settle(&mut self, x: T) {
        // Steady state of a constant input: band-pass 0, low-pass x.
        self.ic1 = T::zero();
        self.ic2 = x;
    }
    fn dc_gain(&self) -> T {
        // At DC the band-pass is 0 and the low-pass equals x.
        self.mdc
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run<S: Section<f64>>(s: &mut S, xs: &[f64]) -> [f64; 64] {
        let mut out = [0.0; 64];
        for (o, &x) in out.iter_mut().zip(xs) {
            *o = s.process(x);
        }
        out
    }

    #[test]
    fn three_realisations_agree_in_f64() {
        let c = BiquadCoeffs::bilinear([1.0, 3.0, 50.0], [1.0, 5.0, 40.0], 1e-2, None).unwrap();
        let xs: [f64; 64] = core::array::from_fn(|i| ((i * 37 % 11) as f64 - 5.0) * 0.3);
        let a = run(&mut Df2t::new(&c), &xs);
        let b = run(&mut Df1::new(&c), &xs);
        let s = run(&mut Svf::new(&c).unwrap(), &xs);
        for i in 0..64 {
            assert!((a[i] - b[i]).abs() < 1e-12, "{i}: {} {}", a[i], b[i]);
            assert!((a[i] - s[i]).abs() < 1e-12, "{i}: {} {}", a[i], s[i]);
        }
    }

    #[test]
    fn settle_gives_the_dc_response_without_transient() {
        let c = BiquadCoeffs::lowpass(200.0, 1.0, 1e-3).unwrap().scaled(3.0);
        let mut a = Df2t::<f64>::new(&c);
        let mut b = Df1::<f64>::new(&c);
        let mut s = Svf::<f64>::new(&c).unwrap();
        a.settle(2.0);
        b.settle(2.0);
        s.settle(2.0);
        for _ in 0..5 {
            assert!((a.process(2.0) - 6.0).abs() < 1e-12);
            assert!((b.process(2.0) - 6.0).abs() < 1e-12);
            assert!((s.process(2.0) - 6.0).abs() < 1e-12);
        }
        assert!((s.dc_gain() - 3.0).abs() < 1e-12);
    }

    #[test]
    fn svf_rejects_unstable() {
        let c = BiquadCoeffs {
            b: [1.0, 0.0, 0.0],
            a: [-2.0, 1.0],
        }; // double pole at z = 1
        assert_eq!(Svf::<f64>::new(&c).err(), Some(FilterError::Unstable));
    }
}
