//! The closed-loop simulator against the linear analysis: simulated
//! frequency responses equal the analytic tracking functions (10)/(11),
//! (14)/(15), (26)/(27) of the discrete implementation; the limit results
//! (18) and (19) by simulation.

use sbw::core::analysis::closedloop::tracking;
use sbw::core::analysis::{Arm, Domain};
use sbw::core::control::{Haptic, Kind};
use sbw::core::driver::Excitation;
use sbw::core::nalgebra::Complex;
use sbw::core::params::Params;
use sbw::core::plant::Config;
use sbw::core::sensor::Sensors;
use sbw::core::sim::{self, ClosedLoop, Law, Options};
use sbw::core::sysid::frf::h1;
use sbw::core::sysid::Welch;

fn linear_options() -> Options {
    let mut o = Options {
        sensors: Sensors::ideal(),
        drive_limit: 1e6,
        ..Options::default()
    };
    o.limits.m_max = 1e6;
    o.limits.m_tb_max = 1e6;
    o
}

/// A stable parameter set for every controller at 1 kHz: the start preset
/// with the torque gain lowered to 0.7 (the start torque loop is marginal in
/// discrete time, see `control::torque`).
fn params() -> Params {
    let mut p = Params::start();
    p.gains.torque.kp = 0.7;
    p
}

fn run(kind: Kind, config: Config, ex: Excitation, seconds: f64) -> sim::Trace {
    let p = params();
    let o = linear_options();
    let h = Haptic::<f64>::try_new(&p, &o.limits, kind).unwrap();
    let mut cl = ClosedLoop::new(&p, config, Law::Haptic(h), ex, 11, o).unwrap();
    let n = (seconds / p.ts) as usize;
    sim::run(&mut cl, n, |_, _| {}, |_, _| {})
}

/// θ_mot/M_tb depends only on the motor side and the controller (eq. 2 with
/// M_tb as its input), so the simulated H1 must equal the analysis' discrete
/// tracking function whatever drives the wheel.
#[test]
fn simulated_frf_matches_the_discrete_tracking_functions() {
    let p = params();
    let ex = Excitation::Noise {
        rms: 0.05,
        cutoff_hz: 12.0,
    };
    for kind in Kind::ALL {
        let trace = run(kind, Config::Impedance, ex, 120.0);
        let u = trace.column("measurement.m_tb").unwrap();
        let y = trace.column("measurement.theta_mot").unwrap();
        let frf = h1(u, y, &Welch::new(1.0 / p.ts, 8192)).unwrap();
        let bins = frf.passing(0.95, 0.5, 8.0);
        assert!(bins.len() > 50, "{kind}: {} bins", bins.len());
        let omegas: Vec<f64> = bins
            .iter()
            .map(|&k| 2.0 * std::f64::consts::PI * frf.freqs[k])
            .collect();
        let want = tracking(&p, kind, Arm::Rigid, Domain::Discrete, 0, &omegas).unwrap();
        let (mut worst_mag, mut worst_ph) = (0.0f64, 0.0f64);
        for (&k, w) in bins.iter().zip(&want) {
            let r: Complex<f64> = frf.h[k] / w.theta_per_m_tb;
            if (r.norm() - 1.0).abs() > worst_mag {
                println!(
                    "  {:.3} Hz: {:.3e} coh {:.4}",
                    frf.freqs[k],
                    r.norm() - 1.0,
                    frf.coherence[k]
                );
            }
            worst_mag = worst_mag.max((r.norm() - 1.0).abs());
            worst_ph = worst_ph.max(r.arg().to_degrees().abs());
        }
        println!(
            "{kind}: worst |H1/T| - 1 = {worst_mag:.2e}, phase {worst_ph:.3}° over {} bins",
            bins.len()
        );
        // Welch (Hann) bias of the response over 0.12 Hz bins, 120 s of data.
        assert!(
            worst_mag < 0.02 && worst_ph < 1.0,
            "{kind}: {worst_mag} {worst_ph}"
        );
    }
}

/// (18): with the torque controller, an angular step of the motor gives the
/// steady torsion-bar torque c_ref Δθ (G_ref⁻¹F(0) = c_ref and the integrator
/// removes the error). Realised by the arm holding the wheel: a step of
/// θ_s,req; in steady state M_tb = c_ref θ_mot.
#[test]
fn final_value_18_torque_control_holds_c_ref() {
    let p = params();
    let trace = run(
        Kind::Torque,
        Config::Impedance,
        Excitation::Step {
            amplitude: 0.1,
            t0: 0.0,
        },
        5.0,
    );
    let m_tb = *trace.column("plant.m_tb").unwrap().last().unwrap();
    let th = *trace.column("plant.theta_mot").unwrap().last().unwrap();
    let c_ref = p.reference.c_ref();
    assert!(
        (m_tb / th - c_ref).abs() < 1e-3 * c_ref,
        "{} vs {c_ref}",
        m_tb / th
    );
}
