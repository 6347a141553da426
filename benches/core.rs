//! Per-step costs of the sbw-core building blocks (criterion, seeded
//! inputs, `black_box`). Run with `cargo bench --bench core`.
//!
//! The 1 kHz loop budget is 1 ms; every figure here is a fraction of it.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use sbw::core::driver::SplitMix64;
use sbw::core::filter::{BiquadCoeffs, Df1, Df2t, Section, Svf};
use sbw::core::params::Params;
use sbw::core::plant::{self, DiscretePlant, OversampledPlant};
use sbw::core::reference::Reference;
use sbw::core::Real;

/// 4096 seeded inputs in ±0.1 (rad-sized), cycled so the branch predictor
/// and the caches see a realistic, non-constant stream.
fn inputs<T: Real>(seed: u64) -> Vec<T> {
    let mut r = SplitMix64::new(seed);
    (0..4096).map(|_| T::of(0.2 * r.uniform() - 0.1)).collect()
}

fn bench_section<T: Real, S: Section<T>>(c: &mut Criterion, name: &str, mut s: S) {
    let xs = inputs::<T>(1);
    let mut i = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            i = (i + 1) & 4095;
            black_box(s.process(black_box(xs[i])))
        })
    });
}

fn biquads(c: &mut Criterion) {
    let p = Params::start();
    let design = BiquadCoeffs::lowpass(p.reference.omega_f, p.reference.d_f, p.ts).unwrap();
    bench_section(c, "biquad/df2t/f64", Df2t::<f64>::new(&design));
    bench_section(c, "biquad/df2t/f32", Df2t::<f32>::new(&design));
    bench_section(c, "biquad/df1/f64", Df1::<f64>::new(&design));
    bench_section(c, "biquad/df1/f32", Df1::<f32>::new(&design));
    bench_section(c, "biquad/svf/f64", Svf::<f64>::new(&design).unwrap());
    bench_section(c, "biquad/svf/f32", Svf::<f32>::new(&design).unwrap());
}

fn reference_cascades(c: &mut Criterion) {
    let p = Params::start();
    let r = Reference::new(&p.reference).unwrap();
    for (label, f64s, f32s) in [
        (
            "g_ref",
            r.realise::<f64>(p.ts).unwrap().0,
            r.realise::<f32>(p.ts).unwrap().0,
        ),
        (
            "g_ref_inv_f",
            r.realise::<f64>(p.ts).unwrap().1,
            r.realise::<f32>(p.ts).unwrap().1,
        ),
    ] {
        let (mut a, mut b) = (f64s, f32s);
        let xs64 = inputs::<f64>(2);
        let xs32 = inputs::<f32>(2);
        let mut i = 0;
        c.bench_function(&format!("sos/{label}/f64"), |bch| {
            bch.iter(|| {
                i = (i + 1) & 4095;
                black_box(a.process(black_box(xs64[i])))
            })
        });
        c.bench_function(&format!("sos/{label}/f32"), |bch| {
            bch.iter(|| {
                i = (i + 1) & 4095;
                black_box(b.process(black_box(xs32[i])))
            })
        });
    }
}

fn plant_steps(c: &mut Criterion) {
    let p = Params::start();
    let us = inputs::<f64>(3);
    let mut i = 0;
    let mut rigid64 = DiscretePlant::<f64, 2, 5>::rigid_zoh(&p, p.ts).unwrap();
    c.bench_function("plant/zoh_step/rigid/f64", |b| {
        b.iter(|| {
            i = (i + 1) & 4095;
            black_box(rigid64.step(&[0.0, black_box(us[i])]))
        })
    });
    let mut rigid32 = DiscretePlant::<f32, 2, 5>::rigid_zoh(&p, p.ts).unwrap();
    c.bench_function("plant/zoh_step/rigid/f32", |b| {
        b.iter(|| {
            i = (i + 1) & 4095;
            black_box(rigid32.step(&[0.0, black_box(us[i] as f32)]))
        })
    });
    let mut over = OversampledPlant::<f64, 3, 6>::new(&plant::impedance(&p), p.ts, 10).unwrap();
    c.bench_function("plant/period_10_substeps/impedance/f64", |b| {
        b.iter(|| {
            i = (i + 1) & 4095;
            black_box(over.step_held(&[black_box(us[i]), 0.0, 0.0]))
        })
    });
}

criterion_group!(benches, biquads, reference_cascades, plant_steps);
criterion_main!(benches);
