//! What one 1 kHz period costs, and what the host-side analysis costs
//! (criterion, seeded inputs, `black_box`). Run with
//!
//! ```text
//! cargo bench --bench core                 # everything, ≈ 5–8 min
//! cargo bench --bench core -- controller   # a filter
//! python3 scripts/bench_report.py          # → docs/performance.md
//! ```
//!
//! The loop budget is `T_s` = 1 ms; every per-step figure is a fraction of
//! it. Names are `group/what/…/float type`; the report script reads them
//! back from `target/criterion/**/new/`. Besides the timings, this binary
//! writes `target/criterion/sbw/meta.json`: `core::mem::size_of` of every
//! controller's and the plant's state (computed here, not typed into the
//! report) and the load average before and after the run.
//!
//! Groups:
//! - `biquad` — one section per sample: sbw's DF2T / DF1 / SVF and, on the
//!   same design and input, the `biquad` and `idsp` crates (the equivalence
//!   of the three is `tests/biquad_compare.rs`);
//! - `sos` — the reference cascades `G_ref` and `G_ref⁻¹F` (7)–(9);
//! - `plant` — the exact-ZOH plant step (2)–(4), and one period of 10
//!   sub-steps three ways: held input (`Φ x + Γ u`), inputs changing per
//!   sub-step through the period map (`Φ x + Σ Γ_i u_i`, what the loop
//!   runs) and the same stepped sub-step by sub-step;
//! - `driver`, `sensors` — the simulated world's inputs: one sub-step
//!   sample, and a period's 10 in one `VirtualDriver::sample_many` call;
//! - `controller` — each controller's `step` (open loop (9), torque (13),
//!   position (25)/(29); `haptic` steps all three: active + two tracking);
//! - `closed_loop` — one period of `sim::ClosedLoop` (sensors, controller,
//!   drive limit, 10 ZOH sub-steps with the driver sampled at each; the
//!   `_oversampling1` rows with one sub-step);
//! - `simulation` — 60 s at 1 kHz through `sim::run` (what `sbw simulate`
//!   does, trace included; `_oversampling1` as above);
//! - `analysis` — a 1000-point loop frequency response and one margins
//!   computation; `analyze` — the library equivalent of `sbw analyze`.

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{BenchmarkGroup, Criterion};
use sbw::analysis::bandwidth::{controller_bandwidth, Controller as BwController};
use sbw::analysis::loops::{self, Loop, LoopSpec};
use sbw::analysis::margins::{self, all_loop_margins};
use sbw::analysis::reproduce;
use sbw::analysis::sim::{self, ClosedLoop, Law, Options};
use sbw::analysis::{Arm, Domain};
use sbw::core::control::{
    Controller, Haptic, Kind, Limits, Measurement, OpenLoop, PositionControl, TorqueControl,
};
use sbw::core::filter::{BiquadCoeffs, Df1, Df2t, Section, Svf};
use sbw::core::params::Params;
use sbw::core::plant::{self, Config, DiscretePlant, OversampledPlant};
use sbw::core::reference::{Reference, ReferenceFilter};
use sbw::core::sensor::Sensors;
use sbw::core::Real;
use sbw::core::{
    excitation::{Excitation, VirtualDriver},
    rng::SplitMix64,
};

mod compare;
use compare::Step;

/// Inputs are cycled through a 4096-long seeded table so the branch
/// predictor and the caches see a realistic, non-constant stream.
const N_IN: usize = 4096;

/// Periods of the 60 s run at 1 kHz.
const PERIODS_60S: usize = 60_000;

fn inputs<T: Real>(seed: u64) -> Vec<T> {
    compare::inputs(seed, N_IN)
}

/// Seeded measurements: θ_mot uniform in ±0.1 rad, M_tb in ±2 Nm.
fn measurements<T: Real>(seed: u64) -> Vec<Measurement<T>> {
    let mut r = SplitMix64::new(seed);
    (0..N_IN)
        .map(|_| {
            let th = 0.2 * r.uniform() - 0.1;
            let m = 4.0 * r.uniform() - 2.0;
            Measurement::new(T::of(th), T::of(m))
        })
        .collect()
}

/// Per-step groups: short warm-up and measurement (each step is ns).
fn fast_group<'a>(c: &'a mut Criterion, name: &str) -> BenchmarkGroup<'a, WallTime> {
    let mut g = c.benchmark_group(name);
    g.warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_millis(1500))
        .sample_size(60);
    g
}

/// Block groups (ms to s per iteration): ten samples.
fn slow_group<'a>(c: &'a mut Criterion, name: &str, secs: u64) -> BenchmarkGroup<'a, WallTime> {
    let mut g = c.benchmark_group(name);
    g.warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(secs))
        .sample_size(10);
    g
}

type WallTime = criterion::measurement::WallTime;

fn bench_step<T: Copy, S: Step<T>>(g: &mut BenchmarkGroup<WallTime>, id: &str, mut s: S, xs: &[T]) {
    let mut i = 0;
    g.bench_function(id, |b| {
        b.iter(|| {
            i = (i + 1) & (N_IN - 1);
            black_box(s.step(black_box(xs[i])))
        })
    });
}

/// sbw's SVF behind the comparison trait (it has no counterpart in the
/// other crates' float APIs, so it is shown but not compared).
struct SvfStep<T: Real>(Svf<T>);
impl<T: Real> Step<T> for SvfStep<T> {
    #[inline(always)]
    fn step(&mut self, x: T) -> T {
        self.0.process(x)
    }
}

fn biquads(c: &mut Criterion) {
    let d = compare::design();
    let (x64, x32) = (inputs::<f64>(1), inputs::<f32>(1));
    let mut g = fast_group(c, "biquad");
    let (a, b, i) = compare::df2t_f64(&d);
    bench_step(&mut g, "df2t/f64/sbw", a, &x64);
    bench_step(&mut g, "df2t/f64/biquad", b, &x64);
    bench_step(&mut g, "df2t/f64/idsp", i, &x64);
    let (a, b, i) = compare::df2t_f32(&d);
    bench_step(&mut g, "df2t/f32/sbw", a, &x32);
    bench_step(&mut g, "df2t/f32/biquad", b, &x32);
    bench_step(&mut g, "df2t/f32/idsp", i, &x32);
    let (a, b, i) = compare::df1_f64(&d);
    bench_step(&mut g, "df1/f64/sbw", a, &x64);
    bench_step(&mut g, "df1/f64/biquad", b, &x64);
    bench_step(&mut g, "df1/f64/idsp", i, &x64);
    let (a, b, i) = compare::df1_f32(&d);
    bench_step(&mut g, "df1/f32/sbw", a, &x32);
    bench_step(&mut g, "df1/f32/biquad", b, &x32);
    bench_step(&mut g, "df1/f32/idsp", i, &x32);
    bench_step(
        &mut g,
        "svf/f64/sbw",
        SvfStep(Svf::<f64>::new(&d).unwrap()),
        &x64,
    );
    bench_step(
        &mut g,
        "svf/f32/sbw",
        SvfStep(Svf::<f32>::new(&d).unwrap()),
        &x32,
    );
    g.finish();
}

struct Cascade<T: Real>(ReferenceFilter<T>);
impl<T: Real> Step<T> for Cascade<T> {
    #[inline(always)]
    fn step(&mut self, x: T) -> T {
        self.0.process(x)
    }
}

fn reference_cascades(c: &mut Criterion) {
    let p = Params::start();
    let r = Reference::new(&p.reference).unwrap();
    let (g64, gi64) = r.realise::<f64>(p.ts).unwrap();
    let (g32, gi32) = r.realise::<f32>(p.ts).unwrap();
    let (x64, x32) = (inputs::<f64>(2), inputs::<f32>(2));
    let mut g = fast_group(c, "sos");
    bench_step(&mut g, "g_ref/f64", Cascade(g64), &x64);
    bench_step(&mut g, "g_ref/f32", Cascade(g32), &x32);
    bench_step(&mut g, "g_ref_inv_f/f64", Cascade(gi64), &x64);
    bench_step(&mut g, "g_ref_inv_f/f32", Cascade(gi32), &x32);
    g.finish();
}

fn plant_steps(c: &mut Criterion) {
    let p = Params::start();
    let us = inputs::<f64>(3);
    let mut g = fast_group(c, "plant");
    let mut i = 0;
    let mut rigid64 = DiscretePlant::<f64, 2, 5>::rigid_zoh(&p, p.ts).unwrap();
    g.bench_function("zoh_step/rigid/f64", |b| {
        b.iter(|| {
            i = (i + 1) & (N_IN - 1);
            black_box(rigid64.step(&[0.0, black_box(us[i])]))
        })
    });
    let mut rigid32 = DiscretePlant::<f32, 2, 5>::rigid_zoh(&p, p.ts).unwrap();
    g.bench_function("zoh_step/rigid/f32", |b| {
        b.iter(|| {
            i = (i + 1) & (N_IN - 1);
            black_box(rigid32.step(&[0.0, black_box(us[i] as f32)]))
        })
    });
    let mut imp = DiscretePlant::<f64, 3, 6>::impedance_zoh(&p, p.ts).unwrap();
    g.bench_function("zoh_step/impedance/f64", |b| {
        b.iter(|| {
            i = (i + 1) & (N_IN - 1);
            black_box(imp.step(&[black_box(us[i]), 0.0, 0.0]))
        })
    });
    // One period of 10 sub-steps, three ways: the input held (`Φ x + Γ u`),
    // the input changing at every sub-step through the period map
    // (`Φ x + Σ Γ_i u_i`, what the closed loop runs), and the same stepped
    // sub-step by sub-step (the reference realisation).
    let over = OversampledPlant::<f64, 3, 6>::new(&plant::impedance(&p), p.ts, 10).unwrap();
    let mut held = over;
    g.bench_function("period_10_substeps/impedance/f64", |b| {
        b.iter(|| {
            i = (i + 1) & (N_IN - 1);
            black_box(held.step_held(&[black_box(us[i]), 0.0, 0.0]))
        })
    });
    let mut map = over;
    g.bench_function("period_map_10_varying/impedance/f64", |b| {
        b.iter(|| {
            i = (i + 1) & (N_IN - 1);
            let u = black_box(&us[i % (N_IN - 16)..][..16]);
            black_box(map.advance_with(|j| [u[j as usize], 0.0, 0.5]))
        })
    });
    let mut sub = over;
    g.bench_function("substeps_10_varying/impedance/f64", |b| {
        b.iter(|| {
            i = (i + 1) & (N_IN - 1);
            let u = black_box(&us[i % (N_IN - 16)..][..16]);
            black_box(sub.step_substeps(|j| [u[j as usize], 0.0, 0.5]))
        })
    });
    g.finish();
}

/// The `sbw simulate` default manoeuvre: 40 tones log-spaced 0.2–10 Hz,
/// 0.05 rad RMS (src/cli/simulate.rs).
const MULTISINE: Excitation = Excitation::Multisine {
    rms: 0.05,
    f0: 0.2,
    f1: 10.0,
    tones: 40,
};
const NOISE: Excitation = Excitation::Noise {
    rms: 0.05,
    cutoff_hz: 10.0,
};
const SINE: Excitation = Excitation::Sine {
    amplitude: 0.05,
    hz: 2.0,
};
const STEP: Excitation = Excitation::Step {
    amplitude: 0.05,
    t0: 0.5,
};
const EXCITATIONS: [(&str, Excitation); 4] = [
    ("step", STEP),
    ("sine", SINE),
    ("noise", NOISE),
    ("multisine40", MULTISINE),
];

fn world_inputs(c: &mut Criterion) {
    let p = Params::start();
    let dt = p.ts / 10.0;
    let mut g = fast_group(c, "driver");
    for (name, ex) in EXCITATIONS {
        let mut d = VirtualDriver::new(ex, 0, dt).unwrap();
        let mut k = 0u64;
        g.bench_function(format!("sample/{name}"), |b| {
            b.iter(|| {
                // The simulator's sub-step grid, 60 s long, then again.
                k += 1;
                if k == 600_000 {
                    k = 0;
                }
                black_box(d.sample(black_box(k as f64 * dt)))
            })
        });
        // A period's 10 sub-steps in one call, as the closed loop samples.
        let mut d = VirtualDriver::new(ex, 0, dt).unwrap();
        let mut k = 0u64;
        let mut buf = [(0.0, 0.0); 10];
        g.bench_function(format!("sample_many_10/{name}"), |b| {
            b.iter(|| {
                k += 1;
                if k == 60_000 {
                    k = 0;
                }
                d.sample_many(black_box(k as f64 * p.ts), dt, 0, &mut buf);
                black_box(&buf);
            })
        });
    }
    g.finish();
    let mut g = fast_group(c, "sensors");
    let mut s = Sensors::rig(0);
    let xs = inputs::<f64>(4);
    let mut i = 0;
    g.bench_function("measure/rig", |b| {
        b.iter(|| {
            i = (i + 1) & (N_IN - 1);
            black_box(s.measure(black_box(xs[i]), black_box(20.0 * xs[i])))
        })
    });
    g.finish();
}

fn bench_controller<T: Real, C: Controller<T>>(
    g: &mut BenchmarkGroup<WallTime>,
    id: &str,
    mut ctrl: C,
) {
    let ms = measurements::<T>(5);
    let mut i = 0;
    g.bench_function(id, |b| {
        b.iter(|| {
            i = (i + 1) & (N_IN - 1);
            black_box(ctrl.step(black_box(&ms[i])))
        })
    });
}

fn controllers(c: &mut Criterion) {
    let p = Params::start();
    let l = Limits::default();
    let mut g = fast_group(c, "controller");
    bench_controller(
        &mut g,
        "open_loop/f64",
        OpenLoop::<f64>::try_new(&p, &l).unwrap(),
    );
    bench_controller(
        &mut g,
        "open_loop/f32",
        OpenLoop::<f32>::try_new(&p, &l).unwrap(),
    );
    bench_controller(
        &mut g,
        "torque/f64",
        TorqueControl::<f64>::try_new(&p, &l).unwrap(),
    );
    bench_controller(
        &mut g,
        "torque/f32",
        TorqueControl::<f32>::try_new(&p, &l).unwrap(),
    );
    // The rig preset's torque control: the same law with the feedback
    // low-pass H on M_tb (one more state-variable section per step).
    let rig = Params::rig();
    bench_controller(
        &mut g,
        "torque_filtered/f64",
        TorqueControl::<f64>::try_new(&rig, &l).unwrap(),
    );
    bench_controller(
        &mut g,
        "torque_filtered/f32",
        TorqueControl::<f32>::try_new(&rig, &l).unwrap(),
    );
    bench_controller(
        &mut g,
        "position/f64",
        PositionControl::<f64>::try_new(&p, &l).unwrap(),
    );
    bench_controller(
        &mut g,
        "position/f32",
        PositionControl::<f32>::try_new(&p, &l).unwrap(),
    );
    let h64 = Haptic::<f64>::try_new(&p, &l, Kind::Torque).unwrap();
    let h32 = Haptic::<f32>::try_new(&p, &l, Kind::Torque).unwrap();
    bench_controller(&mut g, "haptic_torque/f64", h64);
    bench_controller(&mut g, "haptic_torque/f32", h32);
    g.finish();
}

/// The `sbw simulate` default loop: start preset, arm impedance, the
/// switchable [`Haptic`] controllers with torque control active, default
/// options (10 ZOH sub-steps, the rig's sensor quantisation, 7.5 Nm drive
/// limit, no delay), seed 0.
/// `oversampling` 1 is the loop without the world's sub-steps (the linear
/// comparison of `bench_simulate.py` runs that way).
fn closed_loop<T: Real>(ex: Excitation, oversampling: u32) -> ClosedLoop<T> {
    let p = Params::start();
    let h = Haptic::<T>::try_new(&p, &Limits::default(), Kind::Torque).unwrap();
    let options = Options {
        oversampling,
        ..Options::default()
    };
    ClosedLoop::new(&p, Config::Impedance, Law::Haptic(h), ex, 0, options).unwrap()
}

/// Time `iters` periods of a loop restarted from rest every 60 s of
/// simulated time (the start gains' torque loop is only marginally stable
/// at 1 kHz, see `control::torque`: a restart keeps the measured state the
/// one of a real 60 s run). The restart is a copy of a `Copy` struct.
fn time_periods<T: Real>(start: &ClosedLoop<T>, iters: u64) -> Duration {
    let mut sim = *start;
    let mut k = 0;
    let t0 = Instant::now();
    for _ in 0..iters {
        if k == PERIODS_60S {
            sim = *start;
            k = 0;
        }
        // By reference: the harness does not copy the 136-byte sample.
        black_box(&sim.step());
        k += 1;
    }
    t0.elapsed()
}

fn closed_loop_steps(c: &mut Criterion) {
    let mut g = fast_group(c, "closed_loop");
    for (name, ex) in EXCITATIONS {
        let s = closed_loop::<f64>(ex, 10);
        g.bench_function(format!("step/torque/f64/{name}"), |b| {
            b.iter_custom(|iters| time_periods(&s, iters))
        });
    }
    let s = closed_loop::<f32>(STEP, 10);
    g.bench_function("step/torque/f32/step", |b| {
        b.iter_custom(|iters| time_periods(&s, iters))
    });
    for (name, ex) in [("step", STEP), ("multisine40", MULTISINE)] {
        let s = closed_loop::<f64>(ex, 1);
        g.bench_function(format!("step_oversampling1/torque/f64/{name}"), |b| {
            b.iter_custom(|iters| time_periods(&s, iters))
        });
    }
    g.finish();
}

fn simulations(c: &mut Criterion) {
    let mut g = slow_group(c, "simulation", 6);
    for (name, ex) in EXCITATIONS {
        let s = closed_loop::<f64>(ex, 10);
        g.bench_function(format!("60s/torque/f64/{name}"), |b| {
            b.iter(|| {
                let mut sim = s;
                black_box(sim::run(&mut sim, PERIODS_60S, |_, _| {}, |_, _| {}))
            })
        });
    }
    for (name, ex) in [("step", STEP), ("multisine40", MULTISINE)] {
        let s = closed_loop::<f64>(ex, 1);
        g.bench_function(format!("60s_oversampling1/torque/f64/{name}"), |b| {
            b.iter(|| {
                let mut sim = s;
                black_box(sim::run(&mut sim, PERIODS_60S, |_, _| {}, |_, _| {}))
            })
        });
    }
    g.finish();
}

/// `n` frequencies log-spaced over `[lo, hi]` rad/s.
fn logspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let r = (hi / lo).ln();
    (0..n)
        .map(|i| lo * (r * i as f64 / (n - 1) as f64).exp())
        .collect()
}

fn analysis(c: &mut Criterion) {
    let p = Params::start();
    // 0.1 Hz – 500 Hz (the discrete loop's Nyquist frequency).
    let grid = logspace(
        2.0 * std::f64::consts::PI * 0.1,
        std::f64::consts::PI / p.ts,
        1000,
    );
    let mut g = slow_group(c, "analysis", 4);
    for (label, spec) in [
        (
            "L_o_M/rigid/continuous",
            LoopSpec::new(Loop::OM, Arm::Rigid, Domain::Continuous, 0),
        ),
        (
            "L_o_M/rigid/discrete_d1",
            LoopSpec::new(Loop::OM, Arm::Rigid, Domain::Discrete, 1),
        ),
    ] {
        let l = loops::loop_system(&p, &spec).unwrap();
        g.bench_function(format!("freqresp_1000/{label}"), |b| {
            b.iter(|| {
                let mut acc = 0.0;
                for &w in &grid {
                    acc += l.freqresp_siso(black_box(w)).unwrap().norm();
                }
                black_box(acc)
            })
        });
        g.bench_function(format!("margins/{label}"), |b| {
            b.iter(|| black_box(margins::margins(black_box(&l)).unwrap()))
        });
        g.bench_function(format!("build_and_margins/{label}"), |b| {
            b.iter(|| black_box(margins::loop_margins(black_box(&p), &spec).unwrap()))
        });
    }
    g.finish();

    // `sbw analyze` (src/cli/analyze.rs) without its text formatting: every
    // loop's margins in six settings, the controller bandwidths (torque and
    // position × arm × continuous / discrete d0 / d1) and the reproduction
    // targets R1–R8.
    let mut g = slow_group(c, "analyze", 20);
    g.bench_function("reproduction/start", |b| {
        b.iter(|| {
            let loops = all_loop_margins(black_box(&p)).unwrap();
            let mut bws = Vec::with_capacity(12);
            for ctl in [BwController::Torque, BwController::Position] {
                for arm in Arm::ALL {
                    for (dom, d) in [
                        (Domain::Continuous, 0),
                        (Domain::Discrete, 0),
                        (Domain::Discrete, 1),
                    ] {
                        bws.push(controller_bandwidth(&p, ctl, arm, dom, d).unwrap().hz);
                    }
                }
            }
            let targets = reproduce::targets(&p).unwrap();
            black_box((loops, bws, targets))
        })
    });
    g.finish();
}

/// `size_of` of the state every period touches, and the run's context.
fn write_meta(phase: &str) {
    use std::mem::size_of;
    let sizes: Vec<(&str, usize)> = vec![
        ("OpenLoop<f32>", size_of::<OpenLoop<f32>>()),
        ("OpenLoop<f64>", size_of::<OpenLoop<f64>>()),
        ("TorqueControl<f32>", size_of::<TorqueControl<f32>>()),
        ("TorqueControl<f64>", size_of::<TorqueControl<f64>>()),
        ("PositionControl<f32>", size_of::<PositionControl<f32>>()),
        ("PositionControl<f64>", size_of::<PositionControl<f64>>()),
        (
            "Haptic<f32> (all three + selector)",
            size_of::<Haptic<f32>>(),
        ),
        (
            "Haptic<f64> (all three + selector)",
            size_of::<Haptic<f64>>(),
        ),
        (
            "DiscretePlant<f32, 2, 5> (hands-off / rigid)",
            size_of::<DiscretePlant<f32, 2, 5>>(),
        ),
        (
            "DiscretePlant<f64, 2, 5> (hands-off / rigid)",
            size_of::<DiscretePlant<f64, 2, 5>>(),
        ),
        (
            "DiscretePlant<f64, 3, 6> (impedance)",
            size_of::<DiscretePlant<f64, 3, 6>>(),
        ),
        (
            "OversampledPlant<f64, 3, 6>",
            size_of::<OversampledPlant<f64, 3, 6>>(),
        ),
        (
            "ReferenceFilter<f32> (2 SVF sections)",
            size_of::<ReferenceFilter<f32>>(),
        ),
        ("Df2t<f32>", size_of::<Df2t<f32>>()),
        ("Df1<f32>", size_of::<Df1<f32>>()),
        ("Svf<f32>", size_of::<Svf<f32>>()),
        ("Measurement<f32>", size_of::<Measurement<f32>>()),
        ("VirtualDriver", size_of::<VirtualDriver>()),
        ("ClosedLoop<f64>", size_of::<ClosedLoop<f64>>()),
        ("BiquadCoeffs (f64 design)", size_of::<BiquadCoeffs>()),
    ];
    let dir = criterion_dir().join("sbw");
    let _ = std::fs::create_dir_all(&dir);
    let path = dir.join("meta.json");
    let mut meta: serde_json::Value = std::fs::read_to_string(&path)
        .ok()
        .and_then(|s| serde_json::from_str(&s).ok())
        .unwrap_or_else(|| serde_json::json!({}));
    meta["size_of"] = sizes
        .iter()
        .map(|(n, s)| serde_json::json!({"type": n, "bytes": s}))
        .collect();
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    meta[format!("loadavg_{phase}")] = serde_json::Value::String(load.trim().to_string());
    meta[format!("unix_time_{phase}")] = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0)
        .into();
    if let Ok(s) = serde_json::to_string_pretty(&meta) {
        let _ = std::fs::write(&path, s);
    }
}

/// Where criterion writes (`CRITERION_HOME`, else `<target>/criterion`).
fn criterion_dir() -> std::path::PathBuf {
    if let Some(h) = std::env::var_os("CRITERION_HOME") {
        return h.into();
    }
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target"));
    target.join("criterion")
}

fn main() {
    write_meta("start");
    let mut c = Criterion::default().configure_from_args();
    biquads(&mut c);
    reference_cascades(&mut c);
    plant_steps(&mut c);
    world_inputs(&mut c);
    controllers(&mut c);
    closed_loop_steps(&mut c);
    simulations(&mut c);
    analysis(&mut c);
    c.final_summary();
    write_meta("end");
}
