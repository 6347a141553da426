//! Subcommands of the `sbw` binary, one module each.

pub mod analyze;
pub mod demo;
pub mod identify;
#[cfg(feature = "live")]
pub mod live;
pub mod log;
pub mod paced_sim;
pub mod pacing;
pub mod params;
pub mod period_topics;
pub mod preflight;
pub mod replay;
pub mod run;
pub mod simulate;
pub mod tune;

use sbw::core::params::Params;

/// A boxed error for command results.
pub type Error = Box<dyn std::error::Error + Send + Sync>;

/// Load `--params FILE` or the `--preset NAME` (default `chugh2018`).
pub fn load_params(file: Option<&std::path::Path>, preset: Option<&str>) -> Result<Params, Error> {
    load_params_or(file, preset, sbw::core::params::DEFAULT_PRESET)
}

/// [`load_params`] with another default preset (`sbw run` and `sbw demo`
/// default to the rig preset).
pub fn load_params_or(
    file: Option<&std::path::Path>,
    preset: Option<&str>,
    default: &str,
) -> Result<Params, Error> {
    match (file, preset) {
        (Some(_), Some(_)) => Err("give either --params or --preset, not both".into()),
        (Some(path), None) => Ok(Params::load(path)?),
        (None, name) => {
            let name = name.unwrap_or(default);
            Params::preset(name).ok_or_else(|| {
                format!(
                    "unknown preset `{name}` (known: {})",
                    sbw::core::params::PRESETS.join(", ")
                )
                .into()
            })
        }
    }
}
