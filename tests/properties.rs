//! Property tests of sbw-core (proptest): agreement of the biquad
//! realisations, f32 tracking of the reference cascades, finiteness of every
//! per-sample step for bounded input, and `Params::validate` rejecting each
//! kind of bad parameter with the matching `ParamError`.
//!
//! Case counts are kept small (debug build, a few seconds in all). Signal
//! errors use the norm-wise relative error of `common::rel_err`.

mod common;

use proptest::prelude::*;

use common::rel_err;
use sbw::core::filter::sos::SosDesign;
use sbw::core::filter::{BiquadCoeffs, Df1, Df2t, Section, Svf};
use sbw::core::params::{ParamError, Params, ReferenceParams};
use sbw::core::plant::DiscretePlant;
use sbw::core::reference::Reference;

// ---------------------------------------------------------------------------
// Strategies and helpers
// ---------------------------------------------------------------------------

/// SplitMix64: a deterministic input signal from one drawn seed (cheaper to
/// generate and shrink than a drawn vector of thousands of samples).
struct Rng(u64);

impl Rng {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[-1, 1)`.
    fn sym(&mut self) -> f64 {
        2.0 * self.next_f64() - 1.0
    }
}

/// `n` samples bounded by `amp`: random steps (held 1–200 samples) plus
/// white noise, so both the slow reference modes and the fast filter are
/// excited.
fn signal(seed: u64, n: usize, amp: f64) -> Vec<f64> {
    let mut rng = Rng(seed);
    let mut level = 0.0;
    let mut hold = 0usize;
    (0..n)
        .map(|_| {
            if hold == 0 {
                level = 0.7 * rng.sym();
                hold = 1 + (rng.next_f64() * 200.0) as usize;
            }
            hold -= 1;
            amp * (level + 0.3 * rng.sym())
        })
        .collect()
}

/// A strictly stable biquad: a complex pole pair of radius ≤ 0.995 or two
/// real poles in (−0.995, 0.995), with a random numerator.
fn stable_section() -> impl Strategy<Value = BiquadCoeffs> {
    let poles = prop_oneof![
        (0.0f64..0.995, 0.0f64..std::f64::consts::PI)
            .prop_map(|(r, phi)| [-2.0 * r * phi.cos(), r * r]),
        (-0.995f64..0.995, -0.995f64..0.995).prop_map(|(p1, p2)| [-(p1 + p2), p1 * p2]),
    ];
    (prop::array::uniform3(-2.0f64..2.0), poles).prop_map(|(b, a)| BiquadCoeffs { b, a })
}

/// Reference parameters inside the SPEC §3 / §7 ranges: yaw 1–2 Hz, pinion
/// 2–3 Hz, damping ratios 0.3–0.8, J_ref ≥ 5 J_mot, c_ref 5–30 Nm/rad, the
/// filter F around its default.
fn reference_params() -> impl Strategy<Value = ReferenceParams> {
    (
        (0.03f64..0.15, 5.0f64..30.0),
        (1.0f64..2.0, 0.3f64..0.8),
        (2.0f64..3.0, 0.3f64..0.8),
        0.3f64..0.8,
        (100.0f64..400.0, 0.7f64..1.3),
    )
        .prop_map(|((j, c), (fy, zy), (fp, zp), zz, (wf, df))| {
            ReferenceParams::from_modes(j, c, fy, zy, fp, zp, zz, wf, df)
        })
}

/// Plant and arm parameters uniformly inside the SPEC §7 ranges.
fn plant_params() -> impl Strategy<Value = Params> {
    (
        (0.02f64..0.06, 0.005f64..0.5, 50.0f64..2000.0),
        (0.01f64..1.0, 0.002f64..0.03, 0.01f64..0.5),
        (0.0f64..0.15, 0.0f64..100.0, 0.5f64..5.0),
    )
        .prop_map(
            |((j_s, b_s, c_tb), (k_tb, j_mot, b_mot), (j_arm, c_arm, k_arm))| {
                let mut p = Params::start();
                p.plant.j_s = j_s;
                p.plant.b_s = b_s;
                p.plant.c_tb = c_tb;
                p.plant.k_tb = k_tb;
                p.plant.j_mot = j_mot;
                p.plant.b_mot = b_mot;
                p.arm.j_arm = j_arm;
                p.arm.c_arm = c_arm;
                p.arm.k_arm = k_arm;
                p
            },
        )
}

fn run<T: Copy>(x: &[f64], conv: impl Fn(f64) -> T, mut step: impl FnMut(T) -> f64) -> Vec<f64> {
    x.iter().map(|&v| step(conv(v))).collect()
}

fn run_f64<S: Section<f64>>(mut s: S, x: &[f64]) -> Vec<f64> {
    run(x, |v| v, |v| s.process(v))
}

fn run_f32<S: Section<f32>>(mut s: S, x: &[f64]) -> Vec<f64> {
    run(x, |v| v as f32, |v| f64::from(s.process(v)))
}

/// Error of `got` against `want` relative to the larger of the output and
/// input scales: a high-pass section's output may be far smaller than the
/// signals inside the recursion, whose round-off is what the two
/// realisations differ by.
fn err_vs_io(got: &[f64], want: &[f64], x: &[f64]) -> f64 {
    let inf = |v: &[f64]| v.iter().fold(0.0f64, |m, e| m.max(e.abs()));
    let scale = inf(want).max(inf(x));
    let diff = got
        .iter()
        .zip(want)
        .fold(0.0f64, |m, (g, w)| m.max((g - w).abs()));
    if got.iter().all(|g| g.is_finite()) {
        diff / scale
    } else {
        f64::INFINITY
    }
}

fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|e| e.is_finite())
}

// ---------------------------------------------------------------------------
// Realisations
// ---------------------------------------------------------------------------

/// Df1 / Df2t / f64 Svf on the same stable section: the same transfer
/// function, so they differ only by round-off amplified by the section's
/// noise gain (≈ 1/(1 − r)² ≤ 4e4 for pole radius r ≤ 0.995). Measured
/// worst over 3000 cases: 4.4e-14.
const TOL_REALISATIONS: f64 = 1e-11;

/// f32 Svf cascades of the reference against the f64 design (Df2t f64),
/// input of amplitude 0.1 rounded to f32: measured worst over 300 random
/// references 6.6e-6 (`G_ref`; `G_ref⁻¹F` 5e-7); budget with margin.
const TOL_REFERENCE_F32: f64 = 5e-5;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn df1_and_df2t_agree_in_f64(c in stable_section(), seed in any::<u64>(), n in 50usize..600) {
        let x = signal(seed, n, 1.0);
        let a = run_f64(Df2t::<f64>::new(&c), &x);
        let b = run_f64(Df1::<f64>::new(&c), &x);
        let e = err_vs_io(&b, &a, &x);
        prop_assert!(e <= TOL_REALISATIONS, "df1 vs df2t {e:e} for {c:?}");
    }

    #[test]
    fn svf_agrees_with_df2t_in_f64(c in stable_section(), seed in any::<u64>(), n in 50usize..600) {
        let x = signal(seed, n, 1.0);
        let a = run_f64(Df2t::<f64>::new(&c), &x);
        let s = Svf::<f64>::new(&c);
        prop_assert!(s.is_ok(), "stable section rejected: {c:?}");
        let e = err_vs_io(&run_f64(s.unwrap(), &x), &a, &x);
        prop_assert!(e <= TOL_REALISATIONS, "svf vs df2t {e:e} for {c:?}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// 3 s at 1 kHz: long enough for the 1–2 Hz yaw mode to ring.
    #[test]
    fn f32_svf_tracks_f64_on_reference_cascades(r in reference_params(), seed in any::<u64>()) {
        prop_assert!(r.validate().is_ok(), "{r:?}");
        let reference = Reference::new(&r).unwrap();
        let ts = 1e-3;
        let x = signal(seed, 3000, 0.1);
        let designs: [(&str, SosDesign<2>); 2] = [
            ("g_ref", reference.g_ref_sos(ts).unwrap()),
            ("g_ref_inv_f", reference.g_ref_inv_f_sos(ts).unwrap()),
        ];
        for (what, d) in designs {
            let mut exact = d.df2t::<f64>();
            let want = run(&x, |v| v, |v| exact.process(v));
            let mut svf = d.svf::<f32>().unwrap();
            let got = run(&x, |v| v as f32, |v| f64::from(svf.process(v)));
            let e = rel_err(&got, &want);
            prop_assert!(e <= TOL_REFERENCE_F32, "{what}: f32 svf error {e:e} for {r:?}");
        }
    }
}

// ---------------------------------------------------------------------------
// Finite steps for finite bounded input
// ---------------------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// Every configuration, ZOH at 1 ms and 0.1 ms, stepped in f64 and f32
    /// with inputs bounded by 10 (Nm, rad, rad/s) for 1000 steps.
    #[test]
    fn plant_steps_stay_finite(p in plant_params(), seed in any::<u64>(), dt_exp in 3i32..=4) {
        prop_assert!(p.validate().is_ok());
        let dt = 10f64.powi(-dt_exp);
        let n = 1000;
        let u = signal(seed, 3 * n, 10.0);
        let mut ho64 = DiscretePlant::<f64, 2, 5>::hands_off_zoh(&p, dt).unwrap();
        let mut ri32 = DiscretePlant::<f32, 2, 5>::rigid_zoh(&p, dt).unwrap();
        let mut im64 = DiscretePlant::<f64, 3, 6>::impedance_zoh(&p, dt).unwrap();
        let mut im32 = DiscretePlant::<f32, 3, 6>::impedance_zoh(&p, dt).unwrap();
        for k in 0..n {
            let (a, b, c) = (u[3 * k], u[3 * k + 1], u[3 * k + 2]);
            let y1 = ho64.step(&[a, b]);
            let y2 = ri32.step(&[a as f32, b as f32]).map(f64::from);
            let y3 = im64.step(&[0.1 * a, b, c]);
            let y4 = im32.step(&[0.1 * a as f32, b as f32, c as f32]).map(f64::from);
            prop_assert!(
                all_finite(&y1) && all_finite(&y2) && all_finite(&y3) && all_finite(&y4),
                "non-finite output at step {k}"
            );
        }
        prop_assert!(ho64.x.iter().chain(im64.x.iter()).all(|v| v.is_finite()));
    }

    /// F, F s, F s² for any filter below 0.8× Nyquist, and both reference
    /// cascades, in every realisation and both precisions, with inputs up to
    /// 1e3.
    #[test]
    fn filter_steps_stay_finite(
        wf_frac in 0.005f64..0.8,
        d_f in 0.1f64..3.0,
        r in reference_params(),
        seed in any::<u64>(),
        amp in 1e-3f64..1e3,
    ) {
        let ts = 1e-3;
        let wf = wf_frac * std::f64::consts::PI / ts;
        let x = signal(seed, 1000, amp);
        let sections = [
            BiquadCoeffs::lowpass(wf, d_f, ts).unwrap(),
            BiquadCoeffs::lowpass_derivative(wf, d_f, ts).unwrap(),
            BiquadCoeffs::lowpass_second_derivative(wf, d_f, ts).unwrap(),
        ];
        for c in &sections {
            prop_assert!(c.is_stable(), "{c:?}");
            let svf64 = Svf::<f64>::new(c).unwrap();
            let svf32 = Svf::<f32>::new(c).unwrap();
            prop_assert!(all_finite(&run_f64(Df2t::<f64>::new(c), &x)));
            prop_assert!(all_finite(&run_f64(Df1::<f64>::new(c), &x)));
            prop_assert!(all_finite(&run_f64(svf64, &x)));
            prop_assert!(all_finite(&run_f32(Df2t::<f32>::new(c), &x)));
            prop_assert!(all_finite(&run_f32(Df1::<f32>::new(c), &x)));
            prop_assert!(all_finite(&run_f32(svf32, &x)));
        }
        let reference = Reference::new(&r).unwrap();
        let (g32, gi32) = reference.realise::<f32>(ts).unwrap();
        let (g64, gi64) = reference.realise::<f64>(ts).unwrap();
        let (mut g32, mut gi32, mut g64, mut gi64) = (g32, gi32, g64, gi64);
        for &v in &x {
            let y = [
                f64::from(g32.process(v as f32)),
                f64::from(gi32.process(v as f32)),
                g64.process(v),
                gi64.process(v),
            ];
            prop_assert!(all_finite(&y));
        }
    }
}

// ---------------------------------------------------------------------------
// Params::validate
// ---------------------------------------------------------------------------

type Setter = fn(&mut Params, f64);

/// Fields that must be > 0, by their error key.
const POSITIVE: &[(&str, Setter)] = &[
    ("j_s", |p, v| p.plant.j_s = v),
    ("c_tb", |p, v| p.plant.c_tb = v),
    ("j_mot", |p, v| p.plant.j_mot = v),
    ("reference.num", |p, v| p.reference.num[0] = v),
    ("reference.den", |p, v| p.reference.den[0] = v),
    ("reference.omega_f", |p, v| p.reference.omega_f = v),
    ("reference.d_f", |p, v| p.reference.d_f = v),
    ("ts", |p, v| p.ts = v),
];

/// Fields that must be ≥ 0.
const NON_NEGATIVE: &[(&str, Setter)] = &[
    ("b_s", |p, v| p.plant.b_s = v),
    ("k_tb", |p, v| p.plant.k_tb = v),
    ("b_mot", |p, v| p.plant.b_mot = v),
    ("j_arm", |p, v| p.arm.j_arm = v),
    ("c_arm", |p, v| p.arm.c_arm = v),
    ("k_arm", |p, v| p.arm.k_arm = v),
    ("gains.torque.kp", |p, v| p.gains.torque.kp = v),
    ("gains.torque.ki", |p, v| p.gains.torque.ki = v),
    ("gains.position.kp", |p, v| p.gains.position.kp = v),
    ("gains.position.kd", |p, v| p.gains.position.kd = v),
    ("gains.position.ki", |p, v| p.gains.position.ki = v),
    ("gains.position.kd2", |p, v| p.gains.position.kd2 = v),
];

/// Every other reference coefficient (only finiteness is a per-field rule;
/// the sign conditions come from the Hurwitz tests).
const COEFFS: &[(&str, Setter)] = &[
    ("reference.num", |p, v| p.reference.num[1] = v),
    ("reference.num", |p, v| p.reference.num[2] = v),
    ("reference.den", |p, v| p.reference.den[1] = v),
    ("reference.den", |p, v| p.reference.den[2] = v),
    ("reference.den", |p, v| p.reference.den[3] = v),
    ("reference.den", |p, v| p.reference.den[4] = v),
];

fn all_fields() -> Vec<(&'static str, Setter)> {
    POSITIVE
        .iter()
        .chain(NON_NEGATIVE)
        .chain(COEFFS)
        .copied()
        .collect()
}

fn with(set: Setter, v: f64) -> Params {
    let mut p = Params::start();
    set(&mut p, v);
    p
}

fn non_finite() -> impl Strategy<Value = f64> {
    prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)]
}

/// Zero (both signs), subnormal and normal negatives.
fn not_positive() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(0.0),
        Just(-0.0),
        Just(-f64::MIN_POSITIVE),
        Just(-5e-324),
        -1e6f64..0.0,
        Just(-f64::MAX),
    ]
}

fn negative() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(-5e-324),
        Just(-f64::MIN_POSITIVE),
        -1e6f64..0.0,
        Just(-f64::MAX),
    ]
}

/// `a4 (s² + p1 s + p0)(s² + q1 s + q0)` with the first factor unstable
/// (roots in the open right half-plane, or a positive real root) and the
/// second stable.
fn unstable_quartic() -> impl Strategy<Value = [f64; 5]> {
    let bad = prop_oneof![
        (-100.0f64..-1e-3, 1e-2f64..1e4),
        (-100.0f64..100.0, -1e4f64..-1e-3),
    ];
    (0.1f64..10.0, bad, 0.1f64..100.0, 0.1f64..1e4).prop_map(|(a4, (p1, p0), q1, q0)| {
        [
            a4,
            a4 * (p1 + q1),
            a4 * (p0 + q0 + p1 * q1),
            a4 * (p1 * q0 + q1 * p0),
            a4 * p0 * q0,
        ]
    })
}

/// `b2 (s² + z1 s + z0)` with a zero in the closed right half-plane
/// (`z1 ≤ 0` or `z0 ≤ 0`, boundaries included: imaginary-axis zeros and a
/// zero at the origin make `G_ref⁻¹F` marginally stable, also rejected).
fn non_minimum_phase_quadratic() -> impl Strategy<Value = [f64; 3]> {
    let bad = prop_oneof![
        (-100.0f64..=0.0, 1e-2f64..1e4),
        (-100.0f64..100.0, -1e4f64..=0.0),
    ];
    (0.1f64..100.0, bad).prop_map(|(b2, (z1, z0))| [b2, b2 * z1, b2 * z0])
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn validate_rejects_non_finite_in_every_field(i in 0..all_fields().len(), v in non_finite()) {
        let (field, set) = all_fields()[i];
        prop_assert_eq!(with(set, v).validate(), Err(ParamError::NonFinite { field }));
    }

    #[test]
    fn validate_rejects_non_positive(i in 0..POSITIVE.len(), v in not_positive()) {
        let (field, set) = POSITIVE[i];
        prop_assert_eq!(with(set, v).validate(), Err(ParamError::NotPositive { field }));
    }

    #[test]
    fn validate_rejects_negative(i in 0..NON_NEGATIVE.len(), v in negative()) {
        let (field, set) = NON_NEGATIVE[i];
        prop_assert_eq!(with(set, v).validate(), Err(ParamError::Negative { field }));
    }

    /// Zero (either sign) and any finite positive value are valid for a
    /// damping or a gain.
    #[test]
    fn validate_accepts_zero_and_positive_non_negative_fields(
        i in 0..NON_NEGATIVE.len(),
        v in prop_oneof![Just(0.0), Just(-0.0), 0.0f64..1e6],
    ) {
        let (_, set) = NON_NEGATIVE[i];
        prop_assert_eq!(with(set, v).validate(), Ok(()));
    }

    #[test]
    fn validate_rejects_a_non_hurwitz_denominator(den in unstable_quartic()) {
        let mut p = Params::start();
        p.reference.den = den;
        prop_assert_eq!(p.validate(), Err(ParamError::NotHurwitz { field: "reference.den" }));
    }

    #[test]
    fn validate_rejects_a_non_minimum_phase_numerator(num in non_minimum_phase_quadratic()) {
        let mut p = Params::start();
        p.reference.num = num;
        prop_assert_eq!(
            p.validate(),
            Err(ParamError::NotMinimumPhase { field: "reference.num" })
        );
    }

    /// `ω_f T_s ≥ π` has no pre-warped bilinear transform; just below is fine.
    #[test]
    fn validate_checks_the_filter_against_nyquist(ts in 1e-4f64..1e-2, k in 1.0001f64..100.0) {
        let nyquist = std::f64::consts::PI / ts;
        let mut p = Params::start();
        p.ts = ts;
        p.reference.omega_f = k * nyquist;
        prop_assert_eq!(
            p.validate(),
            Err(ParamError::AboveNyquist { field: "reference.omega_f" })
        );
        p.reference.omega_f = nyquist / k;
        prop_assert_eq!(p.validate(), Ok(()));
    }

    /// Random references inside the SPEC ranges are valid.
    #[test]
    fn validate_accepts_references_in_range(r in reference_params()) {
        let mut p = Params::start();
        p.reference = r;
        prop_assert_eq!(p.validate(), Ok(()));
    }
}

/// The marginal case with exact coefficients: `(s² + 4)(s² + 2s + 5)` has
/// roots ±2j on the imaginary axis, so `G_ref` would not be asymptotically
/// stable.
#[test]
fn validate_rejects_imaginary_axis_poles() {
    let mut p = Params::start();
    p.reference.den = [1.0, 2.0, 9.0, 8.0, 20.0];
    assert_eq!(
        p.validate(),
        Err(ParamError::NotHurwitz {
            field: "reference.den"
        })
    );
}
