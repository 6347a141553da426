//! Reliability figures: adversarial measurements through
//! every controller, and a soak with hands-on/off transitions.
//!
//! The normal test run does the short versions (10⁶ adversarial steps per
//! controller and float type, 60 s of soak per controller). The documented
//! long runs are the ignored tests, in release mode:
//!
//! ```text
//! SBW_PROPERTY_STEPS=100000000 cargo test --release --test reliability -- --ignored --nocapture
//! ```
//!
//! (`SBW_SOAK_S`, default 3600, sets the long soak). Every run writes its
//! figures as JSON to `target/reliability/`, from which
//! `scripts/reliability_report.py` generates `docs/reliability.md`.

use std::fmt::Write as _;
use std::path::PathBuf;

use sbw::core::control::{Controller, Haptic, Kind, Limits, Measurement};
use sbw::core::excitation::Excitation;
use sbw::core::params::{Params, DEFAULT_PRESET};
use sbw::core::plant::Config;
use sbw::core::rng::SplitMix64;
use sbw::core::sim::{ClosedLoop, Law, Options};
use sbw::core::Real;

fn out_dir() -> PathBuf {
    // CARGO_TARGET_TMPDIR is target/tmp.
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .parent()
        .unwrap()
        .join("reliability");
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn env_usize(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
        .map_or(default, |v| v as usize)
}

/// What an adversarial input stream contains, per step (probabilities).
/// Plausible values are the majority so that the controllers spend time
/// in normal operation between faults; every class of bad value appears.
#[derive(Clone, Copy, Debug)]
enum Class {
    Normal,
    Nan,
    Inf,
    Huge,
    Denormal,
    OutOfRange,
    Alternating,
}

const CLASSES: [(Class, f64); 7] = [
    (Class::Normal, 0.80),
    (Class::Nan, 0.02),
    (Class::Inf, 0.02),
    (Class::Huge, 0.02),
    (Class::Denormal, 0.04),
    (Class::OutOfRange, 0.02),
    (Class::Alternating, 0.08),
];

struct Adversary {
    rng: SplitMix64,
    flip: f64,
}

impl Adversary {
    fn value(&mut self, class: Class, scale: f64, range: f64) -> f64 {
        let u = self.rng.uniform() * 2.0 - 1.0;
        match class {
            Class::Normal => u * scale,
            Class::Nan => f64::NAN,
            Class::Inf => {
                if u > 0.0 {
                    f64::INFINITY
                } else {
                    f64::NEG_INFINITY
                }
            }
            Class::Huge => u.signum() * [1e30, 1e300, f64::MAX][(self.rng.next_u64() % 3) as usize],
            // f64 denormals; in f32 they round to 0 or to f32 denormals.
            Class::Denormal => u * [1e-310, 1e-40, 1e-320][(self.rng.next_u64() % 3) as usize],
            Class::OutOfRange => u.signum() * range * (1.0 + 10.0 * u.abs()),
            // Plausible but extreme, flipping sign every period.
            Class::Alternating => {
                self.flip = -self.flip;
                self.flip * range * 0.999
            }
        }
    }

    fn class(&mut self) -> Class {
        let mut r = self.rng.uniform();
        for (c, p) in CLASSES {
            if r < p {
                return c;
            }
            r -= p;
        }
        Class::Normal
    }

    fn measurement<T: Real>(&mut self, l: &Limits) -> Measurement<T> {
        let (a, b) = (self.class(), self.class());
        Measurement::new(
            T::of(self.value(a, 1.0, l.theta_max)),
            T::of(self.value(b, 10.0, l.m_tb_max)),
        )
    }
}

#[derive(Default)]
struct PropertyFigures {
    steps: u64,
    faults: u64,
    switches: u64,
    resets: u64,
    max_abs: f64,
    max_rate_ratio: f64,
}

/// `steps` adversarial periods through `kind` in `T`: cases of 1000
/// periods, each with a fresh controller and random limits (rate limit
/// 50, 500 or 5000 Nm/s; quantum 0.03 Nm or none); 1 % of the periods try
/// a switch to a random controller, and a latched fault is reset with
/// probability 10 % per period. Every command must be finite, within
/// ±M_max and within the rate limit (plus one quantum) of the previous
/// command — except right after `reset()`, an explicit operator action,
/// where it must be within one rate step (plus one quantum) of 0.
fn adversarial<T: Real>(kind: Kind, steps: usize, seed: u64) -> PropertyFigures {
    let p = Params::preset(DEFAULT_PRESET).unwrap();
    let ts = p.ts;
    let mut adv = Adversary {
        rng: SplitMix64::new(seed),
        flip: 1.0,
    };
    let mut fig = PropertyFigures::default();
    let cases = steps.div_ceil(1000);
    for case in 0..cases {
        let rate = [50.0, 500.0, 5000.0][case % 3];
        let quantum = if case % 2 == 0 {
            Some(Limits::SENSO_QUANTUM)
        } else {
            None
        };
        let l = Limits {
            rate_max: Some(rate),
            quantum,
            ..Limits::default()
        };
        let bound = rate * ts + quantum.unwrap_or(0.0) + 1e-5;
        let mut c = Haptic::<T>::try_new(&p, &l, kind).unwrap();
        let mut prev = 0.0f64;
        for _ in 0..1000 {
            let m = adv.measurement::<T>(&l);
            if adv.rng.uniform() < 0.01 {
                let to = Kind::ALL[(adv.rng.next_u64() % 3) as usize];
                if c.switch_to(to, &m).is_ok() {
                    fig.switches += 1;
                }
            }
            let u = c.step(&m).to_f64();
            assert!(u.is_finite(), "{kind}: non-finite command from {m:?}");
            assert!(u.abs() <= l.m_max, "{kind}: |{u}| > M_max");
            let d = (u - prev).abs();
            assert!(
                d <= bound,
                "{kind}: |ΔM_mot| {d} > {bound} (rate {rate}, q {quantum:?})"
            );
            fig.max_abs = fig.max_abs.max(u.abs());
            fig.max_rate_ratio = fig.max_rate_ratio.max(d / (rate * ts));
            prev = u;
            fig.steps += 1;
            if c.signals().fault.is_some() && adv.rng.uniform() < 0.1 {
                fig.faults += 1;
                fig.resets += 1;
                c.reset();
                // After a reset the actuator restarts from 0.
                prev = 0.0;
            }
        }
    }
    fig
}

fn property_run(steps: usize, name: &str) {
    let mut json = String::from("{\"steps_per_controller_and_type\": ");
    let _ = write!(json, "{steps}, \"runs\": [");
    let mut first = true;
    for kind in Kind::ALL {
        for (ty, f) in [
            (
                "f64",
                adversarial::<f64> as fn(Kind, usize, u64) -> PropertyFigures,
            ),
            ("f32", adversarial::<f32>),
        ] {
            let t0 = std::time::Instant::now();
            let fig = f(kind, steps, 0xBAD5EED ^ kind as u64);
            let secs = t0.elapsed().as_secs_f64();
            println!(
                "{kind} {ty}: {} steps, {} faults latched and reset, {} switches, \
                 max|M_mot| {:.3} Nm, max|ΔM_mot| {:.3} of the rate step ({secs:.1} s)",
                fig.steps, fig.faults, fig.switches, fig.max_abs, fig.max_rate_ratio
            );
            if !first {
                json.push_str(", ");
            }
            first = false;
            let _ = write!(
                json,
                "{{\"controller\": \"{kind}\", \"type\": \"{ty}\", \"steps\": {}, \"faults\": {}, \
                 \"switches\": {}, \"max_abs_nm\": {}, \"max_rate_ratio\": {}, \"seconds\": {secs}}}",
                fig.steps, fig.faults, fig.switches, fig.max_abs, fig.max_rate_ratio
            );
        }
    }
    json.push_str("]}\n");
    std::fs::write(out_dir().join(format!("{name}.json")), json).unwrap();
}

/// Issue 9 §1, normal run: 10⁶ adversarial periods per controller and float
/// type (see [`adversarial`]).
#[test]
fn adversarial_measurements_never_give_a_bad_command() {
    property_run(1_000_000, "properties");
}

/// Issue 9 §1, the documented long run (`SBW_PROPERTY_STEPS`, default 10⁸).
#[test]
#[ignore = "long: 10⁸ periods per controller; run in release (module docs)"]
fn adversarial_measurements_long_run() {
    property_run(
        env_usize("SBW_PROPERTY_STEPS", 100_000_000),
        "properties_long",
    );
}

struct SoakFigures {
    periods: usize,
    transitions: usize,
    max_abs_u: f64,
    max_abs_integrator: f64,
    /// Mean over the last second at rest (drift) …
    final_reference: f64,
    final_u: f64,
    /// … and the largest value there (quantisation dither).
    dither_reference: f64,
    dither_u: f64,
}

/// `seconds` of simulated time with `kind` in f32 on the defaults (rig
/// sensors), the hand on the wheel (arm impedance, band-limited noise
/// 0.1 rad RMS below 3 Hz) and off it (no input) alternately every 5 s,
/// then 10 s hands off at rest. Nothing may fault or become non-finite,
/// the integrator stays bounded, and at rest the reference filter has not
/// drifted: the means of its output (M_tb,ref or θ_mot,ref) and of the
/// command over the last second are below 5 mNm / 0.1 mrad. Their maxima
/// there, the zero-mean dither the quantised sensors excite (largest for
/// torque control hands off, whose discrete loop has a lightly damped
/// ~136 Hz mode; see tests/closed_loop.rs), are reported.
fn soak(kind: Kind, seconds: f64) -> SoakFigures {
    let p = Params::preset(DEFAULT_PRESET).unwrap();
    let o = Options::default();
    let noise = Excitation::Noise {
        rms: 0.1,
        cutoff_hz: 3.0,
    };
    let h = Haptic::<f32>::try_new(&p, &o.limits, kind).unwrap();
    let mut cl = ClosedLoop::new(&p, Config::Impedance, Law::Haptic(h), noise, 9, o).unwrap();
    let per = (5.0 / p.ts).round() as usize;
    let n = (seconds / p.ts).round() as usize;
    let rest = (10.0 / p.ts).round() as usize;
    let mut fig = SoakFigures {
        periods: n + rest,
        transitions: 0,
        max_abs_u: 0.0,
        max_abs_integrator: 0.0,
        final_reference: 0.0,
        final_u: 0.0,
        dither_reference: 0.0,
        dither_u: 0.0,
    };
    for k in 0..n + rest {
        if k % per == 0 && k > 0 {
            let hands_on = (k / per).is_multiple_of(2) && k < n;
            if hands_on {
                cl.set_config(Config::Impedance).unwrap();
                cl.set_excitation(noise).unwrap();
            } else if cl.config() == Config::Impedance {
                cl.set_config(Config::HandsOff).unwrap();
                cl.mute_driver();
            }
            fig.transitions += 1;
        }
        let s = cl.step();
        assert!(
            s.values().iter().all(|v| v.is_finite()),
            "{kind}: non-finite at {} s",
            s.t
        );
        assert_eq!(s.fault, 0.0, "{kind}: fault at {} s", s.t);
        fig.max_abs_u = fig.max_abs_u.max(s.m_mot.abs());
        fig.max_abs_integrator = fig.max_abs_integrator.max(s.integrator.abs());
        if k + 1000 >= n + rest {
            fig.final_reference += s.reference / 1000.0;
            fig.final_u += s.m_mot / 1000.0;
            fig.dither_reference = fig.dither_reference.max(s.reference.abs());
            fig.dither_u = fig.dither_u.max(s.m_mot.abs());
        }
    }
    fig
}

fn soak_run(seconds: f64, name: &str) {
    let mut json = format!("{{\"seconds\": {seconds}, \"runs\": [");
    for (i, kind) in Kind::ALL.into_iter().enumerate() {
        let t0 = std::time::Instant::now();
        let f = soak(kind, seconds);
        let secs = t0.elapsed().as_secs_f64();
        println!(
            "{kind}: {} periods, {} hands-on/off transitions, max|M_mot| {:.3} Nm, \
             max|integrator| {:.3} Nm; last 1 s at rest: mean reference {:.2e}, mean M_mot {:.2e} Nm, \
             dither max|reference| {:.2e}, max|M_mot| {:.2e} Nm ({secs:.1} s)",
            f.periods,
            f.transitions,
            f.max_abs_u,
            f.max_abs_integrator,
            f.final_reference,
            f.final_u,
            f.dither_reference,
            f.dither_u
        );
        assert!(
            f.max_abs_integrator < 7.5,
            "{kind}: integrator at its clamp"
        );
        assert!(
            f.final_u.abs() < 5e-3,
            "{kind}: mean M_mot at rest {}",
            f.final_u
        );
        let ref_bound = if kind == Kind::Position { 1e-4 } else { 5e-3 };
        assert!(
            f.final_reference.abs() < ref_bound,
            "{kind}: mean reference at rest {}",
            f.final_reference
        );
        if i > 0 {
            json.push_str(", ");
        }
        let _ = write!(
            json,
            "{{\"controller\": \"{kind}\", \"periods\": {}, \"transitions\": {}, \"max_abs_nm\": {}, \
             \"max_abs_integrator_nm\": {}, \"rest_reference\": {}, \"rest_command_nm\": {}, \"dither_reference\": {}, \"dither_command_nm\": {}, \"seconds\": {secs}}}",
            f.periods, f.transitions, f.max_abs_u, f.max_abs_integrator, f.final_reference, f.final_u,
            f.dither_reference, f.dither_u
        );
    }
    json.push_str("]}\n");
    std::fs::write(out_dir().join(format!("{name}.json")), json).unwrap();
}

/// Issue 9 §4, normal run: 60 s per controller.
#[test]
fn soak_with_hands_on_off_transitions() {
    soak_run(60.0, "soak");
}

/// Issue 9 §4, the documented long run: one hour per controller
/// (`SBW_SOAK_S`).
#[test]
#[ignore = "long: one hour of simulated time per controller; run in release (module docs)"]
fn soak_one_hour() {
    soak_run(env_usize("SBW_SOAK_S", 3600) as f64, "soak_long");
}
