//! Closed-loop simulation helpers for the controller tests: a controller in
//! `T` against the exact-ZOH plant in `f64`, oversampled 10× so the command
//! is held for the period while the driver's input is not.

use std::vec::Vec;

use super::{Controller, Measurement};
use crate::params::Params;
use crate::plant::{self, out, OversampledPlant};
use crate::Real;

pub const OVERSAMPLING: u32 = 10;

/// How the driver acts on the wheel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Drive {
    /// Arm impedance (4) driven by `θ_s,req`, `ω_s,req` (driver input =
    /// `(θ_s,req, ω_s,req)`).
    Impedance,
    /// Arm rigidly on the wheel, exogenous `M_arm` (driver input =
    /// `(M_arm, unused)`).
    Rigid,
}

pub enum Plant {
    Imp(OversampledPlant<f64, 3, 6>),
    Rig(OversampledPlant<f64, 2, 5>),
}

impl Plant {
    pub fn new(p: &Params, drive: Drive) -> Self {
        match drive {
            Drive::Impedance => {
                Plant::Imp(OversampledPlant::new(&plant::impedance(p), p.ts, OVERSAMPLING).unwrap())
            }
            Drive::Rigid => {
                Plant::Rig(OversampledPlant::new(&plant::rigid(p), p.ts, OVERSAMPLING).unwrap())
            }
        }
    }

    /// `(θ_mot, M_tb)` at the start of the period (these outputs have no
    /// feed-through, so they do not depend on this period's input).
    pub fn measure(&self) -> (f64, f64) {
        match self {
            Plant::Imp(pl) => {
                let y = pl.plant.model.c * pl.plant.x;
                (y[out::THETA_MOT], y[out::M_TB])
            }
            Plant::Rig(pl) => {
                let y = pl.plant.model.c * pl.plant.x;
                (y[out::THETA_MOT], y[out::M_TB])
            }
        }
    }

    /// One period from `t0` with the motor torque held and the driver's
    /// input sampled at every sub-step.
    pub fn step(&mut self, t0: f64, ts: f64, m_mot: f64, driver: &impl Fn(f64) -> (f64, f64)) {
        let dt = ts / f64::from(OVERSAMPLING);
        match self {
            Plant::Imp(pl) => {
                pl.step_with(|i| {
                    let (th, om) = driver(t0 + f64::from(i) * dt);
                    [th, om, m_mot]
                });
            }
            Plant::Rig(pl) => {
                pl.step_with(|i| [driver(t0 + f64::from(i) * dt).0, m_mot]);
            }
        }
    }
}

/// Logarithmic chirp `amp · sin φ(t)` from `f0` to `f1` Hz over `dur` s (0
/// afterwards) and its exact derivative.
pub fn chirp(t: f64, amp: f64, f0: f64, f1: f64, dur: f64) -> (f64, f64) {
    if t > dur {
        return (0.0, 0.0);
    }
    let two_pi = 2.0 * core::f64::consts::PI;
    let beta = (f1 / f0).ln() / dur;
    let phase = two_pi * f0 * ((beta * t).exp() - 1.0) / beta;
    let rate = two_pi * f0 * (beta * t).exp();
    (amp * phase.sin(), amp * rate * phase.cos())
}

/// The test chirp of the brief: 0.1 → 5 Hz over `dur` s, `amp` \[rad or Nm\].
pub fn test_chirp(amp: f64, dur: f64) -> impl Fn(f64) -> (f64, f64) {
    move |t| chirp(t, amp, 0.1, 5.0, dur)
}

/// What one closed-loop run recorded, per period.
#[derive(Default)]
pub struct Trace {
    pub u: Vec<f64>,
    pub theta: Vec<f64>,
    pub m_tb: Vec<f64>,
    pub integrator: Vec<f64>,
    pub saturated: Vec<bool>,
    pub faulted: usize,
}

impl Trace {
    pub fn max_abs(v: &[f64]) -> f64 {
        v.iter().fold(0.0, |m, x| m.max(x.abs()))
    }
    pub fn max_step(v: &[f64]) -> f64 {
        v.windows(2).fold(0.0, |m, w| m.max((w[1] - w[0]).abs()))
    }
}

/// Run `n` periods of `c` in closed loop with the plant; `hook(k, c, m)` is
/// called before each step (to switch, inject faults, …) and may replace the
/// measurement.
pub fn run<T: Real, C: Controller<T>>(
    c: &mut C,
    p: &Params,
    drive: Drive,
    n: usize,
    driver: impl Fn(f64) -> (f64, f64),
    mut hook: impl FnMut(usize, &mut C, &mut Measurement<T>),
) -> Trace {
    let mut plant = Plant::new(p, drive);
    let mut tr = Trace::default();
    for k in 0..n {
        let t = k as f64 * p.ts;
        let (th, mtb) = plant.measure();
        let mut m = Measurement::new(T::of(th), T::of(mtb));
        hook(k, c, &mut m);
        let u = c.step(&m).to_f64();
        let s = c.signals();
        tr.u.push(u);
        tr.theta.push(th);
        tr.m_tb.push(mtb);
        tr.integrator.push(s.integrator.to_f64());
        tr.saturated.push(s.saturated);
        tr.faulted += usize::from(s.fault.is_some());
        plant.step(t, p.ts, u, &driver);
    }
    tr
}

/// `‖a − b‖₂ / ‖b‖₂`.
pub fn rel_rms(a: &[f64], b: &[f64]) -> f64 {
    let (mut e, mut n) = (0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        e += (x - y) * (x - y);
        n += y * y;
    }
    (e / n).sqrt()
}
