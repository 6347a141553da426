//! Gain design (`sbw::analysis::tune`), checked with the independent
//! analysis code: every number below is recomputed from the tuned
//! parameters with `margins::loop_margins`, `bandwidth::loop_bandwidth_hz`
//! and closed-loop eigenvalues, not read from the tuner's report.
//!
//! * the worst case over the `J_arm` grid has the requested PM within 0.5°
//!   and bandwidth within 1 %, every loop is stable (eigenvalues), the
//!   contact loop `L_d` is stable with PM > 0 over `J_arm × c_arm`, and the
//!   enforced bounds (21) / (36), (38) hold at every `J_arm`;
//! * on both presets, continuous and discrete, and on random plants inside
//!   the SPEC §7 ranges;
//! * an infeasible request gives `Infeasible` with a closest design that is
//!   stable and whose reported margins are the analysis code's.

use sbw::analysis::bandwidth::{loop_bandwidth_hz, Controller};
use sbw::analysis::bounds;
use sbw::analysis::closedloop::{contact_margins, haptic_loop};
use sbw::analysis::loops::{closed_loop, Loop, LoopSpec};
use sbw::analysis::margins::loop_margins;
use sbw::analysis::tune::{self, Kd2Rule, Outcome, PositionStructure, Request, TuneError};
use sbw::analysis::{Arm, Domain};
use sbw::core::control::Kind;
use sbw::core::params::{Params, ReferenceParams, PRESETS};

fn inner(c: Controller) -> Loop {
    c.inner_loop()
}

fn outer(c: Controller) -> Loop {
    match c {
        Controller::Torque => Loop::OM,
        Controller::Position => Loop::OTheta,
    }
}

fn kind(c: Controller) -> Kind {
    match c {
        Controller::Torque => Kind::Torque,
        Controller::Position => Kind::Position,
    }
}

/// Recompute everything the request promises for `q` and assert it.
/// Returns the worst `(PM, bandwidth)`.
fn check_design(q: &Params, req: &Request, what: &str) -> (f64, f64) {
    let c = req.controller;
    let (dom, d) = (req.domain, req.delay_samples);
    let mut worst_pm = f64::INFINITY;
    let mut worst_bw = f64::INFINITY;
    for j in req.j_arm_grid(q) {
        let mut r = *q;
        r.arm.j_arm = j;
        let spec = LoopSpec::new(inner(c), Arm::Rigid, dom, d);
        let m = loop_margins(&r, &spec).unwrap();
        worst_pm = worst_pm.min(m.pm_deg.expect("a crossover"));
        worst_bw = worst_bw.min(loop_bandwidth_hz(&r, &spec).unwrap().expect("a bandwidth"));
        // Stability from eigenvalues, inner and outer loops and the full
        // haptic loop.
        assert!(
            closed_loop(&r, &spec).unwrap().is_stable().unwrap(),
            "{what}: inner J {j}"
        );
        let ospec = LoopSpec::new(outer(c), Arm::Rigid, dom, d);
        assert!(
            closed_loop(&r, &ospec).unwrap().is_stable().unwrap(),
            "{what}: outer J {j}"
        );
        assert!(
            haptic_loop(&r, kind(c), Arm::Rigid, dom, d).unwrap().stable,
            "{what}: haptic J {j}"
        );
        // Contact stability over the c_arm grid.
        for &ca in &req.c_arm {
            let mut s = r;
            s.arm.c_arm = ca;
            let l = contact_margins(&s, kind(c), Arm::Rigid).unwrap();
            // No crossover: an infinite PM.
            assert!(
                l.stable && l.pm_deg.is_none_or(|x| x > 0.0),
                "{what}: L_d J {j} c {ca}"
            );
        }
        // The enforced analytic bounds.
        match c {
            Controller::Torque => {
                assert!(
                    r.gains.torque.ki < bounds::ki_m_upper(&r, Arm::Rigid),
                    "{what}: (21)"
                );
            }
            Controller::Position => {
                let g = r.gains.position;
                assert!(
                    g.ki < bounds::ki_theta_upper(&r, Arm::Rigid),
                    "{what}: (36)"
                );
                if let Some((b, cc)) = bounds::kd_theta_quadratic(&r, Arm::Rigid) {
                    assert!(g.kd * g.kd + b * g.kd + cc > 0.0, "{what}: (38)");
                }
            }
        }
    }
    assert!(
        (worst_pm - req.pm_deg).abs() <= 0.5,
        "{what}: worst PM {worst_pm} vs {}",
        req.pm_deg
    );
    assert!(
        (worst_bw / req.bandwidth_hz - 1.0).abs() <= 0.01,
        "{what}: worst bandwidth {worst_bw} vs {}",
        req.bandwidth_hz
    );
    (worst_pm, worst_bw)
}

fn tuned(p: &Params, req: &Request, what: &str) -> Params {
    match tune::tune(p, req).unwrap() {
        Outcome::Tuned(d) => {
            // The report is the analysis code's.
            let (pm, _) = d.report.worst_pm().unwrap();
            let (got, _) = check_design(&d.params, req, what);
            assert!((pm - got).abs() < 1e-9, "{what}: report {pm} vs {got}");
            // Only the tuned controller's gains change.
            let mut back = d.params;
            match req.controller {
                Controller::Torque => back.gains.torque = p.gains.torque,
                Controller::Position => back.gains.position = p.gains.position,
            }
            assert_eq!(&back, p, "{what}");
            d.params
        }
        Outcome::Infeasible { reason, .. } => panic!("{what}: infeasible: {reason}"),
    }
}

/// `sbw tune --domain discrete --delay 1` on the rig preset designs the PI
/// around its feedback filter H (beyond the paper) and meets the request.
#[test]
fn rig_torque_tunes_at_one_sample_of_delay_with_its_filter() {
    let p = Params::rig();
    assert!(p.gains.torque.filter.is_some());
    let req = Request::torque(40.0, 15.0).discrete(1);
    let q = tuned(&p, &req, "rig torque 40/15 d1");
    assert_eq!(q.gains.torque.filter, p.gains.torque.filter, "H is kept");
}

#[test]
fn presets_continuous_and_discrete() {
    // The rig preset has its own request below: its torque loop carries
    // the feedback low-pass H, which moves what is reachable.
    for name in PRESETS.iter().filter(|n| **n != "rig") {
        let p = Params::preset(name).unwrap();
        for req in [
            Request::paper(Controller::Torque),
            Request::paper(Controller::Position),
            Request::torque(40.0, 10.0),
            Request::position(55.0, 3.0),
            Request::paper(Controller::Torque).discrete(0),
            Request::position(42.0, 3.0).discrete(0),
            // One sample of delay: without K_d2 (its high-frequency gain
            // K_d2 ω_f² costs the phase the delay takes).
            Request {
                position: PositionStructure {
                    kd2: Kd2Rule::Fixed(0.0),
                    ..PositionStructure::default()
                },
                ..Request::position(42.0, 2.0).discrete(1)
            },
        ] {
            let what = format!(
                "{name} {} {}/{} {} d{}",
                req.controller.name(),
                req.pm_deg,
                req.bandwidth_hz,
                req.domain,
                req.delay_samples
            );
            tuned(&p, &req, &what);
        }
    }
}

#[test]
fn paper_position_design_has_its_worst_case_at_the_largest_arm() {
    // R4/R6: the arm inertia is what limits position control, so the
    // worst case of both PM and bandwidth is J_arm,max and the hands-off
    // loop is faster and better damped.
    let p = Params::chugh2018();
    let req = Request::paper(Controller::Position);
    let Outcome::Tuned(d) = tune::tune(&p, &req).unwrap() else {
        panic!()
    };
    let (_, j_pm) = d.report.worst_pm().unwrap();
    let (_, j_bw) = d.report.worst_bandwidth().unwrap();
    assert_eq!(j_pm, p.arm.j_arm);
    assert_eq!(j_bw, p.arm.j_arm);
    let none = &d.report.cases[0];
    assert_eq!(none.j_arm, 0.0);
    assert!(none.inner.pm_deg.unwrap() > 50.0 && none.bandwidth_hz.unwrap() > 7.0);
}

/// xorshift64*: a deterministic generator for the random plants.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
    fn log(&mut self, lo: f64, hi: f64) -> f64 {
        lo * (hi / lo).powf(self.next())
    }
}

/// A plant, arm and reference inside the SPEC §7 physical ranges.
fn random_params(rng: &mut Rng) -> Params {
    let mut p = Params::start();
    p.plant.j_s = rng.uniform(0.02, 0.06);
    p.plant.b_s = rng.log(0.005, 0.5);
    p.plant.c_tb = rng.log(50.0, 2000.0);
    p.plant.k_tb = rng.log(0.01, 1.0);
    p.plant.j_mot = rng.log(0.002, 0.03);
    p.plant.b_mot = rng.log(0.01, 0.5);
    p.arm.j_arm = rng.uniform(0.01, 0.15);
    p.arm.c_arm = rng.uniform(0.0, 100.0);
    p.arm.k_arm = rng.uniform(0.5, 5.0);
    p.reference = ReferenceParams::from_modes(
        rng.uniform(5.0, 20.0) * p.plant.j_mot,
        rng.log(5.0, 30.0),
        rng.uniform(1.0, 2.0),
        0.5,
        rng.uniform(2.0, 3.0),
        0.35,
        0.6,
        200.0,
        1.0,
    );
    p.validate().unwrap();
    p
}

#[test]
fn random_plants_inside_the_spec_ranges() {
    // A fixed request is not feasible on every plant (a heavily damped bar
    // keeps the PM above 35° up to high gains), so: the fixed request, and
    // where the tuner answers Infeasible, a request just inside the closest
    // design it reports — which must then be met. Either way the design is
    // checked independently. (Torque control is infeasible outright on some
    // draws: with a light wheel damping b_s and a stiff reference c_ref the
    // outer loop L_o_M needs the inner bandwidth (23) asks for.)
    let mut rng = Rng(0x5b1d_2018_c0ff_ee11);
    let (mut ok_t, mut ok_p) = (0, 0);
    for i in 0..16 {
        let p = random_params(&mut rng);
        for (req, ok) in [
            (Request::torque(35.0, 8.0), &mut ok_t),
            (Request::position(45.0, 2.5), &mut ok_p),
        ] {
            let what = format!("plant {i} {}: {:?}", req.controller.name(), p.plant);
            let req = match tune::tune(&p, &req).unwrap() {
                Outcome::Tuned(d) => {
                    check_design(&d.params, &req, &what);
                    *ok += 1;
                    continue;
                }
                Outcome::Infeasible { closest, reason } => {
                    eprintln!("{what}: {reason}");
                    let Some(d) = closest else { continue };
                    assert!(d.report.all_stable(), "{what}");
                    let (pm, _) = d.report.worst_pm().unwrap();
                    let (bw, _) = d.report.worst_bandwidth().unwrap();
                    let f = if reason.contains("highest") {
                        0.98
                    } else if reason.contains("lowest") {
                        1.02
                    } else {
                        1.0
                    };
                    Request::new(req.controller, pm.clamp(1.0, 89.0), f * bw)
                }
            };
            if let Outcome::Tuned(d) = tune::tune(&p, &req).unwrap() {
                check_design(&d.params, &req, &what);
                *ok += 1;
            }
        }
    }
    assert!(
        ok_t >= 10 && ok_p >= 10,
        "tuned: torque {ok_t}, position {ok_p} of 12"
    );
}

#[test]
fn infeasible_bandwidth_reports_a_stable_closest_design() {
    for p in [Params::start(), Params::chugh2018()] {
        for req in [Request::torque(35.0, 200.0), Request::position(42.0, 200.0)] {
            let Outcome::Infeasible { closest, reason } = tune::tune(&p, &req).unwrap() else {
                panic!("200 Hz must be infeasible");
            };
            assert!(reason.contains("highest bandwidth"), "{reason}");
            let d = closest.expect("a closest design");
            let c = req.controller;
            // The closest design is the highest bandwidth that meets the PM:
            // its PM is the requested one, its bandwidth below 200 Hz.
            let mut worst_pm = f64::INFINITY;
            let mut worst_bw = f64::INFINITY;
            for (cse, j) in d.report.cases.iter().zip(req.j_arm_grid(&p)) {
                let mut r = d.params;
                r.arm.j_arm = j;
                let spec = LoopSpec::new(inner(c), Arm::Rigid, Domain::Continuous, 0);
                let m = loop_margins(&r, &spec).unwrap();
                assert!(m.stable && closed_loop(&r, &spec).unwrap().is_stable().unwrap());
                let ospec = LoopSpec::new(outer(c), Arm::Rigid, Domain::Continuous, 0);
                assert!(closed_loop(&r, &ospec).unwrap().is_stable().unwrap());
                // Reported margins are correct.
                assert_eq!(cse.j_arm, j);
                assert_eq!(cse.inner.pm_deg, m.pm_deg);
                let bw = loop_bandwidth_hz(&r, &spec).unwrap().unwrap();
                assert_eq!(cse.bandwidth_hz, Some(bw));
                worst_pm = worst_pm.min(m.pm_deg.unwrap());
                worst_bw = worst_bw.min(bw);
            }
            assert!((worst_pm - req.pm_deg).abs() < 0.5, "{worst_pm}");
            assert!(worst_bw < 100.0, "{worst_bw}");
            // And asking for exactly that bandwidth is feasible.
            let again = Request::new(c, req.pm_deg, 0.995 * worst_bw);
            tuned(&p, &again, "at the reported limit");
        }
    }
}

#[test]
fn one_sample_delay_torque_is_reported_infeasible_with_a_stable_design() {
    // With one sample of command delay no torque design of chugh2018 keeps
    // L_o_M stable at PM 30° and 5 Hz (the preset's own gains are unstable there,
    // docs/reproduction.md): the answer is the admissible design at the
    // bandwidth with the PM nearest to the request, verified stable.
    let p = Params::chugh2018();
    let req = Request::torque(30.0, 5.0).discrete(1);
    let Outcome::Infeasible { closest, reason } = tune::tune(&p, &req).unwrap() else {
        panic!("expected infeasible");
    };
    assert!(reason.contains("no admissible design has PM"), "{reason}");
    let d = closest.expect("closest");
    assert!(d.report.all_stable());
    for j in req.j_arm_grid(&p) {
        let mut r = d.params;
        r.arm.j_arm = j;
        for l in [Loop::InM, Loop::OM] {
            let spec = LoopSpec::new(l, Arm::Rigid, Domain::Discrete, 1);
            assert!(
                closed_loop(&r, &spec).unwrap().is_stable().unwrap(),
                "{l} {j}"
            );
        }
    }
    let (bw, _) = d.report.worst_bandwidth().unwrap();
    assert!((bw / 5.0 - 1.0).abs() < 0.01, "{bw}");
}

#[test]
fn retune_in_one_line_and_errors() {
    let p = Params::chugh2018();
    let (q, report) = tune::tune_params(&p, &Request::paper(Controller::Torque)).unwrap();
    assert!(report.all_stable() && report.bounds_hold());
    assert_ne!(q.gains.torque, p.gains.torque);
    assert_eq!(q.gains.position, p.gains.position);
    match tune::tune_params(&p, &Request::torque(35.0, 200.0)) {
        Err(TuneError::Infeasible { closest, .. }) => assert!(closest.is_some()),
        other => panic!("{other:?}"),
    }
    let mut bad = p;
    bad.plant.j_mot = -1.0;
    let e = tune::tune(&bad, &Request::paper(Controller::Torque)).unwrap_err();
    assert_eq!(e.to_string(), "parameter `j_mot` must be > 0");
    let e = tune::tune(&p, &Request::torque(120.0, 12.0)).unwrap_err();
    assert_eq!(
        e.to_string(),
        "tuning request: `pm_deg` must lie in (0, 90) degrees"
    );
}

#[test]
fn an_outer_margin_request_moves_the_limit_off_the_stability_boundary() {
    // Without it, the highest-bandwidth design sits where L_o_M loses
    // stability (outer PM ≈ 0); with 20° asked for, the limit is lower and
    // the verified outer PM is the requested one.
    let p = Params::chugh2018();
    let mut req = Request::torque(35.0, 200.0);
    let Outcome::Infeasible {
        closest: Some(free),
        ..
    } = tune::tune(&p, &req).unwrap()
    else {
        panic!()
    };
    req.min_outer_pm_deg = Some(20.0);
    let Outcome::Infeasible {
        closest: Some(held),
        reason,
    } = tune::tune(&p, &req).unwrap()
    else {
        panic!()
    };
    assert!(reason.contains("outer-loop PM"), "{reason}");
    let (opm, _) = held.report.worst_outer_pm().unwrap();
    assert!((opm - 20.0).abs() < 0.5, "{opm}");
    assert!(free.report.worst_outer_pm().unwrap().0 < 5.0);
    let (bw_free, _) = free.report.worst_bandwidth().unwrap();
    let (bw_held, _) = held.report.worst_bandwidth().unwrap();
    assert!(bw_held < bw_free, "{bw_held} {bw_free}");
    // And a feasible request keeps it.
    req.bandwidth_hz = 12.0;
    let Outcome::Tuned(d) = tune::tune(&p, &req).unwrap() else {
        panic!()
    };
    assert!(d.report.worst_outer_pm().unwrap().0 >= 20.0 - 0.25);
    check_design(&d.params, &req, "outer PM 20");
}
