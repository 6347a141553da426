//! `sbw simulate`: one closed-loop run with a virtual driver, written to an
//! MCAP or CSV log, with its figures of merit.
//!
//! The options become a [`Scenario`] ([`scenario`]), which checks them and
//! builds the closed loop; [`cli_error`] words a rejected value as the
//! option that gave it (`--f0 must be in …`). [`run_loop`] steps the loop
//! with a progress bar on a terminal, [`write_log`] writes the trace.
//! With `--realtime` the same loop is paced to the wall clock instead and
//! its log goes through the logger thread, and `--live` serves it to the
//! Foxglove app ([`paced_sim`](super::paced_sim)); without `--realtime`
//! nothing of that runs (the output is that of before, bit for bit).

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use clap::{Args, ValueEnum};
use sbw::analysis::sim::scenario::{
    ControllerChoice, ExcitationKind, ExcitationSpec, Field, ScenarioError,
};
use sbw::analysis::sim::{self, ClosedLoop, Metrics, Options, Scenario, Trace, CHANNELS};
use sbw::can::log::{Channel, Log};
use sbw::core::control::Limits;
use sbw::core::params::Params;
use sbw::core::plant::Config;

use super::{load_params, Error};

/// A `--controller` parser over [`ControllerChoice`]'s `FromStr`, offering
/// `choices` with their descriptions.
pub fn controller_parser(
    choices: &'static [ControllerChoice],
) -> impl TypedValueParser<Value = ControllerChoice> {
    PossibleValuesParser::new(
        choices
            .iter()
            .map(|c| PossibleValue::new(c.name()).help(c.describe())),
    )
    .try_map(|s| s.parse::<ControllerChoice>())
}

/// The `--excitation` parser over [`ExcitationKind`]'s `FromStr`.
fn excitation_parser() -> impl TypedValueParser<Value = ExcitationKind> {
    PossibleValuesParser::new(ExcitationKind::ALL.iter().map(|k| {
        PossibleValue::new(k.name()).help(match k {
            ExcitationKind::Step => "Step at 0.5 s",
            ExcitationKind::Sine => "Sine at --hz",
            ExcitationKind::Chirp => "Logarithmic chirp --f0 → --f1 over the run",
            ExcitationKind::Multisine => "Multisine in [--f0, --f1], seeded phases",
            ExcitationKind::Noise => "Band-limited noise up to --f1",
        })
    }))
    .try_map(|s| s.parse::<ExcitationKind>())
}

/// A name with its first letter in upper case (`torque` → `Torque`).
fn title(name: &str) -> String {
    let mut c = name.chars();
    c.next()
        .map(|f| f.to_uppercase().chain(c).collect())
        .unwrap_or_default()
}

/// The plant configuration.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ConfigArg {
    /// Wheel alone.
    HandsOff,
    /// Arm inertia rigidly on the wheel, M_arm exogenous.
    Rigid,
    /// Arm impedance (4) driven by the intended angle.
    Impedance,
}

impl From<ConfigArg> for Config {
    fn from(c: ConfigArg) -> Self {
        match c {
            ConfigArg::HandsOff => Config::HandsOff,
            ConfigArg::Rigid => Config::Rigid,
            ConfigArg::Impedance => Config::Impedance,
        }
    }
}

/// `sbw simulate …`
#[derive(Args, Debug)]
pub struct SimulateArgs {
    /// Control law.
    #[arg(long, value_parser = controller_parser(&ControllerChoice::ALL), default_value = "torque")]
    pub controller: ControllerChoice,
    /// Plant configuration.
    #[arg(long, value_enum, default_value_t = ConfigArg::Impedance)]
    pub config: ConfigArg,
    /// Driver manoeuvre.
    #[arg(long, value_parser = excitation_parser(), default_value = "multisine")]
    pub excitation: ExcitationKind,
    /// Simulated time [s].
    #[arg(long, default_value_t = 60.0, allow_negative_numbers = true)]
    pub duration: f64,
    /// Amplitude (RMS for multisine and noise): rad for `impedance`, Nm
    /// otherwise. Default 0.05 rad / 1 Nm / 0.3 Nm (motor).
    #[arg(long, allow_negative_numbers = true)]
    pub amplitude: Option<f64>,
    /// Sine frequency [Hz].
    #[arg(long, default_value_t = 2.0, allow_negative_numbers = true)]
    pub hz: f64,
    /// Lowest excitation frequency [Hz].
    #[arg(long, default_value_t = 0.2, allow_negative_numbers = true)]
    pub f0: f64,
    /// Highest excitation frequency [Hz].
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    pub f1: f64,
    /// Parameter file (TOML).
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Built-in preset (default `chugh2018`).
    #[arg(long)]
    pub preset: Option<String>,
    /// Seed of the excitation and sensor noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// One-sample transport delay between command and actuation (0 or 1).
    #[arg(long, default_value_t = 0)]
    pub delay: u8,
    /// ZOH sub-steps per 1 ms period.
    #[arg(long, default_value_t = 10)]
    pub oversampling: u32,
    /// Quantise the command to the drive's 0.03 Nm.
    #[arg(long)]
    pub quantise: bool,
    /// Torque-sensor white noise, standard deviation [Nm].
    #[arg(long, default_value_t = 0.0)]
    pub torque_noise: f64,
    /// Reference-law stiffness c_ref [Nm/rad] (`--controller reference`).
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    pub c_ref: f64,
    /// Reference-law damping k_ref [Nms/rad] (`--controller reference`).
    #[arg(long, default_value_t = 0.5, allow_negative_numbers = true)]
    pub k_ref: f64,
    /// Log file: `.mcap`, `.csv` or `.mf4` (ASAM MDF 4).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Pace the loop to the wall clock: one period per sample period at
    /// absolute deadlines on the monotonic clock (best-effort real time),
    /// reporting missed deadlines and the wake-up lateness as `sbw run
    /// --realtime` does. The same values as without it (same seed); the
    /// log then goes through the logger thread and adds the `/latency`
    /// topic.
    #[arg(long)]
    pub realtime: bool,
    /// Serve the simulated run's channels live over the Foxglove WebSocket
    /// protocol on ADDR (default 127.0.0.1:8765), as `sbw run --live`
    /// does: try the live view without hardware. Needs `--realtime`.
    #[cfg(feature = "live")]
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = super::live::DEFAULT_ADDR)]
    pub live: Option<String>,
}

/// The command-line option of a field.
fn flag(field: Field) -> &'static str {
    match field {
        Field::Duration | Field::SweepDuration => "duration",
        Field::Oversampling => "oversampling",
        Field::DelaySamples => "delay",
        Field::TorqueNoise => "torque-noise",
        Field::CRef => "c-ref",
        Field::KRef => "k-ref",
        Field::Amplitude | Field::Rms => "amplitude",
        Field::Hz => "hz",
        Field::F0 => "f0",
        Field::F1 | Field::CutoffHz => "f1",
        // Not options of `sbw simulate`.
        other => other.name(),
    }
}

/// A rejected scenario in the words of the command line.
pub fn cli_error(e: ScenarioError) -> Error {
    match e {
        ScenarioError::Range {
            field: Field::Oversampling,
            got,
            ..
        } => format!("--oversampling must be in 1..=1000, got {got}"),
        ScenarioError::Range {
            field: Field::DelaySamples,
            got,
            ..
        } => format!("--delay must be 0 or 1, got {got}"),
        ScenarioError::Range { field, lo, hi, got } => {
            format!("--{} must be in [{lo}, {hi}], got {got}", flag(field))
        }
        ScenarioError::Band { f0, f1 } => {
            format!("--f1 ({f1} Hz) must not be below --f0 ({f0} Hz)")
        }
        ScenarioError::MotorNeedsHandsOff { .. } => {
            "--controller motor is the hands-off motor-excitation test: use --config hands-off"
                .to_owned()
        }
        other => other.to_string(),
    }
    .into()
}

/// The scenario of the arguments: `--hz` is the sine's, `--f1` also the
/// noise corner; `--f0` and `--f1` are checked whatever the excitation.
pub fn scenario(a: &SimulateArgs) -> Scenario {
    let mut limits = Limits::default();
    if a.quantise {
        limits.quantum = Some(Limits::SENSO_QUANTUM);
    }
    let mut options = Options {
        oversampling: a.oversampling,
        delay_samples: a.delay,
        limits,
        ..Options::default()
    };
    options.sensors.torque_noise = a.torque_noise;
    let kind = a.excitation;
    let reference = a.controller == ControllerChoice::Reference;
    Scenario {
        controller: a.controller,
        config: a.config.into(),
        excitation: ExcitationSpec {
            amplitude: a.amplitude,
            f0: Some(a.f0),
            f1: Some(a.f1),
            hz: (kind == ExcitationKind::Sine).then_some(a.hz),
            cutoff_hz: (kind == ExcitationKind::Noise).then_some(a.f1),
            ..ExcitationSpec::new(kind)
        },
        duration: a.duration,
        seed: a.seed,
        options,
        c_ref: reference.then_some(a.c_ref),
        k_ref: reference.then_some(a.k_ref),
    }
}

/// Build the closed loop of a scenario, errors in the words of the
/// command line.
pub fn build(s: &Scenario, p: &Params) -> Result<ClosedLoop<f64>, Error> {
    s.build(p).map_err(cli_error)
}

/// Run with a progress bar on a terminal for runs longer than a second of
/// wall time (estimated: more than 200 000 periods).
pub fn run_loop(sim: &mut ClosedLoop<f64>, periods: usize, label: &str) -> Trace {
    let show = periods > 200_000 && std::io::stderr().is_terminal();
    sim::run(
        sim,
        periods,
        |_, _| {},
        |done, total| {
            if show && (done % 20_000 == 0 || done == total) {
                let frac = done as f64 / total as f64;
                let bar = (frac * 30.0) as usize;
                eprint!(
                    "\r{label} [{}{}] {:3.0} %",
                    "#".repeat(bar),
                    ".".repeat(30 - bar),
                    frac * 100.0
                );
                if done == total {
                    eprintln!();
                }
                let _ = std::io::stderr().flush();
            }
        },
    )
}

/// Write a trace to `.mcap`, `.csv` or `.mf4`, always calling `finish()`.
pub fn write_log(path: &Path, trace: &Trace, metadata: &[(&str, String)]) -> Result<(), Error> {
    let channels: Vec<Channel> = CHANNELS.iter().map(|(t, f)| Channel::new(t, f)).collect();
    let mut log = Log::create(path, &channels, metadata)?;
    let mut row = Vec::with_capacity(8);
    for k in 0..trace.len() {
        let mut col = 0;
        for (ci, (_, fields)) in CHANNELS.iter().enumerate() {
            row.clear();
            row.extend((0..fields.len()).map(|j| trace.columns[col + j][k]));
            col += fields.len();
            log.write(trace.t[k], ci, &row)?;
        }
    }
    log.finish()?;
    Ok(())
}

/// Print the metrics of one run.
pub fn print_metrics(m: &Metrics) {
    println!("  tracking M_tb → θ_mot vs G_ref     |dB| / phase° (bins)");
    for (t, o) in m.theta.iter().zip(&m.omega) {
        println!(
            "    {:>4.1}–{:<4.1} Hz   θ: {:6.2} dB {:6.1}° ({:3})   ω: {:6.2} dB {:6.1}° ({:3})",
            t.f_lo, t.f_hi, t.mag_db, t.phase_deg, t.bins, o.mag_db, o.phase_deg, o.bins
        );
    }
    println!(
        "  RMS tracking error {:.3e} rad ({:.1} % of the reference)",
        m.rms_tracking_error,
        100.0 * m.rms_tracking_error / m.rms_reference
    );
    println!(
        "  motor torque: peak {:.3} Nm, RMS {:.3} Nm, saturated {:.2} % of periods",
        m.peak_torque,
        m.rms_torque,
        100.0 * m.saturation_fraction
    );
    println!(
        "  command above {} Hz: {:.4} Nm RMS; steady-state peak (after {} s) {:.3} Nm",
        sbw::analysis::sim::metrics::HF_HZ,
        m.hf_command_rms,
        sbw::analysis::sim::metrics::SETTLE_S,
        m.steady_peak_torque
    );
    println!(
        "  fault latched: {}, all signals finite: {}",
        m.faulted, m.finite
    );
}

/// The log's metadata of a run.
fn metadata(a: &SimulateArgs, p: &Params) -> Vec<(&'static str, String)> {
    let mut meta = vec![
        ("controller", a.controller.name().to_string()),
        ("config", format!("{:?}", a.config).to_lowercase()),
        ("excitation", a.excitation.name().to_string()),
        ("seed", a.seed.to_string()),
        // What `sbw identify` needs to model the run: the transport
        // delay of the command, and the known law of test (b) (6).
        ("delay_samples", a.delay.to_string()),
        ("oversampling", a.oversampling.to_string()),
        ("quantise", a.quantise.to_string()),
        ("torque_noise", a.torque_noise.to_string()),
        ("duration_s", a.duration.to_string()),
        ("params_toml", p.to_toml()),
        ("sbw_version", env!("CARGO_PKG_VERSION").to_string()),
    ];
    if a.controller == ControllerChoice::Reference {
        meta.push(("c_ref", a.c_ref.to_string()));
        meta.push(("k_ref", a.k_ref.to_string()));
    }
    meta
}

/// Run `sbw simulate`.
pub fn run(a: &SimulateArgs) -> Result<(), Error> {
    let p = load_params(a.params.as_deref(), a.preset.as_deref())?;
    let mut s = scenario(a);
    // The limit-cycle monitor: the file's `[safety.limit_cycle]`, else the
    // default. No soft start: the simulated loop starts at rest with its
    // states consistent (the file's `[safety.soft_start]` is for `sbw run`).
    s.options.safety.limit_cycle =
        super::preflight::safety_or(a.params.as_deref(), p.ts, Options::SAFETY)?.limit_cycle;
    let mut sim = build(&s, &p)?;
    let periods = s.periods(p.ts);
    let meta = metadata(a, &p);
    #[cfg(feature = "live")]
    let live_addr = a.live.as_deref();
    #[cfg(not(feature = "live"))]
    let live_addr: Option<&str> = None;
    if live_addr.is_some() && !a.realtime {
        // As fast as it can, a minute of simulated time passes in well
        // under a second: nothing a viewer could follow.
        return Err("--live needs --realtime (the run as fast as it can is over before a viewer could follow it): use `sbw simulate --realtime --live`".into());
    }
    let mut paced = None;
    let trace = if a.realtime {
        let period = std::time::Duration::from_secs_f64(p.ts);
        #[cfg(feature = "live")]
        let live = match live_addr {
            Some(addr) => Some(super::live::start(addr, &super::paced_sim::channels())?),
            None => None,
        };
        #[cfg(not(feature = "live"))]
        let live: Option<((), sbw::can::log::thread::RecordTap)> = None;
        #[cfg(feature = "live")]
        if let Some((l, _)) = &live {
            println!(
                "live: serving the simulated loop's channels on ws://{} (foxglove.sdk.v1)",
                l.addr
            );
        }
        let outputs = super::paced_sim::Outputs {
            out: a.out.as_deref(),
            meta: &meta,
            tap: live.as_ref().map(|(_, tap)| tap.clone()),
        };
        let r = super::paced_sim::run(&mut sim, periods, period, outputs)?;
        paced = Some((r.summary, r.log, live));
        r.trace
    } else {
        run_loop(&mut sim, periods, "simulate")
    };
    println!(
        "{} control, {:?} plant, {} excitation, {} s, seed {}",
        title(a.controller.name()),
        a.config,
        title(a.excitation.name()),
        a.duration,
        a.seed
    );
    match sim::metrics(&trace, &p) {
        Ok(m) => print_metrics(&m),
        Err(e) => println!("  (no frequency-domain metrics: {e})"),
    }
    if let Some(f) = sim.guard().fault() {
        let at = trace
            .column("controller.fault")
            .and_then(|c| c.iter().position(|&v| v != 0.0))
            .map_or(f64::NAN, |k| k as f64 * p.ts);
        println!("  runtime safety: {f} at {at:.3} s, the torque ramped to zero");
    }
    if let Some((summary, log, live)) = paced {
        println!("{summary}");
        if let Some(stats) = log {
            println!(
                "{}: {stats}",
                a.out
                    .as_ref()
                    .map_or_else(|| "live view".to_string(), |p| p.display().to_string())
            );
        }
        #[cfg(feature = "live")]
        if let Some((live, _)) = live {
            live.report_and_stop();
        }
        #[cfg(not(feature = "live"))]
        let _ = live;
        if let Some(out) = &a.out {
            println!("  log: {} ({} periods)", out.display(), trace.len());
        }
        return Ok(());
    }
    if let Some(out) = &a.out {
        write_log(out, &trace, &meta)?;
        println!("  log: {} ({} periods)", out.display(), trace.len());
    }
    Ok(())
}
