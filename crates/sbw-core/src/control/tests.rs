//! Closed-loop tests of the three controllers against the plant (exact ZOH,
//! 10× oversampled, f64; ideal sensors) on the SPEC §7 start parameters,
//! through the simulator [`crate::sim::ClosedLoop`].

use std::println;
use std::vec::Vec;

use super::*;
use crate::excitation::Excitation;
use crate::plant::Config;
use crate::sensor::Sensors;
use crate::sim::{ClosedLoop, Law, Options};

const TS: f64 = 1e-3;
/// Length of the chirp runs \[s\] and the quiet tail after them \[s\].
const CHIRP_S: f64 = 60.0;
const TAIL_S: f64 = 4.0;

/// The start parameters with the torque controller's proportional gain
/// lowered from 1 to 0.7. With K_p,M = 1 the *discrete* torque loop at
/// T_s = 1 ms is marginally unstable on the start plant: the motor inertia
/// against the reference inverse's high-frequency stiffness
/// `(1 + K_p,M) J_ref ω_f²` forms a ~150 Hz mode (continuous: ζ = 0.19) that
/// the ZOH's half-period delay (≈ 27° there) pushes to |z| = 1.00005
/// (rigid), 1.00001 (impedance), 0.9979 (hands-off). K_p,M = 0.7 damps it
/// to |z| ≈ 0.985. See `torque_chirp_*_start_gains` (ignored) for the start
/// gains.
fn stable_params() -> Params {
    let mut p = Params::start();
    p.gains.torque.kp = 0.7;
    p
}

fn periods(s: f64) -> usize {
    (s / TS).round() as usize
}

/// How the driver acts on the wheel in these tests.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Drive {
    /// Arm impedance (4) driven by `θ_s,req`.
    Impedance,
    /// Arm rigidly on the wheel, exogenous `M_arm`.
    Rigid,
}

impl Drive {
    fn config(self) -> Config {
        match self {
            Drive::Impedance => Config::Impedance,
            Drive::Rigid => Config::Rigid,
        }
    }
}

/// What one closed-loop run recorded, per period.
struct Trace {
    u: Vec<f64>,
    theta: Vec<f64>,
    integrator: Vec<f64>,
    saturated: Vec<bool>,
    faulted: usize,
}

impl Trace {
    fn max_abs(v: &[f64]) -> f64 {
        v.iter().fold(0.0, |m, x| m.max(x.abs()))
    }
    fn max_step(v: &[f64]) -> f64 {
        v.windows(2).fold(0.0, |m, w| m.max((w[1] - w[0]).abs()))
    }
}

/// `‖a − b‖₂ / ‖b‖₂`.
fn rel_rms(a: &[f64], b: &[f64]) -> f64 {
    let (mut e, mut n) = (0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        e += (x - y) * (x - y);
        n += y * y;
    }
    (e / n).sqrt()
}

/// `kind` in `T` with limits `l` against the plant, ideal sensors.
pub(super) fn closed_loop<T: Real>(
    p: &Params,
    l: &Limits,
    kind: Kind,
    drive: Drive,
    ex: Excitation,
) -> ClosedLoop<T> {
    let h = Haptic::<T>::try_new(p, l, kind).unwrap();
    let o = Options {
        sensors: Sensors::ideal(),
        limits: *l,
        ..Options::default()
    };
    ClosedLoop::new(p, drive.config(), Law::Haptic(h), ex, 0, o).unwrap()
}

/// `kind` (f64, default limits) with the arm rigidly on the wheel, holding
/// 2 Nm from `t = 0`.
pub(super) fn holding_2nm(p: &Params, kind: Kind) -> ClosedLoop<f64> {
    let hold = Excitation::Step {
        amplitude: 2.0,
        t0: 0.0,
    };
    closed_loop(p, &Limits::default(), kind, Drive::Rigid, hold)
}

/// Run `n` periods; `each(k, loop)` before each (switch, inject, script).
fn run<T: Real>(
    cl: &mut ClosedLoop<T>,
    n: usize,
    mut each: impl FnMut(usize, &mut ClosedLoop<T>),
) -> Trace {
    let mut tr = Trace {
        u: Vec::with_capacity(n),
        theta: Vec::with_capacity(n),
        integrator: Vec::with_capacity(n),
        saturated: Vec::with_capacity(n),
        faulted: 0,
    };
    for k in 0..n {
        each(k, cl);
        let s = cl.step();
        tr.u.push(s.m_mot);
        tr.theta.push(s.theta_mot);
        tr.integrator.push(s.integrator);
        tr.saturated.push(s.saturated != 0.0);
        tr.faulted += usize::from(s.fault != 0.0);
    }
    tr
}

fn mute_at<T: Real>(k: usize, at: usize, cl: &mut ClosedLoop<T>) {
    if k == at {
        cl.mute_driver();
    }
}

fn haptic<T: Real>(cl: &mut ClosedLoop<T>) -> &mut Haptic<T> {
    cl.haptic_mut().unwrap()
}

/// The chirp of the brief for each drive: θ_s,req 0.2 rad (Impedance) or
/// M_arm 1 Nm (Rigid), 0.1 → 5 Hz over 60 s (then muted).
fn chirp(drive: Drive) -> Excitation {
    let amplitude = match drive {
        Drive::Impedance => 0.2,
        Drive::Rigid => 1.0,
    };
    Excitation::Chirp {
        amplitude,
        f0: 0.1,
        f1: 5.0,
        duration: CHIRP_S,
    }
}

/// 60 s chirp + quiet tail, in f64 and in f32: stable, bounded, within the
/// torque limit, never faulted, and f32 within 1e-4 (RMS-normalised) of f64.
fn chirp_case(kind: Kind, drive: Drive, p: Params) {
    let l = Limits::default();
    let n = periods(CHIRP_S + TAIL_S);
    let n_chirp = periods(CHIRP_S);
    let a = run(
        &mut closed_loop::<f64>(&p, &l, kind, drive, chirp(drive)),
        n,
        |k, cl| mute_at(k, n_chirp, cl),
    );
    let b = run(
        &mut closed_loop::<f32>(&p, &l, kind, drive, chirp(drive)),
        n,
        |k, cl| mute_at(k, n_chirp, cl),
    );
    let tail = periods(CHIRP_S + TAIL_S - 1.0);
    let rel = rel_rms(&b.u[..n_chirp], &a.u[..n_chirp]);
    let sat = a.saturated.iter().filter(|s| **s).count();
    let u_max = Trace::max_abs(&a.u);
    let th_max = Trace::max_abs(&a.theta);
    let u_tail = Trace::max_abs(&a.u[tail..]);
    let th_tail = Trace::max_abs(&a.theta[tail..]);
    println!(
        "{kind} {drive:?}: max|M_mot| {u_max:.3} Nm ({sat} saturated), max|θ_mot| {th_max:.3} rad, \
         last 1 s of tail: max|M_mot| {u_tail:.2e} Nm, max|θ_mot| {th_tail:.2e} rad; \
         f32 vs f64 rel. RMS {rel:.2e}"
    );
    for tr in [&a, &b] {
        assert_eq!(tr.faulted, 0, "{kind} {drive:?}: unexpected fault");
        assert!(tr.u.iter().all(|u| u.is_finite() && u.abs() <= 7.5));
    }
    // Bounded: well inside the plausibility range, the 0.2 rad / 1 Nm input
    // scaled by at most the reference compliance and the closed-loop peaking.
    assert!(th_max < 1.0, "{kind} {drive:?}: |θ_mot| up to {th_max}");
    // Stable: after the input stops, the loop comes to rest.
    assert!(
        u_tail < 1e-3 && th_tail < 1e-4,
        "{kind} {drive:?}: no decay"
    );
    assert!(rel < 1e-4, "{kind} {drive:?}: f32 vs f64 {rel:e}");
}

#[test]
fn open_loop_chirp_impedance() {
    chirp_case(Kind::OpenLoop, Drive::Impedance, Params::start());
}
#[test]
fn open_loop_chirp_rigid() {
    chirp_case(Kind::OpenLoop, Drive::Rigid, Params::start());
}
#[test]
fn torque_chirp_impedance() {
    chirp_case(Kind::Torque, Drive::Impedance, stable_params());
}
#[test]
fn torque_chirp_rigid() {
    chirp_case(Kind::Torque, Drive::Rigid, stable_params());
}
#[test]
#[ignore = "start gains K_p,M = 1: the discrete torque loop has a ~152 Hz mode at |z| = 1.00001 (see stable_params)"]
fn torque_chirp_impedance_start_gains() {
    chirp_case(Kind::Torque, Drive::Impedance, Params::start());
}
#[test]
#[ignore = "start gains K_p,M = 1: the discrete torque loop has a ~152 Hz mode at |z| = 1.00005 (see stable_params)"]
fn torque_chirp_rigid_start_gains() {
    chirp_case(Kind::Torque, Drive::Rigid, Params::start());
}
#[test]
fn position_chirp_impedance() {
    chirp_case(Kind::Position, Drive::Impedance, Params::start());
}
#[test]
fn position_chirp_rigid() {
    chirp_case(Kind::Position, Drive::Rigid, Params::start());
}

/// Hard steering (1 rad, 0.1 → 5 Hz over 6 s) drives every controller into
/// saturation: the limit holds, the quantised output stays on the grid, a
/// rate limit is obeyed, and nothing faults or diverges.
#[test]
fn hard_steering_respects_saturation_quantisation_and_rate_limit() {
    let p = stable_params();
    let q = Limits::SENSO_QUANTUM;
    let n = periods(7.0);
    let drv = Excitation::Chirp {
        amplitude: 1.0,
        f0: 0.1,
        f1: 5.0,
        duration: 6.0,
    };
    let cases = [
        (Limits::default(), "saturation"),
        (
            Limits {
                rate_max: Some(200.0),
                quantum: Some(q),
                ..Limits::default()
            },
            "rate 200 Nm/s, quantised",
        ),
    ];
    for kind in Kind::ALL {
        for (l, what) in cases {
            let mut cl = closed_loop::<f32>(&p, &l, kind, Drive::Impedance, drv);
            let tr = run(&mut cl, n, |k, cl| {
                if k == periods(6.0) {
                    cl.mute_driver();
                }
            });
            let sat = tr.saturated.iter().filter(|s| **s).count();
            let step = Trace::max_step(&tr.u);
            println!(
                "{kind}, {what}: max|M_mot| {:.4}, {sat} limited periods, max|ΔM_mot| {step:.4}",
                Trace::max_abs(&tr.u)
            );
            assert_eq!(tr.faulted, 0, "{kind} {what}");
            assert!(sat > 0, "{kind} {what}: the test must saturate");
            for &u in &tr.u {
                assert!(u.is_finite() && u.abs() <= 7.5, "{kind} {what}: {u}");
                if l.quantum.is_some() {
                    assert!(((u / q) - (u / q).round()).abs() < 1e-4, "{u} off grid");
                }
            }
            if let Some(r) = l.rate_max {
                let bound = r * TS + l.quantum.unwrap_or(0.0) + 1e-5;
                assert!(step <= bound, "{kind} {what}: {step} > {bound}");
            }
        }
    }
}

/// Every kind of bad measurement latches the right fault, ramps the command
/// from its last value to zero within |u0|/slope + 1 period, holds 0 and
/// stays finite afterwards (also when the measurements are good again),
/// freezes the integrator, and is cleared only by reset().
#[test]
fn bad_measurements_fault_and_ramp_to_zero() {
    let p = stable_params();
    let l = Limits {
        quantum: Some(Limits::SENSO_QUANTUM),
        ..Limits::default()
    };
    let slope = l.fault_ramp_slope();
    // The driver leans on the wheel with 4 Nm: a sizeable command to ramp down.
    let hold = Excitation::Step {
        amplitude: 4.0,
        t0: 0.0,
    };
    let k0 = periods(2.0);
    type Corrupt = fn(&mut Measurement<f64>);
    let cases: [(Corrupt, Signal, FaultReason); 6] = [
        (
            |m| m.theta_mot = f64::NAN,
            Signal::ThetaMot,
            FaultReason::NonFinite,
        ),
        (
            |m| m.theta_mot = f64::NEG_INFINITY,
            Signal::ThetaMot,
            FaultReason::NonFinite,
        ),
        (
            |m| m.theta_mot = 30.0,
            Signal::ThetaMot,
            FaultReason::OutOfRange,
        ),
        (|m| m.m_tb = f64::NAN, Signal::MTb, FaultReason::NonFinite),
        (
            |m| m.m_tb = f64::INFINITY,
            Signal::MTb,
            FaultReason::NonFinite,
        ),
        (|m| m.m_tb = -31.0, Signal::MTb, FaultReason::OutOfRange),
    ];
    let mut worst_ramp = 0.0f64;
    for kind in Kind::ALL {
        for (corrupt, signal, reason) in cases {
            let mut cl = closed_loop::<f64>(&p, &l, kind, Drive::Rigid, hold);
            let mut i_at_fault = 0.0;
            let mut u0 = 0.0;
            let tr = run(&mut cl, k0 + 500, |k, cl| {
                if k == k0 {
                    let s = haptic(cl).signals();
                    u0 = s.command;
                    i_at_fault = s.integrator;
                    // The true (ideal-sensor) reading with one field corrupted.
                    let y = cl.plant_state();
                    let mut m = Measurement::new(y.theta_mot, y.m_tb);
                    corrupt(&mut m);
                    cl.force_measurement(m.theta_mot, m.m_tb);
                }
            });
            let c = haptic(&mut cl);
            assert!(u0.abs() > 3.0, "{kind}: the command to ramp down is {u0}");
            let f = c.signals().fault.expect("fault latched");
            assert_eq!(f, Fault { signal, reason }, "{kind}");
            let zero_at = tr.u[k0..].iter().position(|u| *u == 0.0).unwrap();
            // Period k0 + j outputs the j+1-th ramp step: zero after
            // ⌈|u0|/(slope T_s)⌉ ≤ |u0|/(slope T_s) + 1 ramp periods.
            let ramp_time = (zero_at + 1) as f64 * TS;
            let bound = u0.abs() / slope + TS;
            worst_ramp = worst_ramp.max(ramp_time - u0.abs() / slope);
            assert!(ramp_time <= bound + 1e-12, "{kind}: {ramp_time} > {bound}");
            let mut prev = u0;
            for &u in &tr.u[k0..] {
                assert!(u.is_finite() && u.abs() <= prev.abs() + 1e-12);
                prev = u;
            }
            assert!(tr.u[k0 + zero_at..].iter().all(|u| *u == 0.0));
            // Frozen: the integrator never saw the bad sample nor the later good ones.
            assert_eq!(c.signals().integrator, i_at_fault, "{kind}");
            // A switch is refused while faulted.
            let m = Measurement::new(0.0, 0.0);
            let other = if kind == Kind::Torque {
                Kind::Position
            } else {
                Kind::Torque
            };
            assert_eq!(c.switch_to(other, &m), Err(f));
            assert_eq!(c.active(), kind);
            c.reset();
            assert_eq!(c.signals().fault, None);
            assert!(c.step(&Measurement::new(0.1, 0.0)).abs() > 0.0);
        }
    }
    println!("fault ramp: worst time beyond |u0|/slope = {worst_ramp:.2e} s (bound 1 period)");
}

/// Forced saturation in closed loop: the driver (rigid arm) holds 3 Nm,
/// then shoves with 12 Nm for 50 ms — beyond the 7.5 Nm the motor can
/// answer — then holds 3 Nm again. While the command is limited the torque
/// controller's integrator never moves towards the limit (the bound of the
/// module docs), it stays within ±M_max, and the loop returns to its
/// operating point. The same run without a limit (M_max = 1000 Nm) is
/// reported for comparison.
#[test]
fn anti_windup_after_forced_saturation_in_closed_loop() {
    let p = stable_params();
    // The arm holds 3 Nm, shoves with 10 Nm from 2.0 to 2.3 s, holds 3 Nm.
    let arm = |m: f64| Excitation::Step {
        amplitude: m,
        t0: 0.0,
    };
    let n = periods(8.0);
    let run = |l: Limits| {
        let mut cl = closed_loop::<f64>(&p, &l, Kind::Torque, Drive::Rigid, arm(3.0));
        run(&mut cl, n, |k, cl| {
            if k == periods(2.0) {
                cl.set_excitation(arm(10.0)).unwrap();
            } else if k == periods(2.3) {
                cl.set_excitation(arm(3.0)).unwrap();
            }
        })
    };
    let l = Limits::default();
    let tr = run(l);
    let free = run(Limits {
        m_max: 1000.0,
        m_tb_max: 1000.0,
        ..l
    });
    let sat: Vec<usize> = (0..n).filter(|&k| tr.saturated[k]).collect();
    assert!(sat.len() >= 10, "the shove must saturate: {}", sat.len());
    let mut worst = f64::NEG_INFINITY;
    for &k in &sat {
        // Period k was limited: i[k+1] − i[k] must not point towards the limit.
        let d = (tr.integrator[k] - tr.integrator[k - 1]) * tr.u[k].signum();
        if tr.saturated[k - 1] {
            worst = worst.max(d);
        }
    }
    assert!(
        worst <= 0.0,
        "integrator wound towards the limit by {worst}"
    );
    assert!(Trace::max_abs(&tr.integrator) <= l.m_max);
    let k_end = *sat.last().unwrap();
    // Time to settle within 0.05 Nm of the operating point, both runs.
    let settled = |v: &[f64]| {
        let last = v.iter().rposition(|u| (u - 3.0).abs() > 0.05).unwrap_or(0);
        (last + 1) as f64 * TS - 2.0
    };
    let i_peak = |v: &[f64]| v[sat[0]..].iter().fold(0.0f64, |m, u| m.max(u.abs()));
    println!(
        "forced saturation: {} limited periods ({:.3}–{:.3} s); integrator peak {:.3} Nm \
         (unlimited run: {:.3}); settled to ±0.05 Nm {:.3} s after the shove (unlimited: {:.3} s)",
        sat.len(),
        sat[0] as f64 * TS,
        k_end as f64 * TS,
        i_peak(&tr.integrator),
        i_peak(&free.integrator),
        settled(&tr.u),
        settled(&free.u),
    );
    // Back at rest: M_mot = M_tb = 3 Nm, θ_mot = 3/c_ref.
    let final_u = tr.u[n - 1];
    assert!((final_u - 3.0).abs() < 1e-2, "{final_u}");
    let th = tr.theta[n - 1];
    assert!((th - 3.0 / p.reference.c_ref()).abs() < 1e-3, "{th}");
}

/// A forced saturation with scripted measurements (no plant): a constant
/// torque error of 3 Nm saturates the command for 2 s, then the error
/// vanishes. With conditional integration the integrator is frozen at its
/// value at the onset (+ at most one increment), so the command drops back
/// at once to that value instead of staying at the clamp (7.5 Nm) — or, with
/// no anti-windup at all, at the 660 Nm a free integrator would reach.
#[test]
fn anti_windup_bound_with_scripted_error() {
    let p = Params::start();
    let l = Limits::default();
    let mut c = TorqueControl::<f64>::try_new(&p, &l).unwrap();
    // θ_mot = 0 → M_tb,ref = 0; M_tb = −3 Nm → e = 3 Nm.
    let bad = Measurement::new(0.0, -3.0);
    let e = 3.0;
    let mut onset = None;
    for k in 0..2000 {
        c.step(&bad);
        let s = c.signals();
        if s.saturated && onset.is_none() {
            onset = Some((k, s.integrator));
        }
    }
    let (k_on, i_on) = onset.expect("saturates");
    let i_end = c.signals().integrator;
    let bound = i_on + p.gains.torque.ki * TS * e;
    println!(
        "scripted saturation from period {k_on}: integrator {i_on:.4} at onset, {i_end:.4} \
         after 2 s (bound {bound:.4}; clamp-only would give 7.5)"
    );
    assert!(i_end <= bound + 1e-12, "{i_end} > {bound}");
    let u = c.step(&Measurement::new(0.0, 0.0));
    assert!((u - i_end).abs() < 1e-12 && u < 7.5 - 2.5, "{u}");
}

/// Steady steering with the arm impedance (θ_s,req = 0.3 rad at 0.25 Hz).
/// At t = 4.3 s (mid-swing, wheel moving at ~0.4 rad/s) the active
/// controller is switched, for every ordered pair. The command does not
/// change across the switch by more than one quantisation step (0.03 Nm),
/// nor per period afterwards: for the first 20 ms with the command
/// quantised to the rig's 0.03 Nm, for the first second unquantised.
#[test]
fn bumpless_switch_in_steady_steering() {
    let p = stable_params();
    let q = Limits::SENSO_QUANTUM;
    for quantum in [Some(q), None] {
        let l = Limits {
            quantum,
            ..Limits::default()
        };
        let drv = Excitation::Sine {
            amplitude: 0.3,
            hz: 0.25,
        };
        let ks = periods(4.3);
        // Quantised, the torque controller alone already steps by 2q now and
        // then in steady steering (see the report): hold the quantised case
        // to one step for the first 20 ms, the unquantised one for 1 s.
        let window = if quantum.is_some() { 20 } else { 1000 };
        let (mut worst_at, mut worst_near) = (0.0f64, 0.0f64);
        for from in Kind::ALL {
            for to in Kind::ALL {
                if from == to {
                    continue;
                }
                let mut cl = closed_loop::<f32>(&p, &l, from, Drive::Impedance, drv);
                let tr = run(&mut cl, ks + 1500, |k, cl| {
                    if k == ks {
                        assert!(cl.switch_to(to));
                    }
                });
                assert_eq!(haptic(&mut cl).active(), to);
                assert_eq!(tr.faulted, 0);

                let before = Trace::max_step(&tr.u[ks - 1000..ks]);
                let at = (tr.u[ks] - tr.u[ks - 1]).abs();
                let near = Trace::max_step(&tr.u[ks - 1..ks + window]);
                let after = Trace::max_step(&tr.u[ks - 1..ks + 1000]);
                println!(
                    "{from} → {to} (quantum {quantum:?}): |ΔM| before {before:.4}, at switch {at:.4}, \
                     first {window} ms {near:.4}, first 1 s {after:.4} Nm"
                );
                worst_at = worst_at.max(at);
                worst_near = worst_near.max(near);
            }
        }
        println!(
            "quantum {quantum:?}: worst |ΔM| at switch {worst_at:.4}, first {window} ms {worst_near:.4}"
        );
        assert!(worst_at <= q + 1e-6, "{worst_at}");
        assert!(worst_near <= q + 1e-6, "{worst_near}");
    }
}

/// The periods of a run with the inactive controllers tracked or not
/// ([`Haptic::set_tracking`]), as the bits of every logged signal.
fn run_bits<T: Real>(kind: Kind, track: bool, switch: Option<(usize, Kind)>) -> Vec<u64> {
    let p = stable_params();
    let l = Limits {
        quantum: Some(Limits::SENSO_QUANTUM),
        ..Limits::default()
    };
    let h = Haptic::<T>::try_new(&p, &l, kind).unwrap();
    let mut o = Options::default();
    o.sensors.torque_noise = 0.01;
    o.sensors.angle_noise = 1e-4;
    let ex = Excitation::Noise {
        rms: 0.1,
        cutoff_hz: 5.0,
    };
    let mut cl = ClosedLoop::new(&p, Config::Impedance, Law::Haptic(h), ex, 7, o).unwrap();
    let mut bits = Vec::new();
    for k in 0..6000 {
        // Tracked for the first second in both runs, then as asked: a
        // switch after that must not use the filters tracked then.
        if k == 1000 {
            haptic(&mut cl).set_tracking(track);
        }
        if let Some((at, to)) = switch {
            if k == at {
                assert!(cl.switch_to(to));
            }
        }
        bits.extend(cl.step().values().iter().map(|v| v.to_bits()));
    }
    bits
}

/// Tracking off leaves every logged signal of a run without a switch bit
/// for bit as it was (rig sensors with noise, quantised command, the
/// limit-cycle monitor on), in f64 and f32.
#[test]
fn tracking_off_changes_no_signal_of_a_run_without_a_switch() {
    for kind in Kind::ALL {
        assert!(run_bits::<f64>(kind, true, None) == run_bits::<f64>(kind, false, None));
        assert!(run_bits::<f32>(kind, true, None) == run_bits::<f32>(kind, false, None));
    }
}

/// With tracking off a switch settles the incoming controller on the
/// switch's sample: the same run as one never tracked at all (the filters
/// tracked before tracking was turned off are not used), and different from
/// the tracked switch.
#[test]
fn a_switch_with_tracking_off_settles_the_incoming_controller() {
    for from in Kind::ALL {
        for to in Kind::ALL {
            if from == to {
                continue;
            }
            let sw = Some((4000, to));
            let off = run_bits::<f64>(from, false, sw);
            let mut never = {
                // Never tracked: tracking off from the first period.
                let p = stable_params();
                let l = Limits {
                    quantum: Some(Limits::SENSO_QUANTUM),
                    ..Limits::default()
                };
                let mut h = Haptic::<f64>::try_new(&p, &l, from).unwrap();
                h.set_tracking(false);
                let mut o = Options::default();
                o.sensors.torque_noise = 0.01;
                o.sensors.angle_noise = 1e-4;
                let ex = Excitation::Noise {
                    rms: 0.1,
                    cutoff_hz: 5.0,
                };
                ClosedLoop::new(&p, Config::Impedance, Law::Haptic(h), ex, 7, o).unwrap()
            };
            let mut never_bits = Vec::new();
            for k in 0..6000 {
                if k == 4000 {
                    assert!(never.switch_to(to));
                }
                never_bits.extend(never.step().values().iter().map(|v| v.to_bits()));
            }
            assert!(off == never_bits, "{from} → {to}");
            assert!(off != run_bits::<f64>(from, true, sw), "{from} → {to}");
        }
    }
}
