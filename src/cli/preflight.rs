//! The runtime safety of `sbw run` before and around the loop: the
//! preflight stability check (`--delay-samples`, `--min-pm`, `--force`;
//! [`sbw::analysis::preflight`]) and the guarded controller (soft start and
//! limit-cycle monitor, [`Guarded`]) with the settings of the parameter
//! file's optional `[safety]` section.

use std::path::{Path, PathBuf};

use clap::Args;
use sbw::analysis::preflight::{preflight, DEFAULT_MIN_PM_DEG};
use sbw::core::control::{ControlError, Guarded, Haptic, Kind, Limits, SafetyConfig};
use sbw::core::params::safety_file::safety_from_toml;
use sbw::core::params::Params;

use super::Error;

/// The haptic controllers as `sbw run` steps them: all three, one active,
/// with the soft start and the limit-cycle monitor.
pub type RunController = Guarded<f64, Haptic<f64>>;

/// `sbw run`'s preflight options.
#[derive(Args, Clone, Debug)]
pub struct PreflightArgs {
    /// Samples of command delay the preflight assumes for the drive (the
    /// discrete margins of the controller's loop with z⁻ⁿ on the command).
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub delay_samples: u32,
    /// The smallest phase margin [deg] the preflight accepts.
    #[arg(long, value_name = "DEG", default_value_t = DEFAULT_MIN_PM_DEG, allow_negative_numbers = true)]
    pub min_pm: f64,
    /// Take the delay from an earlier `sbw run` log instead: its measured
    /// command-to-effect latency (p99, metadata `latency_p99_ms`) rounded
    /// up to whole periods.
    #[arg(long, value_name = "LOG")]
    pub latency_from: Option<PathBuf>,
    /// Enable the drive even when the preflight refuses the loop (recorded
    /// in the log's metadata as `preflight = forced: …`).
    #[arg(long)]
    pub force: bool,
}

/// Check `kind` on `p` before the drive is enabled. Prints the margins;
/// returns the log metadata value (`passed: …` or `forced: …`), or the
/// refusal as the error (exit code 1) unless `--force`.
pub fn check(p: &Params, kind: Kind, a: &PreflightArgs) -> Result<String, Error> {
    let delay = match &a.latency_from {
        None => a.delay_samples,
        Some(log) => {
            let d = delay_from_log(log, p.ts)?;
            println!("preflight: delay from {}: {} sample(s)", log.display(), d);
            d
        }
    };
    let a = &PreflightArgs {
        delay_samples: delay,
        ..a.clone()
    };
    let r = preflight(p, kind, a.delay_samples, a.min_pm)?;
    let text = r.to_string();
    let summary = |verdict: &str| {
        let pms: Vec<String> = r
            .loops
            .iter()
            .map(|m| {
                let pm = m.pm_deg.map_or("inf".to_string(), |x| format!("{x:.1}"));
                format!(
                    "{} {} PM {pm} deg {}",
                    m.name,
                    m.arm.name(),
                    if m.stable { "stable" } else { "unstable" }
                )
            })
            .collect();
        format!(
            "{verdict}: {kind}, {} sample(s) of delay, PM >= {} deg; {}",
            a.delay_samples,
            a.min_pm,
            pms.join("; ")
        )
    };
    if r.passed() {
        print!("{text}");
        return Ok(summary("passed"));
    }
    if a.force {
        // On stdout with the run's summary (stderr carries errors only).
        print!("{text}");
        println!("preflight FORCED: enabling the drive although the preflight refuses this loop (--force; recorded in the log metadata)");
        return Ok(summary("forced"));
    }
    Err(format!(
        "{}refusing to enable the drive: the {kind} loop fails the preflight at {} sample(s) of command delay \
         (use the `rig` preset, designed for one sample of delay, or gains with margin, e.g. `sbw tune --domain discrete --delay {}`; or override with --force)",
        text, a.delay_samples, a.delay_samples
    )
    .into())
}

/// The samples of delay an earlier run measured: its p99 command-to-effect
/// latency over the period `ts` \[s\], rounded up (a 1.000 ms echo at
/// 1 kHz is 1 sample).
pub fn delay_from_log(log: &Path, ts: f64) -> Result<u32, Error> {
    let data = sbw::can::log::read::read(log)?;
    let p99: f64 = data
        .metadata
        .get("latency_p99_ms")
        .and_then(|v| v.parse().ok())
        .ok_or_else(|| {
            format!(
                "{}: no measured latency (`latency_p99_ms`) in the log's metadata (a log of `sbw run --out`)",
                log.display()
            )
        })?;
    let samples = data
        .metadata
        .get("latency_samples")
        .and_then(|v| v.parse::<u64>().ok());
    if samples == Some(0) || !(p99.is_finite() && p99 >= 0.0) {
        return Err(format!("{}: the log measured no latency", log.display()).into());
    }
    // A hair of tolerance for the printed rounding (1.000 ms → 1, not 2).
    Ok((p99 * 1e-3 / ts - 1e-6).ceil().max(0.0) as u32)
}

/// The runtime-safety settings of `sbw run`: the `[safety]` section of
/// `--params FILE` where given, each absent part [`SafetyConfig::DEFAULT`].
pub fn safety(params_file: Option<&Path>, ts: f64) -> Result<SafetyConfig, Error> {
    safety_or(params_file, ts, SafetyConfig::DEFAULT)
}

/// The `[safety]` section of `--params FILE`, each absent part `default`'s
/// (all of it without a file).
pub fn safety_or(
    params_file: Option<&Path>,
    ts: f64,
    default: SafetyConfig,
) -> Result<SafetyConfig, Error> {
    let Some(path) = params_file else {
        return Ok(default);
    };
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("{}: cannot access parameter file: {e}", path.display()))?;
    safety_from_toml(&text, ts, default).map_err(|e| format!("{}: {e}", path.display()).into())
}

/// The guarded controllers of a run.
pub fn controller(
    p: &Params,
    limits: &Limits,
    kind: Kind,
    safety: &SafetyConfig,
) -> Result<RunController, ControlError> {
    Guarded::new(Haptic::try_new(p, limits, kind)?, safety, limits, p.ts)
}
