//! Torque control, Fig. 3(b): the open loop's reference (9) as the higher
//! level and a PI law on the torsion-bar torque error as the lower level,
//!
//! ```text
//! M_tb,ref = G_ref⁻¹F θ_mot                                              (9)
//! M_mot    = (K_p,M + K_i,M/s)(M_tb,ref − M_tb)                         (13)
//! ```
//!
//! Sign: in steady hands-on holding `M_tb = M_mot` (SPEC §1), so the inner
//! loop `L_in,M = G_Fb,M · M_tb/M_mot` (20) is a negative-feedback loop with
//! a positive low-frequency plant gain: when the driver's torque exceeds the
//! reference (`M_tb > M_tb,ref`) the command drops and the motor yields, and
//! the integrator drives `M_tb → M_tb,ref` at rest.
//!
//! Discretisation: `G_ref⁻¹F` as in the open loop (state-variable cascade of
//! the reference module); the integral by forward Euler with
//! conditional-integration anti-windup ([`Integrator`](super::Integrator)), so the discrete law
//! is `u[k] = K_p e[k] + i[k]`, `i[k+1] = i[k] + K_i T_s e[k]`. Forward
//! Euler also keeps the high-frequency gain of the law at `K_p` (backward
//! Euler or trapezoidal integration would add `K_i T_s` or `K_i T_s/2` to
//! it), which matters for the mode described below.
//!
//! A bumpless switch fades the error present at the switch in and loads
//! the integrator with the handed-over command; only what exceeds `±M_max`
//! (or everything, when `K_i,M = 0`) goes into the decaying command offset
//! ([`TransferOffset`](super::TransferOffset)).
//!
//! ## Discrete stability with the start gains
//!
//! At high frequency `G_ref⁻¹F → J_ref ω_f²` (2400 Nm/rad for the start
//! reference), a virtual spring the outer loop puts on the motor inertia:
//! with the inner PI it forms a mode near
//! `√((1 + K_p,M) J_ref ω_f² / J_mot)` ≈ 160 Hz (continuous closed loop:
//! ζ = 0.19). At `T_s` = 1 ms that is `ωT_s ≈ 1`, and the ZOH's half-period
//! delay (≈ 27° there) leaves the start gains `K_p,M = 1, K_i,M = 110`
//! **marginally unstable** on the start plant: |z| = 1.00005 hands-on rigid,
//! 1.00001 with the arm impedance, 0.9979 hands-off (closed-loop
//! eigenvalues of the exact-ZOH plant with this controller). `K_p,M` = 0.6–0.7
//! damps it best (|z| ≈ 0.983–0.985); the tests run the torque loop at 0.7.
//! With the optional one-sample transport delay of SPEC §2 the loop is
//! unstable for every `K_p,M` from 0.2 to 1 (|z| = 1.06–1.21 at 87–125 Hz)
//! — as is the open loop (|z| = 1.10 at 120 Hz): the start reference is too
//! stiff at high frequency for a delayed 1 kHz loop on this motor inertia.
//!
//! ```
//! use sbw_core::control::{Controller, Limits, Measurement, TorqueControl};
//! use sbw_core::params::Params;
//!
//! let p = Params::start();
//! let mut c = TorqueControl::<f64>::try_new(&p, &Limits::default()).unwrap();
//! // At θ_mot = 0 the reference is 0; a measured 0.5 Nm is too much torque:
//! // the proportional part answers at once with −K_p,M · 0.5 Nm (the motor
//! // yields), the integrator keeps lowering the command.
//! let u0 = c.step(&Measurement::new(0.0, 0.5));
//! assert!((u0 + 0.5).abs() < 1e-12);
//! let u1 = c.step(&Measurement::new(0.0, 0.5));
//! assert!((u1 - (-0.5 - 110.0 * 1e-3 * 0.5)).abs() < 1e-12);
//! ```

use super::error::ControlError;
use super::feedback::MtbFilter;
use super::limits::Limits;
use super::measurement::Measurement;
use super::stage::{pi_controller, Pi, Stage};
use super::tracking::{Filters, Inputs, TorqueReference, Tracking};
use crate::params::Params;
use crate::reference::Reference;
use crate::Real;

/// The torque controller (13) (module docs).
#[derive(Clone, Copy, Debug)]
pub struct TorqueControl<T: Real> {
    /// `G_ref⁻¹F` and the optional `H` on `M_tb`, tracked while inactive.
    filters: Tracking<T, TorqueFilters<T>>,
    /// `K_p,M + K_i,M/s` with anti-windup and the switch fade-in.
    pi: Pi<T>,
    /// Fault ramp, plausibility, actuator, transfer offset.
    stage: Stage<T>,
}

impl<T: Real> TorqueControl<T> {
    /// Validate `p` and `l` and compute the coefficients (f64 design,
    /// rounded once to `T`); gains and the optional feedback filter from
    /// `p.gains.torque`.
    pub fn try_new(p: &Params, l: &Limits) -> Result<Self, ControlError> {
        p.validate()?;
        let stage = Stage::new(l, p.ts)?;
        let (_, g_inv_f) = Reference::new(&p.reference)?.realise::<T>(p.ts)?;
        let g = p.gains.torque;
        let filters = TorqueFilters {
            reference: TorqueReference::new(g_inv_f),
            m_tb: MtbFilter::new(g.filter.as_ref(), p.ts)?,
        };
        Ok(TorqueControl {
            filters: Tracking::new(filters),
            pi: Pi::new(g.kp, g.ki, l, p.ts),
            stage,
        })
    }
}

/// The higher level (9) and the optional feedback filter `H`: the error
/// of the law is `M_tb,ref − H M_tb` (`H = 1`, the paper's (13), without a
/// filter; see [`crate::params::FeedbackFilter`]).
#[derive(Clone, Copy, Debug)]
pub(crate) struct TorqueFilters<T: Real> {
    reference: TorqueReference<T>,
    m_tb: MtbFilter<T>,
}

impl<T: Real> Filters<T> for TorqueFilters<T> {
    #[inline(always)]
    fn process(&mut self, m: &Measurement<T>) -> Inputs<T> {
        let mut x = self.reference.process(m);
        // Without a filter this is `M_tb,ref − M_tb` bit for bit.
        x.error = x.reference - self.m_tb.process(m.m_tb);
        x
    }

    fn settle(&mut self, m: &Measurement<T>) {
        self.reference.settle(m);
        self.m_tb.settle(m.m_tb);
    }

    fn reset(&mut self) {
        self.reference.reset();
        self.m_tb.reset();
    }
}

// (13): too little torsion-bar torque (M_tb < M_tb,ref) → e > 0 → more
// motor torque, which by (2) loads the torsion bar.
pi_controller!(TorqueControl);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::tests::holding_2nm;
    use crate::control::{Controller, Kind, Measurement};

    #[test]
    fn sign_more_torque_when_the_bar_carries_too_little() {
        let p = Params::start();
        let mut c = TorqueControl::<f64>::try_new(&p, &Limits::default()).unwrap();
        // θ_mot = 0 → M_tb,ref = 0; M_tb = −0.4 Nm: e = +0.4 → M_mot = +K_p e.
        let u = c.step(&Measurement::new(0.0, -0.4));
        assert!((u - 0.4 * p.gains.torque.kp).abs() < 1e-12, "{u}");
        assert!((c.signals().error - 0.4).abs() < 1e-12);
    }

    #[test]
    fn at_rest_the_torsion_bar_tracks_the_reference() {
        // Rigid arm holding 2 Nm (K_p,M = 0.7: see control::tests::stable_params).
        let mut p = Params::start();
        p.gains.torque.kp = 0.7;
        let mut cl = holding_2nm(&p, Kind::Torque);
        let last = (0..8000).map(|_| cl.step()).last().unwrap();
        let s = cl.haptic_mut().unwrap().signals();
        let (th, u) = (last.theta_mot, last.m_mot);
        // M_tb → M_tb,ref = c_ref θ_mot, so θ_mot → M_tb/c_ref and M_mot → M_tb = 2 Nm.
        assert!(s.error.abs() < 1e-6, "e = {}", s.error);
        assert!((th - 2.0 / p.reference.c_ref()).abs() < 1e-6, "{th}");
        assert!((u - 2.0).abs() < 1e-6);
        assert!((s.integrator - 2.0).abs() < 1e-6); // the integral holds the torque
    }

    #[test]
    fn prepare_switch_continues_the_handed_over_command() {
        let p = Params::start();
        for (ki, m_mot) in [(110.0, 1.7), (110.0, -7.5), (0.0, 1.7)] {
            let mut q = p;
            q.gains.torque.ki = ki;
            let mut c = TorqueControl::<f64>::try_new(&q, &Limits::default()).unwrap();
            let m = Measurement::new(0.1, 0.4);
            c.prepare_switch(&m, m_mot);
            assert_eq!(c.step(&m), m_mot, "ki {ki}");
            let s = c.signals();
            // With an integrator it holds the command, without one the offset does.
            if ki > 0.0 {
                assert!(s.offset == 0.0 && (s.integrator - m_mot).abs() < 0.2);
            } else {
                assert!(s.integrator == 0.0 && s.offset != 0.0);
            }
        }
    }
}
