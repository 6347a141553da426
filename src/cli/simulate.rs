//! `sbw simulate`: one closed-loop run with a virtual driver, written to an
//! MCAP or CSV log, with its figures of merit.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use sbw::analysis::sim::{self, ClosedLoop, Law, Metrics, Options, Trace, CHANNELS};
use sbw::can::log::{Channel, Log};
use sbw::core::control::{Haptic, Kind, Limits};
use sbw::core::excitation::Excitation;
use sbw::core::params::Params;
use sbw::core::plant::Config;

use super::{load_params, Error};

/// The control law of a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ControllerArg {
    /// Open loop (9).
    Open,
    /// Torque control (13).
    Torque,
    /// Position control (25), (29).
    Position,
    /// Motor off (identification test a).
    None,
    /// M_mot = c_ref θ_mot + k_ref ω_mot (identification test b).
    Reference,
    /// The excitation is the motor torque, hands off (identification test c).
    Motor,
}

impl ControllerArg {
    /// The haptic kind, for the three controllers.
    pub fn kind(self) -> Option<Kind> {
        match self {
            ControllerArg::Open => Some(Kind::OpenLoop),
            ControllerArg::Torque => Some(Kind::Torque),
            ControllerArg::Position => Some(Kind::Position),
            _ => None,
        }
    }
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

/// The driver manoeuvre.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ExcitationArg {
    /// Step at 0.5 s.
    Step,
    /// Sine at --hz.
    Sine,
    /// Logarithmic chirp --f0 → --f1 over the run.
    Chirp,
    /// Multisine in [--f0, --f1], seeded phases.
    Multisine,
    /// Band-limited noise up to --f1.
    Noise,
}

/// `sbw simulate …`
#[derive(Args, Debug)]
pub struct SimulateArgs {
    /// Control law.
    #[arg(long, value_enum, default_value_t = ControllerArg::Torque)]
    pub controller: ControllerArg,
    /// Plant configuration.
    #[arg(long, value_enum, default_value_t = ConfigArg::Impedance)]
    pub config: ConfigArg,
    /// Driver manoeuvre.
    #[arg(long, value_enum, default_value_t = ExcitationArg::Multisine)]
    pub excitation: ExcitationArg,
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
    /// Log file: `.mcap` or `.csv`.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

fn check(name: &str, v: f64, lo: f64, hi: f64) -> Result<f64, Error> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(v)
    } else {
        Err(format!("--{name} must be in [{lo}, {hi}], got {v}").into())
    }
}

/// Build the excitation from the arguments.
pub fn excitation(a: &SimulateArgs) -> Result<Excitation, Error> {
    let default_amp = match (a.controller, a.config) {
        (ControllerArg::Motor, _) => 0.3,
        (_, ConfigArg::Impedance) => 0.05,
        _ => 1.0,
    };
    let amp = check("amplitude", a.amplitude.unwrap_or(default_amp), -10.0, 10.0)?;
    let f0 = check("f0", a.f0, 1e-3, 200.0)?;
    let f1 = check("f1", a.f1, 1e-3, 200.0)?;
    if f1 < f0 {
        return Err(format!("--f1 ({f1} Hz) must not be below --f0 ({f0} Hz)").into());
    }
    Ok(match a.excitation {
        ExcitationArg::Step => Excitation::Step {
            amplitude: amp,
            t0: 0.5,
        },
        ExcitationArg::Sine => Excitation::Sine {
            amplitude: amp,
            hz: check("hz", a.hz, 1e-3, 200.0)?,
        },
        ExcitationArg::Chirp => Excitation::Chirp {
            amplitude: amp,
            f0,
            f1,
            duration: a.duration,
        },
        ExcitationArg::Multisine => Excitation::Multisine {
            rms: amp,
            f0,
            f1,
            tones: 40,
        },
        ExcitationArg::Noise => Excitation::Noise {
            rms: amp,
            cutoff_hz: f1,
        },
    })
}

/// Build the closed loop from the arguments.
pub fn build(a: &SimulateArgs, p: &Params) -> Result<ClosedLoop<f64>, Error> {
    check("duration", a.duration, 1e-3, 3600.0)?;
    if a.delay > 1 {
        return Err(format!("--delay must be 0 or 1, got {}", a.delay).into());
    }
    if a.oversampling == 0 || a.oversampling > 1000 {
        return Err(format!("--oversampling must be in 1..=1000, got {}", a.oversampling).into());
    }
    check("torque-noise", a.torque_noise, 0.0, 10.0)?;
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
    let law = match a.controller {
        ControllerArg::None => Law::Off,
        ControllerArg::Reference => Law::Reference {
            c_ref: check("c-ref", a.c_ref, 0.0, 1e4)?,
            k_ref: check("k-ref", a.k_ref, 0.0, 1e3)?,
        },
        ControllerArg::Motor => {
            if a.config != ConfigArg::HandsOff {
                return Err("--controller motor is the hands-off motor-excitation test: use --config hands-off".into());
            }
            Law::Motor
        }
        c => Law::Haptic(Haptic::try_new(
            p,
            &limits,
            c.kind().unwrap_or(Kind::Torque),
        )?),
    };
    Ok(ClosedLoop::new(
        p,
        a.config.into(),
        law,
        excitation(a)?,
        a.seed,
        options,
    )?)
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

/// Write a trace to `.mcap` or `.csv`, always calling `finish()`.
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
        "  fault latched: {}, all signals finite: {}",
        m.faulted, m.finite
    );
}

/// Run `sbw simulate`.
pub fn run(a: &SimulateArgs) -> Result<(), Error> {
    let p = load_params(a.params.as_deref(), a.preset.as_deref())?;
    let mut sim = build(a, &p)?;
    let periods = (a.duration / p.ts).round() as usize;
    let trace = run_loop(&mut sim, periods, "simulate");
    println!(
        "{:?} control, {:?} plant, {:?} excitation, {} s, seed {}",
        a.controller, a.config, a.excitation, a.duration, a.seed
    );
    match sim::metrics(&trace, &p) {
        Ok(m) => print_metrics(&m),
        Err(e) => println!("  (no frequency-domain metrics: {e})"),
    }
    if let Some(out) = &a.out {
        let meta = [
            ("controller", format!("{:?}", a.controller).to_lowercase()),
            ("config", format!("{:?}", a.config).to_lowercase()),
            ("excitation", format!("{:?}", a.excitation).to_lowercase()),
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
        let mut meta = meta.to_vec();
        if a.controller == ControllerArg::Reference {
            meta.push(("c_ref", a.c_ref.to_string()));
            meta.push(("k_ref", a.k_ref.to_string()));
        }
        write_log(out, &trace, &meta)?;
        println!("  log: {} ({} periods)", out.display(), trace.len());
    }
    Ok(())
}
