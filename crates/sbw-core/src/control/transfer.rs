//! The bumpless-transfer offsets: what a controller taking over a running
//! command (see [`crate::control::switch`]) cannot represent in its own
//! states, decaying to zero.
//!
//! Two uses, both with the same exponential decay
//!
//! ```text
//! o[k+1] = λ o[k],  λ = exp(−T_s/τ)      (τ = Limits::transfer_tau, default 50 ms)
//! ```
//!
//! - **error offset** (torque and position control): the incoming law's
//!   control error at the switch, `e₀`, is subtracted from the error it acts
//!   on, so its proportional and integral parts start from zero and the
//!   mismatch between the two controllers' operating points is faded in;
//! - **command offset**: a controller with an integrator loads the
//!   handed-over command into its integral term; one without (the open
//!   loop, or `K_i = 0` such as the default position gains) has no state
//!   that could hold a torque, so the difference between the handed-over
//!   command and what its law would output is added to its command as a
//!   decaying offset (also the part beyond `±M_max` an integrator cannot
//!   hold).
//!
//! The first command after the switch therefore equals the handed-over one
//! and the new controller's own law takes over within ~3τ. The decay is an
//! exact exponential (not a ramp), so an offset's own contribution to the
//! per-period change, `(1 − λ)|o| ≈ T_s |o|/τ`, is largest at the switch
//! and falls off after it; for a command offset with τ = 50 ms and
//! `|o|` ≤ 1.5 Nm it stays below one 0.03 Nm quantisation step (the loop
//! then shares it out further). Values below 1e-6 (Nm or rad) are flushed
//! to exactly zero (no subnormals in `f32`).
//!
//! Why offsets and not a command blend: the offsets leave the new feedback
//! law active from the first period (the loop stays closed and keeps its
//! damping), whereas blending two commands would need the outgoing
//! controller to keep producing commands.
//!
//! ```
//! use sbw_core::control::TransferOffset;
//!
//! let mut o = TransferOffset::<f64>::new(0.05, 1e-3);
//! o.set(1.0);
//! for _ in 0..50 {
//!     o.advance();
//! }
//! assert!((o.value() - (-1.0f64).exp()).abs() < 1e-12); // one τ later
//! ```

use crate::Real;

/// Below this magnitude (Nm or rad) an offset is set to exactly zero.
pub const FLUSH: f64 = 1e-6;

/// An exponentially decaying transfer offset (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TransferOffset<T: Real> {
    lambda: T,
    flush: T,
    o: T,
}

impl<T: Real> TransferOffset<T> {
    /// Time constant `tau` \[s\] > 0 at period `ts` \[s\] (validated by the
    /// controllers' `try_new` through [`super::Limits::validate`]).
    #[must_use]
    pub fn new(tau: f64, ts: f64) -> Self {
        TransferOffset {
            lambda: T::of(libm::exp(-ts / tau)),
            flush: T::of(FLUSH),
            o: T::zero(),
        }
    }

    /// The offset of this period.
    #[must_use]
    #[inline(always)]
    pub fn value(&self) -> T {
        self.o
    }

    /// Start a new transfer with offset `o`.
    pub fn set(&mut self, o: T) {
        self.o = o;
    }

    /// Decay by one period.
    #[inline]
    pub fn advance(&mut self) {
        let o = self.o * self.lambda;
        self.o = if o.abs() < self.flush { T::zero() } else { o };
    }

    /// Zero the offset.
    pub fn reset(&mut self) {
        self.o = T::zero();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decays_to_exactly_zero() {
        let mut o = TransferOffset::<f32>::new(0.05, 1e-3);
        o.set(-7.5);
        let mut k = 0;
        while o.value() != 0.0 {
            let before = o.value();
            o.advance();
            assert!(o.value().abs() < before.abs());
            k += 1;
            assert!(k < 1000);
        }
        // ln(7.5/1e-6)·50 ≈ 791 periods.
        assert!((780..=800).contains(&k), "{k}");
    }
}
