//! The preflight stability check of `sbw run` ([`preflight`]): before a
//! drive is enabled, the discrete margins of the chosen controller and
//! parameters at the drive's command delay, judged against a phase-margin
//! threshold.
//!
//! The loops checked are the ones the firmware actually closes, broken at
//! the motor-torque command (SPEC §5): `L_O` (12) for the open loop,
//! `L_o,M` (22) for torque control, `L_o,θ` (37) for position control,
//! each hands off (`J_arm = 0`) and with the arm rigidly on the wheel
//! (`J_arm` of the parameters), in the discrete implementation (ZOH plant
//! at `T_s`, the controller as realised) with `delay_samples` samples of
//! command delay `z⁻ⁿ`. A loop **fails** when its closed loop is unstable
//! (eigenvalues; never inferred from margins) or its phase margin, the
//! smallest over all gain crossovers, is below `min_pm_deg` (default
//! [`DEFAULT_MIN_PM_DEG`] = 30°, the R10 criterion). A loop without a gain
//! crossover has no phase margin to lose and passes when stable.
//!
//! Units: degrees, dB, Hz, samples of `T_s`.
//!
//! ```
//! use sbw_analysis::preflight::{preflight, DEFAULT_MIN_PM_DEG};
//! use sbw_core::control::Kind;
//! use sbw_core::params::Params;
//!
//! // The start torque gains are unstable with one sample of delay.
//! let r = preflight(&Params::start(), Kind::Torque, 1, DEFAULT_MIN_PM_DEG).unwrap();
//! assert!(!r.passed());
//! assert!(r.to_string().contains("L_o_M"));
//! ```

use core::fmt;

use sbw_core::control::Kind;
use sbw_core::params::Params;

use crate::loops::{Loop, LoopSpec, MAX_DELAY_SAMPLES};
use crate::margins::{loop_margins, LoopMargins};
use crate::{AnalysisError, Arm, Domain};

/// The default phase-margin threshold \[deg\] (R10: PM ≥ 30°).
pub const DEFAULT_MIN_PM_DEG: f64 = 30.0;

/// The loop a controller closes (module docs).
#[must_use]
pub const fn loop_of(kind: Kind) -> Loop {
    match kind {
        Kind::OpenLoop => Loop::O,
        Kind::Torque => Loop::OM,
        Kind::Position => Loop::OTheta,
    }
}

/// The outcome of a preflight: every setting's margins and the verdict.
#[derive(Clone, Debug)]
pub struct Preflight {
    /// The controller.
    pub kind: Kind,
    /// Samples of command delay assumed.
    pub delay_samples: u32,
    /// The threshold \[deg\].
    pub min_pm_deg: f64,
    /// The margins, hands off then rigid arm.
    pub loops: Vec<LoopMargins>,
}

impl Preflight {
    /// Why a setting fails, or `None` when it passes.
    #[must_use]
    pub fn failure(&self, m: &LoopMargins) -> Option<String> {
        if !m.stable {
            return Some(format!(
                "unstable ({} closed-loop eigenvalue(s) outside the unit circle)",
                m.detail.closed_loop_unstable
            ));
        }
        match m.pm_deg {
            Some(pm) if pm < self.min_pm_deg => Some(format!(
                "phase margin {pm:.1}° below {:.1}°",
                self.min_pm_deg
            )),
            _ => None,
        }
    }

    /// Does every setting pass?
    #[must_use]
    pub fn passed(&self) -> bool {
        self.loops.iter().all(|m| self.failure(m).is_none())
    }
}

fn opt(v: Option<f64>, unit: &str, digits: usize) -> String {
    v.map_or_else(|| "∞".to_string(), |x| format!("{x:.digits$}{unit}"))
}

impl fmt::Display for Preflight {
    /// One line per setting: loop, arm, PM (at its crossover), gain
    /// margins, delay margin, stability, verdict.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "preflight: {} control, discrete (T_s = 1 period), {} sample(s) of command delay, PM ≥ {:.1}°",
            self.kind, self.delay_samples, self.min_pm_deg
        )?;
        for m in &self.loops {
            let pm = match (m.pm_deg, m.crossover_hz) {
                (Some(pm), Some(hz)) => format!("{pm:.1}° at {hz:.1} Hz"),
                _ => "∞ (no crossover)".to_string(),
            };
            let dm = m
                .delay_margin_s
                .map_or_else(|| "-".to_string(), |s| format!("{:.2} ms", s * 1e3));
            let verdict = self
                .failure(m)
                .map_or_else(|| "ok".to_string(), |why| format!("FAIL: {why}"));
            writeln!(
                f,
                "  {} arm {:<5}  PM {pm}, GM {} / {}, delay margin {dm}, {}: {verdict}",
                m.name,
                m.arm.name(),
                opt(m.gm_upper_db, " dB", 1),
                opt(m.gm_lower_db, " dB", 1),
                if m.stable { "stable" } else { "unstable" },
            )?;
        }
        Ok(())
    }
}

/// The discrete margins of `kind`'s loop on `p` at `delay_samples` samples
/// of command delay (≤ [`MAX_DELAY_SAMPLES`]), judged against
/// `min_pm_deg` (module docs).
pub fn preflight(
    p: &Params,
    kind: Kind,
    delay_samples: u32,
    min_pm_deg: f64,
) -> Result<Preflight, AnalysisError> {
    if delay_samples > MAX_DELAY_SAMPLES {
        return Err(AnalysisError::Unsupported {
            what: "more than 16 samples of delay",
        });
    }
    if !(min_pm_deg.is_finite() && (0.0..180.0).contains(&min_pm_deg)) {
        return Err(AnalysisError::Unsupported {
            what: "a phase-margin threshold outside [0, 180) degrees",
        });
    }
    let mut loops = Vec::with_capacity(2);
    for arm in Arm::ALL {
        let spec = LoopSpec::new(loop_of(kind), arm, Domain::Discrete, delay_samples);
        loops.push(loop_margins(p, &spec)?);
    }
    Ok(Preflight {
        kind,
        delay_samples,
        min_pm_deg,
        loops,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The torque gains of the `chugh2018` preset as of issue 16 (hard-coded,
    /// so the test does not depend on the preset staying unrobust).
    fn unrobust() -> Params {
        let mut p = Params::chugh2018();
        p.gains.torque.kp = 9.267573e-1;
        p.gains.torque.ki = 1.126107e2;
        p
    }

    #[test]
    fn refuses_an_unstable_delayed_loop_and_passes_a_slow_one() {
        let p = unrobust();
        let r = preflight(&p, Kind::Torque, 1, DEFAULT_MIN_PM_DEG).unwrap();
        assert_eq!(r.loops.len(), 2);
        assert!(r
            .loops
            .iter()
            .all(|m| m.name == "L_o_M" && m.delay_samples == 1));
        assert!(!r.passed(), "{r}");
        assert!(r.loops.iter().any(|m| !m.stable), "{r}");
        assert!(r.to_string().contains("FAIL: unstable"), "{r}");
        // No delay: the same gains are stable.
        let r0 = preflight(&p, Kind::Torque, 0, 0.0).unwrap();
        assert!(r0.loops.iter().all(|m| m.stable), "{r0}");
        // A gentle torque loop passes with one sample of delay; its margins
        // are those of `loop_margins` (not recomputed here).
        let mut slow = p;
        slow.gains.torque.kp = 0.1;
        slow.gains.torque.ki = 5.0;
        let spec = LoopSpec::new(Loop::OM, Arm::Rigid, Domain::Discrete, 1);
        let want = loop_margins(&slow, &spec).unwrap();
        let r = preflight(&slow, Kind::Torque, 1, 0.0).unwrap();
        assert_eq!(r.loops[1].pm_deg, want.pm_deg);
        assert_eq!(r.loops[1].stable, want.stable);
        // A threshold above a passing loop's PM refuses it, naming the PM.
        if let Some(pm) = want.pm_deg.filter(|_| want.stable) {
            let r = preflight(&slow, Kind::Torque, 1, (pm + 1.0).min(179.0)).unwrap();
            assert!(!r.passed());
            assert!(r.to_string().contains("below"), "{r}");
        }
        assert!(preflight(&p, Kind::Torque, 17, 30.0).is_err());
        assert!(preflight(&p, Kind::Torque, 1, f64::NAN).is_err());
    }
}
