//! Zero heap allocations in everything a 1 kHz loop calls per period,
//! counted by a global allocator over 10⁵ steps (SPEC §9).
//!
//! This file is its own test binary with one `#[test]`, and the counting
//! allocator (`crates/sbw-can/tests/support/counting_alloc.rs`, shared with
//! sbw-can's `tests/alloc.rs`) counts only on the thread inside [`count`]
//! (a thread-local flag), so the test harness's own threads — which allocate, e.g. to
//! report a slow test on a loaded machine — cannot add to the figure.
//! `GlobalAlloc` is an unsafe trait, hence the `allow`.
#![allow(unsafe_code)]

use sbw::core::control::{Controller, Haptic, Kind, Limits, Measurement};
use sbw::core::excitation::Excitation;
use sbw::core::params::Params;
use sbw::core::plant::{self, Config, DiscretePlant, OversampledPlant};
use sbw::core::reference::Reference;
use sbw::core::sim::{ClosedLoop, Law, Options};

#[path = "../crates/sbw-can/tests/support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::count;

const STEPS: usize = 100_000;

#[test]
fn per_step_code_never_allocates() {
    // The counter works: a Vec allocates once.
    assert_eq!(count(|| drop(std::hint::black_box(vec![1u8; 16]))), 1);
    let p = Params::start();
    let limits = Limits {
        quantum: Some(Limits::SENSO_QUANTUM),
        rate_max: Some(500.0),
        ..Limits::default()
    };
    let mut results = Vec::new();
    // Built outside the counted regions: construction may allocate nothing
    // either, but only the loop body is the claim.
    for kind in Kind::ALL {
        let mut h64 = Haptic::<f64>::try_new(&p, &limits, kind).unwrap();
        let mut h32 = Haptic::<f32>::try_new(&p, &limits, kind).unwrap();
        let n = count(|| {
            for k in 0..STEPS {
                let x = (k as f64 * 1e-3).sin() * 0.1;
                let bad = if k % 9973 == 0 { f64::NAN } else { x };
                std::hint::black_box(h64.step(&Measurement::new(bad, 2.0 * x)));
                std::hint::black_box(h32.step(&Measurement::new(x as f32, 2.0 * x as f32)));
                if k % 10_000 == 5_000 {
                    h64.reset();
                }
            }
        });
        results.push((format!("{kind} controller (f64 + f32)"), n));
    }
    let mut h = Haptic::<f64>::try_new(&p, &limits, Kind::OpenLoop).unwrap();
    let n = count(|| {
        for k in 0..STEPS {
            let m = Measurement::new((k as f64 * 1e-3).sin() * 0.1, 0.5);
            if k % 1000 == 0 {
                let next = Kind::ALL[(k / 1000) % 3];
                let _ = h.switch_to(next, &m);
            }
            std::hint::black_box(h.step(&m));
        }
    });
    results.push(("bumpless switching every 1000 steps".into(), n));

    let r = Reference::new(&p.reference).unwrap();
    let (mut g, mut gi) = r.realise::<f32>(p.ts).unwrap();
    let n = count(|| {
        for k in 0..STEPS {
            let x = (k as f32 * 1e-3).sin();
            std::hint::black_box(g.process(x) + gi.process(x));
        }
    });
    results.push(("reference filters (f32)".into(), n));

    let mut plant64 = DiscretePlant::<f64, 2, 5>::rigid_zoh(&p, p.ts).unwrap();
    let mut over = OversampledPlant::<f32, 3, 6>::new(&plant::impedance(&p), p.ts, 10).unwrap();
    let n = count(|| {
        for k in 0..STEPS {
            let u = (k as f64 * 1e-3).sin();
            std::hint::black_box(plant64.step(&[u, -u]));
            std::hint::black_box(over.step_held(&[u as f32 * 0.1, 0.0, 0.0]));
        }
    });
    results.push(("plant ZOH step and oversampled period".into(), n));

    let law = Law::Haptic(Haptic::<f64>::try_new(&p, &limits, Kind::Torque).unwrap());
    let ex = Excitation::Multisine {
        rms: 0.05,
        f0: 0.2,
        f1: 10.0,
        tones: 40,
    };
    let mut cl = ClosedLoop::new(&p, Config::Impedance, law, ex, 1, Options::default()).unwrap();
    let n = count(|| {
        for _ in 0..STEPS {
            std::hint::black_box(cl.step());
        }
    });
    results.push((
        "simulator inner step (plant + driver + sensors + controller)".into(),
        n,
    ));

    for (what, n) in &results {
        println!("{what}: {n} allocations in {STEPS} steps");
    }
    assert!(results.iter().all(|(_, n)| *n == 0), "{results:?}");
}
