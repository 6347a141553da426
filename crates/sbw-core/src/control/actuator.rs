//! The output stage every controller shares: torque saturation, optional
//! torque-rate limit, optional command quantisation, and the fault ramp
//! ([`Actuator`]), configured by [`Limits`].
//!
//! Per period, a raw command `u` becomes the output `M_mot` by
//!
//! ```text
//! u_sat = clamp(u, ±M_max)                                   saturation
//! u_lim = clamp(u_sat, u_lim[k−1] ± r T_s)                   rate limit (optional)
//! M_mot = clamp(q · round(u_lim / q), ±q ⌊M_max / q⌋)        quantisation (optional)
//! ```
//!
//! The rate limiter acts on the *unquantised* `u_lim`, so a slope below
//! `q/(2 T_s)` still moves the command (a quantised limiter would round
//! every step back to where it was). Quantisation rounds to the nearest
//! level but never beyond the limit: the largest level is `q ⌊M_max/q⌋`.
//! Hence `|M_mot| ≤ M_max` always, and with both options on
//! `|ΔM_mot| ≤ r T_s + q` per period.
//!
//! When a fault is latched ([`Actuator::trip`]) the output ramps from its
//! last value to zero at [`Limits::fault_ramp_slope`] per second (reaching
//! zero after at most `|M_mot|/slope + T_s`) and then stays exactly 0.
//!
//! ```
//! use sbw_core::control::{Actuator, Limits, Saturation};
//!
//! let l = Limits { quantum: Some(0.03), ..Limits::default() };
//! let mut a = Actuator::<f32>::new(&l, 1e-3).unwrap();
//! assert_eq!(a.apply(100.0), 7.5); // saturated at +7.5 Nm
//! assert_eq!(a.saturation(), Saturation::High);
//! assert!((a.apply(0.046) - 0.06).abs() < 1e-6); // nearest 0.03 Nm level
//! ```

use super::error::ControlError;
use super::limits::{clamp, Limits, Saturation};
use super::measurement::{Fault, FaultReason, Signal, Signals};
use crate::Real;

/// The shared output stage (module docs): coefficients rounded once to `T`,
/// state of the rate limiter and the fault latch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Actuator<T: Real> {
    m_max: T,
    quantise: bool,
    q: T,
    inv_q: T,
    level_max: T,
    rate_limit: bool,
    rate_step: T,
    fault_step: T,
    /// Continuous (unquantised) limited command: the rate-limiter and ramp
    /// state.
    u_lim: T,
    /// Last output.
    u_out: T,
    /// Last raw command.
    u_raw: T,
    sat: Saturation,
    fault: Option<Fault>,
}

impl<T: Real> Actuator<T> {
    /// Validate `l` and round it to `T` for period `ts` \[s\] (> 0, finite).
    pub fn new(l: &Limits, ts: f64) -> Result<Self, ControlError> {
        l.validate()?;
        if !(ts.is_finite() && ts > 0.0) {
            return Err(ControlError::BadLimit { field: "ts" });
        }
        let q = l.quantum.unwrap_or(1.0);
        Ok(Actuator {
            m_max: T::of(l.m_max),
            quantise: l.quantum.is_some(),
            q: T::of(q),
            inv_q: T::of(1.0 / q),
            level_max: T::of(l.level_max()),
            rate_limit: l.rate_max.is_some(),
            rate_step: T::of(l.rate_max.unwrap_or(0.0) * ts),
            fault_step: T::of(l.fault_ramp_slope() * ts),
            u_lim: T::zero(),
            u_out: T::zero(),
            u_raw: T::zero(),
            sat: Saturation::None,
            fault: None,
        })
    }

    /// Turn a raw command into the output (module docs) and remember the
    /// limiting side. A non-finite raw command latches a
    /// [`Signal::Command`] fault and ramps instead. Must not be called while
    /// a fault is latched (the controllers call [`Actuator::ramp`] then).
    #[inline]
    pub fn apply(&mut self, raw: T) -> T {
        if !raw.finite() {
            return self.trip(Fault {
                signal: Signal::Command,
                reason: FaultReason::NonFinite,
            });
        }
        self.u_raw = raw;
        let mut u = clamp(raw, -self.m_max, self.m_max);
        if self.rate_limit {
            u = clamp(u, self.u_lim - self.rate_step, self.u_lim + self.rate_step);
        }
        self.sat = if raw > u {
            Saturation::High
        } else if raw < u {
            Saturation::Low
        } else {
            Saturation::None
        };
        self.u_lim = u;
        self.u_out = self.quantised(u);
        self.u_out
    }

    /// Latch `fault` (the first one latched is kept) and output the first
    /// step of the ramp from the last output towards zero.
    pub fn trip(&mut self, fault: Fault) -> T {
        self.latch(fault);
        self.ramp()
    }

    /// Latch `fault` (the first one latched is kept) without stepping: the
    /// next [`Actuator::ramp`] takes the first step from the last output.
    pub fn latch(&mut self, fault: Fault) {
        if self.fault.is_none() {
            self.fault = Some(fault);
            // Ramp from what was actually applied.
            self.u_lim = self.u_out;
        }
    }

    /// One period of the fault ramp: move the output one slope step towards
    /// zero, then hold exactly 0.
    #[inline]
    pub fn ramp(&mut self) -> T {
        let s = self.fault_step;
        let u = self.u_lim;
        // Sign-symmetric ramp; the last partial step lands on exactly 0.
        self.u_lim = if u > s {
            u - s
        } else if u < -s {
            u + s
        } else {
            T::zero()
        };
        self.sat = Saturation::None;
        self.u_raw = self.u_lim;
        self.u_out = self.quantised(self.u_lim);
        self.u_out
    }

    /// Continue from a command applied by someone else (bumpless switch):
    /// the rate limiter and the fault ramp start from `m_mot`, clamped to
    /// the limit. A non-finite `m_mot` latches a [`Signal::Command`] fault
    /// with the output at 0.
    pub fn preset(&mut self, m_mot: T) {
        self.sat = Saturation::None;
        if m_mot.finite() {
            let u = clamp(m_mot, -self.m_max, self.m_max);
            self.u_lim = u;
            self.u_out = u;
            self.u_raw = u;
        } else {
            self.u_lim = T::zero();
            self.u_out = T::zero();
            self.u_raw = T::zero();
            if self.fault.is_none() {
                self.fault = Some(Fault {
                    signal: Signal::Command,
                    reason: FaultReason::NonFinite,
                });
            }
        }
    }

    /// Back to rest, fault cleared.
    pub fn reset(&mut self) {
        self.u_lim = T::zero();
        self.u_out = T::zero();
        self.u_raw = T::zero();
        self.sat = Saturation::None;
        self.fault = None;
    }

    /// The latched fault.
    #[must_use]
    pub fn fault(&self) -> Option<Fault> {
        self.fault
    }

    /// The limiting side of the last command.
    #[must_use]
    pub fn saturation(&self) -> Saturation {
        self.sat
    }

    /// The last output `M_mot`.
    #[must_use]
    pub fn command(&self) -> T {
        self.u_out
    }

    /// The last raw command.
    #[must_use]
    pub fn unsaturated(&self) -> T {
        self.u_raw
    }

    /// The saturation limit `M_max` in `T`.
    #[must_use]
    pub fn limit(&self) -> T {
        self.m_max
    }

    /// The controller-independent part of [`Signals`], completed with the
    /// controller's own internals.
    #[must_use]
    pub fn signals(
        &self,
        reference: T,
        error: T,
        integrator: T,
        derivative: T,
        offset: T,
    ) -> Signals<T> {
        Signals {
            reference,
            error,
            integrator,
            derivative,
            offset,
            unsaturated: self.u_raw,
            command: self.u_out,
            saturated: self.sat != Saturation::None,
            fault: self.fault,
        }
    }

    #[inline(always)]
    fn quantised(&self, u: T) -> T {
        if self.quantise {
            // Round half away from zero, then never beyond the largest level.
            let v = (u * self.inv_q).round() * self.q;
            clamp(v, -self.level_max, self.level_max)
        } else {
            u
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quantised_limits(m_max: f64) -> Limits {
        Limits {
            m_max,
            quantum: Some(Limits::SENSO_QUANTUM),
            ..Limits::default()
        }
    }

    fn on_grid(u: f64, q: f64) -> bool {
        ((u / q) - libm::round(u / q)).abs() < 1e-4
    }

    #[test]
    fn saturation_is_never_exceeded() {
        let mut a = Actuator::<f64>::new(&Limits::default(), 1e-3).unwrap();
        for k in 0..2000 {
            let raw = 20.0 * libm::sin(k as f64 * 0.01) + if k == 7 { 1e30 } else { 0.0 };
            let u = a.apply(raw);
            assert!(u.abs() <= 7.5, "{u}");
            let want = if raw > 7.5 {
                Saturation::High
            } else if raw < -7.5 {
                Saturation::Low
            } else {
                Saturation::None
            };
            assert_eq!(a.saturation(), want, "raw {raw}");
        }
    }

    #[test]
    fn quantisation_rounds_to_nearest_and_never_beyond_the_limit() {
        let q = Limits::SENSO_QUANTUM;
        for (m_max, top) in [(7.5, 7.5), (7.51, 7.5), (7.49, 7.47), (0.03, 0.03)] {
            let l = quantised_limits(m_max);
            assert!((l.level_max() - top).abs() < 1e-12, "{m_max}");
            assert!(l.level_max() <= m_max);
            let mut a = Actuator::<f32>::new(&l, 1e-3).unwrap();
            assert!((a.apply(100.0) as f64 - top).abs() < 1e-6);
            assert!(a.apply(100.0) <= m_max as f32);
            assert!(a.apply(-100.0) >= -(m_max as f32));
        }
        let mut a = Actuator::<f64>::new(&quantised_limits(7.5), 1e-3).unwrap();
        for (raw, want) in [
            (0.044, 0.03),
            (0.046, 0.06),
            (-0.044, -0.03),
            (-0.046, -0.06),
            (0.014, 0.0),
            (7.49, 7.5),
            (3.0, 3.0),
        ] {
            let u = a.apply(raw);
            assert!((u - want).abs() < 1e-12, "{raw} → {u}, want {want}");
        }
        for k in 0..10_000 {
            let u = a.apply(8.0 * libm::sin(k as f64 * 1.3e-3));
            assert!(on_grid(u, q) && u.abs() <= 7.5, "{u}");
        }
    }

    #[test]
    fn rate_limit_is_respected_and_moves_below_half_a_quantum() {
        let ts = 1e-3;
        // 10 Nm/s is 0.01 Nm per period, below q/2: a quantised limiter
        // would stall; the unquantised one moves at exactly the slope.
        for (rate, quantum) in [(10.0, Some(0.03)), (50.0, None), (50.0, Some(0.03))] {
            let l = Limits {
                rate_max: Some(rate),
                quantum,
                ..Limits::default()
            };
            let mut a = Actuator::<f64>::new(&l, ts).unwrap();
            let bound = rate * ts + quantum.unwrap_or(0.0) + 1e-12;
            let mut prev = 0.0;
            let mut worst = 0.0f64;
            let mut at_250 = 0.0;
            for k in 0..3000 {
                // A square wave between ±5 Nm every 0.5 s.
                let raw = if (k / 500) % 2 == 0 { 5.0 } else { -5.0 };
                let u = a.apply(raw);
                worst = worst.max((u - prev).abs());
                prev = u;
                if k == 249 {
                    at_250 = u;
                }
            }
            assert!(worst <= bound, "rate {rate}: {worst} > {bound}");
            assert!(worst >= rate * ts * 0.99, "the limiter must move");
            // 250 periods in, the command has moved by the slope (no stall).
            let want = (rate * 0.25f64).min(5.0);
            let tol = quantum.unwrap_or(0.0) / 2.0 + 1e-9;
            assert!((at_250 - want).abs() <= tol, "{at_250} vs {want}");
        }
    }

    #[test]
    fn fault_ramp_reaches_zero_in_time_and_stays() {
        let ts = 1e-3;
        for quantum in [None, Some(0.03)] {
            let l = Limits {
                quantum,
                ..Limits::default()
            };
            let mut a = Actuator::<f32>::new(&l, ts).unwrap();
            let u0 = a.apply(-6.0) as f64;
            let f = Fault {
                signal: Signal::MTb,
                reason: FaultReason::OutOfRange,
            };
            let bound = (u0.abs() / l.fault_slope / ts).floor() as usize + 1;
            let mut prev = u0;
            let mut zero_at = None;
            for k in 1..=200 {
                let u = if k == 1 { a.trip(f) } else { a.ramp() } as f64;
                assert!(u.abs() <= prev.abs() + 1e-6, "monotone");
                assert!((u - prev).abs() <= l.fault_slope * ts + 0.03 + 1e-6);
                if u == 0.0 && zero_at.is_none() {
                    zero_at = Some(k);
                }
                if zero_at.is_some() {
                    assert_eq!(u, 0.0);
                }
                prev = u;
            }
            assert!(zero_at.unwrap() <= bound, "{zero_at:?} > {bound}");
            assert_eq!(a.fault(), Some(f));
            a.reset();
            assert_eq!(a.fault(), None);
        }
    }
}
