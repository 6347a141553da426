//! Position control, Fig. 3(c): the reference itself as the higher level and
//! a PID²-type law on the motor-angle error as the lower level,
//!
//! ```text
//! θ_mot,ref = G_ref M_tb                                                 (§III.D)
//! M_mot = G_FB,θ (θ_mot,ref − θ_mot),
//! G_FB,θ = −(K_p,θ + K_i,θ/s + F(s)(K_d,θ s + K_d2,θ s²))        (25), (29)
//!       ⇔ M_mot = (K_p + K_i/s + F(s)(K_d s + K_d2 s²)) e,  e = θ_mot − θ_mot,ref
//! ```
//!
//! Sign: `θ_mot/M_mot < 0` at low frequency (a positive `M_mot` drives the
//! motor negative, eq. 2), hence the leading minus of (29): a motor that is
//! ahead of its reference (`e > 0`) gets a positive command, which pushes it
//! back. The filter `F` of (8) is applied to the derivative terms only, as
//! in the paper (the same `F` the open loop and torque control use in
//! `G_ref⁻¹F`, for a fair comparison).
//!
//! ## Realisation
//!
//! - `G_ref`: the reference module's state-variable cascade, static gain
//!   `1/c_ref` applied at the output.
//! - The two filtered derivatives share F's denominator (both from
//!   [`BiquadCoeffs::lowpass_derivative`] and
//!   [`BiquadCoeffs::lowpass_second_derivative`], pre-warped at ω_f with the
//!   numerator at `K = 2/T_s`), so `K_d F·s + K_d2 F·s²` is **one** biquad
//!   with the gain-weighted numerator sum. It is realised as a trapezoidal
//!   state-variable section ([`Svf`]): `F·s` has its zero at `z = 1` (and
//!   `F·s²` a double one), and in the SVF these zeros are *structural* — the
//!   section's DC weight and (for `F·s`) its high-pass weight are exactly 0
//!   in any precision, the output is a pure band-pass/high-pass mix, so a
//!   constant error never leaks into the derivative term and
//!   [`Section::settle`] to a constant error gives exactly zero output. The
//!   SVF only needs stable poles, which F's (`z ≈ 0.82` for ω_f = 200 rad/s
//!   at 1 kHz) are. A transposed direct form would do as well here (the
//!   poles are far from `z = 1`); the SVF keeps one realisation for every
//!   filter of the controllers.
//! - The integral: forward Euler with conditional-integration anti-windup
//!   ([`Integrator`](super::Integrator)).
//!
//! With the default gains (`K_i,θ = 0`) there is no integrator: the static
//! error is `e = M_mot/K_p,θ`, so the rendered static stiffness is
//! `1/(1/c_ref + 1/K_p,θ)` (8.6 Nm/rad for c_ref = 12, K_p = 30), and a
//! bumpless switch into this controller relies on the decaying
//! [`TransferOffset`](super::TransferOffset).
//!
//! ```
//! use sbw_core::control::{Controller, Limits, Measurement, PositionControl};
//! use sbw_core::params::Params;
//!
//! let p = Params::start();
//! let mut c = PositionControl::<f32>::try_new(&p, &Limits::default()).unwrap();
//! // The driver holds 1.2 Nm on the torsion bar, the motor sits at 0.1 rad.
//! let m = Measurement::new(0.1, 1.2);
//! let mut u = 0.0;
//! for _ in 0..10_000 {
//!     u = c.step(&m);
//! }
//! // θ_mot,ref → G_ref(0) M_tb = M_tb/c_ref = 0.1 rad: no error, no torque.
//! assert!((c.signals().reference - 0.1).abs() < 1e-5);
//! assert!(u.abs() < 1e-3);
//! ```

use super::error::ControlError;
use super::limits::Limits;
use super::measurement::Measurement;
use super::stage::{pi_controller, Pi, Stage};
use super::tracking::{Filters, Inputs, Tracking};
use crate::filter::{BiquadCoeffs, Section, Svf};
use crate::params::Params;
use crate::reference::{Reference, ReferenceFilter};
use crate::Real;

/// The position controller (25), (29) (module docs).
#[derive(Clone, Copy, Debug)]
pub struct PositionControl<T: Real> {
    /// `G_ref` and the derivative section, tracked while inactive.
    filters: Tracking<T, AngleReference<T>>,
    /// `K_p,θ + K_i,θ/s` with anti-windup and the switch fade-in (the
    /// faded-in error is the angle error \[rad\]).
    pi: Pi<T>,
    /// Fault ramp, plausibility, actuator, transfer offset.
    stage: Stage<T>,
}

/// The filters of the position law: `θ_mot,ref = G_ref M_tb`, the angle
/// error and its filtered derivatives.
#[derive(Clone, Copy, Debug)]
struct AngleReference<T: Real> {
    g_ref: ReferenceFilter<T>,
    /// `K_d F·s + K_d2 F·s²` as one section.
    deriv: Svf<T>,
}

impl<T: Real> Filters<T> for AngleReference<T> {
    #[inline]
    fn process(&mut self, m: &Measurement<T>) -> Inputs<T> {
        let theta_ref = self.g_ref.process(m.m_tb);
        // (25), (29) with the minus of G_FB,θ folded in: e = θ_mot − θ_mot,ref,
        // so a motor ahead of its reference gets a positive, restoring M_mot (2).
        let e = m.theta_mot - theta_ref;
        Inputs {
            reference: theta_ref,
            error: e,
            derivative: self.deriv.process(e),
        }
    }

    fn settle(&mut self, m: &Measurement<T>) {
        // The steady state of the current sample; the derivative term of a
        // constant error is exactly 0.
        self.g_ref.settle(m.m_tb);
        let e = m.theta_mot - {
            let mut f = self.g_ref;
            f.process(m.m_tb)
        };
        self.deriv.settle(e);
    }

    fn reset(&mut self) {
        self.g_ref.reset();
        self.deriv.reset();
    }
}

/// The f64 design of `K_d F(s) s + K_d2 F(s) s²` at `ts`.
pub fn derivative_design(p: &Params) -> Result<BiquadCoeffs, ControlError> {
    let (wf, df) = (p.reference.omega_f, p.reference.d_f);
    let g = p.gains.position;
    let d1 = BiquadCoeffs::lowpass_derivative(wf, df, p.ts)?;
    let d2 = BiquadCoeffs::lowpass_second_derivative(wf, df, p.ts)?;
    // Both denominators are `lowpass_den(ω_f, D_f)` mapped with the same
    // pre-warped K: identical, so the numerators add.
    let b0 = g.kd * d1.b[0] + g.kd2 * d2.b[0];
    let b1 = g.kd * d1.b[1] + g.kd2 * d2.b[1];
    // Both terms vanish at DC (z = 1): b0 + b1 + b2 = 0. Forming b2 from it
    // makes the sum exactly 0 in the realisation (the SVF's DC weight), also
    // when K_d2 ≠ 0 where the three rounded sums need not cancel; for
    // K_d2 = 0 it is the exact −b0 anyway (b1 = 0).
    Ok(BiquadCoeffs {
        b: [b0, b1, -(b0 + b1)],
        a: d1.a,
    })
}

impl<T: Real> PositionControl<T> {
    /// Validate `p` and `l` and compute the coefficients (f64 design,
    /// rounded once to `T`); gains from `p.gains.position`.
    pub fn try_new(p: &Params, l: &Limits) -> Result<Self, ControlError> {
        p.validate()?;
        let stage = Stage::new(l, p.ts)?;
        let (g_ref, _) = Reference::new(&p.reference)?.realise::<T>(p.ts)?;
        let deriv = Svf::new(&derivative_design(p)?)?;
        let g = p.gains.position;
        Ok(PositionControl {
            filters: Tracking::new(AngleReference { g_ref, deriv }),
            pi: Pi::new(g.kp, g.ki, l, p.ts),
            stage,
        })
    }
}

pi_controller!(PositionControl);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::tests::holding_2nm;
    use crate::control::{Controller, Kind};
    use crate::filter::Df2t;

    #[test]
    fn reference_angle_is_g_ref_of_the_torque_and_the_sign_restores() {
        let p = Params::start();
        let mut c = PositionControl::<f64>::try_new(&p, &Limits::default()).unwrap();
        let m_tb = -1.8;
        for _ in 0..10_000 {
            c.step(&Measurement::new(0.0, m_tb));
        }
        // θ_mot,ref → G_ref(0) M_tb = M_tb / c_ref.
        let want = m_tb / p.reference.c_ref();
        assert!((c.signals().reference - want).abs() < 1e-9);
        // θ_mot = 0 is ahead of θ_mot,ref = −0.15 rad: e > 0, M_mot = K_p e > 0
        // pushes the motor back negative (2).
        let u = c.step(&Measurement::new(0.0, m_tb));
        assert!((u - p.gains.position.kp * (-want)).abs() < 1e-8, "{u}");
    }

    #[test]
    fn closed_loop_static_stiffness() {
        // Rigid arm holding 2 Nm. Without an integral (start gains) the
        // static error is M_mot/K_p, θ_mot = M_tb (1/c_ref + 1/K_p); with
        // K_i,θ > 0 the reference is reached, θ_mot = M_tb / c_ref.
        let c_ref = Params::start().reference.c_ref();
        for ki in [0.0, 100.0] {
            let mut p = Params::start();
            p.gains.position.ki = ki;
            let mut cl = holding_2nm(&p, Kind::Position);
            let last = (0..10_000).map(|_| cl.step()).last().unwrap();
            let (th, u) = (last.theta_mot, last.m_mot);
            let kp = p.gains.position.kp;
            let want = if ki > 0.0 {
                2.0 / c_ref
            } else {
                2.0 * (1.0 / c_ref + 1.0 / kp)
            };
            assert!((th - want).abs() < 1e-5, "ki {ki}: {th} vs {want}");
            assert!((u - 2.0).abs() < 1e-5);
        }
    }

    #[test]
    fn derivative_section_matches_df2t_and_its_dc_zero_is_exact() {
        let mut p = Params::start();
        p.gains.position.kd2 = 0.01;
        let d = derivative_design(&p).unwrap();
        let mut svf = Svf::<f64>::new(&d).unwrap();
        let mut df = Df2t::<f64>::new(&d);
        for k in 0..2000 {
            let x = 0.1 * libm::sin(k as f64 * 0.37) + if k > 1000 { 0.05 } else { 0.0 };
            let (a, b) = (svf.process(x), df.process(x));
            assert!((a - b).abs() < 1e-9 * (1.0 + b.abs()), "{k}: {a} vs {b}");
        }
        // Low frequency: K_d s → K_d j ω.
        let w = 1.0;
        let h = d.response(w * p.ts);
        assert!((h.im / (p.gains.position.kd * w) - 1.0).abs() < 1e-4, "{h}");
        // Settled on a constant error, the f32 section outputs exactly 0.
        let mut s32 = Svf::<f32>::new(&d).unwrap();
        s32.settle(0.123);
        for _ in 0..10 {
            assert_eq!(s32.process(0.123), 0.0);
        }
    }

    #[test]
    fn prepare_switch_continues_the_handed_over_command() {
        let p = Params::start();
        for (ki, m_mot) in [(0.0, 1.7), (50.0, 1.7), (50.0, 9.0)] {
            let mut q = p;
            q.gains.position.ki = ki;
            let mut c = PositionControl::<f64>::try_new(&q, &Limits::default()).unwrap();
            let meas = |k: usize| Measurement::new(0.01 * k as f64 * 1e-3, 0.5);
            for k in 0..300 {
                c.track(&meas(k));
            }
            let m = meas(300);
            c.prepare_switch(&m, m_mot);
            let u = c.step(&m);
            // Handed-over commands beyond the limit are clamped to it.
            assert!((u - m_mot.min(7.5)).abs() < 1e-12, "ki {ki}: {u}");
        }
    }
}
