//! Open loop, Fig. 3(a): the reference inverse as the higher-level control
//! and no feedback,
//!
//! ```text
//! M_mot = M_tb,ref = G_ref⁻¹F θ_mot                                      (9)
//! ```
//!
//! Sign: a positive motor angle gives a positive command, which by (2)
//! (`J_mot θ̈_mot + b_mot θ̇_mot = M_tb − M_mot`) pushes the motor back — the
//! reference acts as a virtual spring of static stiffness `c_ref`, and the
//! loop `L_O = −G_ref⁻¹F · θ_mot/M_mot` (12) is a negative-feedback loop
//! because `θ_mot/M_mot < 0` at low frequency.
//!
//! `G_ref⁻¹F` is the reference module's two-section state-variable cascade
//! ([`crate::reference`]), robust in `f32` for its 1–3 Hz poles at 1 kHz.
//! The open loop has no integrator, so a bumpless switch into it uses the
//! decaying [`TransferOffset`](super::TransferOffset).
//!
//! ```
//! use sbw_core::control::{Controller, Limits, Measurement, OpenLoop};
//! use sbw_core::params::Params;
//!
//! let p = Params::start();
//! let mut c = OpenLoop::<f32>::try_new(&p, &Limits::default()).unwrap();
//! let m = Measurement::new(0.1, 0.0); // motor held at 0.1 rad
//! let mut u = 0.0;
//! for _ in 0..10_000 {
//!     u = c.step(&m);
//! }
//! // M_mot → c_ref θ_mot = 12 Nm/rad · 0.1 rad, resisting the motion.
//! assert!((u - 1.2).abs() < 1e-4, "{u}");
//! ```

use super::controller::Controller;
use super::error::ControlError;
use super::limits::Limits;
use super::measurement::{Measurement, Signals};
use super::stage::Stage;
use super::tracking::{TorqueReference, Tracking};
use crate::params::Params;
use crate::reference::Reference;
use crate::Real;

/// The open-loop haptic controller (9) (module docs).
#[derive(Clone, Copy, Debug)]
pub struct OpenLoop<T: Real> {
    /// `G_ref⁻¹F`, tracked while inactive.
    filters: Tracking<T, TorqueReference<T>>,
    /// Fault ramp, plausibility, actuator, transfer offset.
    stage: Stage<T>,
}

impl<T: Real> OpenLoop<T> {
    /// Validate `p` and `l` and compute the coefficients (f64 design,
    /// rounded once to `T`).
    pub fn try_new(p: &Params, l: &Limits) -> Result<Self, ControlError> {
        p.validate()?;
        let stage = Stage::new(l, p.ts)?;
        let (_, g_inv_f) = Reference::new(&p.reference)?.realise::<T>(p.ts)?;
        Ok(OpenLoop {
            filters: Tracking::new(TorqueReference::new(g_inv_f)),
            stage,
        })
    }

    /// Mark the filters as not tracked (see `Tracking::untrack`).
    #[inline]
    pub(crate) fn untrack(&mut self) {
        self.filters.untrack();
    }
}

impl<T: Real> Controller<T> for OpenLoop<T> {
    #[inline]
    fn step(&mut self, m: &Measurement<T>) -> T {
        if let Some(u) = self.stage.guard(m) {
            // The bad sample never reaches the filter.
            return u;
        }
        let x = self.filters.step(m);
        // (9): θ_mot > 0 → M_tb,ref > 0 → M_mot > 0 resists by (2).
        self.stage.emit(x.reference)
    }

    fn reset(&mut self) {
        self.filters.reset();
        self.stage.reset();
    }

    fn track(&mut self, m: &Measurement<T>) {
        self.filters.track(&self.stage, m);
    }

    fn signals(&self) -> Signals<T> {
        self.filters.signals(&self.stage, T::zero())
    }

    fn prepare_switch(&mut self, m: &Measurement<T>, m_mot: T) {
        let Some(x) = self.filters.prepare(&mut self.stage, m, m_mot) else {
            return;
        };
        // No integrator: the whole difference goes into the decaying offset.
        self.stage.set_offset(self.stage.command() - x.reference);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{FaultReason, Signal};

    #[test]
    fn theta_held_gives_c_ref_theta_with_the_resisting_sign() {
        let p = Params::start();
        let c_ref = p.reference.c_ref();
        for theta in [0.1, -0.25] {
            let mut c = OpenLoop::<f64>::try_new(&p, &Limits::default()).unwrap();
            let m = Measurement::new(theta, 0.3);
            let mut u = 0.0;
            for _ in 0..10_000 {
                u = c.step(&m);
            }
            // M_mot → c_ref θ_mot, same sign as θ_mot: it pushes the motor back (2).
            assert!((u - c_ref * theta).abs() < 1e-9, "{u}");
            let s = c.signals();
            assert_eq!(s.reference, u);
            assert!((s.error - (u - 0.3)).abs() < 1e-12);
            assert!(!s.saturated && s.fault.is_none());
        }
    }

    #[test]
    fn prepare_switch_continues_the_handed_over_command() {
        let p = Params::start();
        for tracked in [false, true] {
            let mut c = OpenLoop::<f64>::try_new(&p, &Limits::default()).unwrap();
            let meas = |k: usize| Measurement::new(0.2 * libm::sin(k as f64 * 2e-3), 1.0);
            for k in 0..500 {
                if tracked {
                    c.track(&meas(k));
                }
            }
            let m = meas(500);
            c.prepare_switch(&m, 1.7);
            assert_eq!(c.step(&m), 1.7, "tracked {tracked}");
            // The offset decays (τ = 50 ms): after 1 s the law is on its own.
            for k in 501..1500 {
                c.step(&meas(k));
            }
            assert!(c.signals().offset.abs() < 1e-6);
        }
    }

    #[test]
    fn a_bad_sample_at_the_switch_ramps_from_the_handed_over_command() {
        let p = Params::start();
        let mut c = OpenLoop::<f32>::try_new(&p, &Limits::default()).unwrap();
        c.prepare_switch(&Measurement::new(f32::NAN, 0.0), 2.0);
        let f = c.signals().fault.unwrap();
        assert_eq!(
            (f.signal, f.reason),
            (Signal::ThetaMot, FaultReason::NonFinite)
        );
        let u = c.step(&Measurement::new(0.0, 0.0));
        assert!((u - 1.9).abs() < 1e-6, "{u}"); // one 0.1 Nm ramp step from 2 Nm
    }

    #[test]
    fn bad_parameters_and_limits_are_rejected() {
        let mut p = Params::start();
        p.plant.j_mot = 0.0;
        let e = OpenLoop::<f64>::try_new(&p, &Limits::default()).unwrap_err();
        assert_eq!(
            e,
            ControlError::Param(crate::params::ParamError::NotPositive { field: "j_mot" })
        );
        assert_eq!(e.to_string(), "parameter `j_mot` must be > 0");
        let l = Limits {
            m_max: f64::NAN,
            ..Limits::default()
        };
        let e = OpenLoop::<f64>::try_new(&Params::start(), &l).unwrap_err();
        assert_eq!(e, ControlError::BadLimit { field: "m_max" });
    }
}
