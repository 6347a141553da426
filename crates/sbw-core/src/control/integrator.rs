//! The integral term `K_i/s` of the torque (13) and position (29) laws,
//! discretised by forward Euler with conditional-integration anti-windup.
//!
//! ## Rule
//!
//! ```text
//! u[k]   = … + i[k]                          the command of period k uses i[k]
//! i[k+1] = clamp(i[k] + K_i T_s e[k], ±M_max)   unless the step is held (below)
//! ```
//!
//! i.e. `K_i T_s z⁻¹ / (1 − z⁻¹)` per period: the integral acts one period
//! after the error that fed it, which keeps the saturation decision of
//! period `k` (made on `u[k]`) causal. The state `i` is the integral term
//! itself, in Nm.
//!
//! ## Anti-windup
//!
//! *Conditional integration:* the step is held (`i[k+1] = i[k]`) when the
//! command of period `k` was limited (saturation or rate limit, see
//! [`Saturation`]) and the increment has the sign that would push it further
//! into the limit. *Clamping:* the state never leaves `[−M_max, M_max]`.
//!
//! **Bound.** While the command stays limited at `+M_max` the state is
//! non-increasing (non-decreasing at `−M_max`), so at the end of a forced
//! saturation `i` is at most its value at the first limited period, and
//! always `|i| ≤ M_max`: the integrator contributes *no* overshoot beyond its
//! pre-saturation value. The only excess is the single increment
//! `K_i T_s |e|` integrated in the period before the limit was first hit.
//!
//! ```
//! use sbw_core::control::{Integrator, Saturation};
//!
//! let mut i = Integrator::<f64>::new(100.0, 1e-3, 7.5);
//! i.update(2.0, Saturation::None);
//! assert!((i.value() - 0.2).abs() < 1e-12); // K_i T_s e
//! i.update(2.0, Saturation::High); // would push further into +M_max: held
//! assert!((i.value() - 0.2).abs() < 1e-12);
//! i.update(-1.0, Saturation::High); // back out of the limit: integrates
//! assert!((i.value() - 0.1).abs() < 1e-12);
//! ```

use super::limits::{clamp, Saturation};
use crate::Real;

/// A forward-Euler integral term with conditional integration and clamping
/// (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Integrator<T: Real> {
    /// `K_i T_s`, rounded once to `T`; 0 when the law has no integral.
    k: T,
    limit: T,
    i: T,
}

impl<T: Real> Integrator<T> {
    /// `ki` \[1/s or Nm/(rad s)\] ≥ 0, period `ts` \[s\], clamp `limit` \[Nm\]
    /// (the torque limit). Validated by the controllers' `try_new`.
    #[must_use]
    pub fn new(ki: f64, ts: f64, limit: f64) -> Self {
        Integrator {
            k: T::of(ki * ts),
            limit: T::of(limit),
            i: T::zero(),
        }
    }

    /// `true` when `K_i > 0`.
    #[must_use]
    pub fn present(&self) -> bool {
        self.k > T::zero()
    }

    /// The integral term `i[k]` \[Nm\].
    #[must_use]
    #[inline(always)]
    pub fn value(&self) -> T {
        self.i
    }

    /// Integrate the error `e[k]` of a period whose command was limited on
    /// side `sat` (module docs).
    #[inline]
    pub fn update(&mut self, e: T, sat: Saturation) {
        let d = self.k * e;
        let held = match sat {
            Saturation::High => d > T::zero(),
            Saturation::Low => d < T::zero(),
            Saturation::None => false,
        };
        if !held {
            self.i = clamp(self.i + d, -self.limit, self.limit);
        }
    }

    /// Set the state to `target` as far as it can hold it (bumpless
    /// transfer) and return the rest: all of `target` when there is no
    /// integral (`K_i = 0`), the part beyond `±M_max` otherwise.
    pub fn set(&mut self, target: T) -> T {
        if self.present() {
            self.i = clamp(target, -self.limit, self.limit);
            target - self.i
        } else {
            self.i = T::zero();
            target
        }
    }

    /// Zero the state.
    pub fn reset(&mut self) {
        self.i = T::zero();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn held_only_in_the_direction_of_the_limit_and_clamped() {
        let mut i = Integrator::<f32>::new(1000.0, 1e-3, 7.5);
        for _ in 0..100 {
            i.update(1.0, Saturation::None);
        }
        assert_eq!(i.value(), 7.5); // clamped, not 100
        i.update(-1.0, Saturation::Low); // would push into −M_max: held
        assert_eq!(i.value(), 7.5);
        i.update(-1.0, Saturation::High);
        assert_eq!(i.value(), 6.5);
    }

    #[test]
    fn set_returns_what_it_cannot_hold() {
        let mut none = Integrator::<f64>::new(0.0, 1e-3, 7.5);
        assert!(!none.present());
        assert_eq!(none.set(2.0), 2.0);
        assert_eq!(none.value(), 0.0);
        none.update(5.0, Saturation::None);
        assert_eq!(none.value(), 0.0);
        let mut some = Integrator::<f64>::new(110.0, 1e-3, 7.5);
        assert_eq!(some.set(2.0), 0.0);
        assert_eq!(some.value(), 2.0);
        assert_eq!(some.set(9.0), 1.5);
        assert_eq!(some.value(), 7.5);
    }
}
