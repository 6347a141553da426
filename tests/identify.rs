//! `sbw identify`'s plans (sbw-core `sysid::plan`) on runs of the closed-loop
//! simulator behind `sbw simulate` (`sim::ClosedLoop`: oversampled ZOH
//! world, sensors, the identification laws of paper §II.D), for random true
//! `(J_mot, b_mot)`; the coherence gate against a deliberately uncorrelated
//! band. (`tests/sysid.rs` checks the estimator and models on a separate,
//! exact per-period simulation; this file checks the whole experiment as the
//! CLI runs it, on the simulator users run.)
//!
//! * `passive_*`, `reference_*`, `motor_*`: 10 random true values each,
//!   log-uniform in the SPEC §7 ranges (J_mot 0.002–0.03 kg m², b_mot
//!   0.01–0.5 Nms/rad), seeded: recovered within 2 % with ideal sensors, and
//!   inside the reported 95 % intervals with the rig's quantisation (0.009°,
//!   0.01 Nm) plus sensor noise (σ 1e-4 rad, 5e-3 Nm); coverage rule at
//!   [`MISSES_ALLOWED`].
//! * `coherence_gate_removes_an_uncorrelated_band`.
//!
//! Each test prints its table (`cargo test --test identify -- --nocapture`).

use sbw::analysis::sim::{self, ClosedLoop, Law, Options, Trace, CHANNELS};
use sbw::analysis::sysid::plan::{Identified, MotorModel, Plan, Signal};
use sbw::analysis::sysid::{self, WheelSide};
use sbw::core::excitation::Excitation;
use sbw::core::params::Params;
use sbw::core::plant::Config;
use sbw::core::rng::SplitMix64;
use sbw::core::sensor::Sensors;

/// Random cases per test.
const N_CASES: u64 = 10;
/// Noise-free recovery: within 2 %.
const TOL_IDEAL: f64 = 0.02;
/// Of the 20 intervals (J and b of 10 cases) at most this many may miss:
/// one miss is expected for calibrated 95 % intervals, P(≥ 4) = 1.6 % for
/// Binomial(20, 0.05). The seeds are fixed, so the outcome is deterministic.
const MISSES_ALLOWED: usize = 3;
/// Simulated time per run [s].
const SECS: f64 = 60.0;
const FS: f64 = 1000.0;

/// The `i`-th random true `(J_mot, b_mot)`, log-uniform in the SPEC §7
/// ranges.
fn true_values(i: u64) -> (f64, f64) {
    let mut r = SplitMix64::new(0x0001_DE47_0000 + i);
    let j = (0.002f64.ln() + r.uniform() * (0.03f64 / 0.002).ln()).exp();
    let b = (0.01f64.ln() + r.uniform() * (0.5f64 / 0.01).ln()).exp();
    (j, b)
}

fn params_with(j: f64, b: f64) -> Params {
    let mut p = Params::start();
    p.plant.j_mot = j;
    p.plant.b_mot = b;
    p.validate().unwrap();
    p
}

/// Ideal sensors, or the rig's quantisation with white noise.
fn sensors(noisy: bool) -> Sensors {
    if noisy {
        let mut s = Sensors::rig(0);
        s.angle_noise = 1e-4;
        s.torque_noise = 5e-3;
        s
    } else {
        Sensors::ideal()
    }
}

fn run(p: &Params, config: Config, law: Law<f64>, ex: Excitation, noisy: bool, seed: u64) -> Trace {
    let options = Options {
        sensors: sensors(noisy),
        ..Options::default()
    };
    let mut sim = ClosedLoop::new(p, config, law, ex, seed, options).unwrap();
    let trace = sim::run(&mut sim, (SECS * FS) as usize, |_, _| {}, |_, _| {});
    // The models are linear: the drive must not have clipped the command.
    let (cmd, applied) = (
        column(&trace, "/command", "m_mot"),
        column(&trace, "/command", "m_mot_applied"),
    );
    assert_eq!(cmd, applied, "the drive limited the motor torque");
    trace
}

/// The column of `topic.field` in a trace ([`CHANNELS`] order).
fn column<'a>(trace: &'a Trace, topic: &str, field: &str) -> &'a [f64] {
    let mut i = 0;
    for (t, fields) in CHANNELS {
        for f in fields {
            if t == topic && *f == field {
                return &trace.columns[i];
            }
            i += 1;
        }
    }
    panic!("no channel {topic}.{field}");
}

fn signal(trace: &Trace, s: Signal) -> &[f64] {
    column(trace, s.topic, s.field)
}

fn identify(plan: &Plan, trace: &Trace) -> Identified {
    plan.identify(signal(trace, plan.input), signal(trace, plan.output))
        .unwrap()
}

#[derive(Default)]
struct Tally {
    failures: Vec<String>,
    misses: usize,
    intervals: usize,
}

impl Tally {
    fn ideal(&mut self, case: u64, id: &Identified, j: f64, b: f64) -> String {
        let (ej, eb) = (id.j_mot.value / j - 1.0, id.b_mot.value / b - 1.0);
        if !(ej.abs() <= TOL_IDEAL && eb.abs() <= TOL_IDEAL) {
            self.failures.push(format!(
                "case {case}: J {:+.2} %, b {:+.2} %",
                100.0 * ej,
                100.0 * eb
            ));
        }
        format!("J {:+.3} % b {:+.3} %", 100.0 * ej, 100.0 * eb)
    }

    fn noisy(&mut self, id: &Identified, j: f64, b: f64) -> String {
        let (ij, ib) = (id.j_mot.contains(j), id.b_mot.contains(b));
        self.intervals += 2;
        self.misses += usize::from(!ij) + usize::from(!ib);
        let mark = |x: bool| if x { "in" } else { "OUT" };
        format!(
            "J {:.5} [{:.5}, {:.5}] {} b {:.4} [{:.4}, {:.4}] {} ({} bins)",
            id.j_mot.value,
            id.j_mot.ci95[0],
            id.j_mot.ci95[1],
            mark(ij),
            id.b_mot.value,
            id.b_mot.ci95[0],
            id.b_mot.ci95[1],
            mark(ib),
            id.fit.bins_used
        )
    }

    fn check(&self, what: &str) {
        println!(
            "{what}: {} of {} intervals miss, coverage {:.0} % (allowed misses {MISSES_ALLOWED})",
            self.misses,
            self.intervals,
            100.0 * (1.0 - self.misses as f64 / self.intervals as f64)
        );
        assert!(
            self.failures.is_empty(),
            "{what}: noise-free beyond 2 %: {:?}",
            self.failures
        );
        assert!(
            self.misses <= MISSES_ALLOWED,
            "{what}: {} of {} 95 % intervals miss",
            self.misses,
            self.intervals
        );
    }
}

/// Run a test on all cases: `setup(p)` gives the plant configuration, law,
/// excitation and plan for the true parameters `p`.
fn all_cases(what: &str, setup: impl Fn(&Params) -> (Config, Law<f64>, Excitation, Plan)) {
    let mut tally = Tally::default();
    println!("{what}: case, true J_mot, b_mot | noise-free | quantised + noisy (95 % interval)");
    for i in 0..N_CASES {
        let (j, b) = true_values(i);
        let p = params_with(j, b);
        let (config, law, ex, plan) = setup(&p);
        let ideal = identify(&plan, &run(&p, config, law, ex, false, 10 + i));
        let noisy = identify(&plan, &run(&p, config, law, ex, true, 100 + i));
        println!(
            "{i} J {j:.5} b {b:.4} | {} | {}",
            tally.ideal(i, &ideal, j, b),
            tally.noisy(&noisy, j, b)
        );
    }
    tally.check(what);
}

/// The driver's intended angle: band-limited noise up to 40 Hz.
const DRIVER: Excitation = Excitation::Noise {
    rms: 0.2,
    cutoff_hz: 40.0,
};

#[test]
fn passive_recovers_random_motors() {
    // (a) motor off, the driver excites through the arm impedance (4).
    all_cases("(a) passive", |_| {
        (Config::Impedance, Law::Off, DRIVER, Plan::passive(FS))
    });
}

#[test]
fn reference_recovers_random_motors() {
    // (b) M_mot = c_ref θ_mot + k_ref ω_mot, the driver excites (smaller,
    // against the reference spring the motor must supply).
    let (c_ref, k_ref) = (12.0, 0.2);
    all_cases("(b) reference", |p| {
        (
            Config::Impedance,
            Law::Reference { c_ref, k_ref },
            Excitation::Noise {
                rms: 0.1,
                cutoff_hz: 40.0,
            },
            Plan::reference(FS, c_ref, k_ref, p.plant.k_tb, 0),
        )
    });
}

#[test]
fn motor_recovers_random_motors() {
    // (c) hands off, band-limited noise torque on the motor; the wheel side
    // (J_s, b_s, c_tb, k_tb) is known.
    all_cases("(c) motor", |p| {
        (
            Config::HandsOff,
            Law::Motor,
            Excitation::Noise {
                rms: 0.3,
                cutoff_hz: 60.0,
            },
            Plan::motor(FS, WheelSide::from_plant(&p.plant), 0, MotorModel::Wheel),
        )
    });
}

#[test]
fn coherence_gate_removes_an_uncorrelated_band() {
    // Passive run, ideal sensors; the motor-angle channel gets an independent
    // disturbance in 30–40 Hz (200 tones at random frequencies and phases,
    // unrelated to the driver), ten times the signal's power there. The
    // gate must drop every bin the disturbance dominates, keep every bin it
    // does not reach, and the fit must still recover J_mot, b_mot.
    let p = Params::start();
    let (j, b) = (p.plant.j_mot, p.plant.b_mot);
    let trace = run(&p, Config::Impedance, Law::Off, DRIVER, false, 7);
    let plan = Plan::passive(FS);
    let theta = signal(&trace, plan.output);
    let mut r = SplitMix64::new(42);
    let tones: Vec<(f64, f64)> = (0..200)
        .map(|_| {
            (
                30.0 + 10.0 * r.uniform(),
                2.0 * std::f64::consts::PI * r.uniform(),
            )
        })
        .collect();
    let dist: Vec<f64> = (0..theta.len())
        .map(|k| {
            let t = k as f64 / FS;
            tones
                .iter()
                .map(|(f, ph)| (2.0 * std::f64::consts::PI * f * t + ph).sin())
                .sum()
        })
        .collect();
    let (freqs, s_sig) = sysid::welch(theta, &plan.welch).unwrap();
    let (_, s_dist) = sysid::welch(&dist, &plan.welch).unwrap();
    let in_band = |lo: f64, hi: f64, s: &[f64]| -> f64 {
        let v: Vec<f64> = freqs
            .iter()
            .zip(s)
            .filter(|(f, _)| **f >= lo && **f <= hi)
            .map(|(_, x)| *x)
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let scale = (10.0 * in_band(31.0, 39.0, &s_sig) / in_band(31.0, 39.0, &s_dist)).sqrt();
    let y: Vec<f64> = theta
        .iter()
        .zip(&dist)
        .map(|(s, d)| s + scale * d)
        .collect();
    let id = plan.identify(signal(&trace, plan.input), &y).unwrap();
    let used: std::collections::BTreeSet<usize> = id.fit.bins.iter().map(|x| x.index).collect();
    let (mut dominated, mut dropped, mut clean, mut kept) = (0, 0, 0, 0);
    for (k, &f) in freqs.iter().enumerate() {
        if f < plan.options.f_min || f > plan.options.f_max {
            assert!(!used.contains(&k), "bin {f} Hz outside the band used");
            continue;
        }
        let ratio = scale * scale * s_dist[k] / s_sig[k];
        if ratio > 1.0 {
            dominated += 1;
            dropped += usize::from(!used.contains(&k));
        } else if ratio < 1e-3 {
            clean += 1;
            kept += usize::from(used.contains(&k));
        }
        // Which bins: all of 31–39 Hz go, everything below 28 and above
        // 42 Hz stays.
        if (31.0..=39.0).contains(&f) {
            assert!(
                !used.contains(&k),
                "bin {f:.2} Hz in the disturbed band was used"
            );
        }
        if !(28.0..=42.0).contains(&f) {
            assert!(used.contains(&k), "clean bin {f:.2} Hz was dropped");
        }
    }
    let (ej, eb) = (id.j_mot.value / j - 1.0, id.b_mot.value / b - 1.0);
    println!(
        "disturbed bins {dominated}, dropped {dropped}; clean bins {clean}, kept {kept}; used {}; J {:+.3} %, b {:+.3} %",
        id.fit.bins_used,
        100.0 * ej,
        100.0 * eb
    );
    assert!(dominated >= 60, "{dominated} disturbed bins");
    assert_eq!(dropped, dominated);
    assert_eq!(kept, clean);
    assert!(ej.abs() < TOL_IDEAL && eb.abs() < TOL_IDEAL, "{ej} {eb}");
    // Without the gate the disturbed bins are fitted too.
    let all = plan
        .with_coherence(0.0)
        .identify(signal(&trace, plan.input), &y)
        .unwrap();
    assert!(all.fit.bins_used >= id.fit.bins_used + dominated);
}
