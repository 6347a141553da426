//! The sampled loop a rig runs (R10): the exact-ZOH plant at 1 kHz, the
//! firmware's discrete controller and 0 or 1 sample of command delay.
//!
//! - The analysis and the simulation agree on random plants, in both
//!   directions: a closed loop the analysis finds unstable (spectral
//!   radius of the sampled haptic loop > 1) limit-cycles, saturates or
//!   faults in the nonlinear simulation; one it finds stable does not.
//! - The presets in `sbw simulate`'s default scenario (hands on with the
//!   arm impedance, multisine 0.2–10 Hz) at 0 and 1 sample of delay: the
//!   criterion of issue 15 (fixed before judging) is no command content
//!   above 40 Hz over 0.05 Nm RMS and no steady-state peak over 6 Nm. The
//!   rig preset meets it for every controller; `chugh2018` does not at one
//!   sample of delay (its open loop and torque control limit-cycle), which
//!   is asserted so that a change of either shows.

use sbw::analysis::closedloop::haptic_loop;
use sbw::analysis::sim::metrics::Metrics;
use sbw::analysis::sim::scenario::ControllerChoice;
use sbw::analysis::sim::{self, Scenario};
use sbw::analysis::{Arm, Domain};
use sbw::core::control::Kind;
use sbw::core::params::Params;
use sbw::core::plant::Config;
use sbw::core::rng::SplitMix64;

/// Largest |z| of the sampled haptic loop of `kind`, arm rigid.
fn spectral_radius(p: &Params, kind: Kind, delay: u32) -> f64 {
    let hl = haptic_loop(p, kind, Arm::Rigid, Domain::Discrete, delay).unwrap();
    hl.system
        .poles()
        .unwrap()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

fn simulate(p: &Params, c: ControllerChoice, config: Config, delay: u8, seconds: f64) -> Metrics {
    let mut sc = Scenario {
        controller: c,
        config,
        duration: seconds,
        ..Scenario::default()
    };
    sc.options.delay_samples = delay;
    let mut sim = sc.build::<f64>(p).unwrap();
    let trace = sim::run(&mut sim, sc.periods(p.ts), |_, _| {}, |_, _| {});
    sim::metrics(&trace, p).unwrap()
}

fn log_uniform(rng: &mut SplitMix64, lo: f64, hi: f64) -> f64 {
    lo * (hi / lo).powf(rng.uniform())
}

#[test]
fn analysis_and_simulation_agree_on_random_plants_both_ways() {
    let mut rng = SplitMix64::new(15);
    let (mut stable, mut unstable, mut skipped) = (0, 0, 0);
    let choices = [
        (ControllerChoice::Open, Kind::OpenLoop),
        (ControllerChoice::Torque, Kind::Torque),
        (ControllerChoice::Position, Kind::Position),
    ];
    for i in 0..36 {
        // A plant inside SPEC §7's ranges, the chugh2018 reference modes,
        // F and the gains scaled at random so both outcomes occur.
        let mut p = Params::chugh2018();
        p.plant.j_s = log_uniform(&mut rng, 0.02, 0.06);
        p.plant.b_s = log_uniform(&mut rng, 0.005, 0.5);
        p.plant.c_tb = log_uniform(&mut rng, 200.0, 2000.0);
        p.plant.k_tb = log_uniform(&mut rng, 0.05, 1.0);
        p.plant.b_mot = log_uniform(&mut rng, 0.01, 0.5);
        p.arm.j_arm = log_uniform(&mut rng, 0.01, 0.15);
        p.reference.omega_f = log_uniform(&mut rng, 60.0, 250.0);
        p.gains.torque.kp *= log_uniform(&mut rng, 0.2, 3.0);
        p.gains.position.kp *= log_uniform(&mut rng, 0.5, 2.0);
        p.gains.position.kd *= log_uniform(&mut rng, 0.5, 2.0);
        let (choice, kind) = choices[i % 3];
        let delay = ((i / 3) % 2) as u8;
        let rho = spectral_radius(&p, kind, u32::from(delay));
        // A barely unstable loop grows too slowly to tell in 3 s (the
        // reference's own 1–3 Hz modes keep every stable loop near
        // |z| = 0.997, so only the unstable side has a margin).
        if rho > 1.0 && rho <= 1.005 {
            skipped += 1;
            continue;
        }
        let m = simulate(&p, choice, Config::Rigid, delay, 3.0);
        let what = format!(
            "case {i} {choice:?} d{delay} |z|max {rho:.4}: hf {:.3} Nm, saturated {:.1} %, faulted {}, steady peak {:.2}",
            m.hf_command_rms,
            100.0 * m.saturation_fraction,
            m.faulted,
            m.steady_peak_torque
        );
        if rho > 1.0 {
            unstable += 1;
            assert!(
                m.faulted || m.saturation_fraction > 0.05 || m.hf_command_rms > 0.5,
                "analysis unstable, simulation quiet: {what}"
            );
        } else {
            stable += 1;
            assert!(
                // A stable but lightly damped loop may ring at 0.1 Nm on
                // the sensors' quantisation (chugh2018's d0 buzz); a limit
                // cycle saturates at 7.5 Nm.
                !m.faulted && m.saturation_fraction == 0.0 && m.hf_command_rms < 0.5,
                "analysis stable, simulation oscillates: {what}"
            );
        }
    }
    eprintln!("random plants: {stable} stable, {unstable} unstable, {skipped} marginal skipped");
    // Both directions were exercised.
    assert!(
        stable >= 5 && unstable >= 5,
        "stable {stable}, unstable {unstable}, skipped {skipped}"
    );
}

/// The criterion of the presets (module docs).
const HF_MAX_NM: f64 = 0.05;
const PEAK_MAX_NM: f64 = 6.0;

fn quiet(m: &Metrics) -> bool {
    m.hf_command_rms <= HF_MAX_NM && m.steady_peak_torque <= PEAK_MAX_NM && !m.faulted
}

#[test]
fn rig_preset_is_quiet_at_zero_and_one_sample_of_delay() {
    let p = Params::rig();
    for c in ControllerChoice::HAPTIC {
        for d in [0u8, 1] {
            let m = simulate(&p, c, Config::Impedance, d, 10.0);
            assert!(
                quiet(&m),
                "rig {c:?} d{d}: hf {:.4} Nm, steady peak {:.3} Nm, faulted {}",
                m.hf_command_rms,
                m.steady_peak_torque,
                m.faulted
            );
        }
    }
}

#[test]
fn chugh2018_limit_cycles_at_one_sample_of_delay() {
    let p = Params::chugh2018();
    for (c, quiet_d1) in [
        (ControllerChoice::Open, false),
        (ControllerChoice::Torque, false),
        (ControllerChoice::Position, true),
    ] {
        let m = simulate(&p, c, Config::Impedance, 1, 5.0);
        assert_eq!(
            quiet(&m),
            quiet_d1,
            "chugh2018 {c:?} d1: hf {:.4} Nm, steady peak {:.3} Nm",
            m.hf_command_rms,
            m.steady_peak_torque
        );
    }
}
