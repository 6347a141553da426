//! Runtime safety around any controller ([`Guarded`]): the soft start and
//! the limit-cycle monitor, configured by [`SafetyConfig`].
//!
//! One period of `Guarded::step(m)`:
//!
//! 1. A latched guard fault: one step of the fault ramp (the controller's
//!    own [`Actuator`] ramp, [`Limits::fault_ramp_slope`], default
//!    100 Nm/s), then exactly 0 — nothing else.
//! 2. **Prime** (first period after `new`/`reset`, with a soft start):
//!    [`Controller::prime`] initialises the controller's filters and
//!    integrator from this first measurement, as a bumpless switch from a
//!    motor holding `M_mot = M_tb` — the steady state of (2) at rest
//!    (`J_mot θ̈ + b_mot θ̇ = M_tb − M_mot = 0`). So the law's first
//!    command is the steady-state one (no filter transient from zero
//!    states: an encoder reading −0.036 rad at start no longer gives a
//!    −62 Nm reference in period 0), and the law moves to its own operating
//!    point with the decaying transfer offset.
//! 3. The controller steps; its output `u` is scaled by the ramp-in gain
//!    `g[k] = (k/N)²` ([`SoftStart`], default `T_ramp` = 200 ms), through
//!    the same output stage (saturation, rate limit, quantisation). After
//!    the ramp the controller's output passes unchanged (bit for bit).
//! 4. The monitor ([`LimitCycleMonitor`]) sees the output and `M_tb`; when
//!    it latches, the output ramps from its last value to zero (step 1
//!    from the next period; this period already takes the first step).
//!
//! The guard's fault is reported in [`Controller::signals`] (so a
//! supervisor that watches the controller's fault — `sbw_can`'s does —
//! trips on it and takes its own safe-state ramp) and cleared only by
//! [`Controller::reset`]. The controller's own faults pass through.
//!
//! ```
//! use sbw_core::control::{
//!     Controller, FaultReason, Guarded, Limits, Measurement, OpenLoop, SafetyConfig,
//! };
//! use sbw_core::params::Params;
//!
//! let p = Params::start();
//! let l = Limits::default();
//! let c = OpenLoop::<f32>::try_new(&p, &l).unwrap();
//! let mut g = Guarded::new(c, &SafetyConfig::default(), &l, p.ts).unwrap();
//! // Started with the wheel turned by 3 rad: the open loop wants
//! // c_ref · 3 rad ≫ 7.5 Nm, the ramp-in holds the first 50 ms below 0.5 Nm.
//! let m = Measurement::new(3.0, 0.0);
//! for _ in 0..50 {
//!     assert!(g.step(&m).abs() <= 0.47);
//! }
//! // A command buzzing at ±7.5 Nm, 100 Hz, is latched and ramped out.
//! for k in 0..300 {
//!     let th = if (k / 5) % 2 == 0 { 3.0 } else { -3.0 };
//!     g.step(&Measurement::new(th, 0.0));
//! }
//! assert_eq!(g.signals().fault.unwrap().reason, FaultReason::LimitCycle);
//! assert_eq!(g.step(&m), 0.0);
//! ```

use super::actuator::Actuator;
use super::controller::Controller;
use super::error::ControlError;
use super::limit_cycle::{LimitCycleConfig, LimitCycleMonitor};
use super::limits::Limits;
use super::measurement::{Measurement, Signals};
use super::soft_start::SoftStart;
use crate::Real;

/// The runtime-safety settings (SI units; `None` switches a part off).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SafetyConfig {
    /// Soft start: prime from the first measurement, then ramp in over
    /// this time \[s\] (default 0.2; `Some(0.0)`: prime only).
    pub soft_start: Option<f64>,
    /// The limit-cycle monitor (default [`LimitCycleConfig::DEFAULT`]).
    pub limit_cycle: Option<LimitCycleConfig>,
}

impl SafetyConfig {
    /// The defaults: a 200 ms soft start and the default monitor.
    pub const DEFAULT: SafetyConfig = SafetyConfig {
        soft_start: Some(0.2),
        limit_cycle: Some(LimitCycleConfig::DEFAULT),
    };

    /// Everything off: [`Guarded`] then passes its controller through.
    pub const OFF: SafetyConfig = SafetyConfig {
        soft_start: None,
        limit_cycle: None,
    };

    /// Check every setting for the period `ts` \[s\]; errors name the
    /// field ([`ControlError::BadSafety`]).
    pub fn validate(&self, ts: f64) -> Result<(), ControlError> {
        if let Some(t) = self.soft_start {
            SoftStart::<f64>::new(t, ts)?;
        }
        if let Some(c) = self.limit_cycle {
            c.validate(ts)?;
        }
        Ok(())
    }
}

impl Default for SafetyConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The guard's state, apart from the controller it guards: a simulator
/// that owns its controller elsewhere steps it with
/// [`Guard::step`]; [`Guarded`] bundles both.
#[derive(Clone, Copy, Debug)]
pub struct Guard<T: Real> {
    ramp: Option<SoftStart<T>>,
    monitor: Option<LimitCycleMonitor<T>>,
    /// The output stage of the ramp-in and the fault ramp (the same
    /// limits as the controller's).
    act: Actuator<T>,
    primed: bool,
}

impl<T: Real> Guard<T> {
    /// Validate and round `cfg` and `l` for the period `ts` \[s\].
    pub fn new(cfg: &SafetyConfig, l: &Limits, ts: f64) -> Result<Self, ControlError> {
        cfg.validate(ts)?;
        Ok(Guard {
            ramp: match cfg.soft_start {
                Some(t) => Some(SoftStart::new(t, ts)?),
                None => None,
            },
            monitor: match &cfg.limit_cycle {
                Some(c) => Some(LimitCycleMonitor::new(c, ts)?),
                None => None,
            },
            act: Actuator::new(l, ts)?,
            primed: false,
        })
    }

    /// One period of `c` guarded (module docs).
    #[inline]
    pub fn step<C: Controller<T> + ?Sized>(&mut self, c: &mut C, m: &Measurement<T>) -> T {
        if self.act.fault().is_some() {
            return self.act.ramp();
        }
        if !self.primed {
            self.primed = true;
            if self.ramp.is_some() {
                c.prime(m, m.m_tb);
            }
        }
        let u = c.step(m);
        let y = match &mut self.ramp {
            Some(r) if !r.done() => {
                let g = r.next_gain();
                self.act.apply(g * u)
            }
            _ => {
                // After the ramp: pass through, keep the stage in step.
                self.act.preset(u);
                u
            }
        };
        if let Some(mon) = &mut self.monitor {
            if let Some(f) = mon.observe(y, m.m_tb) {
                return self.act.trip(f);
            }
        }
        y
    }

    /// `s` (the controller's signals) with the guard's output and fault.
    #[must_use]
    pub fn signals(&self, mut s: Signals<T>) -> Signals<T> {
        s.command = self.act.command();
        if let Some(f) = self.act.fault() {
            s.fault = Some(f);
            s.saturated = false;
        }
        s
    }

    /// The guard's own latched fault (a limit cycle).
    #[must_use]
    pub fn fault(&self) -> Option<super::measurement::Fault> {
        self.act.fault()
    }

    /// The monitor, when on (its RMS estimates, for logging).
    #[must_use]
    pub fn monitor(&self) -> Option<&LimitCycleMonitor<T>> {
        self.monitor.as_ref()
    }

    /// A switch handed `m_mot` over: continue from it, no priming.
    pub fn continue_from(&mut self, m_mot: T) {
        self.primed = true;
        if self.act.fault().is_none() {
            self.act.preset(m_mot);
        }
    }

    /// Back to rest: fault cleared, ramp and priming armed again.
    pub fn reset(&mut self) {
        self.act.reset();
        if let Some(r) = &mut self.ramp {
            r.reset();
        }
        if let Some(m) = &mut self.monitor {
            m.reset();
        }
        self.primed = false;
    }
}

/// A controller with the runtime-safety [`Guard`] (module docs).
#[derive(Clone, Copy, Debug)]
pub struct Guarded<T: Real, C: Controller<T>> {
    inner: C,
    guard: Guard<T>,
}

impl<T: Real, C: Controller<T>> Guarded<T, C> {
    /// Guard `inner` with `cfg`; `l` and `ts` \[s\] as the controller's.
    pub fn new(inner: C, cfg: &SafetyConfig, l: &Limits, ts: f64) -> Result<Self, ControlError> {
        Ok(Guarded {
            inner,
            guard: Guard::new(cfg, l, ts)?,
        })
    }

    /// The guarded controller.
    #[must_use]
    pub fn inner(&self) -> &C {
        &self.inner
    }

    /// The guarded controller (e.g. to switch a
    /// [`Haptic`](super::Haptic) bumplessly).
    pub fn inner_mut(&mut self) -> &mut C {
        &mut self.inner
    }

    /// The guard.
    #[must_use]
    pub fn guard(&self) -> &Guard<T> {
        &self.guard
    }
}

impl<T: Real, C: Controller<T>> Controller<T> for Guarded<T, C> {
    #[inline]
    fn step(&mut self, m: &Measurement<T>) -> T {
        self.guard.step(&mut self.inner, m)
    }

    fn reset(&mut self) {
        self.inner.reset();
        self.guard.reset();
    }

    fn signals(&self) -> Signals<T> {
        self.guard.signals(self.inner.signals())
    }

    fn track(&mut self, m: &Measurement<T>) {
        self.inner.track(m);
    }

    fn prepare_switch(&mut self, m: &Measurement<T>, m_mot: T) {
        self.inner.prepare_switch(m, m_mot);
        self.guard.continue_from(m_mot);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{FaultReason, Haptic, Kind, Signal, TorqueControl};
    use crate::params::Params;

    #[test]
    fn off_is_a_pass_through_and_after_the_ramp_the_output_is_the_controllers() {
        let p = Params::start();
        let l = Limits {
            quantum: Some(Limits::SENSO_QUANTUM),
            ..Limits::default()
        };
        let meas = |k: usize| Measurement::new(0.1 * libm::sin(k as f64 * 3e-3), 0.5);
        for cfg in [SafetyConfig::OFF, SafetyConfig::DEFAULT] {
            let mut bare = Haptic::<f64>::try_new(&p, &l, Kind::OpenLoop).unwrap();
            let mut g = Guarded::new(bare, &cfg, &l, p.ts).unwrap();
            if cfg.soft_start.is_some() {
                // Primed at k = 0 like the guard does.
                bare.prime(&meas(0), 0.5);
            }
            for k in 0..2000 {
                let (a, b) = (bare.step(&meas(k)), g.step(&meas(k)));
                if k >= 200 || cfg.soft_start.is_none() {
                    assert_eq!(a, b, "{k}");
                }
            }
            assert_eq!(g.signals().command, g.inner().signals().command);
        }
    }

    #[test]
    fn priming_gives_the_steady_state_command_first() {
        // A driver holding 2 Nm at θ_mot = 0.3 rad: primed, the torque
        // controller's first raw command is the held 2 Nm (M_mot = M_tb),
        // not the filter transient of a zero state.
        let p = Params::start();
        let l = Limits::default();
        let m = Measurement::new(0.3, 2.0);
        let mut c = TorqueControl::<f64>::try_new(&p, &l).unwrap();
        c.prime(&m, 2.0);
        assert!((c.step(&m) - 2.0).abs() < 1e-12);
        let mut cold = TorqueControl::<f64>::try_new(&p, &l).unwrap();
        assert!(cold.step(&m).abs() > 7.0, "a cold start saturates");
    }

    #[test]
    fn a_limit_cycle_latches_and_ramps_to_zero_until_reset() {
        let p = Params::start();
        let l = Limits::default();
        let c = TorqueControl::<f64>::try_new(&p, &l).unwrap();
        let cfg = SafetyConfig {
            soft_start: None,
            ..SafetyConfig::DEFAULT
        };
        let mut g = Guarded::new(c, &cfg, &l, p.ts).unwrap();
        let mut tripped = None;
        let mut last = 0.0f64;
        for k in 0..400 {
            // The bar's torque flips ±5 Nm every 4 periods (125 Hz): the PI
            // answers in kind.
            let m_tb = if (k / 4) % 2 == 0 { 5.0 } else { -5.0 };
            let u = g.step(&Measurement::new(0.0, m_tb));
            if tripped.is_none() && g.signals().fault.is_some() {
                tripped = Some(k);
            } else if tripped.is_some() {
                // Towards 0 at 0.1 Nm per period, never away from it.
                assert!(
                    u.abs() <= last.abs() && last.abs() - u.abs() <= 0.1 + 1e-9,
                    "{k}: {u}"
                );
            }
            last = u;
        }
        let k0 = tripped.unwrap();
        assert!(k0 < 40, "{k0}");
        let f = g.signals().fault.unwrap();
        assert_eq!(
            (f.signal, f.reason),
            (Signal::Command, FaultReason::LimitCycle)
        );
        assert_eq!(last, 0.0);
        g.reset();
        assert_eq!(g.signals().fault, None);
        let bad = SafetyConfig {
            soft_start: Some(-1.0),
            ..SafetyConfig::DEFAULT
        };
        assert_eq!(
            Guarded::new(c, &bad, &l, p.ts).unwrap_err().to_string(),
            "safety setting `soft_start.ramp_time` must be in [0, 10] s"
        );
    }
}
