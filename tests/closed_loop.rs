//! The closed-loop simulator against the linear analysis: simulated
//! frequency responses equal the analytic tracking functions (10)/(11),
//! (14)/(15), (26)/(27) of the discrete implementation; the limit results
//! (18) and (33) by simulation; every controller stable and bounded for
//! 60 s of chirp on the defaults in all three configurations, f32 equal to
//! f64; and the paper's R8 ordering on simulated data.
//!
//! (19) and (34) are initial values (s → ∞) of the paper's unfiltered
//! laws; the implemented laws filter by F (strictly proper), whose initial
//! value is 0, so they are checked as limits in `analysis::limits`
//! (tests/analysis.rs), not by simulation.

use sbw::analysis::closedloop::tracking;
use sbw::analysis::sim::{self, ClosedLoop, Law, Options};
use sbw::analysis::sysid::frf::h1;
use sbw::analysis::sysid::Welch;
use sbw::analysis::{Arm, Domain};
use sbw::core::control::{Haptic, Kind};
use sbw::core::excitation::Excitation;
use sbw::core::nalgebra::Complex;
use sbw::core::params::{Params, DEFAULT_PRESET};
use sbw::core::plant::Config;
use sbw::core::sensor::Sensors;
use sbw::core::Real;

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

/// The defaults every command uses.
fn defaults() -> Params {
    Params::preset(DEFAULT_PRESET).unwrap()
}

const CHIRP_S: f64 = 60.0;
const TAIL_S: f64 = 4.0;

/// The chirp of the brief per configuration, 0.1 → 5 Hz over 60 s: the
/// driver's intended angle 0.2 rad (`Impedance`), the arm torque 1 Nm
/// (`Rigid`), an external wheel torque 0.5 Nm (`HandsOff`).
fn chirp(config: Config) -> Excitation {
    let amplitude = match config {
        Config::Impedance => 0.2,
        Config::Rigid => 1.0,
        Config::HandsOff => 0.5,
    };
    Excitation::Chirp {
        amplitude,
        f0: 0.1,
        f1: 5.0,
        duration: CHIRP_S,
    }
}

/// 60 s of chirp, then the driver muted for a 4 s tail.
fn chirp_run<T: Real>(kind: Kind, config: Config, p: &Params, o: Options) -> sim::Trace {
    let h = Haptic::<T>::try_new(p, &o.limits, kind).unwrap();
    let mut cl = ClosedLoop::new(p, config, Law::Haptic(h), chirp(config), 5, o).unwrap();
    let n_chirp = (CHIRP_S / p.ts).round() as usize;
    let n = ((CHIRP_S + TAIL_S) / p.ts).round() as usize;
    sim::run(
        &mut cl,
        n,
        |k, cl| {
            if k == n_chirp {
                cl.mute_driver();
            }
        },
        |_, _| {},
    )
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// Issue 3 §5: every controller is bounded on the defaults (the
/// `chugh2018` preset, the rig's sensor quantisation, the default ±7.5 Nm
/// limit) in all three configurations for 60 s of chirp: never faulted,
/// every command finite and within the limit, the motor angle bounded.
/// After the driver goes quiet the quantised loop dithers but stays small
/// (last second of the tail: |M_mot| < 0.5 Nm, |θ_mot| < 3 angle steps of
/// 0.009°). The torque loop's dither is the largest: its discrete
/// closed loop has a 136 Hz mode with ζ ≈ 0.04 (motor inertia against
/// `(1 + K_p,M)` times the reference inverse's high-frequency stiffness,
/// see `analysis::closedloop`), which the 0.01 Nm torque-sensor steps
/// excite. Linear stability (rest) is asserted with ideal sensors in
/// [`f32_controllers_match_f64_and_come_to_rest_over_a_60_s_run`].
#[test]
fn every_controller_is_bounded_for_60_s_of_chirp_in_every_configuration() {
    let p = defaults();
    let o = Options::default();
    let step = 0.009_f64.to_radians();
    for config in [Config::HandsOff, Config::Rigid, Config::Impedance] {
        for kind in Kind::ALL {
            let tr = chirp_run::<f64>(kind, config, &p, o);
            let u = tr.column("command.m_mot").unwrap();
            let th = tr.column("plant.theta_mot").unwrap();
            let fault = tr.column("controller.fault").unwrap();
            let tail = ((CHIRP_S + TAIL_S - 1.0) / p.ts) as usize;
            let (u_max, th_max) = (max_abs(u), max_abs(th));
            let (u_tail, th_tail) = (max_abs(&u[tail..]), max_abs(&th[tail..]));
            println!(
                "{kind} {config:?} (rig sensors): max|M_mot| {u_max:.3} Nm, max|θ_mot| {th_max:.3} rad; \
                 last 1 s: max|M_mot| {u_tail:.2e} Nm, max|θ_mot| {th_tail:.2e} rad"
            );
            assert!(
                fault.iter().all(|f| *f == 0.0),
                "{kind} {config:?}: faulted"
            );
            assert!(
                u.iter().all(|u| u.is_finite() && u.abs() <= 7.5),
                "{kind} {config:?}: command out of range"
            );
            assert!(th_max < 1.0, "{kind} {config:?}: |θ_mot| up to {th_max}");
            assert!(
                u_tail < 0.5 && th_tail < 3.0 * step,
                "{kind} {config:?}: tail |M_mot| {u_tail}, |θ_mot| {th_tail}"
            );
        }
    }
}

/// SPEC §9: with ideal sensors every loop is linearly
/// stable in simulation — after the 60 s chirp the last second of the
/// 4 s quiet tail has max |M_mot| and max |θ_mot| below 1e-3 of their
/// maxima over the run (the slowest mode, ~1.2 Hz with ζ ≈ 0.3 in the
/// rigid configuration, decays by ~e⁻⁷ in 3 s) — and the
/// f32 controllers agree with the f64 ones within 1e-4 (‖u32 − u64‖₂ /
/// ‖u64‖₂ of the command over the chirp), in every configuration. Ideal
/// sensors, so that a rounding difference cannot flip a quantisation step
/// and be amplified into a different trajectory.
#[test]
fn f32_controllers_match_f64_and_come_to_rest_over_a_60_s_run() {
    let p = defaults();
    let o = Options {
        sensors: Sensors::ideal(),
        ..Options::default()
    };
    for config in [Config::HandsOff, Config::Rigid, Config::Impedance] {
        for kind in Kind::ALL {
            let a = chirp_run::<f64>(kind, config, &p, o);
            let b = chirp_run::<f32>(kind, config, &p, o);
            let n = (CHIRP_S / p.ts) as usize;
            let (ua, ub) = (
                &a.column("command.m_mot").unwrap()[..n],
                &b.column("command.m_mot").unwrap()[..n],
            );
            let (mut e, mut r) = (0.0, 0.0);
            for (x, y) in ub.iter().zip(ua) {
                e += (x - y) * (x - y);
                r += y * y;
            }
            let rel = (e / r).sqrt();
            let tail = ((CHIRP_S + TAIL_S - 1.0) / p.ts) as usize;
            let (u, th) = (
                a.column("command.m_mot").unwrap(),
                a.column("plant.theta_mot").unwrap(),
            );
            let (u_tail, th_tail) = (max_abs(&u[tail..]), max_abs(&th[tail..]));
            let (u_max, th_max) = (max_abs(u), max_abs(th));
            println!(
                "{kind} {config:?} (ideal sensors): f32 vs f64 relative RMS {rel:.2e}; \
                 last 1 s: max|M_mot| {u_tail:.2e} Nm, max|θ_mot| {th_tail:.2e} rad"
            );
            assert!(rel < 1e-4, "{kind} {config:?}: {rel:e}");
            assert!(
                u_tail < 1e-3 * u_max && th_tail < 1e-3 * th_max,
                "{kind} {config:?}: no rest, |M_mot| {u_tail} of {u_max}, |θ_mot| {th_tail} of {th_max}"
            );
        }
    }
}

/// (33) by simulation: a step load torque on the hands-off wheel (1 Nm
/// external torque, i.e. ΔM_dist = −1 Nm in the paper's sign, which adds
/// the disturbance to M_mot) against position control with K_i,θ > 0. In
/// steady state the integrator alone holds the load, so the integrated
/// position error ∫(θ_mot − θ_mot,ref) dt, summed from the logged error,
/// tends to −ΔM_dist/K_i,θ = 1/K_i,θ rad·s. Ideal sensors; 1e-3 relative.
#[test]
fn final_value_33_integrated_position_error_after_a_load_step() {
    let p = defaults();
    let ki = p.gains.position.ki;
    assert!(ki > 0.0);
    let o = Options {
        sensors: Sensors::ideal(),
        ..Options::default()
    };
    let h = Haptic::<f64>::try_new(&p, &o.limits, Kind::Position).unwrap();
    let step = Excitation::Step {
        amplitude: 1.0,
        t0: 0.1,
    };
    let mut cl = ClosedLoop::new(&p, Config::HandsOff, Law::Haptic(h), step, 1, o).unwrap();
    let tr = sim::run(&mut cl, 20_000, |_, _| {}, |_, _| {});
    let e = tr.column("controller.error").unwrap();
    let integral: f64 = e.iter().sum::<f64>() * p.ts;
    let want = 1.0 / ki;
    let last = *e.last().unwrap();
    println!("(33): ∫e dt = {integral:.6e}, 1/K_i = {want:.6e}, final e {last:.2e}");
    assert!(last.abs() < 1e-6, "the error has not settled: {last}");
    assert!(
        (integral - want).abs() < 1e-3 * want,
        "∫e dt {integral} vs {want}"
    );
    // The integrator holds the load (M_mot = M_tb = 1 Nm).
    let i = *tr.column("controller.integrator").unwrap().last().unwrap();
    assert!((i - 1.0).abs() < 1e-6, "integrator {i}");
}

/// R8 on simulated data (the demo's manoeuvre, 30 s): hands on with the
/// arm impedance, the driver's intent a 0.2–10 Hz multisine. Over the
/// driver's excitation range above 2 Hz (2–5 Hz) the H1 estimate of
/// M_tb → ω_mot is closer in magnitude to s·G_ref with torque control than
/// with position control, and with both than with the open loop; the
/// open loop misses by at least 0.5 dB more than torque control.
#[test]
fn r8_closed_loop_tracks_omega_better_than_open_loop_above_2_hz() {
    let p = defaults();
    let o = Options::default();
    let ex = Excitation::Multisine {
        rms: 0.05,
        f0: 0.2,
        f1: 10.0,
        tones: 40,
    };
    let mut dev = [0.0; 3];
    for (i, kind) in Kind::ALL.into_iter().enumerate() {
        let h = Haptic::<f64>::try_new(&p, &o.limits, kind).unwrap();
        let mut cl = ClosedLoop::new(&p, Config::Impedance, Law::Haptic(h), ex, 1, o).unwrap();
        let tr = sim::run(&mut cl, 30_000, |_, _| {}, |_, _| {});
        let m = sim::metrics(&tr, &p).unwrap();
        assert!(m.omega[1].bins >= 5, "{kind}: {} bins", m.omega[1].bins);
        dev[i] = m.omega[1].mag_db;
        println!(
            "{kind}: ω_mot 2–5 Hz {:.2} dB {:.1}° ({} bins)",
            m.omega[1].mag_db, m.omega[1].phase_deg, m.omega[1].bins
        );
    }
    let [open, torque, position] = dev;
    assert!(torque < position && position < open, "{dev:?}");
    assert!(open - torque > 0.5, "{dev:?}");
}
