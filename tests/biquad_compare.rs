//! The benchmark's biquad comparison is apples to apples: sbw's sections, the
//! `biquad` crate and the `idsp` crate, built from the same design and fed
//! the same seeded input, produce the same outputs (not timed; the timing is
//! `cargo bench --bench core -- biquad`).
//!
//! Tolerances, relative to the largest output: 1e-13 in `f64`, 1e-5 in
//! `f32` (measured: 2e-15 and 1e-6 for DF2T, bit-identical for DF1). The three hold bit-identical coefficients and differ only in the
//! order of the additions in the recurrence, so the outputs differ by
//! round-off amplified by the section's noise gain (F's double pole at
//! z ≈ 0.82). Each float type is also checked against the `f64` result of
//! sbw's own section, so "agree" cannot mean "all equally wrong".

#[path = "../benches/compare.rs"]
mod compare;

use compare::{design, inputs, run, Step};

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

fn worst(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

fn check<T: Copy + Into<f64>>(
    label: &str,
    tol: f64,
    xs: &[T],
    exact: &[f64],
    ours: &mut impl Step<T>,
    theirs: [(&str, &mut dyn FnMut(T) -> T); 2],
) {
    let widen = |v: Vec<T>| -> Vec<f64> { v.into_iter().map(Into::into).collect() };
    let y_ours = widen(run(ours, xs));
    let scale = max_abs(&y_ours);
    assert!(scale > 1e-3, "{label}: the input must excite the filter");
    let e = worst(&y_ours, exact) / scale;
    assert!(e <= tol, "{label}: sbw vs the f64 result: {e:e} > {tol:e}");
    for (name, f) in theirs {
        let y: Vec<f64> = xs.iter().map(|&x| f(x).into()).collect();
        let e = worst(&y_ours, &y) / scale;
        println!("{label}: sbw vs {name}: max |Δy| / max |y| = {e:.2e}");
        assert!(e <= tol, "{label}: sbw vs {name}: {e:e} > {tol:e}");
    }
}

#[test]
fn sbw_biquad_and_idsp_agree_on_the_same_design_and_input() {
    let c = design();
    let x64 = inputs::<f64>(1, 4096);
    let x32 = inputs::<f32>(1, 4096);
    let exact = run(&mut sbw::core::filter::Df2t::<f64>::new(&c), &x64);

    let (mut a, mut b, mut i) = compare::df2t_f64(&c);
    check(
        "df2t f64",
        1e-13,
        &x64,
        &exact,
        &mut a,
        [("biquad", &mut |x| b.step(x)), ("idsp", &mut |x| i.step(x))],
    );
    let (mut a, mut b, mut i) = compare::df1_f64(&c);
    check(
        "df1 f64",
        1e-13,
        &x64,
        &exact,
        &mut a,
        [("biquad", &mut |x| b.step(x)), ("idsp", &mut |x| i.step(x))],
    );
    // The f32 streams are the f32-rounded f64 inputs, so the f64 result is
    // the reference up to the input rounding (far below 1e-5).
    let exact32 = run(
        &mut sbw::core::filter::Df2t::<f64>::new(&c),
        &x32.iter().map(|&x| f64::from(x)).collect::<Vec<_>>(),
    );
    let (mut a, mut b, mut i) = compare::df2t_f32(&c);
    check(
        "df2t f32",
        1e-5,
        &x32,
        &exact32,
        &mut a,
        [("biquad", &mut |x| b.step(x)), ("idsp", &mut |x| i.step(x))],
    );
    let (mut a, mut b, mut i) = compare::df1_f32(&c);
    check(
        "df1 f32",
        1e-5,
        &x32,
        &exact32,
        &mut a,
        [("biquad", &mut |x| b.step(x)), ("idsp", &mut |x| i.step(x))],
    );
}
