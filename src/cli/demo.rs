//! `sbw demo`: the main job on built-in defaults — the three haptic
//! controllers against the same driver manoeuvre, compared on how well the
//! motor renders the steering-feel reference (the paper's Fig. 6).
//!
//! The manoeuvre: hands on with the arm impedance (4), the driver's
//! intended angle a 40-tone multisine 0.2–10 Hz (0.05 rad RMS, seeded),
//! 60 s at 1 kHz, 10 ZOH sub-steps per period, the rig's sensor
//! quantisation. Each run is logged to `DIR/demo-<controller>.mcap`.

use std::path::PathBuf;

use clap::Args;
use sbw::core::sim;

use super::simulate::{
    build, run_loop, write_log, ConfigArg, ControllerArg, ExcitationArg, SimulateArgs,
};
use super::{load_params, Error};

/// `sbw demo [--params FILE | --preset NAME] [--duration S] [--out-dir DIR]`
#[derive(Args)]
pub struct DemoArgs {
    /// Built-in preset name (default `start`).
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
}

fn fmt_dev(mag: f64, phase: f64) -> String {
    if mag.is_nan() {
        "     —       ".to_string()
    } else {
        format!("{mag:4.2} dB {phase:4.1}°")
    }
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
    let p = load_params(args.params.as_deref(), args.preset.as_deref())?;
    if !args.no_logs {
        std::fs::create_dir_all(&args.out_dir).map_err(|e| {
            format!(
                "{}: cannot create log directory: {e}",
                args.out_dir.display()
            )
        })?;
    }
    println!(
        "sbw demo — {} s per controller, hands on (arm impedance), multisine 0.2–10 Hz, {}",
        args.duration,
        args.params
            .as_ref()
            .map(|f| f.display().to_string())
            .unwrap_or_else(|| format!("preset `{}`", args.preset.as_deref().unwrap_or("start")))
    );
    println!();
    println!(
        "{:<9} {:>7} | {:^27} | {:^27} | {:>9} {:>8} {:>6}",
        "", "", "M_tb → θ_mot vs G_ref", "M_tb → ω_mot vs s·G_ref", "RMS err", "peak", "sat"
    );
    println!(
        "{:<9} {:>7} | {:>13} {:>13} | {:>13} {:>13} | {:>9} {:>8} {:>6}",
        "control",
        "bounded",
        "0.2–2 Hz",
        "2–10 Hz",
        "0.2–2 Hz",
        "2–10 Hz",
        "[% ref]",
        "[Nm]",
        "[%]"
    );
    let mut logs = Vec::new();
    for controller in [
        ControllerArg::Open,
        ControllerArg::Torque,
        ControllerArg::Position,
    ] {
        let a = SimulateArgs {
            controller,
            config: ConfigArg::Impedance,
            excitation: ExcitationArg::Multisine,
            duration: args.duration,
            amplitude: None,
            hz: 2.0,
            f0: 0.2,
            f1: 10.0,
            params: None,
            preset: None,
            seed: 1,
            delay: 0,
            oversampling: 10,
            quantise: false,
            torque_noise: 0.0,
            c_ref: 0.0,
            k_ref: 0.0,
            out: None,
        };
        let mut loop_ = build(&a, &p)?;
        let periods = (args.duration / p.ts).round() as usize;
        let trace = run_loop(&mut loop_, periods, controller_name(controller));
        let m = sim::metrics(&trace, &p)?;
        // Above 2 Hz: combine the 2–5 and 5–10 Hz bands (RMS over both).
        let hi = |b: &[sim::BandDeviation; 3]| {
            let n = (b[1].bins + b[2].bins).max(1) as f64;
            let sq = |x: f64| if x.is_nan() { 0.0 } else { x * x };
            (
                ((sq(b[1].mag_db) * b[1].bins as f64 + sq(b[2].mag_db) * b[2].bins as f64) / n)
                    .sqrt(),
                ((sq(b[1].phase_deg) * b[1].bins as f64 + sq(b[2].phase_deg) * b[2].bins as f64)
                    / n)
                    .sqrt(),
            )
        };
        let (th_hi, om_hi) = (hi(&m.theta), hi(&m.omega));
        let bounded = m.finite && !m.faulted && m.saturation_fraction < 0.01;
        println!(
            "{:<9} {:>7} | {:>13} {:>13} | {:>13} {:>13} | {:>9.1} {:>8.2} {:>6.2}",
            controller_name(controller),
            if bounded { "yes" } else { "NO" },
            fmt_dev(m.theta[0].mag_db, m.theta[0].phase_deg),
            fmt_dev(th_hi.0, th_hi.1),
            fmt_dev(m.omega[0].mag_db, m.omega[0].phase_deg),
            fmt_dev(om_hi.0, om_hi.1),
            100.0 * m.rms_tracking_error / m.rms_reference,
            m.peak_torque,
            100.0 * m.saturation_fraction
        );
        if !args.no_logs {
            let path = args
                .out_dir
                .join(format!("demo-{}.mcap", controller_name(controller)));
            let meta = [
                ("controller", controller_name(controller).to_string()),
                ("config", "impedance".to_string()),
                ("excitation", "multisine 0.2-10 Hz".to_string()),
                ("seed", "1".to_string()),
                ("params_toml", p.to_toml()),
                ("sbw_version", env!("CARGO_PKG_VERSION").to_string()),
            ];
            write_log(&path, &trace, &meta)?;
            logs.push(path);
        }
    }
    println!();
    println!(
        "Deviations are RMS over the bins with coherence ≥ 0.95 (magnitude |dB|, phase degrees);"
    );
    println!("RMS err is θ_mot − G_ref·M_tb in the time domain, in % of the reference angle.");
    if !logs.is_empty() {
        println!();
        println!("logs (MCAP, open in Foxglove):");
        for l in logs {
            println!("  {}", l.display());
        }
    }
    Ok(())
}

fn controller_name(c: ControllerArg) -> &'static str {
    match c {
        ControllerArg::Open => "open",
        ControllerArg::Torque => "torque",
        ControllerArg::Position => "position",
        ControllerArg::None => "none",
        ControllerArg::Reference => "reference",
        ControllerArg::Motor => "motor",
    }
}
