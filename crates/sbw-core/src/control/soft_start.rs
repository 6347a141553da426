//! The ramp-in of a soft start ([`SoftStart`]): the gain `g[k]` that takes
//! a controller's output from zero to full over `T_ramp` after a start or a
//! reset ([`Guarded`](super::Guarded) applies it and first primes the
//! controller's states from the first measurement).
//!
//! ```text
//! g[k] = (k / N)²   for k < N = round(T_ramp / T_s),   then 1
//! M_mot[k] = g[k] · u[k]
//! ```
//!
//! **Why quadratic.** It bounds the output in the first `t` seconds by
//! `(t/T_ramp)² M_max` for *any* command the law computes, saturated or
//! not: with the default `T_ramp` = 200 ms, 0.0625 · 7.5 Nm = 0.47 Nm in
//! the first 50 ms, whatever the initial encoder angle (an open loop
//! started at θ_mot = π wants `c_ref π` ≫ `M_max`). A linear ramp would
//! allow 1.9 Nm there, a smoothstep 1.2 Nm. The price is the steepest
//! slope at the end, `2 M_max / T_ramp` = 75 Nm/s at full torque, below
//! the 100 Nm/s of the fault ramp. The first output is exactly 0.
//!
//! ```
//! use sbw_core::control::SoftStart;
//!
//! let mut r = SoftStart::<f32>::new(0.2, 1e-3).unwrap();
//! assert_eq!(r.next_gain(), 0.0);
//! for _ in 1..50 {
//!     r.next_gain();
//! }
//! assert!((r.next_gain() - 0.0625).abs() < 1e-6); // k = 50: (50/200)²
//! for _ in 51..200 {
//!     r.next_gain();
//! }
//! assert_eq!(r.next_gain(), 1.0);
//! assert!(r.done());
//! ```

use super::error::ControlError;
use crate::Real;

/// The ramp-in gain schedule (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SoftStart<T: Real> {
    n: u32,
    inv_n: T,
    k: u32,
}

impl<T: Real> SoftStart<T> {
    /// A ramp over `ramp_time` \[s\] (finite, in `[0, 10]`; 0: no ramp) at
    /// the period `ts` \[s\].
    pub fn new(ramp_time: f64, ts: f64) -> Result<Self, ControlError> {
        if !(ts.is_finite() && ts > 0.0) {
            return Err(ControlError::BadLimit { field: "ts" });
        }
        if !(ramp_time.is_finite() && (0.0..=10.0).contains(&ramp_time)) {
            return Err(ControlError::BadSafety {
                field: "soft_start.ramp_time",
                expected: "in [0, 10] s",
            });
        }
        let n = libm::round(ramp_time / ts) as u32;
        Ok(SoftStart {
            n,
            inv_n: T::of(if n > 0 { 1.0 / f64::from(n) } else { 0.0 }),
            k: 0,
        })
    }

    /// The gain of this period, then advance one period.
    #[inline]
    pub fn next_gain(&mut self) -> T {
        if self.k >= self.n {
            return T::one();
        }
        let x = T::of(f64::from(self.k)) * self.inv_n;
        self.k += 1;
        x * x
    }

    /// Has the ramp reached full gain (every later gain is 1)?
    #[must_use]
    pub fn done(&self) -> bool {
        self.k >= self.n
    }

    /// The ramp length in periods.
    #[must_use]
    pub fn periods(&self) -> u32 {
        self.n
    }

    /// Start the ramp again from zero.
    pub fn reset(&mut self) {
        self.k = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounded_monotone_and_complete() {
        let mut r = SoftStart::<f64>::new(0.2, 1e-3).unwrap();
        assert_eq!(r.periods(), 200);
        let g: std::vec::Vec<f64> = (0..300).map(|_| r.next_gain()).collect();
        assert_eq!(g[0], 0.0);
        assert!(g.windows(2).all(|w| w[1] >= w[0]));
        // The bound of the module docs: g ≤ (t/T)², 0.0625 at 50 ms.
        assert!(g[..=50].iter().all(|&x| x <= 0.0625 + 1e-15));
        assert_eq!(g[200], 1.0);
        // No ramp: full gain at once.
        let mut none = SoftStart::<f32>::new(0.0, 1e-3).unwrap();
        assert!(none.done());
        assert_eq!(none.next_gain(), 1.0);
        r.reset();
        assert_eq!(r.next_gain(), 0.0);
        for bad in [-0.1, f64::NAN, 11.0] {
            assert_eq!(
                SoftStart::<f64>::new(bad, 1e-3).unwrap_err(),
                ControlError::BadSafety {
                    field: "soft_start.ramp_time",
                    expected: "in [0, 10] s"
                }
            );
        }
    }
}
