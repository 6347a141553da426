//! The optional `[safety]` section of a parameter file — host only (`toml`
//! feature): the runtime-safety settings of
//! [`SafetyConfig`] (soft start, limit-cycle monitor).
//!
//! ```toml
//! [safety.soft_start]      # absent: the caller's default
//! enabled = true           # false: no priming, no ramp-in
//! ramp_time = 0.2          # [s], in [0, 10]
//!
//! [safety.limit_cycle]     # absent: the caller's default
//! enabled = true
//! corner_hz = 40.0         # high-pass corner [Hz], in (0, 0.45/T_s)
//! tau = 0.02               # energy average time constant [s], ≥ T_s
//! command_rms = 1.0        # threshold on M_mot above the corner [Nm RMS]
//! m_tb_rms = 1.0           # threshold on M_tb above the corner [Nm RMS]
//! hold = 0.02              # time above a threshold before the fault [s]
//! ```
//!
//! Every key is optional (an absent key takes its default,
//! [`LimitCycleConfig::DEFAULT`], 0.2 s), unknown keys are rejected, and
//! the values are validated with the field named
//! ([`ControlError::BadSafety`](crate::control::ControlError::BadSafety)).
//! The rest of the file is the parameter set ([`Params::from_toml`]
//! ignores this section).
//!
//! ```
//! use sbw_core::control::SafetyConfig;
//! use sbw_core::params::safety_file::safety_from_toml;
//!
//! let text = "[safety.limit_cycle]\ncommand_rms = 2.0\n";
//! let s = safety_from_toml(text, 1e-3, SafetyConfig::DEFAULT).unwrap();
//! assert_eq!(s.limit_cycle.unwrap().command_rms, 2.0);
//! assert_eq!(s.soft_start, Some(0.2)); // absent: the default
//! let e = safety_from_toml("[safety.limit_cycle]\ntau = 0.0\n", 1e-3, SafetyConfig::DEFAULT)
//!     .unwrap_err();
//! assert!(e.contains("limit_cycle.tau"), "{e}");
//! ```
//!
//! [`Params::from_toml`]: super::Params::from_toml

use std::string::{String, ToString};

use serde::Deserialize;

use crate::control::{LimitCycleConfig, SafetyConfig};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileSoftStart {
    #[serde(default = "yes")]
    enabled: bool,
    ramp_time: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileLimitCycle {
    #[serde(default = "yes")]
    enabled: bool,
    corner_hz: Option<f64>,
    tau: Option<f64>,
    command_rms: Option<f64>,
    m_tb_rms: Option<f64>,
    hold: Option<f64>,
}

fn yes() -> bool {
    true
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileSafety {
    soft_start: Option<FileSoftStart>,
    limit_cycle: Option<FileLimitCycle>,
}

/// Only the `[safety]` table of the whole file (the rest is not looked at).
#[derive(Deserialize)]
struct Whole {
    safety: Option<FileSafety>,
}

/// The `[safety]` section of a parameter file's `text` for the period `ts`
/// \[s\]: each absent sub-section takes its part of `default`. The error
/// text names the key (toml's message, or the rejected field and its
/// range).
pub fn safety_from_toml(
    text: &str,
    ts: f64,
    default: SafetyConfig,
) -> Result<SafetyConfig, String> {
    let whole: Whole =
        toml::from_str(text).map_err(|e| format!("[safety]: {}", e.to_string().trim_end()))?;
    let mut out = default;
    if let Some(s) = whole.safety {
        if let Some(ss) = s.soft_start {
            out.soft_start = ss.enabled.then(|| ss.ramp_time.unwrap_or(0.2));
        }
        if let Some(lc) = s.limit_cycle {
            let d = LimitCycleConfig::DEFAULT;
            out.limit_cycle = lc.enabled.then(|| LimitCycleConfig {
                corner_hz: lc.corner_hz.unwrap_or(d.corner_hz),
                tau: lc.tau.unwrap_or(d.tau),
                command_rms: lc.command_rms.unwrap_or(d.command_rms),
                m_tb_rms: lc.m_tb_rms.unwrap_or(d.m_tb_rms),
                hold: lc.hold.unwrap_or(d.hold),
            });
        }
    }
    out.validate(ts).map_err(|e| e.to_string())?;
    Ok(out)
}

/// The `[safety]` section of `s` as TOML (every key, for `params show`).
#[must_use]
pub fn safety_to_toml(s: &SafetyConfig) -> String {
    let mut t = String::from("[safety.soft_start]\n");
    match s.soft_start {
        Some(r) => t.push_str(&format!("enabled = true\nramp_time = {r:?}\n")),
        None => t.push_str("enabled = false\n"),
    }
    t.push_str("\n[safety.limit_cycle]\n");
    match s.limit_cycle {
        Some(c) => t.push_str(&format!(
            "enabled = true\ncorner_hz = {:?}\ntau = {:?}\ncommand_rms = {:?}\nm_tb_rms = {:?}\nhold = {:?}\n",
            c.corner_hz, c.tau, c.command_rms, c.m_tb_rms, c.hold
        )),
        None => t.push_str("enabled = false\n"),
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;

    #[test]
    fn round_trip_defaults_off_and_errors() {
        let d = SafetyConfig::DEFAULT;
        let text = format!("{}\n{}", Params::start().to_toml(), safety_to_toml(&d));
        // The parameter set ignores the section, the safety parser the rest.
        assert_eq!(Params::from_toml(&text).unwrap(), Params::start());
        assert_eq!(safety_from_toml(&text, 1e-3, SafetyConfig::OFF).unwrap(), d);
        // Absent: the caller's default.
        let plain = Params::start().to_toml();
        assert_eq!(
            safety_from_toml(&plain, 1e-3, SafetyConfig::OFF).unwrap(),
            SafetyConfig::OFF
        );
        let off = "[safety.soft_start]\nenabled = false\n[safety.limit_cycle]\nenabled = false\n";
        assert_eq!(safety_from_toml(off, 1e-3, d).unwrap(), SafetyConfig::OFF);
        for (text, needle) in [
            (
                "[safety.limit_cycle]\ncorner = 40.0\n",
                "unknown field `corner`",
            ),
            (
                "[safety.limit_cycle]\ncorner_hz = 600.0\n",
                "limit_cycle.corner_hz",
            ),
            ("[safety.limit_cycle]\nhold = -1.0\n", "limit_cycle.hold"),
            (
                "[safety.soft_start]\nramp_time = -0.1\n",
                "soft_start.ramp_time",
            ),
            ("[safety.soft_start]\nramp_time = \"slow\"\n", "ramp_time"),
            ("[safety]\nwatchdog = 1\n", "unknown field `watchdog`"),
        ] {
            let e = safety_from_toml(text, 1e-3, d).unwrap_err();
            assert!(e.contains(needle), "{text}: {e}");
        }
    }
}
