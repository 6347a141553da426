//! Limit-cycle detection ([`LimitCycleMonitor`]): a sustained
//! high-frequency oscillation of the motor torque command `M_mot` or of the
//! measured torsion-bar torque `M_tb` is a loop that has lost its phase
//! margin (too much delay for its gains, a drive's own lag, late feedback)
//! and buzzes the driver's hands. The monitor sees it from the signals
//! alone, whatever its cause, and names it as a [`Fault`] with
//! [`FaultReason::LimitCycle`].
//!
//! ## The estimate
//!
//! Per signal `x` (`M_mot` and `M_tb`, both in Nm) and period `k`:
//!
//! ```text
//! y[k] = H_hp(z) x[k],   H_hp(s) = s² / (s² + √2 ω_c s + ω_c²)      2nd-order Butterworth high-pass,
//!                                                                    bilinear, pre-warped at ω_c
//! E[k] = E[k−1] + α (y[k]² − E[k−1]),  α = 1 − exp(−T_s/τ)           the energy above f_c (EWMA)
//! trip when E ≥ rms² for `hold` consecutive periods
//! ```
//!
//! `√E` is the RMS of the signal's content above the corner
//! [`corner_hz`](LimitCycleConfig::corner_hz) (default 60 Hz) over the last
//! ~τ ([`tau`](LimitCycleConfig::tau), default 10 ms). The comparison is on
//! `E` against `rms²`, so there is no square root per period; the whole
//! update is one biquad, three multiply-adds and a compare per signal.
//!
//! ## Why these defaults
//!
//! - **Corner 60 Hz.** A driver's hands excite up to ~10 Hz (the paper's
//!   multisine band); the limit cycles of a delayed 1 kHz loop on this motor
//!   sit at 85–160 Hz (the discrete closed-loop poles that leave the unit
//!   circle: [`torque`](super::torque) module docs). The high-pass passes
//!   those at ≥ 0.89 in amplitude and attenuates 10 Hz by 31 dB
//!   (`(10/60)²`), 2 Hz by 59 dB.
//! - **Thresholds 3.0 Nm RMS on `M_mot`, 4.5 Nm RMS on `M_tb`.** The
//!   delayed-loop limit cycles of `tests/limit_cycle.rs` carry 6–7 Nm RMS
//!   above the corner in both signals. The hardest healthy case measured,
//!   steering 1 rad at up to 5 Hz with the arm impedance into saturation
//!   (the torque reverses from −7.5 to +7.5 Nm within tens of periods, the
//!   torsion bar by ±11 Nm), peaks at 1.6 Nm on `M_mot` and 3.1 Nm on
//!   `M_tb` (position control on the `start` preset; 0.9 / 1.1 Nm on
//!   `chugh2018`); the rest of the healthy catalogue stays below 0.5 Nm.
//!   One 0.03 Nm quantisation step flickering every period has ≤ 0.03 Nm.
//! - **τ = 10 ms, hold 30 ms.** A decaying transient (a driver's step, a
//!   hands-on/off transition, a bumpless switch) may exceed a threshold
//!   briefly; a limit cycle stays. A single transient deposits its energy
//!   `Σy²` at once and then `E` decays as `exp(−t/τ)`: the worst edge a
//!   command can make, a jump of the full 7.5 Nm within one period, gives
//!   `Σy² = A²/(2√2 ω_c T_s)` ≈ 53 Nm² and `E` ≈ 5 Nm², below the 9 Nm² of
//!   the threshold (a unit test; a 15 Nm jump is back below it after
//!   ≈ 8 ms, inside the hold). A saturated limit cycle keeps `E` at
//!   36–50 Nm² and is latched ≈ 30 ms after it reaches ~4.5 Nm amplitude,
//!   well within the 100 ms the runtime-safety requirement allows.
//!
//! Signs do not matter (the estimate is an energy). Units: Nm for both
//! signals and thresholds, Hz, s.
//!
//! ```
//! use sbw_core::control::{FaultReason, LimitCycleConfig, LimitCycleMonitor, Signal};
//!
//! let mut m = LimitCycleMonitor::<f32>::new(&LimitCycleConfig::default(), 1e-3).unwrap();
//! // A 100 Hz, ±7.5 Nm oscillation of the command: latched within 35 ms.
//! let mut at = None;
//! for k in 0..200 {
//!     let u = if (k / 5) % 2 == 0 { 7.5 } else { -7.5 };
//!     if let Some(f) = m.observe(u, 1.0) {
//!         assert_eq!((f.signal, f.reason), (Signal::Command, FaultReason::LimitCycle));
//!         at.get_or_insert(k);
//!     }
//! }
//! assert!(at.unwrap() < 35, "{at:?}");
//! // A slow 2 Hz steering torque of the same amplitude: never.
//! m.reset();
//! for k in 0..2000 {
//!     let u = 7.5 * libm::sinf(2.0 * core::f32::consts::PI * 2.0 * k as f32 * 1e-3);
//!     assert_eq!(m.observe(u, u), None);
//! }
//! ```

use super::error::ControlError;
use super::measurement::{Fault, FaultReason, Signal};
use crate::filter::{BiquadCoeffs, Df2t, Section};
use crate::Real;

/// The settings of a [`LimitCycleMonitor`] (f64 design values, SI units;
/// module docs for the defaults).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LimitCycleConfig {
    /// Corner of the high-pass \[Hz\], in `(0, 0.45/T_s)` (default 60).
    pub corner_hz: f64,
    /// Time constant of the energy average τ \[s\], ≥ `T_s` (default 0.01).
    pub tau: f64,
    /// Threshold of the high-passed command's RMS \[Nm\], > 0 (default 3.0).
    pub command_rms: f64,
    /// Threshold of the high-passed measured torque's RMS \[Nm\], > 0
    /// (default 4.5).
    pub m_tb_rms: f64,
    /// How long the energy must stay above a threshold before the fault
    /// latches \[s\], in `[0, 10]` (default 0.03; rounded to whole periods,
    /// at least one).
    pub hold: f64,
}

impl LimitCycleConfig {
    /// The defaults (module docs).
    pub const DEFAULT: LimitCycleConfig = LimitCycleConfig {
        corner_hz: 60.0,
        tau: 0.01,
        command_rms: 3.0,
        m_tb_rms: 4.5,
        hold: 0.03,
    };

    /// Check every field for the period `ts` \[s\]; the error names the
    /// field (`limit_cycle.corner_hz`, …).
    pub fn validate(&self, ts: f64) -> Result<(), ControlError> {
        let bad = |field, expected| Err(ControlError::BadSafety { field, expected });
        if !(ts.is_finite() && ts > 0.0) {
            return Err(ControlError::BadLimit { field: "ts" });
        }
        if !(self.corner_hz.is_finite() && self.corner_hz > 0.0 && self.corner_hz * ts < 0.45) {
            return bad("limit_cycle.corner_hz", "in (0, 0.45/T_s) Hz");
        }
        if !(self.tau.is_finite() && self.tau >= ts) {
            return bad("limit_cycle.tau", "finite and at least one period T_s [s]");
        }
        if !(self.command_rms.is_finite() && self.command_rms > 0.0) {
            return bad("limit_cycle.command_rms", "finite and > 0 Nm");
        }
        if !(self.m_tb_rms.is_finite() && self.m_tb_rms > 0.0) {
            return bad("limit_cycle.m_tb_rms", "finite and > 0 Nm");
        }
        if !(self.hold.is_finite() && (0.0..=10.0).contains(&self.hold)) {
            return bad("limit_cycle.hold", "in [0, 10] s");
        }
        Ok(())
    }

    /// The high-pass design at `ts` (validated settings).
    fn high_pass(&self, ts: f64) -> Result<BiquadCoeffs, ControlError> {
        let w = 2.0 * core::f64::consts::PI * self.corner_hz;
        Ok(BiquadCoeffs::bilinear(
            [1.0, 0.0, 0.0],
            [1.0, core::f64::consts::SQRT_2 * w, w * w],
            ts,
            Some(w),
        )?)
    }
}

impl Default for LimitCycleConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The energy estimate of one signal (module docs).
#[derive(Clone, Copy, Debug)]
struct Channel<T: Real> {
    hp: Df2t<T>,
    energy: T,
    threshold: T,
    /// Consecutive periods at or above the threshold.
    above: u32,
}

impl<T: Real> Channel<T> {
    #[inline(always)]
    fn observe(&mut self, x: T, alpha: T) -> T {
        let y = self.hp.process(x);
        let e = self.energy + alpha * (y * y - self.energy);
        if !e.finite() {
            // A non-finite input must not poison the filter and the
            // estimate forever (the controllers' plausibility checks own
            // non-finite values): start again from rest.
            self.hp.reset();
            self.energy = T::zero();
            self.above = 0;
            return self.energy;
        }
        self.energy = e;
        if self.energy >= self.threshold {
            self.above = self.above.saturating_add(1);
        } else {
            self.above = 0;
        }
        self.energy
    }
}

/// Detects a sustained high-frequency oscillation of `M_mot` or `M_tb`
/// (module docs). `Copy` state, O(1) and allocation-free per period.
#[derive(Clone, Copy, Debug)]
pub struct LimitCycleMonitor<T: Real> {
    command: Channel<T>,
    m_tb: Channel<T>,
    alpha: T,
    hold: u32,
    started: bool,
    fault: Option<Fault>,
}

impl<T: Real> LimitCycleMonitor<T> {
    /// Validate `c` for the period `ts` \[s\] and round it to `T`.
    pub fn new(c: &LimitCycleConfig, ts: f64) -> Result<Self, ControlError> {
        c.validate(ts)?;
        let hp = Df2t::new(&c.high_pass(ts)?);
        let channel = |rms: f64| Channel {
            hp,
            energy: T::zero(),
            threshold: T::of(rms * rms),
            above: 0,
        };
        Ok(LimitCycleMonitor {
            command: channel(c.command_rms),
            m_tb: channel(c.m_tb_rms),
            alpha: T::of(1.0 - libm::exp(-ts / c.tau)),
            // At least one period above the threshold.
            hold: (libm::round(c.hold / ts) as u32).max(1),
            started: false,
            fault: None,
        })
    }

    /// One period: the command `m_mot` output \[Nm\] and the measured
    /// torque `m_tb` \[Nm\]. Returns the latched fault (new or old): the
    /// command is checked first, so when both oscillate the fault names
    /// [`Signal::Command`]. Once latched nothing is updated until
    /// [`reset`](Self::reset).
    #[inline]
    pub fn observe(&mut self, m_mot: T, m_tb: T) -> Option<Fault> {
        if self.fault.is_some() {
            return self.fault;
        }
        if !self.started {
            // Start from the steady state of the first sample: a torque
            // the driver already holds is no oscillation.
            self.started = true;
            if m_mot.finite() {
                self.command.hp.settle(m_mot);
            }
            if m_tb.finite() {
                self.m_tb.hp.settle(m_tb);
            }
        }
        let a = self.alpha;
        self.command.observe(m_mot, a);
        self.m_tb.observe(m_tb, a);
        let signal = if self.command.above >= self.hold {
            Signal::Command
        } else if self.m_tb.above >= self.hold {
            Signal::MTb
        } else {
            return None;
        };
        self.fault = Some(Fault {
            signal,
            reason: FaultReason::LimitCycle,
        });
        self.fault
    }

    /// The latched fault.
    #[must_use]
    pub fn fault(&self) -> Option<Fault> {
        self.fault
    }

    /// The RMS estimates above the corner `(M_mot, M_tb)` \[Nm\] after the
    /// last period (for logging and for choosing thresholds; a square
    /// root each, not for the per-period path).
    #[must_use]
    pub fn rms(&self) -> (T, T) {
        (self.command.energy.sqrt(), self.m_tb.energy.sqrt())
    }

    /// Back to rest, fault cleared.
    pub fn reset(&mut self) {
        for c in [&mut self.command, &mut self.m_tb] {
            c.hp.reset();
            c.energy = T::zero();
            c.above = 0;
        }
        self.started = false;
        self.fault = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(
        m: &mut LimitCycleMonitor<f64>,
        n: usize,
        f: impl Fn(usize) -> (f64, f64),
    ) -> Option<usize> {
        (0..n).find(|&k| {
            let (u, t) = f(k);
            m.observe(u, t).is_some()
        })
    }

    #[test]
    fn a_sine_trips_above_the_corner_and_not_below() {
        let c = LimitCycleConfig::default();
        let ts = 1e-3;
        let sine = |a: f64, hz: f64| {
            move |k: usize| {
                let v = a * libm::sin(2.0 * core::f64::consts::PI * hz * k as f64 * ts);
                (v, 0.0)
            }
        };
        // 7.5 Nm at 100 Hz: 5.3 Nm RMS; the average crosses 1 Nm RMS within
        // a few periods, then the 30 ms hold.
        let mut m = LimitCycleMonitor::new(&c, ts).unwrap();
        let k = run(&mut m, 1000, sine(7.5, 100.0)).unwrap();
        assert!((30..40).contains(&k), "{k}");
        // 3.5 Nm RMS at 100 Hz (3.3 Nm above the corner) trips, 2.8 Nm RMS
        // does not.
        m.reset();
        assert!(run(&mut m, 1000, sine(3.5 * core::f64::consts::SQRT_2, 100.0)).is_some());
        m.reset();
        assert_eq!(
            run(&mut m, 5000, sine(2.8 * core::f64::consts::SQRT_2, 100.0)),
            None
        );
        // Full torque at 10 Hz (31 dB down: 0.15 Nm RMS) and 2 Hz: never.
        for hz in [2.0, 10.0] {
            m.reset();
            assert_eq!(run(&mut m, 5000, sine(7.5, hz)), None, "{hz} Hz");
        }
        // The measured torque is watched the same way.
        m.reset();
        let k = run(&mut m, 1000, |k| (0.0, sine(8.0, 150.0)(k).0)).unwrap();
        assert_eq!(m.fault().unwrap().signal, Signal::MTb);
        assert!(k <= 45, "{k}");
    }

    #[test]
    fn a_held_torque_and_a_decaying_transient_do_not_trip() {
        let ts = 1e-3;
        let mut m = LimitCycleMonitor::new(&LimitCycleConfig::default(), ts).unwrap();
        // A driver already holding 5 Nm at the first sample, then the
        // module docs' edge, a jump of the command from 0 to 7.5 Nm within
        // one period: not a cycle.
        assert_eq!(
            run(&mut m, 3000, |k| (if k < 100 { 0.0 } else { 7.5 }, 5.0)),
            None
        );
        // A 150 Hz ring of 7.5 Nm decaying with ζ = 0.2 (a lightly damped
        // closed-loop mode after a shove): gone before the hold expires.
        m.reset();
        let w = 2.0 * core::f64::consts::PI * 150.0;
        let ring = |k: usize| {
            let t = k as f64 * ts;
            (7.5 * libm::exp(-0.2 * w * t) * libm::sin(w * t), 0.0)
        };
        assert_eq!(run(&mut m, 3000, ring), None);
        let (u, t) = m.rms();
        assert!(u < 0.01 && t == 0.0, "{u} {t}");
    }

    #[test]
    fn latched_until_reset_and_non_finite_inputs_do_not_stick() {
        let ts = 1e-3;
        let mut m = LimitCycleMonitor::<f32>::new(&LimitCycleConfig::default(), ts).unwrap();
        m.observe(f32::NAN, f32::INFINITY);
        for _ in 0..100 {
            assert_eq!(m.observe(0.0, 0.0), None);
        }
        for k in 0..100 {
            m.observe(if k % 2 == 0 { 5.0 } else { -5.0 }, 0.0);
        }
        let f = m.fault().unwrap();
        assert_eq!(f.to_string(), "m_mot limit cycle (sustained oscillation)");
        assert_eq!(m.observe(0.0, 0.0), Some(f));
        m.reset();
        assert_eq!(m.observe(0.0, 0.0), None);
    }

    #[test]
    fn bad_settings_are_named() {
        let d = LimitCycleConfig::default();
        let field = |c: LimitCycleConfig| match c.validate(1e-3) {
            Err(ControlError::BadSafety { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        assert_eq!(
            field(LimitCycleConfig {
                corner_hz: 450.0,
                ..d
            }),
            "limit_cycle.corner_hz"
        );
        assert_eq!(
            field(LimitCycleConfig {
                corner_hz: f64::NAN,
                ..d
            }),
            "limit_cycle.corner_hz"
        );
        assert_eq!(
            field(LimitCycleConfig { tau: 1e-4, ..d }),
            "limit_cycle.tau"
        );
        assert_eq!(
            field(LimitCycleConfig {
                command_rms: 0.0,
                ..d
            }),
            "limit_cycle.command_rms"
        );
        assert_eq!(
            field(LimitCycleConfig {
                m_tb_rms: -1.0,
                ..d
            }),
            "limit_cycle.m_tb_rms"
        );
        assert_eq!(
            field(LimitCycleConfig { hold: -0.01, ..d }),
            "limit_cycle.hold"
        );
        assert_eq!(d.validate(1e-3), Ok(()));
        assert_eq!(
            LimitCycleConfig { tau: 0.0, ..d }
                .validate(1e-3)
                .unwrap_err()
                .to_string(),
            "safety setting `limit_cycle.tau` must be finite and at least one period T_s [s]"
        );
    }
}
