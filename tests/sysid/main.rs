//! System identification (paper §II.C–D, SPEC §6): Welch spectra against
//! scipy, and the three identification tests on data simulated with
//! sbw-core's own plant, driver and sensor models.
//!
//! * `welch_*`: golden data from `tests/data/gen_sysid.py`
//!   (`scipy.signal.csd` / `welch` / `coherence`, `scipy.stats.t.ppf`).
//! * `test_a_*`, `test_b_*`, `test_c_*`: 10 random true `(J_mot, b_mot)`
//!   log-uniform in the SPEC §7 ranges (J_mot 0.002–0.03, b_mot 0.01–0.5),
//!   seeded; each recovered within 2 % from ideal sensors, and inside the
//!   reported 95 % intervals with quantised, noisy sensors (the rule for
//!   how many intervals may miss is at [`COVERAGE_MISSES_ALLOWED`]).
//! * `coherence_gate_*`, `errors_*`, `intervals_are_calibrated`.
//!
//! Simulation (see [`simulate`]): 1 kHz, sbw-core's plant (`plant::impedance`
//! for (a), (b), `plant::hands_off` for (c)) discretised exactly per period
//! by [`FohPlant`] (sbw-core's ZOH of the input-augmented plant; checked
//! against `OversampledPlant` with 20 sub-steps): the motor torque is held
//! for the period (zero-order hold, as the drive holds it), the driver's
//! excitation (`VirtualDriver`, band-limited noise) and the wheel disturbance are
//! smooth (linear between samples). A sensor (`Sensors`) reads the state at
//! the start of a period; the motor command computed from that reading is
//! held over the period that starts then (no extra transport delay,
//! [`InputHold::Zoh`] with `delay_samples: 0`), except in the test of the
//! one-sample-delay model. Each test prints its table
//! (`cargo test --test sysid -- --nocapture`).
//!
//! Layout: the simulation is here; `golden` (Welch against scipy),
//! `paper` (the three tests), `checks` (interval calibration, coherence
//! gate, errors) are its modules.

use std::path::PathBuf;
use std::sync::OnceLock;

use serde::Deserialize;

use sbw::analysis::sysid::{
    self, Detrend, Fit, FitOptions, InputHold, Model, Rate, ReferenceLaw, Scaling, SysIdError,
    Welch, WheelSide, Window,
};
use sbw::core::discretize::zoh;
use sbw::core::nalgebra::{Complex, DMatrix};
use sbw::core::params::Params;
use sbw::core::plant::{self, out, OversampledPlant};
use sbw::core::sensor::{quantise, Sensors};
use sbw::core::statespace::StateSpace;
use sbw::core::{
    excitation::{Excitation, VirtualDriver},
    rng::SplitMix64,
};

mod checks;
mod golden;
mod paper;

// ---------------------------------------------------------------------------
// Simulation
// ---------------------------------------------------------------------------

/// Controller / sensor rate [Hz].
const FS: f64 = 1000.0;
/// Motor-torque command resolution and rated limit of the rig (SPEC §2).
const TORQUE_STEP: f64 = 0.03;
const TORQUE_LIMIT: f64 = 7.5;

/// The plant stepped once per period, exactly, for inputs that are either
/// held over the period (the motor torque: zero-order hold, as the drive
/// holds it) or linear between the period's end points (the driver's arm and
/// the external disturbance: first-order hold, a smooth human input).
///
/// The exact discretisation is the ZOH (sbw-core's `discretize::zoh`) of the
/// plant augmented with its inputs as states driven by their slopes,
/// `d/dt [x; u] = [[A, B], [0, 0]] [x; u] + [0; I] u̇`:
/// `x[k+1] = A_d x[k] + B0 u[k] + B1 (u[k+1] − u[k])` with `B1 = Γ_x / T`.
///
/// Why not `OversampledPlant` with the driver held per sub-step: a held
/// driver input is a staircase whose images near multiples of the sub-step
/// rate reach the torsion-bar torque and alias into the band when `M_tb` is
/// sampled at 1 kHz (no anti-alias filter on the rig's sensors either).
/// With 2 sub-steps that biased `b_mot` of test (a) by ~2.5 %, with 10 by
/// ~0.05 %; a smooth (FOH) input removes the artefact at one step per
/// period, which the debug-mode test budget needs (plain arrays: nalgebra's
/// generic stepping is ~10 µs per step unoptimised).
/// `foh_plant_matches_oversampled_plant` checks this stepper against
/// `OversampledPlant` with many sub-steps.
struct FohPlant<const M: usize> {
    ad: [[f64; 4]; 4],
    b0: [[f64; M]; 4],
    b1: [[f64; M]; 4],
    /// Rows of `C` for `M_tb`, `θ_mot`, `ω_mot` (no feed-through).
    c: [[f64; 4]; 3],
    x: [f64; 4],
}

impl<const M: usize> FohPlant<M> {
    fn new<const P: usize>(ss: &StateSpace<4, M, P>, ts: f64, foh: [bool; M]) -> Self {
        let n = 4 + M;
        let mut a = DMatrix::<f64>::zeros(n, n);
        let mut b = DMatrix::<f64>::zeros(n, M);
        for i in 0..4 {
            for j in 0..4 {
                a[(i, j)] = ss.a[(i, j)];
            }
            for j in 0..M {
                a[(i, 4 + j)] = ss.b[(i, j)];
            }
        }
        for j in 0..M {
            b[(4 + j, j)] = 1.0;
        }
        let (e, g) = zoh(&a, &b, ts).unwrap();
        let rows = [out::M_TB, out::THETA_MOT, out::OMEGA_MOT];
        for &r in &rows {
            for j in 0..M {
                assert_eq!(ss.d[(r, j)], 0.0);
            }
        }
        FohPlant {
            ad: std::array::from_fn(|i| std::array::from_fn(|j| e[(i, j)])),
            b0: std::array::from_fn(|i| std::array::from_fn(|j| e[(i, 4 + j)])),
            b1: std::array::from_fn(|i| {
                std::array::from_fn(|j| if foh[j] { g[(i, j)] / ts } else { 0.0 })
            }),
            c: std::array::from_fn(|k| std::array::from_fn(|j| ss.c[(rows[k], j)])),
            x: [0.0; 4],
        }
    }

    /// `[M_tb, θ_mot, ω_mot]` of the current state.
    fn read(&self) -> [f64; 3] {
        let x = &self.x;
        let dot = |r: &[f64; 4]| r[0] * x[0] + r[1] * x[1] + r[2] * x[2] + r[3] * x[3];
        [dot(&self.c[0]), dot(&self.c[1]), dot(&self.c[2])]
    }

    /// Advance one period with inputs `u` at its start and `u_next` at its end.
    /// (Written out: this loop dominates the debug-mode test time.)
    fn step(&mut self, u: &[f64; M], u_next: &[f64; M]) {
        let x = self.x;
        let mut du = [0.0; M];
        for j in 0..M {
            du[j] = u_next[j] - u[j];
        }
        for i in 0..4 {
            let a = &self.ad[i];
            let mut s = a[0] * x[0] + a[1] * x[1] + a[2] * x[2] + a[3] * x[3];
            for j in 0..M {
                s += self.b0[i][j] * u[j] + self.b1[i][j] * du[j];
            }
            self.x[i] = s;
        }
    }
}

#[test]
fn foh_plant_matches_oversampled_plant() {
    // Impedance plant driven by a smooth driver angle/rate and a held motor
    // torque: the FOH stepper against `OversampledPlant` with N sub-steps,
    // the driver inputs sampled at each sub-step's midpoint (error O(1/N²)).
    let p = params_with(0.004, 0.1);
    let ts = p.ts;
    let ss = plant::impedance(&p);
    let mut fast = FohPlant::new(&ss, ts, [true, true, false]);
    let n = 20;
    let mut over = OversampledPlant::<f64, 3, 6>::new(&ss, ts, n).unwrap();
    let drv = |t: f64| {
        let w = 2.0 * std::f64::consts::PI * 3.0;
        (0.1 * (w * t).sin(), 0.1 * w * (w * t).cos())
    };
    let (mut worst, mut scale) = (0.0f64, 0.0f64);
    for k in 0..400 {
        let t0 = k as f64 * ts;
        let m_mot = 0.5 * ((k / 37) % 2) as f64 - 0.25;
        let y = over.model().c * over.x();
        let got = fast.read();
        for (g, r) in got.iter().zip([out::M_TB, out::THETA_MOT, out::OMEGA_MOT]) {
            worst = worst.max((g - y[r]).abs());
            scale = scale.max(y[r].abs());
        }
        let (a, b) = (drv(t0), drv(t0 + ts));
        fast.step(&[a.0, a.1, m_mot], &[b.0, b.1, m_mot]);
        over.step_with(|i| {
            let (th, om) = drv(t0 + (f64::from(i) + 0.5) * ts / f64::from(n));
            [th, om, m_mot]
        });
    }
    assert!(worst < 2e-3 * scale, "{worst:e} vs {scale:e}");
}

/// The drivers' sample time [s]: the excitations (band-limited to 8–20 Hz)
/// are generated at 200 Hz by `VirtualDriver` and interpolated linearly in between
/// (a smooth, first-order-hold input; generating them at 1 kHz would double
/// the debug-mode test time, the noise generator being the slowest part).
const DRIVER_DT: f64 = 5e-3;

/// A `VirtualDriver` sampled every [`DRIVER_DT`], interpolated linearly.
struct SmoothDriver {
    drv: VirtualDriver,
    k: u64,
    a: (f64, f64),
    b: (f64, f64),
}

impl SmoothDriver {
    fn new(ex: Excitation, seed: u64) -> Self {
        let mut drv = VirtualDriver::new(ex, seed, DRIVER_DT).unwrap();
        let a = drv.sample(0.0);
        let b = drv.sample(DRIVER_DT);
        SmoothDriver { drv, k: 0, a, b }
    }

    /// `(θ, ω)` of the excitation at `t` (call with non-decreasing `t`).
    fn at(&mut self, t: f64) -> (f64, f64) {
        while t > (self.k + 1) as f64 * DRIVER_DT {
            self.k += 1;
            self.a = self.b;
            self.b = self.drv.sample((self.k + 1) as f64 * DRIVER_DT);
        }
        let f = (t - self.k as f64 * DRIVER_DT) / DRIVER_DT;
        (
            self.a.0 + f * (self.b.0 - self.a.0),
            self.a.1 + f * (self.b.1 - self.a.1),
        )
    }
}

/// The experiment of one test.
#[derive(Clone, Copy, Debug)]
enum Experiment {
    /// (a) Impedance plant (driver through the arm), `M_mot = 0`.
    Passive,
    /// (b) Impedance plant, `M_mot = c_ref θ_mot + k_ref ω_mot` computed from
    /// the reading at the start of period `k` (`ω_mot` the drive's
    /// instantaneous rate, or the backward difference of the angle
    /// readings), applied over period `k + delay` (held, zero-order).
    Reference {
        c_ref: f64,
        k_ref: f64,
        delay: u32,
        rate: Rate,
    },
    /// (c) Hands-off plant, `M_mot` = band-limited noise torque (held per
    /// period), plus (rig runs) a low-amplitude external wheel torque.
    HandsOff,
}

/// Sensor and actuator realism of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Sensing {
    /// Exact readings, unquantised commands, no disturbance.
    Ideal,
    /// The rig: encoder 0.009°, torque sensor 0.01 Nm (`Sensors::rig`), each
    /// with white noise (σ = 1e-4 rad, 5e-3 Nm) before quantisation; the
    /// drive's rate reading with σ = 0.01 rad/s; commands quantised to
    /// 0.03 Nm; hands-off: an external disturbance torque on the wheel
    /// (band-limited noise, 0.01 Nm RMS, 5 Hz).
    Rig,
}

/// Logged channels, one sample per period: the readings, the exact values
/// they were read from, and the motor torque command.
struct Record {
    m_tb: Vec<f64>,
    theta: Vec<f64>,
    m_mot: Vec<f64>,
    m_tb_true: Vec<f64>,
    theta_true: Vec<f64>,
}

fn params_with(j_mot: f64, b_mot: f64) -> Params {
    let mut p = Params::start();
    p.plant.j_mot = j_mot;
    p.plant.b_mot = b_mot;
    p.validate().unwrap();
    p
}

/// The hands-off rig of test (c): a light wheel on a stiff bar (J_s 0.02,
/// c_tb 2000, the ends of the SPEC §7 ranges) so that the paper's lumped
/// form is valid over 1.2–3.25 Hz (`lumped_band_limit` at 0.5 %); with the
/// start plant (J_s 0.04, c_tb 1000) it holds only below 1.9 Hz, which needs
/// minutes of data for enough leakage-free bins.
fn hands_off_params(j_mot: f64, b_mot: f64) -> Params {
    let mut p = params_with(j_mot, b_mot);
    p.plant.j_s = 0.02;
    p.plant.c_tb = 2000.0;
    p.validate().unwrap();
    p
}

fn simulate(p: &Params, exp: Experiment, sensing: Sensing, seed: u64, secs: f64) -> Record {
    let ts = p.ts;
    let n = (secs * FS) as usize;
    let mut sensors = match sensing {
        Sensing::Ideal => Sensors::ideal(),
        Sensing::Rig => {
            let mut s = Sensors::rig(seed ^ 0x5EED);
            s.angle_noise = 1e-4;
            s.torque_noise = 5e-3;
            s
        }
    };
    let mut rate_noise = SplitMix64::new(seed ^ 0xA7E);
    let command = |m: f64| {
        let m = match sensing {
            Sensing::Ideal => m,
            Sensing::Rig => quantise(m, TORQUE_STEP),
        };
        assert!(m.abs() < TORQUE_LIMIT, "motor torque saturated: {m}");
        m
    };
    let mut rec = Record {
        m_tb: Vec::with_capacity(n),
        theta: Vec::with_capacity(n),
        m_mot: Vec::with_capacity(n),
        m_tb_true: Vec::with_capacity(n),
        theta_true: Vec::with_capacity(n),
    };
    match exp {
        Experiment::Passive | Experiment::Reference { .. } => {
            // The driver: band-limited noise in the intended wheel angle
            // (smaller against the reference's spring, which the motor
            // torque must supply within its rating).
            let rms = match exp {
                Experiment::Passive => 0.2,
                _ => 0.1,
            };
            let ex = Excitation::Noise {
                rms,
                cutoff_hz: 8.0,
            };
            let mut drv = SmoothDriver::new(ex, seed);
            let mut plant = FohPlant::new(&plant::impedance(p), ts, [true, true, false]);
            let mut pending = 0.0; // command waiting out the transport delay
            let mut prev_th = 0.0;
            let mut req = drv.at(0.0);
            for k in 0..n {
                let [m_tb_true, th_true, om_true] = plant.read();
                let (th, m_tb) = sensors.measure(th_true, m_tb_true);
                let (cmd, applied) = match exp {
                    Experiment::Passive => (0.0, 0.0),
                    Experiment::Reference {
                        c_ref,
                        k_ref,
                        delay,
                        rate,
                    } => {
                        let om = match rate {
                            Rate::Instantaneous => match sensing {
                                Sensing::Ideal => om_true,
                                Sensing::Rig => om_true + 0.01 * rate_noise.normal(),
                            },
                            Rate::BackwardDifference => (th - prev_th) / ts,
                        };
                        prev_th = th;
                        let cmd = command(c_ref * th + k_ref * om);
                        let applied = match delay {
                            0 => cmd,
                            1 => std::mem::replace(&mut pending, cmd),
                            _ => unimplemented!("delay {delay}"),
                        };
                        (cmd, applied)
                    }
                    Experiment::HandsOff => unreachable!(),
                };
                rec.m_tb.push(m_tb);
                rec.theta.push(th);
                rec.m_mot.push(cmd);
                rec.m_tb_true.push(m_tb_true);
                rec.theta_true.push(th_true);
                let next = drv.at((k + 1) as f64 * ts);
                plant.step(&[req.0, req.1, applied], &[next.0, next.1, applied]);
                req = next;
            }
        }
        Experiment::HandsOff => {
            // The motor excitation: band-limited noise torque [Nm], one value
            // per period; the disturbance: a small smooth wheel torque.
            let ex = Excitation::Noise {
                rms: 0.3,
                cutoff_hz: 20.0,
            };
            let mut exc = SmoothDriver::new(ex, seed);
            let dist_ex = Excitation::Noise {
                rms: 0.01,
                cutoff_hz: 5.0,
            };
            let mut dist = SmoothDriver::new(dist_ex, seed ^ 0xD157);
            let mut disturbance = |t: f64| match sensing {
                Sensing::Ideal => 0.0,
                Sensing::Rig => dist.at(t).0,
            };
            let mut plant = FohPlant::new(&plant::hands_off(p), ts, [true, false]);
            let mut m_ext = disturbance(0.0);
            for k in 0..n {
                let [m_tb_true, th_true, _] = plant.read();
                let (th, m_tb) = sensors.measure(th_true, m_tb_true);
                let cmd = command(exc.at(k as f64 * ts).0);
                rec.m_tb.push(m_tb);
                rec.theta.push(th);
                rec.m_mot.push(cmd);
                rec.m_tb_true.push(m_tb_true);
                rec.theta_true.push(th_true);
                let next = disturbance((k + 1) as f64 * ts);
                plant.step(&[m_ext, cmd], &[next, cmd]);
                m_ext = next;
            }
        }
    }
    rec
}
