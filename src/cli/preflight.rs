//! The runtime safety of `sbw run` before and around the loop: the
//! preflight stability check (`--delay-samples`, `--min-pm`, `--force`;
//! [`sbw::analysis::preflight`]) and the guarded controller (soft start and
//! limit-cycle monitor, [`Guarded`]) with the settings of the parameter
//! file's optional `[safety]` section.

use std::path::Path;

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
    /// Enable the drive even when the preflight refuses the loop (recorded
    /// in the log's metadata as `preflight = forced: …`).
    #[arg(long)]
    pub force: bool,
}

/// Check `kind` on `p` before the drive is enabled. Prints the margins;
/// returns the log metadata value (`passed: …` or `forced: …`), or the
/// refusal as the error (exit code 1) unless `--force`.
pub fn check(p: &Params, kind: Kind, a: &PreflightArgs) -> Result<String, Error> {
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
         (choose gains with margin, e.g. `sbw tune --domain discrete --delay {}`, or override with --force)",
        text, a.delay_samples, a.delay_samples
    )
    .into())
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
