//! `sbw demo`: the main job on built-in defaults — the three haptic
//! controllers against the same driver manoeuvre, compared on how well the
//! motor renders the steering-feel reference (the paper's Fig. 6).
//!
//! The manoeuvre: hands on with the arm impedance (4), the driver's
//! intended angle a 40-tone multisine 0.2–10 Hz (0.05 rad RMS, seeded),
//! 60 s at 1 kHz, 10 ZOH sub-steps per period, the rig's sensor
//! quantisation. Each controller runs through the CAN protocol: the
//! SENSO-Wheel driver, the E2E-protected torque sensor and the supervisor
//! on the in-process virtual bus against the virtual SENSO-Wheel (the
//! drive takes each command one sub-step, 0.1 ms, after it was sent; see
//! `sbw_can::hil`). `--direct` runs the direct simulation instead, no bus:
//! the default [`Scenario`] (that of `sbw simulate`) with the controller
//! and seed 1. Each run is logged to `DIR/demo-<controller>.mcap`.

use std::path::PathBuf;

use clap::Args;
use sbw::analysis::sim;
use sbw::can::driver::DriveKind;

use super::run::{hil_session, hil_trace, Timing, RIG_EXCITATION};
use super::simulate::{build, run_loop, write_log};
use super::{load_params_or, Error};
use sbw::analysis::sim::scenario::{ControllerChoice, ExcitationKind, ExcitationSpec};
use sbw::analysis::sim::Scenario;
use sbw::core::control::Kind;
use sbw::core::plant::Config;

/// `sbw demo [--params FILE | --preset NAME] [--duration S] [--out-dir DIR]`
#[derive(Args)]
pub struct DemoArgs {
    /// Built-in preset name (default `rig`, robust at one sample of bus delay).
    #[arg(long)]
    preset: Option<String>,
    /// Parameter file (TOML).
    #[arg(long)]
    params: Option<PathBuf>,
    /// Simulated time per controller [s].
    #[arg(long, default_value_t = 60.0, allow_negative_numbers = true)]
    duration: f64,
    /// Where the logs go (created if missing).
    #[arg(long, default_value = "sbw-demo")]
    out_dir: PathBuf,
    /// Do not write logs.
    #[arg(long)]
    no_logs: bool,
    /// Simulate directly (no CAN bus, no drive protocol).
    #[arg(long)]
    direct: bool,
}

fn fmt_dev(b: &sim::BandDeviation) -> String {
    if b.mag_db.is_nan() {
        format!("{:>13}", "—")
    } else {
        format!("{:4.2} dB {:4.1}°", b.mag_db, b.phase_deg)
    }
}

/// The comparison table, then R8's verdict computed from it.
fn print_table(rows: &[(&str, sim::Metrics)]) {
    for (title, pick) in [
        (
            "M_tb → ω_mot vs s·G_ref (Fig. 6b)",
            (|m: &sim::Metrics| m.omega) as fn(&sim::Metrics) -> [sim::BandDeviation; 3],
        ),
        ("M_tb → θ_mot vs G_ref (Fig. 6a)", |m: &sim::Metrics| {
            m.theta
        }),
    ] {
        println!("{title}");
        println!(
            "{:<9} {:>7} | {:>13} {:>13} {:>13} | {:>9} {:>8} {:>6}",
            "control", "bounded", "0.2–2 Hz", "2–5 Hz", "5–10 Hz", "RMS err", "peak", "sat"
        );
        println!(
            "{:<9} {:>7} | {:>13} {:>13} {:>13} | {:>9} {:>8} {:>6}",
            "", "", "", "", "", "[% ref]", "[Nm]", "[%]"
        );
        for (name, m) in rows {
            let b = pick(m);
            let bounded = m.finite && !m.faulted && m.saturation_fraction < 0.01;
            println!(
                "{:<9} {:>7} | {} {} {} | {:>9.1} {:>8.2} {:>6.2}",
                name,
                if bounded { "yes" } else { "NO" },
                fmt_dev(&b[0]),
                fmt_dev(&b[1]),
                fmt_dev(&b[2]),
                100.0 * m.rms_tracking_error / m.rms_reference,
                m.peak_torque,
                100.0 * m.saturation_fraction
            );
        }
        println!();
    }
    println!(
        "Deviations: RMS over the bins with coherence ≥ 0.95 (magnitude |dB|, phase degrees)."
    );
    println!("RMS err: θ_mot − G_ref·M_tb in the time domain, in % of the reference angle.");
    // R8 on the simulated data, in its three parts (the reproduction
    // table's, docs/reproduction.md): ω_mot over the driver's excitation
    // range above 2 Hz (the 2–5 Hz band) in (a) magnitude and (b) magnitude
    // and phase, and (c) the time-domain tracking error; each ordered
    // open > position > torque.
    let get = |name: &str, f: fn(&sim::Metrics) -> f64| {
        rows.iter()
            .find(|(n, _)| *n == name)
            .map_or(f64::NAN, |(_, m)| f(m))
    };
    type Part = (&'static str, fn(&sim::Metrics) -> f64, &'static str);
    let parts: [Part; 3] = [
        ("(a) ω_mot 2–5 Hz magnitude", |m| m.omega[1].mag_db, "dB"),
        (
            "(b) ω_mot 2–5 Hz magnitude and phase",
            |m| {
                let d = &m.omega[1];
                let l = d.mag_db * core::f64::consts::LN_10 / 20.0;
                (l * l + d.phase_deg.to_radians().powi(2)).sqrt()
            },
            "",
        ),
        (
            "(c) time-domain tracking error",
            |m| 100.0 * m.rms_tracking_error / m.rms_reference,
            "%",
        ),
    ];
    println!();
    let mut held = 0;
    for (what, f, unit) in parts {
        let (o, t, q) = (get("open", f), get("torque", f), get("position", f));
        let holds = t < q && q < o;
        held += usize::from(holds);
        println!(
            "R8 {what}: open {o:.2}, position {q:.2}, torque {t:.2} {unit} → {}",
            if holds { "holds" } else { "does NOT hold" }
        );
    }
    println!(
        "R8 (closed loop tracks better than open loop, torque best): {}",
        match held {
            3 => "met",
            0 => "not met",
            _ => "partly met",
        }
    );
}

/// Run the demo.
pub fn run(args: &DemoArgs) -> Result<(), Error> {
    if !(args.duration >= 10.0 && args.duration <= 3600.0) {
        return Err(format!(
            "--duration must be in [10, 3600] s (the 0.2 Hz band needs 10 s), got {}",
            args.duration
        )
        .into());
    }
    let p = load_params_or(
        args.params.as_deref(),
        args.preset.as_deref(),
        sbw::core::params::RIG_PRESET,
    )?;
    if !args.no_logs {
        std::fs::create_dir_all(&args.out_dir).map_err(|e| {
            format!(
                "{}: cannot create log directory: {e}",
                args.out_dir.display()
            )
        })?;
    }
    println!(
        "sbw demo — {} s per controller, hands on (arm impedance), multisine 0.2–10 Hz, {}, {}",
        args.duration,
        if args.direct {
            "direct simulation"
        } else {
            "over the virtual CAN bus (SENSO-Wheel protocol, E2E torque sensor)"
        },
        args.params
            .as_ref()
            .map(|f| f.display().to_string())
            .unwrap_or_else(|| format!(
                "preset `{}`",
                args.preset
                    .as_deref()
                    .unwrap_or(sbw::core::params::RIG_PRESET)
            ))
    );
    println!();
    let mut rows = Vec::new();
    let mut logs = Vec::new();
    for controller in ControllerChoice::HAPTIC {
        let scenario = Scenario {
            controller,
            config: Config::Impedance,
            excitation: ExcitationSpec::new(ExcitationKind::Multisine),
            duration: args.duration,
            seed: 1,
            ..Scenario::default()
        };
        let name = controller.name();
        let periods = scenario.periods(p.ts);
        let trace = if args.direct {
            let mut loop_ = build(&scenario, &p)?;
            run_loop(&mut loop_, periods, name)
        } else {
            let kind = controller.kind().unwrap_or(Kind::Torque);
            let (mut s, clock) = hil_session(
                &p,
                kind,
                DriveKind::SensoWheel,
                1,
                RIG_EXCITATION,
                1,
                &Timing::default(),
            )?;
            let (trace, fault) = hil_trace(&mut s, &clock, periods);
            if let Some(f) = fault {
                eprintln!("{name}: the supervisor latched a fault: {f}");
            }
            s.stop()?;
            trace
        };
        let m = sim::metrics(&trace, &p)?;
        if !args.no_logs {
            let path = args.out_dir.join(format!("demo-{name}.mcap"));
            let meta = [
                ("controller", name.to_string()),
                ("config", "impedance".to_string()),
                ("excitation", "multisine 0.2-10 Hz".to_string()),
                (
                    "bus",
                    if args.direct {
                        "none (direct simulation)"
                    } else {
                        "virtual, SENSO-Wheel"
                    }
                    .to_string(),
                ),
                ("seed", "1".to_string()),
                ("params_toml", p.to_toml()),
                ("sbw_version", env!("CARGO_PKG_VERSION").to_string()),
            ];
            write_log(&path, &trace, &meta)?;
            logs.push(path);
        }
        rows.push((name, m));
    }
    print_table(&rows);
    if !logs.is_empty() {
        println!();
        println!("logs (MCAP, open in Foxglove):");
        for l in logs {
            println!("  {}", l.display());
        }
    }
    Ok(())
}
