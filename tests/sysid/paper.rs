//! The paper's three tests (a), (b), (c) on simulated data, each over
//! [`N_CASES`] random true `(J_mot, b_mot)`.

use super::*;

/// Number of random true `(J_mot, b_mot)`.
const N_CASES: u64 = 10;
/// Noise-free recovery: within 2 %.
pub(super) const TOL_IDEAL: f64 = 0.02;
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
