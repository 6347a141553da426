//! sbw-core against golden data computed independently by scipy
//! (`tests/data/gen_golden.py`, committed output in `tests/data/golden/`).
//!
//! Every comparison uses the norm-wise relative error of `common`:
//! `max|got − want| / max|want|` per matrix, coefficient vector or output
//! signal; frequency responses use the pointwise relative error
//! `|H − H_ref| / |H_ref|`, maximised over the frequency grid. Each test
//! prints its worst error (`cargo test --test golden -- --nocapture`).

mod common;

use common::{filters_golden, mat_err, plant_golden, polymul, rel_err, Matrices, Report};

use sbw::core::filter::sos::SosDesign;
use sbw::core::filter::{BiquadCoeffs, Df1, Df2t, Section, Svf};
use sbw::core::params::Params;
use sbw::core::plant;
use sbw::core::reference::Reference;
use sbw::core::statespace::{DiscreteStateSpace, StateSpace};

// ---------------------------------------------------------------------------
// Tolerances
// ---------------------------------------------------------------------------

/// SPEC §2: discretisations agree with `scipy.signal.cont2discrete` to 1e-10
/// relative in f64.
const TOL_C2D: f64 = 1e-10;
/// Continuous plant matrices: the same formulas in another arrangement, so
/// only a few ulps apart.
const TOL_CONTINUOUS: f64 = 1e-14;
/// A biquad design's coefficients against `scipy.signal.bilinear`.
const TOL_COEFFS: f64 = 1e-12;
/// f64 output signals (2000 samples) of every realisation against
/// `lfilter` / `sosfilt`. The reference's poles sit at |z − 1| ≈ 0.0075, so a
/// last-ulp difference in a1, a2 moves the section's DC gain by about
/// 1e-16 / 0.0075² ≈ 2e-12; 1e-10 leaves room for the accumulated round-off
/// of the state recursion.
const TOL_SIGNAL_F64: f64 = 1e-10;
/// Frequency responses of the cascades against `freqz_zpk` (evaluated in
/// f64 near z = 1 the denominators cancel to ~(ωT)², same budget as above).
const TOL_RESPONSE: f64 = 1e-10;
/// The cascade's transfer-function polynomials from `sos_array()` against
/// scipy's `zpk2tf`.
const TOL_TF: f64 = 1e-12;
/// sbw's `from_modes` against the generator's SPEC §3 formula.
const TOL_MODES: f64 = 1e-14;
/// f32 Svf single sections against scipy's f64 output: input rounded to f32,
/// coefficients rounded once from the f64 design, f32 states. Measured worst
/// 8.7e-7 (F s); budget with margin.
const TOL_SECTION_F32: f64 = 1e-5;
/// f32 Svf reference cascades against scipy's f64 output, same conditions:
/// measured worst 2.0e-6 (`G_ref`, poles at |z − 1| ≈ 0.01); budget with
/// margin.
const TOL_CASCADE_F32: f64 = 2e-5;

// ---------------------------------------------------------------------------
// Plant (SPEC §2)
// ---------------------------------------------------------------------------

/// Errors of `[A, B, C, D]`.
fn ss_errs<const M: usize, const P: usize>(
    a: &impl std::ops::Index<(usize, usize), Output = f64>,
    b: &impl std::ops::Index<(usize, usize), Output = f64>,
    c: &impl std::ops::Index<(usize, usize), Output = f64>,
    d: &impl std::ops::Index<(usize, usize), Output = f64>,
    want: &Matrices,
) -> [f64; 4] {
    [
        mat_err(a, (4, 4), &want.a),
        mat_err(b, (4, M), &want.b),
        mat_err(c, (P, 4), &want.c),
        mat_err(d, (P, M), &want.d),
    ]
}

fn continuous_errs<const M: usize, const P: usize>(
    ss: &StateSpace<4, M, P>,
    want: &Matrices,
) -> [f64; 4] {
    ss_errs::<M, P>(&ss.a, &ss.b, &ss.c, &ss.d, want)
}

fn discrete_errs<const M: usize, const P: usize>(
    ss: &StateSpace<4, M, P>,
    method: &common::Method,
    want: &Matrices,
) -> [f64; 4] {
    let dss: DiscreteStateSpace<f64, 4, M, P> = match method.kind.as_str() {
        "zoh" => ss.zoh(method.dt),
        "tustin" => ss.tustin(method.dt, method.prewarp),
        k => panic!("unknown method kind {k}"),
    }
    .unwrap_or_else(|e| panic!("{}: {e}", method.name));
    assert_eq!(dss.dt, method.dt);
    ss_errs::<M, P>(&dss.a, &dss.b, &dss.c, &dss.d, want)
}

/// Compare every case × configuration with `f` (which returns the errors
/// of `[A, B, C, D]`), reporting the worst error per matrix.
fn check_plant(what: &str, tol: f64, f: impl Fn(&str, &Params, &common::ConfigGolden) -> [f64; 4]) {
    let golden = plant_golden();
    assert!(
        golden.cases.len() >= 21,
        "start + >= 20 random parameter sets"
    );
    let mut report = Report::default();
    for case in &golden.cases {
        let p = case.params();
        if case.name == "start" {
            assert_eq!(p, Params::start(), "the start case is the SPEC §7 preset");
        }
        p.validate()
            .unwrap_or_else(|e| panic!("{}: {e}", case.name));
        assert_eq!(case.configs.len(), 3, "{}: every configuration", case.name);
        for (config, g) in &case.configs {
            for (e, m) in f(config, &p, g).into_iter().zip(["A", "B", "C", "D"]) {
                report.record(format!("{what} {m}"), e, || {
                    format!("{}/{config}", case.name)
                });
            }
        }
    }
    report.check(tol);
}

fn check_method(name: &str) {
    let golden = plant_golden();
    let method = golden
        .methods
        .iter()
        .find(|m| m.name == name)
        .unwrap_or_else(|| panic!("method {name} not in plant.json"));
    check_plant(&format!("plant {name}"), TOL_C2D, |config, p, g| {
        let want = &g.discrete[name];
        match config {
            "hands_off" => discrete_errs(&plant::hands_off(p), method, want),
            "rigid" => discrete_errs(&plant::rigid(p), method, want),
            "impedance" => discrete_errs(&plant::impedance(p), method, want),
            c => panic!("unknown configuration {c}"),
        }
    });
}

#[test]
fn plant_continuous_matrices_match_the_spec_equations() {
    check_plant("plant continuous", TOL_CONTINUOUS, |config, p, g| {
        let want = &g.continuous;
        match config {
            "hands_off" => continuous_errs(&plant::hands_off(p), want),
            "rigid" => continuous_errs(&plant::rigid(p), want),
            "impedance" => continuous_errs(&plant::impedance(p), want),
            c => panic!("unknown configuration {c}"),
        }
    });
}

#[test]
fn plant_zoh_1e3_matches_scipy() {
    check_method("zoh_1e-3");
}

#[test]
fn plant_zoh_1e4_matches_scipy() {
    check_method("zoh_1e-4");
}

#[test]
fn plant_bilinear_matches_scipy() {
    check_method("bilinear_1e-3");
}

/// scipy has no pre-warped state-space Tustin; the generator uses
/// `cont2discrete(method="bilinear")` at `dt_eff = 2 tan(ω₀T/2)/ω₀`, which is
/// exactly Tustin pre-warped at ω₀ (see the generator's comment).
#[test]
fn plant_prewarped_tustin_matches_scipy() {
    check_method("tustin_prewarp200_1e-3");
}

// ---------------------------------------------------------------------------
// Filters (SPEC §3, §4)
// ---------------------------------------------------------------------------

fn design(s: &common::SectionGolden) -> BiquadCoeffs {
    let p = &s.params;
    let (w, d) = (p.omega_f.unwrap_or(f64::NAN), p.d_f.unwrap_or(f64::NAN));
    match s.kind.as_str() {
        "lowpass" => BiquadCoeffs::lowpass(w, d, p.ts),
        "lowpass_derivative" => BiquadCoeffs::lowpass_derivative(w, d, p.ts),
        "lowpass_second_derivative" => BiquadCoeffs::lowpass_second_derivative(w, d, p.ts),
        "bilinear" => BiquadCoeffs::bilinear(p.num.unwrap(), p.den.unwrap(), p.ts, p.prewarp),
        k => panic!("unknown section kind {k}"),
    }
    .unwrap_or_else(|e| panic!("{}: {e}", s.name))
}

/// Run a per-sample stepper over the f64 input.
fn run(x: &[f64], mut step: impl FnMut(f64) -> f64) -> Vec<f64> {
    x.iter().map(|&v| step(v)).collect()
}

fn run_section<S: Section<f64>>(mut s: S, x: &[f64]) -> Vec<f64> {
    run(x, |v| s.process(v))
}

fn run_section_f32<S: Section<f32>>(mut s: S, x: &[f64]) -> Vec<f64> {
    run(x, |v| f64::from(s.process(v as f32)))
}

/// The f64 outputs of the three realisations of a cascade.
fn run_cascade_f64<const K: usize>(d: &SosDesign<K>, x: &[f64]) -> [(&'static str, Vec<f64>); 3] {
    let mut df2t = d.df2t::<f64>();
    let mut df1 = d.df1::<f64>();
    let mut svf = d.svf::<f64>().expect("stable cascade");
    [
        ("df2t", run(x, |v| df2t.process(v))),
        ("df1", run(x, |v| df1.process(v))),
        ("svf", run(x, |v| svf.process(v))),
    ]
}

fn run_cascade_svf_f32<const K: usize>(d: &SosDesign<K>, x: &[f64]) -> Vec<f64> {
    let mut svf = d.svf::<f32>().expect("stable cascade");
    run(x, |v| f64::from(svf.process(v as f32)))
}

#[test]
fn filter_section_coefficients_match_scipy() {
    let g = filters_golden();
    assert!(g.sections.len() >= 5);
    let mut report = Report::default();
    for s in &g.sections {
        let c = design(s);
        assert_eq!(s.a[0], 1.0, "{}: scipy normalises a0 = 1", s.name);
        let e = rel_err(&c.b, &s.b).max(rel_err(&c.a, &s.a[1..]));
        report.record("section coefficients (b, a)", e, || s.name.clone());
    }
    report.check(TOL_COEFFS);
}

#[test]
fn filter_sections_f64_outputs_match_lfilter() {
    let g = filters_golden();
    let mut report = Report::default();
    for s in &g.sections {
        let c = design(s);
        let outs = [
            ("df2t", run_section(Df2t::<f64>::new(&c), &g.input)),
            ("df1", run_section(Df1::<f64>::new(&c), &g.input)),
            ("svf", run_section(Svf::<f64>::new(&c).unwrap(), &g.input)),
        ];
        for (real, y) in outs {
            report.record(
                format!("section {} f64 {real}", s.name),
                rel_err(&y, &s.y),
                || "2000 samples".into(),
            );
        }
    }
    report.check(TOL_SIGNAL_F64);
}

/// f32 state-variable sections against scipy's f64 output (input rounded to
/// f32, coefficients rounded once from the f64 design, f32 states).
#[test]
fn filter_sections_f32_svf_tracks_lfilter() {
    let g = filters_golden();
    let mut report = Report::default();
    for s in &g.sections {
        let y = run_section_f32(Svf::<f32>::new(&design(s)).unwrap(), &g.input);
        report.record(
            format!("section {} f32 svf", s.name),
            rel_err(&y, &s.y),
            || "2000 samples".into(),
        );
    }
    report.check(TOL_SECTION_F32);
}

fn reference_designs(
    r: &common::ReferenceGolden,
) -> [(&'static str, SosDesign<2>, &common::CascadeGolden); 2] {
    let rp = r.params();
    let reference = Reference::new(&rp).unwrap_or_else(|e| panic!("{}: {e}", r.name));
    [
        ("g_ref", reference.g_ref_sos(r.ts).unwrap(), &r.g_ref),
        (
            "g_ref_inv_f",
            reference.g_ref_inv_f_sos(r.ts).unwrap(),
            &r.g_ref_inv_f,
        ),
    ]
}

#[test]
fn reference_coefficients_match_the_spec_modes() {
    let g = filters_golden();
    let mut report = Report::default();
    for r in &g.references {
        let rp = r.params();
        rp.validate().unwrap();
        let e = rel_err(&rp.num, &r.num).max(rel_err(&rp.den, &r.den));
        report.record("reference num/den from modes", e, || r.name.clone());
        if r.name == "start" {
            // The preset is the SPEC §7 modal description.
            let start = Params::start();
            assert_eq!(start.reference, rp);
            assert_eq!(start.ts, r.ts);
        }
    }
    report.check(TOL_MODES);
}

#[test]
fn reference_cascades_f64_outputs_match_sosfilt() {
    let g = filters_golden();
    assert!(g.references.len() >= 2);
    let mut report = Report::default();
    for r in &g.references {
        for (what, design, want) in reference_designs(r) {
            for (real, y) in run_cascade_f64(&design, &g.input) {
                report.record(
                    format!("cascade {what} f64 {real}"),
                    rel_err(&y, &want.y),
                    || r.name.clone(),
                );
            }
        }
    }
    report.check(TOL_SIGNAL_F64);
}

#[test]
fn reference_cascades_f32_svf_tracks_sosfilt() {
    let g = filters_golden();
    let mut report = Report::default();
    for r in &g.references {
        for (what, design, want) in reference_designs(r) {
            let y = run_cascade_svf_f32(&design, &g.input);
            report.record(
                format!("cascade {what} f32 svf"),
                rel_err(&y, &want.y),
                || r.name.clone(),
            );
        }
    }
    report.check(TOL_CASCADE_F32);
}

/// `SosDesign::response(θ)` against `freqz_zpk` at 200 log-spaced
/// frequencies 0.01–400 Hz.
#[test]
fn reference_cascades_frequency_response_matches_freqz() {
    let g = filters_golden();
    assert_eq!(g.theta.len(), 200);
    assert_eq!(g.freq_hz.len(), 200);
    let mut report = Report::default();
    for r in &g.references {
        for (what, design, want) in reference_designs(r) {
            for (i, (&th, &f)) in g.theta.iter().zip(&g.freq_hz).enumerate() {
                assert!((th - 2.0 * std::f64::consts::PI * f * r.ts).abs() <= 1e-15 * th);
                let h = design.response(th);
                let (re, im) = (want.response.re[i], want.response.im[i]);
                let e = (h.re - re).hypot(h.im - im) / re.hypot(im);
                report.record(format!("response {what}"), e, || {
                    format!("{} at {f:.3} Hz", r.name)
                });
            }
        }
    }
    report.check(TOL_RESPONSE);
}

/// `sos_array()` is scipy's layout (`[b0, b1, b2, 1, a1, a2]` per row, gain
/// folded into the first row). The section gain distribution and the
/// pole/zero pairing may differ from `zpk2sos`, so the check is on the whole
/// transfer function: the product of the rows' numerators and denominators
/// against scipy's `zpk2tf` (which is also the product of scipy's own rows).
#[test]
fn reference_sos_array_is_the_scipy_transfer_function() {
    let g = filters_golden();
    let tf = |rows: &[[f64; 6]]| {
        rows.iter().fold((vec![1.0], vec![1.0]), |(n, d), r| {
            (polymul(&n, &r[..3]), polymul(&d, &r[3..]))
        })
    };
    let mut report = Report::default();
    for r in &g.references {
        for (what, design, want) in reference_designs(r) {
            let rows = design.sos_array();
            assert!(rows.iter().all(|row| row[3] == 1.0), "a0 = 1 in every row");
            assert_eq!(want.sos.len(), rows.len(), "{what}: section count");
            let (n, d) = tf(&rows);
            let e = rel_err(&n, &want.tf.b).max(rel_err(&d, &want.tf.a));
            report.record(format!("sos_array tf {what}"), e, || r.name.clone());
            let (sn, sd) = tf(&want.sos);
            let e = rel_err(&sn, &want.tf.b).max(rel_err(&sd, &want.tf.a));
            report.record("(golden self-check: scipy sos vs tf)", e, || r.name.clone());
        }
    }
    report.check(TOL_TF);
}
