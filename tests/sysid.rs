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

// ---------------------------------------------------------------------------
// Golden data: Welch spectra against scipy
// ---------------------------------------------------------------------------

/// SPEC §6 / issue 8: equal to scipy to 1e-10 relative.
const TOL_SCIPY: f64 = 1e-10;

fn golden_path(file: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/golden_sysid")
        .join(file)
}

fn load<T: serde::de::DeserializeOwned>(file: &str) -> T {
    let path = golden_path(file);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e} (regenerate with `python tests/data/gen_sysid.py`)",
            path.display()
        )
    });
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[derive(Debug, Deserialize)]
struct WelchCase {
    name: String,
    fs: f64,
    nperseg: usize,
    noverlap: Option<usize>,
    nfft: Option<usize>,
    window: String,
    detrend: String,
    scaling: String,
    x: Vec<f64>,
    y: Vec<f64>,
    f: Vec<f64>,
    pxx: Vec<f64>,
    pyy: Vec<f64>,
    pxy_re: Vec<f64>,
    pxy_im: Vec<f64>,
    cxy: Vec<f64>,
}

#[derive(Debug, Deserialize)]
struct WelchGolden {
    cases: Vec<WelchCase>,
}

fn welch_golden() -> &'static WelchGolden {
    static G: OnceLock<WelchGolden> = OnceLock::new();
    G.get_or_init(|| load("welch.json"))
}

impl WelchCase {
    fn config(&self) -> Welch {
        let mut w = Welch::new(self.fs, self.nperseg);
        w.noverlap = self.noverlap;
        w.nfft = self.nfft;
        w.window = match self.window.as_str() {
            "hann" => Window::Hann,
            "boxcar" => Window::Boxcar,
            o => panic!("window {o}"),
        };
        w.detrend = match self.detrend.as_str() {
            "constant" => Detrend::Constant,
            "linear" => Detrend::Linear,
            "none" => Detrend::None,
            o => panic!("detrend {o}"),
        };
        w.scaling = match self.scaling.as_str() {
            "density" => Scaling::Density,
            "spectrum" => Scaling::Spectrum,
            o => panic!("scaling {o}"),
        };
        w
    }
}

/// Bins whose golden value is rounding noise: below `1e-12 · max|want|`.
/// (With a boxcar window and constant detrending, the DC bin of a
/// detrended segment is exactly zero in exact arithmetic and ~1e-31 in
/// floating point; its relative error, and the coherence there, mean
/// nothing.)
fn negligible(want: &[Complex<f64>]) -> Vec<bool> {
    let max = want.iter().map(|w| w.norm()).fold(0.0, f64::max);
    want.iter().map(|w| w.norm() < 1e-12 * max).collect()
}

/// Relative error against scipy: pointwise `|got_k − want_k| / |want_k|`
/// over the bins not `skip`ped, and the norm-wise `|got_k − want_k| /
/// max|want|` over the skipped ones (absolute where `want` is all zero, as
/// the DC frequency). NaN counts as infinite.
fn rel_err(got: &[Complex<f64>], want: &[Complex<f64>], skip: &[bool]) -> f64 {
    assert_eq!(got.len(), want.len(), "length");
    let max = want.iter().map(|w| w.norm()).fold(0.0, f64::max);
    got.iter()
        .zip(want)
        .zip(skip)
        .map(|((g, w), &skip)| {
            let d = (g - w).norm();
            let scale = if skip || w.norm() == 0.0 {
                max
            } else {
                w.norm()
            };
            let e = if scale == 0.0 { d } else { d / scale };
            if e.is_nan() {
                f64::INFINITY
            } else {
                e
            }
        })
        .fold(0.0, f64::max)
}

fn real(v: &[f64]) -> Vec<Complex<f64>> {
    v.iter().map(|&x| Complex::new(x, 0.0)).collect()
}

#[test]
fn welch_csd_coherence_equal_scipy() {
    let g = welch_golden();
    assert!(g.cases.len() >= 8);
    let mut worst: f64 = 0.0;
    for c in &g.cases {
        let cfg = c.config();
        let (f, pxy) = sysid::csd(&c.x, &c.y, &cfg).unwrap();
        let (f2, pxx) = sysid::welch(&c.x, &cfg).unwrap();
        let (_, pyy) = sysid::welch(&c.y, &cfg).unwrap();
        let (_, cxy) = sysid::coherence(&c.x, &c.y, &cfg).unwrap();
        let want_xy: Vec<Complex<f64>> = c
            .pxy_re
            .iter()
            .zip(&c.pxy_im)
            .map(|(&r, &i)| Complex::new(r, i))
            .collect();
        let (gxx, gyy) = (real(&c.pxx), real(&c.pyy));
        let (nxx, nyy) = (negligible(&gxx), negligible(&gyy));
        let none = vec![false; c.f.len()];
        // Coherence and H1 are 0/0 where an auto-spectrum is rounding noise.
        let undefined: Vec<bool> = nxx.iter().zip(&nyy).map(|(a, b)| *a || *b).collect();
        let n_undefined = undefined.iter().filter(|&&u| u).count();
        assert!(
            n_undefined <= 1,
            "{}: {n_undefined} negligible bins",
            c.name
        );
        let cohs: Vec<Complex<f64>> = c
            .cxy
            .iter()
            .zip(&undefined)
            .map(|(&v, &u)| Complex::new(if u { 0.0 } else { v }, 0.0))
            .collect();
        let zero_undefined = |v: &[f64]| -> Vec<Complex<f64>> {
            v.iter()
                .zip(&undefined)
                .map(|(&x, &u)| Complex::new(if u { 0.0 } else { x }, 0.0))
                .collect()
        };
        let errs = [
            ("f", rel_err(&real(&f), &real(&c.f), &none)),
            ("f(welch)", rel_err(&real(&f2), &real(&c.f), &none)),
            ("pxx", rel_err(&real(&pxx), &gxx, &nxx)),
            ("pyy", rel_err(&real(&pyy), &gyy, &nyy)),
            ("pxy", rel_err(&pxy, &want_xy, &negligible(&want_xy))),
            ("cxy", rel_err(&zero_undefined(&cxy), &cohs, &none)),
        ];
        // H1 and coherence of the FRF API are the same numbers.
        let frf = sysid::h1(&c.x, &c.y, &cfg).unwrap();
        let want_h: Vec<Complex<f64>> = want_xy
            .iter()
            .zip(&c.pxx)
            .map(|(xy, xx)| xy / *xx)
            .collect();
        let h_def: Vec<Complex<f64>> = frf
            .h
            .iter()
            .zip(&undefined)
            .map(|(&h, &u)| if u { Complex::new(0.0, 0.0) } else { h })
            .collect();
        let want_h: Vec<Complex<f64>> = want_h
            .iter()
            .zip(&undefined)
            .map(|(&h, &u)| if u { Complex::new(0.0, 0.0) } else { h })
            .collect();
        let e_h = rel_err(&h_def, &want_h, &none);
        let e_c = rel_err(&zero_undefined(&frf.coherence), &cohs, &none);
        println!(
            "{:<40} {}  h1 {e_h:.1e} frf.coh {e_c:.1e}",
            c.name,
            errs.iter()
                .map(|(n, e)| format!("{n} {e:.1e}"))
                .collect::<Vec<_>>()
                .join("  ")
        );
        for (n, e) in errs.iter().chain(&[("h1", e_h), ("frf.coh", e_c)]) {
            assert!(
                *e <= TOL_SCIPY,
                "{}: {n} pointwise relative error {e:e} > {TOL_SCIPY:e}",
                c.name
            );
            worst = worst.max(*e);
        }
    }
    println!("worst pointwise relative error against scipy: {worst:.2e}");
}

#[derive(Debug, Deserialize)]
struct TQuantile {
    p: f64,
    nu: f64,
    t: f64,
}

#[derive(Debug, Deserialize)]
struct TGolden {
    quantiles: Vec<TQuantile>,
}

#[test]
fn student_t_quantiles_equal_scipy() {
    let g: TGolden = load("t_quantile.json");
    for q in &g.quantiles {
        let got = sysid::stats::t_quantile(q.p, q.nu);
        let err = if q.t == 0.0 {
            got.abs()
        } else {
            (got / q.t - 1.0).abs()
        };
        assert!(err < 1e-10, "t({}, {}) = {got} vs {}", q.p, q.nu, q.t);
    }
}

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

// ---------------------------------------------------------------------------
// The paper's three tests on simulated data
// ---------------------------------------------------------------------------

/// Number of random true `(J_mot, b_mot)`.
const N_CASES: u64 = 10;
/// Noise-free recovery: within 2 % (issue 8).
const TOL_IDEAL: f64 = 0.02;
/// Of the 2 × N_CASES = 20 reported 95 % intervals of one test, at most
/// this many may miss the true value. The expected number of misses of a
/// calibrated interval is 1; P(≥ 4 misses) = 1.6 % for Binomial(20, 0.05).
/// The seeds are fixed, so the outcome is deterministic.
const COVERAGE_MISSES_ALLOWED: usize = 3;

/// The `i`-th random true `(J_mot, b_mot)`, log-uniform in the SPEC §7
/// ranges.
fn true_values(i: u64) -> (f64, f64) {
    let mut r = SplitMix64::new(0x5B1D_0000 + i);
    let j = (0.002f64.ln() + r.uniform() * (0.03f64 / 0.002).ln()).exp();
    let b = (0.01f64.ln() + r.uniform() * (0.5f64 / 0.01).ln()).exp();
    (j, b)
}

/// Outcome of one test on all cases, checked at the end so a failing run
/// still prints the whole table.
#[derive(Default)]
struct Tally {
    ideal_failures: Vec<String>,
    misses: usize,
    intervals: usize,
}

impl Tally {
    fn ideal(&mut self, what: &str, fit: &Fit, j: f64, b: f64) -> String {
        let (ej, eb) = (fit.j.value / j - 1.0, fit.b.value / b - 1.0);
        if !(ej.abs() <= TOL_IDEAL && eb.abs() <= TOL_IDEAL) {
            self.ideal_failures.push(format!(
                "{what}: J {:+.2}%, b {:+.2}%",
                100.0 * ej,
                100.0 * eb
            ));
        }
        format!(
            "J {:.5} ({:+.2}%) b {:.4} ({:+.2}%)",
            fit.j.value,
            100.0 * ej,
            fit.b.value,
            100.0 * eb
        )
    }

    fn rig(&mut self, fit: &Fit, j: f64, b: f64) -> String {
        let (ij, ib) = (fit.j.contains(j), fit.b.contains(b));
        self.intervals += 2;
        self.misses += usize::from(!ij) + usize::from(!ib);
        let mark = |inside: bool| if inside { "in" } else { "OUT" };
        format!(
            "J {:.5} [{:.5}, {:.5}] {} (z {:+.2}) b {:.4} [{:.4}, {:.4}] {} (z {:+.2}) {} bins",
            fit.j.value,
            fit.j.ci95[0],
            fit.j.ci95[1],
            mark(ij),
            (fit.j.value - j) / fit.j.std_err,
            fit.b.value,
            fit.b.ci95[0],
            fit.b.ci95[1],
            mark(ib),
            (fit.b.value - b) / fit.b.std_err,
            fit.bins_used
        )
    }

    fn check(&self, what: &str) {
        println!(
            "{what}: {} of {} intervals miss (allowed {COVERAGE_MISSES_ALLOWED})",
            self.misses, self.intervals
        );
        assert!(
            self.ideal_failures.is_empty(),
            "{what}: noise-free recovery beyond 2 %: {:?}",
            self.ideal_failures
        );
        assert!(
            self.misses <= COVERAGE_MISSES_ALLOWED,
            "{what}: {} of {} 95 % intervals miss the true value",
            self.misses,
            self.intervals
        );
    }
}

/// Test (a) simulated time [s] and its Welch settings / band.
const SECS_A: f64 = 60.0;
const WELCH_A: Welch = Welch::new(FS, 8192);
/// Above ~20 bins (leakage bias ~1/k² for the double integrator) and below
/// the band where the driver's excitation fades.
const BAND_A: (f64, f64) = (2.5, 60.0);

#[test]
fn test_a_passive_identifies_j_mot_and_b_mot() {
    // Passive (M_mot = 0), the driver excites through the arm (impedance
    // plant); input M_tb, output θ_mot, model (5). The sensors read the same
    // trajectory exactly (noise-free fit) and as the rig does (noisy fit).
    let opts = FitOptions::default().with_band(BAND_A.0, BAND_A.1);
    let mut tally = Tally::default();
    println!("(a) passive: case, true J_mot, b_mot | noise-free | rig (95 % interval)");
    for i in 0..N_CASES {
        let (j, b) = true_values(i);
        let p = params_with(j, b);
        let rec = simulate(&p, Experiment::Passive, Sensing::Rig, 100 + i, SECS_A);
        let ideal = sysid::identify(
            &rec.m_tb_true,
            &rec.theta_true,
            &WELCH_A,
            &Model::passive(),
            &opts,
        )
        .unwrap()
        .1;
        let rig = sysid::identify(&rec.m_tb, &rec.theta, &WELCH_A, &Model::passive(), &opts)
            .unwrap()
            .1;
        println!(
            "a{i} J {j:.5} b {b:.4} | {} | {}",
            tally.ideal(&format!("a{i}"), &ideal, j, b),
            tally.rig(&rig, j, b)
        );
    }
    tally.check("(a) passive");
}

/// Test (b) settings: the start reference's stiffness and a damping.
const SECS_B: f64 = 60.0;
const C_REF: f64 = 12.0;
const K_REF: f64 = 0.2;
const WELCH_B: Welch = Welch::new(FS, 8192);
/// Up to 30 Hz: above it the driver's excitation of `M_mot` has faded so
/// far that the sensor noise fed back through the law (an input-noise
/// bias of H1 in closed loop) starts to show against the tight intervals.
const BAND_B: (f64, f64) = (1.0, 30.0);

fn reference_model(p: &Params, rate: Rate, delay: u32) -> Model {
    Model::reference_law(
        ReferenceLaw::new(C_REF, K_REF)
            .with_rate(rate)
            .with_bar_damping(p.plant.k_tb),
    )
    .with_hold(InputHold::Zoh {
        delay_samples: delay,
    })
}

#[test]
fn test_b_reference_identifies_j_mot_and_b_mot() {
    // M_mot = c_ref θ_mot + k_ref ω_mot from the readings, held for the
    // period (no extra delay); the driver excites; input the command M_mot,
    // output M_tb, model (6) with the sampled-data terms.
    let opts = FitOptions::default().with_band(BAND_B.0, BAND_B.1);
    let exp = Experiment::Reference {
        c_ref: C_REF,
        k_ref: K_REF,
        delay: 0,
        rate: Rate::Instantaneous,
    };
    let mut tally = Tally::default();
    println!("(b) reference: case | noise-free | rig (95 % interval) | paper's (6) noise-free");
    for i in 0..N_CASES {
        let (j, b) = true_values(i);
        let p = params_with(j, b);
        let model = reference_model(&p, Rate::Instantaneous, 0);
        let rec = simulate(&p, exp, Sensing::Ideal, 200 + i, SECS_B);
        let (frf, ideal) = sysid::identify(&rec.m_mot, &rec.m_tb, &WELCH_B, &model, &opts).unwrap();
        // The paper's continuous (6), for comparison only.
        let plain = sysid::fit(
            &frf,
            &Model::reference(C_REF, K_REF).with_hold(InputHold::Sampled),
            &opts,
        )
        .unwrap();
        let rec = simulate(&p, exp, Sensing::Rig, 300 + i, SECS_B);
        let rig = sysid::identify(&rec.m_mot, &rec.m_tb, &WELCH_B, &model, &opts)
            .unwrap()
            .1;
        println!(
            "b{i} J {j:.5} b {b:.4} | {} | {} | (6): J {:+.2}% b {:+.2}%",
            tally.ideal(&format!("b{i}"), &ideal, j, b),
            tally.rig(&rig, j, b),
            100.0 * (plain.j.value / j - 1.0),
            100.0 * (plain.b.value / b - 1.0),
        );
    }
    tally.check("(b) reference");
}

#[test]
fn test_b_with_transport_delay_and_differenced_rate() {
    // The same test with a one-sample transport delay and with the rate
    // from the backward difference of the angle readings: each model
    // variant must match its experiment (noise-free, within 2 %), and the
    // delay must not be ignored.
    let (j, b) = true_values(3);
    let p = params_with(j, b);
    let opts = FitOptions::default().with_band(BAND_B.0, BAND_B.1);
    for (delay, rate) in [(1, Rate::Instantaneous), (0, Rate::BackwardDifference)] {
        let exp = Experiment::Reference {
            c_ref: C_REF,
            k_ref: K_REF,
            delay,
            rate,
        };
        let rec = simulate(&p, exp, Sensing::Ideal, 400 + u64::from(delay), SECS_B);
        let fit = sysid::identify(
            &rec.m_mot,
            &rec.m_tb,
            &WELCH_B,
            &reference_model(&p, rate, delay),
            &opts,
        )
        .unwrap()
        .1;
        let (ej, eb) = (fit.j.value / j - 1.0, fit.b.value / b - 1.0);
        println!(
            "delay {delay}, {rate:?}: J {:+.3}% b {:+.3}%",
            100.0 * ej,
            100.0 * eb
        );
        assert!(ej.abs() <= TOL_IDEAL && eb.abs() <= TOL_IDEAL, "{ej} {eb}");
        if delay == 1 {
            // Fitting the delayed data with the undelayed model is wrong.
            let wrong = sysid::identify(
                &rec.m_mot,
                &rec.m_tb,
                &WELCH_B,
                &reference_model(&p, rate, 0),
                &opts,
            );
            let off = match wrong {
                Ok((_, f)) => (f.b.value / b - 1.0).abs().max((f.j.value / j - 1.0).abs()),
                Err(_) => f64::INFINITY,
            };
            let right = ej.abs().max(eb.abs());
            println!("  ignoring the delay: {:.2}% off", 100.0 * off);
            assert!(
                off > 0.01 && off > 20.0 * right,
                "ignoring the delay went unnoticed: {off} vs {right}"
            );
        }
    }
}

/// Test (c) settings: one H1 at the finer resolution the lumped form's low
/// band needs, from 20 bins up (leakage), for both models.
const SECS_C: f64 = 120.0;
const WELCH_C: Welch = Welch::new(FS, 32768);
const F_MIN_C: f64 = 40.0 * FS / 32768.0;
const F_MAX_C_WHEEL: f64 = 60.0;
/// The lumped form's inertia error bound for its band limit.
const LUMPED_EPS: f64 = 0.005;

#[test]
fn test_c_hands_off_identifies_the_lumped_and_the_motor_inertia() {
    // Hands off, the motor excites (noise torque), the rig runs add a small
    // wheel disturbance; input the command M_mot, output θ_mot.
    // * The paper's form −1/(J s² + b s) below the torsion mode: the
    //   physically right quantities are J_mot + J_s and b_mot + b_s.
    // * With the wheel side known, −1/(J s² + b s + Q): J_mot and b_mot.
    let mut lumped_tally = Tally::default();
    let mut wheel_tally = Tally::default();
    println!("(c) hands-off: case | lumped noise-free | lumped rig | wheel noise-free | wheel rig");
    for i in 0..N_CASES {
        let (j, b) = true_values(i);
        let p = hands_off_params(j, b);
        let wheel = WheelSide::from_plant(&p.plant);
        let (jt, bt) = (j + p.plant.j_s, b + p.plant.b_s);
        // The band limit from a prior: the smallest motor of the range.
        let f_max =
            sysid::lumped_band_limit(&wheel, p.plant.j_s + 0.002, p.plant.b_s + 0.01, LUMPED_EPS);
        assert!(f_max < 0.1 * wheel.torsion_mode_hz(0.03));
        let lumped_opts = FitOptions::default().with_band(F_MIN_C, f_max);
        let wheel_opts = FitOptions::default().with_band(F_MIN_C, F_MAX_C_WHEEL);
        let mut row = Vec::new();
        for sensing in [Sensing::Ideal, Sensing::Rig] {
            let rec = simulate(&p, Experiment::HandsOff, sensing, 500 + i, SECS_C);
            let frf = sysid::h1(&rec.m_mot, &rec.theta, &WELCH_C).unwrap();
            let lumped = sysid::fit(&frf, &Model::motor(), &lumped_opts).unwrap();
            let with_wheel =
                sysid::fit(&frf, &Model::motor_with_wheel(wheel), &wheel_opts).unwrap();
            // The lumped inertia is not J_mot: J_s is at least 2/3 of it.
            assert!(lumped.j.value > j + 0.9 * p.plant.j_s, "{}", lumped.j.value);
            match sensing {
                Sensing::Ideal => {
                    row.push(lumped_tally.ideal(&format!("c{i} lumped"), &lumped, jt, bt));
                    row.push(wheel_tally.ideal(&format!("c{i} wheel"), &with_wheel, j, b));
                }
                Sensing::Rig => {
                    row.push(lumped_tally.rig(&lumped, jt, bt));
                    row.push(wheel_tally.rig(&with_wheel, j, b));
                }
            }
        }
        println!(
            "c{i} J {j:.5} b {b:.4} (J+J_s {jt:.5} b+b_s {bt:.4}) | lumped {} | {} | wheel {} | {}",
            row[0], row[2], row[1], row[3]
        );
    }
    lumped_tally.check("(c) lumped, J_mot + J_s, b_mot + b_s");
    wheel_tally.check("(c) with wheel, J_mot, b_mot");
}

// ---------------------------------------------------------------------------
// Interval calibration, coherence gate, errors
// ---------------------------------------------------------------------------

/// `n` samples of a white-noise motor torque command (held per period) into
/// the hands-off plant and the motor angle read with white noise of std
/// `noise`: the structure of test (c), cheap enough for many seeds.
fn held_noise_hands_off(p: &Params, n: usize, noise: f64, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut plant = FohPlant::new(&plant::hands_off(p), p.ts, [true, false]);
    let mut r = SplitMix64::new(seed);
    let (mut u, mut y) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for _ in 0..n {
        let m = 0.3 * r.normal();
        u.push(m);
        y.push(plant.read()[1] + noise * r.normal());
        plant.step(&[0.0, m], &[0.0, m]);
    }
    (u, y)
}

#[test]
fn intervals_are_calibrated() {
    // 30 seeds of the same experiment (exact model, bins k ≥ 41 so leakage
    // is negligible, below the torsion mode): the standardised errors
    // z = (θ̂ − θ)/SE of J and b must look standard normal. Expected: RMS 1,
    // mean 0, 95 % inside the intervals. Tolerances for 60 values: RMS in
    // [0.7, 1.4] (±3.5 σ of the sample RMS), |mean| ≤ 0.5 (±3.9 σ), at least
    // 51 of 60 inside (P ≈ 1e-4 for a calibrated interval). Without the
    // window's bin-to-bin correlation in the covariance the RMS is ≈ 1.4.
    let p = Params::start();
    let (j, b) = (p.plant.j_mot, p.plant.b_mot);
    let model = Model::motor_with_wheel(WheelSide::from_plant(&p.plant));
    let opts = FitOptions::default().with_band(20.0, 50.0);
    let mut z = Vec::new();
    let mut inside = 0;
    for seed in 0..30 {
        let (u, y) = held_noise_hands_off(&p, 20_000, 1e-5, 7000 + seed);
        let fit = sysid::identify(&u, &y, &Welch::new(FS, 2048), &model, &opts)
            .unwrap()
            .1;
        z.push((fit.j.value - j) / fit.j.std_err);
        z.push((fit.b.value - b) / fit.b.std_err);
        inside += usize::from(fit.j.contains(j)) + usize::from(fit.b.contains(b));
    }
    let n = z.len() as f64;
    let mean = z.iter().sum::<f64>() / n;
    let rms = (z.iter().map(|v| v * v).sum::<f64>() / n).sqrt();
    println!(
        "z: mean {mean:+.3}, rms {rms:.3}, {inside} of {} inside",
        z.len()
    );
    assert!((0.7..=1.4).contains(&rms), "rms {rms}");
    assert!(mean.abs() <= 0.5, "mean {mean}");
    assert!(inside >= 51, "{inside} of 60 inside");
}

/// `θ` of the free motor `J θ̈ + b θ̇ = u` for a held input `u` (exact ZOH
/// recursion).
fn free_motor(j: f64, b: f64, u: &[f64]) -> Vec<f64> {
    let t = 1.0 / FS;
    let e = (-b / j * t).exp();
    let (a12, a22) = ((1.0 - e) * j / b, e);
    let (b1, b2) = ((t - a12) / b, (1.0 - e) / b);
    let (mut th, mut om) = (0.0, 0.0);
    u.iter()
        .map(|&v| {
            let y = th;
            let th1 = th + a12 * om + b1 * v;
            om = a22 * om + b2 * v;
            th = th1;
            y
        })
        .collect()
}

#[test]
fn coherence_gate_removes_an_uncorrelated_band() {
    // y = (free motor response to u) + an independent disturbance that
    // dominates around 50 Hz (white noise through a resonator). The gate
    // must drop every bin where the disturbance dominates and keep those
    // where it is negligible, and the fit must still recover J, b within 2 %.
    let (j, b) = (0.005, 0.05);
    let n = 60_000;
    let mut r = SplitMix64::new(99);
    let u: Vec<f64> = (0..n).map(|_| r.normal()).collect();
    let signal = free_motor(j, b, &u);
    let (w0, rr) = (2.0 * std::f64::consts::PI * 50.0 / FS, 0.98);
    let (mut d1, mut d2) = (0.0, 0.0);
    let disturbance: Vec<f64> = (0..n)
        .map(|_| {
            let d = 2.0 * rr * w0.cos() * d1 - rr * rr * d2 + 1e-4 * r.normal();
            d2 = d1;
            d1 = d;
            d
        })
        .collect();
    let y: Vec<f64> = signal
        .iter()
        .zip(&disturbance)
        .map(|(s, d)| s + d)
        .collect();
    let w = Welch::new(FS, 4096);
    let frf = sysid::h1(&u, &y, &w).unwrap();
    // The true disturbance-to-signal ratio per bin, from the separate parts.
    let (_, s_sig) = sysid::welch(&signal, &w).unwrap();
    let (_, s_dist) = sysid::welch(&disturbance, &w).unwrap();
    let band = (10.0, 100.0);
    let model = Model::passive().with_hold(InputHold::Zoh { delay_samples: 0 });
    let fit = sysid::fit(
        &frf,
        &model,
        &FitOptions::default().with_band(band.0, band.1),
    )
    .unwrap();
    let used: std::collections::BTreeSet<usize> = fit.bins.iter().map(|x| x.index).collect();
    let (mut dropped_dominated, mut dominated, mut kept_clean, mut clean) = (0, 0, 0, 0);
    for k in 0..frf.len() {
        let f = frf.freqs[k];
        if f < band.0 || f > band.1 {
            continue;
        }
        let ratio = s_dist[k] / s_sig[k];
        if ratio > 1.0 {
            dominated += 1;
            dropped_dominated += usize::from(!used.contains(&k));
        } else if ratio < 0.005 {
            clean += 1;
            kept_clean += usize::from(used.contains(&k));
        }
        // γ² ≈ 1/(1 + ratio): no bin with a large disturbance may be used.
        if used.contains(&k) {
            assert!(
                ratio < 0.2,
                "bin {f:.2} Hz used with disturbance ratio {ratio}"
            );
        }
    }
    println!(
        "dominated bins {dominated}, dropped {dropped_dominated}; clean bins {clean}, kept {kept_clean}; used {}",
        fit.bins_used
    );
    assert!(dominated >= 20, "{dominated}");
    assert_eq!(dropped_dominated, dominated);
    assert_eq!(kept_clean, clean);
    let (ej, eb) = (fit.j.value / j - 1.0, fit.b.value / b - 1.0);
    assert!(ej.abs() < TOL_IDEAL && eb.abs() < TOL_IDEAL, "{ej} {eb}");
    assert!(fit.j.contains(j) && fit.b.contains(b));
    // A gate at 0 keeps every bin of the band.
    let all = sysid::fit(
        &frf,
        &model,
        &FitOptions::default()
            .with_band(band.0, band.1)
            .with_coherence_min(0.0),
    )
    .unwrap();
    assert_eq!(all.bins_used, frf.passing(0.0, band.0, band.1).len());
    assert!(all.bins_used >= fit.bins_used + dominated);
}

#[test]
fn errors_are_reported_never_a_silent_fit() {
    let w = Welch::new(FS, 1024);
    let mut r = SplitMix64::new(5);
    let u: Vec<f64> = (0..20_000).map(|_| r.normal()).collect();
    let y = free_motor(0.005, 0.05, &u);
    let model = Model::passive().with_hold(InputHold::Zoh { delay_samples: 0 });
    let opts = FitOptions::default().with_band(40.0, 200.0);
    assert!(sysid::identify(&u, &y, &w, &model, &opts).is_ok());
    // Too short for one segment.
    let e = sysid::identify(&u[..1000], &y[..1000], &w, &model, &opts).unwrap_err();
    assert_eq!(
        e,
        SysIdError::TooShort {
            len: 1000,
            nperseg: 1024
        }
    );
    assert!(e.to_string().contains("too few samples"), "{e}");
    // Mismatched (e.g. a truncated channel).
    let e = sysid::identify(&u, &y[..19_999], &w, &model, &opts).unwrap_err();
    assert_eq!(
        e,
        SysIdError::LengthMismatch {
            input: 20_000,
            output: 19_999
        }
    );
    assert!(e.to_string().contains("lengths differ"), "{e}");
    // Non-finite samples.
    let mut bad = y.clone();
    bad[1234] = f64::NAN;
    let e = sysid::identify(&u, &bad, &w, &model, &opts).unwrap_err();
    assert_eq!(
        e,
        SysIdError::NonFinite {
            signal: "output",
            index: 1234
        }
    );
    assert!(e.to_string().contains("not finite"), "{e}");
    let mut bad = u.clone();
    bad[7] = f64::INFINITY;
    assert!(matches!(
        sysid::identify(&bad, &y, &w, &model, &opts),
        Err(SysIdError::NonFinite {
            signal: "input",
            index: 7
        })
    ));
    // Too weak an excitation: a torque so small that the motion stays near
    // the rig's encoder resolution (0.009°), which then reads mostly
    // quantisation noise.
    let weak: Vec<f64> = u.iter().map(|v| 1e-4 * v).collect();
    let mut enc = Sensors::rig(3);
    enc.angle_noise = 0.5 * enc.angle_step;
    let read: Vec<f64> = free_motor(0.005, 0.05, &weak)
        .iter()
        .map(|&th| enc.measure(th, 0.0).0)
        .collect();
    let e = sysid::identify(&weak, &read, &w, &model, &opts).unwrap_err();
    assert!(
        matches!(e, SysIdError::TooFewBins { required: 10, .. }),
        "{e:?}"
    );
    assert!(
        e.to_string().contains("excitation too weak to identify"),
        "{e}"
    );
    // Bad options and model parameters are refused too.
    let bad_opts = FitOptions::default().with_coherence_min(1.5);
    assert!(matches!(
        sysid::identify(&u, &y, &w, &model, &bad_opts),
        Err(SysIdError::InvalidOption { .. })
    ));
    let bad_model = Model::reference(-1.0, 0.2);
    assert!(matches!(
        sysid::identify(&u, &y, &w, &bad_model, &opts),
        Err(SysIdError::InvalidOption { .. })
    ));
}
