//! The linear analysis (`sbw::analysis`) against python-control and
//! scipy: golden data written by `tests/data/gen_analysis.py`
//! (`tests/data/golden_analysis/loops.json`; the generator builds every loop
//! independently from the SPEC's equations).
//!
//! Tolerances (SPEC §5):
//! * phase margin within 0.5°, its crossover frequency within 1 %;
//! * gain margin within 1 % (0.086 dB) and its frequency within 1 %;
//! * bandwidth within 1 %;
//! * the loop's frequency response within 1e-9 relative;
//! * stability (closed-loop eigenvalues) equal to python-control's, and the
//!   Nyquist count of the margins equal to the eigenvalue count.
//!
//! Two documented differences in *definition* are handled explicitly:
//! python-control leaves the Nyquist point `ω = π/T` of a discrete loop out
//! of its phase crossovers (sbw counts it: `L` is real there), so the
//! python-control gain margin is compared with sbw's closest-to-0-dB margin
//! *below* π/T, and sbw's over all crossovers with the generator's dense-grid
//! check (`gm_dense_db`); python-control's `bandwidth` is called with
//! `dbdrop = 20 log₁₀(1/√2)` (SPEC: `|T(0)|/√2`).

use std::path::PathBuf;

use proptest::prelude::*;
use serde::Deserialize;

use sbw::analysis::bandwidth::bandwidth_of;
use sbw::analysis::loops::{self, Loop, LoopSpec};
use sbw::analysis::margins::{self, Margins};
use sbw::analysis::{AnalysisError, Arm, Domain};
use sbw::core::nalgebra::Complex;
use sbw::core::params::{
    ArmParams, Gains, Params, PlantParams, PositionGains, ReferenceParams, TorqueGains,
};

#[derive(Deserialize)]
struct Golden {
    cases: Vec<Case>,
}

#[derive(Deserialize)]
struct JPlant {
    j_s: f64,
    b_s: f64,
    c_tb: f64,
    k_tb: f64,
    j_mot: f64,
    b_mot: f64,
}

#[derive(Deserialize)]
struct JArm {
    j_arm: f64,
    c_arm: f64,
    k_arm: f64,
}

#[derive(Deserialize)]
struct JRef {
    num: [f64; 3],
    den: [f64; 5],
    omega_f: f64,
    d_f: f64,
}

#[derive(Deserialize)]
struct JTorque {
    kp: f64,
    ki: f64,
}

#[derive(Deserialize)]
struct JPosition {
    kp: f64,
    kd: f64,
    ki: f64,
    kd2: f64,
}

#[derive(Deserialize)]
struct JGains {
    torque: JTorque,
    position: JPosition,
}

#[derive(Deserialize)]
struct JParams {
    plant: JPlant,
    arm: JArm,
    reference: JRef,
    gains: JGains,
    ts: f64,
}

impl JParams {
    fn params(&self) -> Params {
        let (pl, a, r, g) = (&self.plant, &self.arm, &self.reference, &self.gains);
        Params {
            plant: PlantParams {
                j_s: pl.j_s,
                b_s: pl.b_s,
                c_tb: pl.c_tb,
                k_tb: pl.k_tb,
                j_mot: pl.j_mot,
                b_mot: pl.b_mot,
            },
            arm: ArmParams {
                j_arm: a.j_arm,
                c_arm: a.c_arm,
                k_arm: a.k_arm,
            },
            reference: ReferenceParams {
                num: r.num,
                den: r.den,
                omega_f: r.omega_f,
                d_f: r.d_f,
            },
            gains: Gains {
                torque: TorqueGains {
                    kp: g.torque.kp,
                    ki: g.torque.ki,
                    filter: None,
                },
                position: PositionGains {
                    kp: g.position.kp,
                    kd: g.position.kd,
                    ki: g.position.ki,
                    kd2: g.position.kd2,
                },
            },
            ts: self.ts,
        }
    }
}

#[derive(Deserialize)]
struct Response {
    omega: Vec<f64>,
    re: Vec<f64>,
    im: Vec<f64>,
}

#[derive(Deserialize)]
struct Case {
    id: String,
    #[serde(rename = "loop")]
    name: String,
    arm: String,
    domain: String,
    delay_samples: u32,
    params: JParams,
    stable: bool,
    nstates: usize,
    pm_deg: Option<f64>,
    crossover_hz: Option<f64>,
    gm_db: Option<f64>,
    gm_hz: Option<f64>,
    gm_dense_db: Option<f64>,
    bandwidth_hz: Option<f64>,
    response: Response,
}

impl Case {
    fn spec(&self) -> LoopSpec {
        let name: Loop = self.name.parse().expect("loop name");
        let arm = match self.arm.as_str() {
            "none" => Arm::None,
            "rigid" => Arm::Rigid,
            other => panic!("arm {other}"),
        };
        let domain = match self.domain.as_str() {
            "continuous" => Domain::Continuous,
            "discrete" => Domain::Discrete,
            other => panic!("domain {other}"),
        };
        LoopSpec::new(name, arm, domain, self.delay_samples)
    }
}

fn golden() -> Golden {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/golden_analysis/loops.json");
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (run tests/data/gen_analysis.py)", path.display()));
    serde_json::from_str(&text).expect("golden JSON")
}

/// The gain margin closest to 0 dB, optionally leaving out the Nyquist point.
fn closest_gm(m: &Margins, nyquist_hz: Option<f64>) -> Option<(f64, f64)> {
    m.phase_crossings
        .iter()
        .filter(|c| nyquist_hz.is_none_or(|f| (c.hz - f).abs() > 1e-9 * f))
        .map(|c| (c.gm_db, c.hz))
        .min_by(|a, b| a.0.abs().total_cmp(&b.0.abs()))
}

#[derive(Default)]
struct Worst {
    pm_deg: f64,
    crossover: f64,
    gm_lin: f64,
    gm_hz: f64,
    bandwidth: f64,
    response: f64,
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn margins_bandwidth_and_responses_agree_with_python_control() {
    let g = golden();
    assert!(g.cases.len() >= 50, "{} cases", g.cases.len());
    assert!(
        g.cases
            .iter()
            .filter(|c| c.id.starts_with("random"))
            .count()
            >= 20
    );
    let mut worst = Worst::default();
    for c in &g.cases {
        let p = c.params.params();
        let spec = c.spec();
        let l = loops::loop_system(&p, &spec).unwrap_or_else(|e| panic!("{}: {e}", c.id));
        assert_eq!(l.n_states(), c.nstates, "{}: state count", c.id);
        let m = margins::margins(&l).unwrap();
        let id = &c.id;

        // Stability: eigenvalues vs python-control's poles of feedback(L, 1).
        assert_eq!(m.stable, c.stable, "{id}: stability");
        let ny = m
            .nyquist
            .unwrap_or_else(|| panic!("{id}: Nyquist count not formed"));
        assert_eq!(
            ny.predicted_unstable, m.closed_loop_unstable as i32,
            "{id}: Nyquist vs eigenvalues"
        );

        // Phase margin and the crossover that sets it.
        match (m.pm_deg, c.pm_deg) {
            (Some(a), Some(b)) => {
                worst.pm_deg = worst.pm_deg.max((a - b).abs());
                assert!((a - b).abs() < 0.5, "{id}: PM {a} vs {b}");
                let (fa, fb) = (m.crossover_hz.unwrap(), c.crossover_hz.unwrap());
                worst.crossover = worst.crossover.max(rel(fa, fb));
                assert!(rel(fa, fb) < 0.01, "{id}: crossover {fa} vs {fb} Hz");
            }
            (None, None) => {}
            (a, b) => panic!("{id}: PM {a:?} vs {b:?}"),
        }

        // Gain margin closest to 0 dB (python-control's single gm).
        let nyquist = (spec.domain == Domain::Discrete).then(|| 0.5 / p.ts);
        match (closest_gm(&m, nyquist), c.gm_db) {
            (Some((a, fa)), Some(b)) => {
                let lin = (10f64.powf((a - b) / 20.0) - 1.0).abs();
                worst.gm_lin = worst.gm_lin.max(lin);
                assert!(lin < 0.01, "{id}: GM {a} vs {b} dB");
                let fb = c.gm_hz.unwrap();
                worst.gm_hz = worst.gm_hz.max(rel(fa, fb));
                assert!(rel(fa, fb) < 0.01, "{id}: GM frequency {fa} vs {fb} Hz");
            }
            (None, None) => {}
            (a, b) => panic!("{id}: GM {a:?} vs {b:?} dB"),
        }
        match (closest_gm(&m, None), c.gm_dense_db) {
            (Some((a, _)), Some(b)) => assert!((a - b).abs() < 0.0864, "{id}: GM (all) {a} vs {b}"),
            (None, None) => {}
            (a, b) => panic!("{id}: GM (all) {a:?} vs {b:?}"),
        }

        // Bandwidth of T = L/(1 + L).
        let bw = bandwidth_of(&l.unity_feedback().unwrap())
            .unwrap()
            .map(|w| w / (2.0 * std::f64::consts::PI));
        match (bw, c.bandwidth_hz) {
            (Some(a), Some(b)) => {
                worst.bandwidth = worst.bandwidth.max(rel(a, b));
                assert!(rel(a, b) < 0.01, "{id}: bandwidth {a} vs {b} Hz");
            }
            (None, None) => {}
            (a, b) => panic!("{id}: bandwidth {a:?} vs {b:?}"),
        }

        // Frequency response from state space.
        for ((w, re), im) in c
            .response
            .omega
            .iter()
            .zip(&c.response.re)
            .zip(&c.response.im)
        {
            let want = Complex::new(*re, *im);
            let got = l.freqresp_siso(*w).unwrap();
            let e = (got - want).norm() / want.norm();
            worst.response = worst.response.max(e);
            assert!(e < 1e-9, "{id}: L({w}) = {got} vs {want} ({e:e})");
        }
    }
    println!(
        "worst against python-control / scipy over {} loops: PM {:.2e} deg, crossover {:.2e}, \
         GM {:.2e} (linear), GM frequency {:.2e}, bandwidth {:.2e}, response {:.2e}",
        g.cases.len(),
        worst.pm_deg,
        worst.crossover,
        worst.gm_lin,
        worst.gm_hz,
        worst.bandwidth,
        worst.response
    );
}

fn arb_params() -> impl Strategy<Value = Params> {
    // SPEC §7 ranges; gains near the defaults.
    (
        (
            0.02..0.06f64,
            0.005..0.5f64,
            50.0..2000.0f64,
            0.01..1.0f64,
            0.002..0.03f64,
            0.01..0.5f64,
        ),
        (0.0..0.15f64, 0.0..100.0f64, 0.5..5.0f64),
        (
            0.5..2.0f64,
            50.0..200.0f64,
            15.0..60.0f64,
            0.5..3.0f64,
            0.0..40.0f64,
        ),
        (1.0..2.0f64, 2.0..3.0f64, 5.0..30.0f64),
    )
        .prop_map(|(pl, arm, g, r)| {
            let mut p = Params::start();
            p.plant = PlantParams {
                j_s: pl.0,
                b_s: pl.1,
                c_tb: pl.2,
                k_tb: pl.3,
                j_mot: pl.4,
                b_mot: pl.5,
            };
            p.arm = ArmParams {
                j_arm: arm.0,
                c_arm: arm.1,
                k_arm: arm.2,
            };
            p.gains.torque = TorqueGains {
                kp: g.0,
                ki: g.1,
                filter: None,
            };
            p.gains.position = PositionGains {
                kp: g.2,
                kd: g.3,
                ki: g.4,
                kd2: 0.0,
            };
            let j_ref = (5.0 * pl.4).max(0.06);
            p.reference =
                ReferenceParams::from_modes(j_ref, r.2, r.0, 0.5, r.1, 0.35, 0.6, 200.0, 1.0);
            p
        })
}

fn arb_spec() -> impl Strategy<Value = LoopSpec> {
    (0..5usize, 0..2usize, 0..3usize).prop_map(|(l, a, s)| {
        let (domain, d) = [
            (Domain::Continuous, 0),
            (Domain::Discrete, 0),
            (Domain::Discrete, 1),
        ][s];
        LoopSpec::new(Loop::ALL[l], Arm::ALL[a], domain, d)
    })
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 64,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// Stable or not, the Nyquist count formed from the margins' phase
    /// crossovers predicts exactly the unstable closed-loop eigenvalues, and
    /// for loops with no unstable open-loop pole and at most one pole at the
    /// origin whose Nyquist plot never crosses the negative real axis left
    /// of −1 (no lower gain margin), the closed loop is stable.
    #[test]
    fn eigenvalue_stability_agrees_with_the_nyquist_criterion(p in arb_params(), spec in arb_spec()) {
        let m = margins::loop_margins(&p, &spec).unwrap();
        let ny = m.detail.nyquist.expect("Nyquist count formed");
        prop_assert_eq!(ny.predicted_unstable, m.detail.closed_loop_unstable as i32, "{:?} {:?}", spec, m);
        prop_assert_eq!(m.stable, ny.predicted_unstable == 0);
        if ny.open_loop_unstable == 0 && ny.poles_at_origin <= 1 && m.gm_lower_db.is_none() {
            prop_assert!(m.stable, "{:?}: simple loop without crossing left of -1 is stable", spec);
        }
        if m.stable {
            prop_assert!(m.delay_margin_s.is_some_and(|d| d >= 0.0) || m.crossings.is_empty());
        }
    }
}

#[test]
fn bad_parameters_are_reported_not_panicked() {
    let mut p = Params::start();
    p.plant.c_tb = -1.0;
    let spec = LoopSpec::new(Loop::OM, Arm::Rigid, Domain::Discrete, 1);
    let e = margins::loop_margins(&p, &spec).unwrap_err();
    assert_eq!(e.to_string(), "parameter `c_tb` must be > 0");
    let mut p = Params::start();
    p.reference.omega_f = 1e4; // above π/T_s
    assert!(matches!(
        margins::loop_margins(&p, &spec),
        Err(AnalysisError::Param(_))
    ));
}

/// Not a check: the start preset's figures, for the report
/// (`cargo test --test analysis start_preset -- --nocapture`).
#[test]
fn start_preset_figures() {
    use sbw::analysis::{bandwidth, bounds, closedloop, limits};
    use sbw::core::control::Kind;
    let p = Params::start();
    println!(
        "{:<11} {:<5} {:<10} {:>2} {:>6} {:>8} {:>9} {:>9} {:>9} {:>8}  crossings [Hz: PM]",
        "loop", "arm", "domain", "d", "stable", "PM", "f_c [Hz]", "GM+ [dB]", "GM- [dB]", "DM [ms]"
    );
    let f = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.2}"));
    for m in margins::all_loop_margins(&p).unwrap() {
        let xs: Vec<String> = m
            .crossings
            .iter()
            .map(|c| format!("{:.1}: {:.1}", c.hz, c.pm_deg))
            .collect();
        println!(
            "{:<11} {:<5} {:<10} {:>2} {:>6} {:>8} {:>9} {:>9} {:>9} {:>8}  {}",
            m.name,
            m.arm.name(),
            m.domain.name(),
            m.delay_samples,
            m.stable,
            f(m.pm_deg),
            f(m.crossover_hz),
            f(m.gm_upper_db),
            f(m.gm_lower_db),
            f(m.delay_margin_s.map(|d| d * 1e3)),
            xs.join(", ")
        );
    }
    for b in bandwidth::controller_bandwidths(&p).unwrap() {
        println!(
            "bandwidth {:<8} arm {:<5}: {} Hz",
            b.controller.name(),
            b.arm.name(),
            f(b.hz)
        );
    }
    for (dom, d) in [(Domain::Discrete, 0), (Domain::Discrete, 1)] {
        for c in [
            bandwidth::Controller::Torque,
            bandwidth::Controller::Position,
        ] {
            for arm in Arm::ALL {
                let b = bandwidth::controller_bandwidth(&p, c, arm, dom, d).unwrap();
                println!(
                    "bandwidth {:<8} arm {:<5} {dom} d{d}: {} Hz",
                    c.name(),
                    arm.name(),
                    f(b.hz)
                );
            }
        }
    }
    for kind in Kind::ALL {
        for arm in Arm::ALL {
            let m = closedloop::contact_margins(&p, kind, arm).unwrap();
            let a = closedloop::admittance(&p, kind, arm).unwrap();
            println!("{:<14} arm {:<5}: stable {} PM {} at {} Hz; admittance passive {} (min Re {:.2e} at {:.1} Hz)",
                m.name, arm.name(), m.stable, f(m.pm_deg), f(m.crossover_hz), a.passive, a.min_re, a.at_hz);
        }
    }
    for b in bounds::all_bounds(&p).unwrap() {
        println!("({}) {:<9} arm {:<5}: value {:.4} analytic {:?} holds {} exact {:?} numerical {:?} discrete {:?} gap {:?} stable {}",
            b.equation, b.parameter, b.arm.name(), b.value, b.analytic, b.holds, b.exact, b.numerical,
            b.numerical_discrete, b.relative_gap, b.stable);
    }
    for arm in Arm::ALL {
        for l in limits::all_limits(&p, arm).unwrap() {
            println!(
                "({}) arm {:<5} {}: analytic {:?} model {:?}",
                l.equation,
                arm.name(),
                l.quantity,
                l.analytic,
                l.model
            );
        }
    }
}
