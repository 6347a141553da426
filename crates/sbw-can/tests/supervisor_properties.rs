//! Issue 9 §1 for the supervisor: adversarial feedback (NaN, ±inf, huge,
//! denormal, jumps, alternating extremes, missing frames) through the
//! supervisor and the controller it guards, 10⁶ periods per controller:
//! whatever arrives, the torque the host sends is finite, within the
//! controller's ±M_max, and changes per period by no more than the larger
//! of the controller's rate step (plus one quantum) and the supervisor's
//! ramp step — the supervisor's ramp is bounded by its own `ramp_slope`,
//! which the test sets equal to the controller's rate limit, so the rate
//! bound holds end to end. A latched fault is reset at random to go on.

use std::time::Duration;

use sbw_can::driver::{DriveStatus, Feedback, PowerState};
use sbw_can::supervisor::{Observation, SafeState, Supervisor, SupervisorConfig};
use sbw_core::control::{Controller, Haptic, Kind, Limits, Measurement};
use sbw_core::params::Params;
use sbw_core::rng::SplitMix64;

fn adversarial(rng: &mut SplitMix64, scale: f64, flip: &mut f64) -> f64 {
    let u = rng.uniform() * 2.0 - 1.0;
    match (rng.uniform() * 100.0) as u32 {
        0..=79 => u * scale,
        80..=81 => f64::NAN,
        82..=83 => f64::INFINITY.copysign(u),
        84..=85 => 1e300_f64.copysign(u),
        86..=89 => u * 1e-310,
        90..=91 => u.signum() * scale * 100.0,
        _ => {
            *flip = -*flip;
            *flip * scale * 3.0
        }
    }
}

#[test]
fn adversarial_feedback_through_supervisor_and_controller() {
    let p = Params::chugh2018();
    let ts = Duration::from_millis(1);
    let steps = 1_000_000u32;
    for kind in Kind::ALL {
        let rate = 200.0;
        let l = Limits {
            rate_max: Some(rate),
            quantum: Some(Limits::SENSO_QUANTUM),
            ..Limits::default()
        };
        let cfg = SupervisorConfig {
            ramp_slope: rate,
            ..SupervisorConfig::default()
        };
        let bound = rate * 1e-3 + Limits::SENSO_QUANTUM + 1e-9;
        let mut sup = Supervisor::new(cfg).unwrap();
        let mut c = Haptic::<f64>::try_new(&p, &l, kind).unwrap();
        let mut rng = SplitMix64::new(0x5AFE ^ kind as u64);
        let mut flip = 1.0;
        let (mut prev, mut trips, mut resets, mut sent) = (0.0f64, 0u32, 0u32, 0u64);
        for k in 0..steps {
            let now = ts * (k + 1);
            let mut o = Observation::at(now);
            // 3 % of the periods bring no feedback frame.
            if rng.uniform() > 0.03 {
                o.feedback = Some(Feedback {
                    theta_mot: adversarial(&mut rng, 0.5, &mut flip),
                    omega_mot: adversarial(&mut rng, 5.0, &mut flip),
                    m_mot: None,
                    at: now,
                    seq: k,
                });
            }
            o.status = Some((
                DriveStatus {
                    state: PowerState::On,
                    fault: None,
                    updated_at: Some(now),
                },
                Duration::ZERO,
            ));
            o.controller_fault = c.signals().fault;
            if sup.observe(&o).is_some() {
                trips += 1;
            }
            let m_tb = adversarial(&mut rng, 5.0, &mut flip);
            let u = match sup.measurement() {
                Some((theta, _)) if sup.state() == SafeState::Running => {
                    c.step(&Measurement::new(theta, m_tb))
                }
                _ => c.step(&Measurement::new(f64::NAN, f64::NAN)),
            };
            let out = sup.limit(u);
            if out.send {
                sent += 1;
                assert!(out.m_mot.is_finite(), "{kind} {k}: {out:?}");
                assert!(out.m_mot.abs() <= l.m_max, "{kind} {k}: {out:?}");
                let d = (out.m_mot - prev).abs();
                assert!(d <= bound, "{kind} {k}: |ΔM| {d} > {bound}");
                prev = out.m_mot;
            }
            if sup.state() == SafeState::Disabled && rng.uniform() < 0.2 {
                // An explicit reset of both, then the drive starts from 0.
                sup.reset();
                c.reset();
                resets += 1;
                prev = 0.0;
            }
        }
        println!(
            "{kind}: {steps} periods, {sent} commands sent, {trips} supervisor trips, {resets} resets"
        );
        assert!(
            trips > 100 && resets > 100 && sent > 100_000,
            "{kind}: the test must exercise both paths"
        );
    }
}
