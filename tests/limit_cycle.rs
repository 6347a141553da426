//! The limit-cycle monitor in the closed-loop simulation (issue 16 §1):
//! delayed loops that limit-cycle are latched within 100 ms of the onset and
//! ramped to zero; the healthy catalogue never trips.
//!
//! The unstable cases are built explicitly (not from the presets, which
//! issue 15 makes robust): the `chugh2018` torque gains as of issue 16
//! (`K_p,M` = 0.9267573, `K_i,M` = 112.6107) with one sample of command
//! delay, the `start` open loop with one sample of delay (|z| = 1.10 at
//! 120 Hz), and position control with 3× its derivative gain `K_d,θ`.
//!
//! **Onset** is the first period in which the *unguarded* run's command
//! moves by more than 1 Nm from one period to the next (the healthy
//! catalogue's largest per-period change is printed: below it). The
//! detection time is the guarded run's trip period minus the onset,
//! asserted ≤ 100 ms for the torque and open-loop cases; the position
//! case grows slowly from a small oscillation and is asserted ≤ 100 ms
//! after its first saturated period.
//!
//! The figures are printed and written to `target/reliability/limit_cycle.json`
//! for `scripts/reliability_report.py`.

use std::fmt::Write as _;
use std::path::PathBuf;

use sbw::core::control::{FaultReason, Haptic, Kind, Limits, SafetyConfig};
use sbw::core::excitation::Excitation;
use sbw::core::params::Params;
use sbw::core::plant::Config;
use sbw::core::sim::{ClosedLoop, Law, Options, Sample};

fn out_dir() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .parent()
        .unwrap()
        .join("reliability");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The `chugh2018` torque gains as of issue 16: unstable with one sample
/// of command delay.
fn unrobust_torque() -> Params {
    let mut p = Params::chugh2018();
    p.gains.torque.kp = 9.267573e-1;
    p.gains.torque.ki = 1.126107e2;
    p
}

const MULTISINE: Excitation = Excitation::Multisine {
    rms: 0.05,
    f0: 0.2,
    f1: 10.0,
    tones: 40,
};

fn sim(
    p: &Params,
    kind: Kind,
    config: Config,
    ex: Excitation,
    delay: u8,
    safety: SafetyConfig,
    seed: u64,
) -> ClosedLoop<f64> {
    let limits = Limits {
        quantum: Some(Limits::SENSO_QUANTUM),
        ..Limits::default()
    };
    let o = Options {
        delay_samples: delay,
        limits,
        safety,
        ..Options::default()
    };
    let h = Haptic::<f64>::try_new(p, &limits, kind).unwrap();
    ClosedLoop::new(p, config, Law::Haptic(h), ex, seed, o).unwrap()
}

struct Detection {
    name: &'static str,
    onset: usize,
    /// The first period the unguarded command reaches the limit.
    saturated: usize,
    tripped: usize,
    zero: usize,
    peak_before: f64,
}

fn detect(name: &'static str, p: &Params, kind: Kind, delay: u8) -> Detection {
    let n = 3000;
    let mut off = sim(
        p,
        kind,
        Config::Impedance,
        MULTISINE,
        delay,
        SafetyConfig::OFF,
        1,
    );
    let bare: Vec<Sample> = (0..n).map(|_| off.step()).collect();
    let onset = (1..n)
        .find(|&k| (bare[k].m_mot - bare[k - 1].m_mot).abs() > 1.0)
        .unwrap_or_else(|| panic!("{name}: the unguarded run must limit-cycle"));
    let saturated = (onset..n)
        .find(|&k| bare[k].m_mot.abs() >= 7.5 - Limits::SENSO_QUANTUM)
        .unwrap_or(n);
    let mut on = sim(
        p,
        kind,
        Config::Impedance,
        MULTISINE,
        delay,
        Options::SAFETY,
        1,
    );
    let run: Vec<Sample> = (0..n).map(|_| on.step()).collect();
    let tripped = run
        .iter()
        .position(|s| s.fault == 1.0)
        .unwrap_or_else(|| panic!("{name}: not detected"));
    let f = on.guard().fault().unwrap();
    assert_eq!(f.reason, FaultReason::LimitCycle, "{name}");
    // Before the trip the guarded run is the unguarded one, bit for bit.
    assert_eq!(run[tripped - 1].m_mot, bare[tripped - 1].m_mot, "{name}");
    let zero = (tripped..n)
        .find(|&k| run[k..].iter().all(|s| s.m_mot_applied == 0.0))
        .unwrap();
    let peak_before = run[..tripped]
        .iter()
        .map(|s| s.m_mot.abs())
        .fold(0.0, f64::max);
    Detection {
        name,
        onset,
        saturated,
        tripped,
        zero,
        peak_before,
    }
}

#[test]
fn delayed_limit_cycles_are_latched_within_100_ms_and_ramped_to_zero() {
    let p = unrobust_torque();
    let mut stiff = Params::chugh2018();
    stiff.gains.position.kd *= 3.0;
    let cases = [
        detect(
            "torque, chugh2018 gains of issue 16, d = 1",
            &p,
            Kind::Torque,
            1,
        ),
        detect(
            "open loop, start, d = 1",
            &Params::start(),
            Kind::OpenLoop,
            1,
        ),
        detect(
            "position, chugh2018 with 3 K_d, d = 1",
            &stiff,
            Kind::Position,
            1,
        ),
    ];
    let mut json = String::from("{\"detections\": [");
    for (i, d) in cases.iter().enumerate() {
        let detect_ms = d.tripped as i64 - d.onset as i64;
        let ramp_ms = d.zero - d.tripped;
        let after_sat = d.tripped as i64 - d.saturated as i64;
        println!(
            "{}: onset {} ms, saturated {} ms, latched {} ms (+{detect_ms} ms after the onset, {after_sat:+} ms after saturating), M_mot applied 0 from {} ms (+{ramp_ms} ms); peak before {:.2} Nm",
            d.name, d.onset, d.saturated, d.tripped, d.zero, d.peak_before
        );
        // The case and the open loop from the first 1 Nm step; a
        // slowly growing cycle (the position case) from its first
        // saturated period.
        if i < 2 {
            assert!(detect_ms <= 100, "{}: {detect_ms} ms", d.name);
        }
        assert!(
            after_sat <= 100,
            "{}: {after_sat} ms after saturating",
            d.name
        );
        // |M_mot| ≤ 7.5 Nm at 100 Nm/s: 75 periods, one more for the
        // command delay, one for the last partial step.
        assert!(ramp_ms <= 77, "{}: {ramp_ms} ms", d.name);
        if i > 0 {
            json.push_str(", ");
        }
        let _ = write!(
            json,
            "{{\"case\": \"{}\", \"onset_ms\": {}, \"saturated_ms\": {}, \"latched_ms\": {}, \"detect_ms\": {detect_ms}, \"zero_ms\": {}, \"peak_nm\": {}}}",
            d.name, d.onset, d.saturated, d.tripped, d.zero, d.peak_before
        );
    }
    json.push_str("]}\n");
    std::fs::write(out_dir().join("limit_cycle.json"), json).unwrap();
}

/// One healthy case: the configuration and the driver's manoeuvre.
fn healthy_cases() -> Vec<(&'static str, Config, Excitation)> {
    vec![
        (
            "hands off, rest",
            Config::HandsOff,
            Excitation::Step {
                amplitude: 0.0,
                t0: 0.0,
            },
        ),
        (
            "hands off, multisine 0.3 Nm to 10 Hz",
            Config::HandsOff,
            Excitation::Multisine {
                rms: 0.3,
                f0: 0.2,
                f1: 10.0,
                tones: 40,
            },
        ),
        (
            "rigid, multisine 0.3 Nm to 10 Hz",
            Config::Rigid,
            Excitation::Multisine {
                rms: 0.3,
                f0: 0.2,
                f1: 10.0,
                tones: 40,
            },
        ),
        (
            "rigid, 3 Nm step",
            Config::Rigid,
            Excitation::Step {
                amplitude: 3.0,
                t0: 0.5,
            },
        ),
        (
            "impedance, multisine 0.05 rad to 10 Hz",
            Config::Impedance,
            MULTISINE,
        ),
        (
            "impedance, chirp 0.05 rad 0.1-10 Hz",
            Config::Impedance,
            Excitation::Chirp {
                amplitude: 0.05,
                f0: 0.1,
                f1: 10.0,
                duration: 8.0,
            },
        ),
        (
            "impedance, fast step 0.3 rad",
            Config::Impedance,
            Excitation::Step {
                amplitude: 0.3,
                t0: 0.5,
            },
        ),
        (
            "impedance, into saturation (1 rad at 0.5 Hz)",
            Config::Impedance,
            Excitation::Sine {
                amplitude: 1.0,
                hz: 0.5,
            },
        ),
        (
            "impedance, noise 0.1 rad below 3 Hz",
            Config::Impedance,
            Excitation::Noise {
                rms: 0.1,
                cutoff_hz: 3.0,
            },
        ),
    ]
}

/// The healthy catalogue's parameters: the preset, except that the `start`
/// preset's torque gains `K_p,M = 1, K_i,M = 110` are *marginally unstable*
/// at 1 kHz (|z| = 1.00005, the torque module docs) and grow into a true
/// limit cycle within seconds (see the next test): its torque loop runs at
/// `K_p,M = 0.7` as in the controller tests.
fn healthy_params(preset: &str, kind: Kind) -> Params {
    let mut p = Params::preset(preset).unwrap();
    if preset == "start" && kind == Kind::Torque {
        p.gains.torque.kp = 0.7;
    }
    p
}

/// The `start` torque gains at 1 kHz without delay: a slowly growing
/// ~150 Hz mode the monitor latches once it is a limit cycle.
#[test]
fn the_marginal_start_torque_gains_are_latched_too() {
    let p = Params::start();
    let mut cl = sim(
        &p,
        Kind::Torque,
        Config::Impedance,
        MULTISINE,
        0,
        Options::SAFETY,
        3,
    );
    let at = (0..8000).map(|_| cl.step()).position(|s| s.fault != 0.0);
    println!("start preset, torque K_p,M = 1, no delay: latched at {at:?} ms");
    assert!(at.is_some());
    assert_eq!(cl.guard().fault().unwrap().reason, FaultReason::LimitCycle);
}

#[test]
fn no_false_trip_over_the_healthy_catalogue() {
    let seconds = 8.0;
    let mut runs = 0;
    let mut trips = Vec::new();
    let (mut worst_u, mut worst_tb, mut worst_du) = (0.0f64, 0.0f64, 0.0f64);
    let mut table = String::from("| preset | controller | case | max RMS above 40 Hz M_mot / M_tb [Nm] |\n|---|---|---|---|\n");
    for preset in ["start", "chugh2018"] {
        for kind in Kind::ALL {
            let p = healthy_params(preset, kind);
            for (name, config, ex) in healthy_cases() {
                let mut cl = sim(&p, kind, config, ex, 0, Options::SAFETY, 3);
                let (mut mu, mut mt, mut prev) = (0.0f64, 0.0f64, 0.0f64);
                for _ in 0..(seconds / p.ts) as usize {
                    let s = cl.step();
                    let (u, t) = cl.guard().monitor().unwrap().rms();
                    mu = mu.max(u);
                    mt = mt.max(t);
                    worst_du = worst_du.max((s.m_mot - prev).abs());
                    prev = s.m_mot;
                    if s.fault != 0.0 {
                        trips.push(format!(
                            "{preset} {kind} {name} at {} s: {:?}",
                            s.t,
                            cl.guard().fault()
                        ));
                        break;
                    }
                }
                runs += 1;
                worst_u = worst_u.max(mu);
                worst_tb = worst_tb.max(mt);
                let _ = writeln!(table, "| {preset} | {kind} | {name} | {mu:.3} / {mt:.3} |");
            }
        }
    }
    println!("{table}");
    println!(
        "{runs} healthy runs of {seconds} s: {} trips; worst RMS above the corner M_mot {worst_u:.3} Nm, M_tb {worst_tb:.3} Nm (thresholds 3.0 / 4.5); largest |ΔM_mot| per period {worst_du:.3} Nm",
        trips.len()
    );
    let json = format!(
        "{{\"runs\": {runs}, \"seconds\": {seconds}, \"trips\": {}, \"worst_rms_command_nm\": {worst_u}, \"worst_rms_m_tb_nm\": {worst_tb}, \"worst_step_nm\": {worst_du}}}\n",
        trips.len()
    );
    std::fs::write(out_dir().join("limit_cycle_healthy.json"), json).unwrap();
    assert!(trips.is_empty(), "{trips:#?}");
}
