//! What the three controllers share around their reference filters: steps
//! 1, 2, 4 and 5 of one period (see the [module docs](super)).
//!
//! - [`Stage`]: the fault ramp, the plausibility check, the [`Actuator`]
//!   (saturation, rate limit, quantisation) and the decaying command
//!   offset of a bumpless switch ([`TransferOffset`]). Every controller
//!   has one.
//! - [`Pi`]: the proportional-integral part of the two feedback laws, (13)
//!   and (25)/(29): `K_p (e − e_off) + i (+ the derivative terms)`, the
//!   integrator's conditional-integration anti-windup, and the control
//!   error that a bumpless switch fades in (`e_off`).
//!
//! - [`pi_controller!`]: the [`Controller`](super::Controller) of a
//!   feedback law, the same for torque and position control.
//!
//! Both are plain `Copy` state with `#[inline]` steps, so a controller's
//! `step` compiles to straight-line code (the benches in `benches/core.rs`
//! measure it). The filters in front of each law, and their tracking for
//! bumpless switching, are in [`tracking`](super::tracking).

use super::actuator::Actuator;
use super::error::ControlError;
use super::integrator::Integrator;
use super::limits::Limits;
use super::measurement::{Measurement, Plausibility, Signals};
use super::transfer::TransferOffset;
use crate::Real;

/// Fault ramp, plausibility check, actuator and transfer offset (module
/// docs).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Stage<T: Real> {
    act: Actuator<T>,
    check: Plausibility<T>,
    /// Bumpless transfer: the command offset \[Nm\] that decays after a
    /// switch.
    offset: TransferOffset<T>,
}

impl<T: Real> Stage<T> {
    /// Validate `l` and round it to `T` for the period `ts` \[s\].
    pub(crate) fn new(l: &Limits, ts: f64) -> Result<Self, ControlError> {
        Ok(Stage {
            act: Actuator::new(l, ts)?,
            check: Plausibility::new(l),
            offset: TransferOffset::new(l.transfer_tau, ts),
        })
    }

    /// Steps 1–2: `Some(command)` when this period belongs to the fault
    /// ramp — a fault was latched before, or `m` is implausible and latches
    /// one now. The caller returns it at once, so a bad sample reaches
    /// neither its filters nor its integrator.
    #[inline]
    pub(crate) fn guard(&mut self, m: &Measurement<T>) -> Option<T> {
        if self.act.fault().is_some() {
            return Some(self.act.ramp());
        }
        if let Err(f) = self.check.check(m) {
            return Some(self.act.trip(f));
        }
        None
    }

    /// May an inactive controller feed `m` to its filters
    /// ([`Controller::track`](super::Controller::track))? Not while a fault
    /// is latched, and never an implausible sample.
    #[inline]
    pub(crate) fn may_track(&self, m: &Measurement<T>) -> bool {
        self.act.fault().is_none() && self.check.check(m).is_ok()
    }

    /// Step 4: limit `raw` plus the transfer offset, then let the offset
    /// decay by one period.
    #[inline]
    pub(crate) fn emit(&mut self, raw: T) -> T {
        let u = self.act.apply(raw + self.offset.value());
        self.offset.advance();
        u
    }

    /// Start of a bumpless switch into this controller: continue from the
    /// handed-over `m_mot`. `false` when the fault ramp takes over instead
    /// (a fault is latched, or `m` is implausible and latches one now); the
    /// caller then leaves its filters alone.
    pub(crate) fn hand_over(&mut self, m: &Measurement<T>, m_mot: T) -> bool {
        self.act.preset(m_mot);
        if self.act.fault().is_some() {
            return false;
        }
        if let Err(f) = self.check.check(m) {
            self.act.latch(f);
            return false;
        }
        true
    }

    /// The (limited) command the actuator continues from.
    #[inline]
    pub(crate) fn command(&self) -> T {
        self.act.command()
    }

    /// Set the decaying command offset (bumpless switch).
    #[inline]
    pub(crate) fn set_offset(&mut self, o: T) {
        self.offset.set(o);
    }

    /// The logged signals, with this stage's offset, saturation and fault.
    #[inline]
    pub(crate) fn signals(&self, reference: T, error: T, integrator: T, d: T) -> Signals<T> {
        self.act
            .signals(reference, error, integrator, d, self.offset.value())
    }

    /// Clear the fault latch, the actuator's memory and the offset.
    pub(crate) fn reset(&mut self) {
        self.act.reset();
        self.offset.reset();
    }
}

/// The PI part of a feedback law (module docs).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Pi<T: Real> {
    kp: T,
    int: Integrator<T>,
    /// The control error faded in after a switch \[unit of e\].
    e_offset: TransferOffset<T>,
}

impl<T: Real> Pi<T> {
    /// Gains `kp` (rounded once to `T`) and `ki` (integrator clamped to
    /// `±l.m_max`), fade-in time constant `l.transfer_tau`, period `ts`.
    pub(crate) fn new(kp: f64, ki: f64, l: &Limits, ts: f64) -> Self {
        Pi {
            kp: T::of(kp),
            int: Integrator::new(ki, ts, l.m_max),
            e_offset: TransferOffset::new(l.transfer_tau, ts),
        }
    }

    /// Steps 3–5 for the error `e`: the command
    /// `K_p (e − e_off) + i + extra` through `stage`, then the integrator
    /// takes `e − e_off` unless the command was limited further into the
    /// limit (anti-windup) or a fault latched, and `e_off` decays. `extra`
    /// is the rest of the law (the position controller's filtered
    /// derivatives; 0 for torque control).
    #[inline]
    pub(crate) fn step(&mut self, stage: &mut Stage<T>, e: T, extra: T) -> T {
        // After a switch the error the new law had at that moment is faded
        // in rather than applied at once (e_off = 0 in normal operation).
        let e_c = e - self.e_offset.value();
        let u = stage.emit(self.kp * e_c + self.int.value() + extra);
        if stage.act.fault().is_none() {
            self.int.update(e_c, stage.act.saturation());
        }
        self.e_offset.advance();
        u
    }

    /// Bumpless switch: fade the present error `e` in (the law starts from
    /// `e − e_off = 0`) and load the integrator with `held`, the part of the
    /// handed-over command the integral is to carry; what it cannot hold
    /// (beyond `±M_max`, or all of it when `K_i = 0`) goes into the stage's
    /// decaying offset.
    pub(crate) fn load(&mut self, stage: &mut Stage<T>, e: T, held: T) {
        self.e_offset.set(e);
        let rest = self.int.set(held);
        stage.set_offset(rest);
    }

    /// The integral term \[Nm\].
    #[inline]
    pub(crate) fn integral(&self) -> T {
        self.int.value()
    }

    /// Clear the integrator and the fade-in.
    pub(crate) fn reset(&mut self) {
        self.int.reset();
        self.e_offset.reset();
    }
}

/// `impl Controller for $name` of a feedback law: a struct `$name<T>` with
/// the fields `filters` ([`Tracking`](super::tracking::Tracking)), `pi`
/// ([`Pi`]) and `stage` ([`Stage`]). One period is the fault guard, the
/// filters, then the PI part with the filtered-derivative term of the
/// inputs as its `extra` (0 for torque control).
macro_rules! pi_controller {
    ($name:ident) => {
        impl<T: $crate::Real> $name<T> {
            /// Mark the filters as not tracked (see `Tracking::untrack`).
            #[inline]
            pub(crate) fn untrack(&mut self) {
                self.filters.untrack();
            }
        }

        impl<T: $crate::Real> $crate::control::Controller<T> for $name<T> {
            #[inline]
            fn step(&mut self, m: &$crate::control::Measurement<T>) -> T {
                if let Some(u) = self.stage.guard(m) {
                    return u;
                }
                let x = self.filters.step(m);
                // After a switch the proportional and integral parts fade the
                // error the law had at that moment in; the derivative term acts
                // on the true error (a constant offset has no derivative, its
                // decay a small one).
                self.pi.step(&mut self.stage, x.error, x.derivative)
            }

            fn reset(&mut self) {
                self.filters.reset();
                self.pi.reset();
                self.stage.reset();
            }

            fn track(&mut self, m: &$crate::control::Measurement<T>) {
                self.filters.track(&self.stage, m);
            }

            fn signals(&self) -> $crate::control::Signals<T> {
                self.filters.signals(&self.stage, self.pi.integral())
            }

            fn prepare_switch(&mut self, m: &$crate::control::Measurement<T>, m_mot: T) {
                let Some(x) = self.filters.prepare(&mut self.stage, m, m_mot) else {
                    return;
                };
                // i + d = M_mot: the integrator carries what the derivative
                // term does not — the whole handed-over command for torque
                // control (d = 0); for position control with the default
                // K_i,θ = 0 all of it decays as the offset.
                let held = self.stage.command() - x.derivative;
                self.pi.load(&mut self.stage, x.error, held);
            }
        }
    };
}
pub(crate) use pi_controller;
