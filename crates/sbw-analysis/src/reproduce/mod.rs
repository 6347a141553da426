//! The reproduction targets R1–R10 and R3a (Fig. 4(a), (16)): the paper's claims (SPEC §7)
//! judged on a parameter set, the table `sbw analyze` prints and writes to
//! `docs/reproduction.md`. One tolerance rule ([`TOLERANCE_RULE`]) holds
//! for every row; each row is a list of checks, and a row with some parts
//! holding reads "partly met" ([`Status`]).
//!
//! Each target is a row of [`TARGETS`]: a [`TargetSpec`] with the claim,
//! where the paper makes it, the criterion and tolerance it is judged by,
//! and the function that judges it. [`targets`] gathers the [`Evidence`]
//! once (continuous design, as the paper's analysis is continuous; see
//! [`metrics`]) and runs every row's `evaluate` on it, giving one
//! [`Target`] per row. The calibration of the `chugh2018` preset to these
//! targets is [`crate::calibrate`].
//!
//! ```
//! use sbw_analysis::reproduce::{targets, TARGETS};
//! use sbw_core::params::Params;
//!
//! let rows = targets(&Params::chugh2018()).unwrap();
//! assert_eq!(rows.len(), TARGETS.len());
//! // The continuous design reproduces R1; its sampled loop misses R10.
//! assert!(rows[0].met, "{rows:#?}");
//! assert!(!rows.iter().find(|t| t.id == "R10").unwrap().met);
//! ```

use sbw_core::params::Params;

use crate::AnalysisError;

pub mod fig4a;
pub mod ident;
mod measure;
pub mod sampled;
mod table;

#[cfg(test)]
pub(crate) use measure::stable;
pub use measure::{
    contact_pms, metrics, r2_departure, time_tracking_error, tracking_deviation, with_fig5_gains,
    Metrics, TrackingDeviation, R2_DB, R2_HZ, R8_HIGH_HZ, R8_HZ, R8_SIM_SECONDS,
};
pub use table::TARGETS;

/// The one tolerance rule of every target (SPEC §7, fixed before judging).
pub const TOLERANCE_RULE: &str =
    "every phase margin and PM drop within +-3 deg of the paper's value; \
every bandwidth and bandwidth drop within +-1 Hz; 'unity' / 'tracks the reference' means \
|H/H_ref - 1| <= 0.1 (magnitude and phase: about +-0.8 dB and +-5.7 deg); orderings, bounds \
and stability strict; R10's floors PM >= 30 deg, |GM| >= 6 dB are minima";

/// The PM tolerance of [`TOLERANCE_RULE`] \[deg\].
pub const PM_TOL_DEG: f64 = 3.0;
/// The bandwidth tolerance of [`TOLERANCE_RULE`] \[Hz\].
pub const BW_TOL_HZ: f64 = 1.0;
/// "Unity" of [`TOLERANCE_RULE`]: `|H/H_ref − 1|` at most this.
pub const UNITY_TOL: f64 = 0.1;

/// One reproduction target: a claim of the paper and how it is judged.
#[derive(Clone, Copy, Debug)]
pub struct TargetSpec {
    /// `R1` … `R10`.
    pub id: &'static str,
    /// What the paper reports (the table's "paper" column).
    pub claim: &'static str,
    /// Where in the paper: the equations and figures the claim rests on.
    pub source: &'static str,
    /// What is checked (each part is one check of the [`Judgement`]).
    pub criterion: &'static str,
    /// The tolerance of the check (from [`TOLERANCE_RULE`]).
    pub tolerance: &'static str,
    /// The judgement of the claim on the evidence of a parameter set.
    pub evaluate: fn(&Evidence<'_>) -> Judgement,
}

/// Everything the targets are judged on, evaluated once per parameter set.
#[derive(Clone, Debug, PartialEq)]
pub struct Evidence<'a> {
    /// The parameter set.
    pub params: &'a Params,
    /// [`metrics`] with the 1-delay instabilities.
    pub metrics: Metrics,
    /// [`contact_pms`].
    pub contact: [[[f64; 5]; 2]; 2],
    /// [`r2_departure`].
    pub r2: (f64, f64),
    /// [`tracking_deviation`] over [`R8_HZ`], `[open, torque, position]`.
    pub r8: [TrackingDeviation; 3],
    /// [`tracking_deviation`] over [`R8_HIGH_HZ`].
    pub r8_high: [TrackingDeviation; 3],
    /// [`time_tracking_error`]: simulated RMS tracking error \[%\],
    /// `[open, torque, position]`.
    pub r8_time: [f64; 3],
    /// R10's sampled loops ([`sampled::Sampled`]).
    pub sampled: sampled::Sampled,
    /// R9's identification runs ([`ident::identification`]).
    pub ident: [ident::IdentResult; 3],
    /// Fig. 4(a) over [`fig4a::FIG4A_HZ`].
    pub fig4a: Vec<fig4a::Fig4aPoint>,
    /// Fig. 5 in (32)'s form at the R5 gains ([`crate::sweeps::fig5_eq32`]):
    /// `[(bandwidth Hz, PM deg); none, rigid]` (reported beside R5).
    pub fig5_eq32: [(f64, f64); 2],
}

impl<'a> Evidence<'a> {
    /// Evaluate everything the targets use on `p`.
    pub fn gather(p: &'a Params) -> Result<Self, AnalysisError> {
        let metrics = metrics(p, true)?;
        let contact = contact_pms(p)?;
        let r2 = r2_departure(p)?;
        let r8 = tracking_deviation(p, R8_HZ)?;
        let r8_high = tracking_deviation(p, R8_HIGH_HZ)?;
        let r8_time = time_tracking_error(p)?;
        let sampled = sampled::Sampled::gather(p)?;
        let ident = ident::identification(p)?;
        let fig4a = fig4a::fig4a(p, fig4a::FIG4A_HZ)?;
        let fig5_eq32 = crate::sweeps::fig5_eq32(p, 30.0, 2.0)?;
        Ok(Evidence {
            params: p,
            metrics,
            contact,
            r2,
            r8,
            r8_high,
            r8_time,
            sampled,
            ident,
            fig4a,
            fig5_eq32,
        })
    }
}

/// One part of a claim, judged.
#[derive(Clone, Debug, PartialEq)]
pub struct Check {
    /// What was checked, with the value and its target.
    pub what: String,
    /// It holds within tolerance.
    pub ok: bool,
}

/// Met, partly met (some parts hold), or not met (none holds).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// Every part holds.
    Met,
    /// Some parts hold, some do not.
    PartlyMet,
    /// No part holds.
    NotMet,
}

impl Status {
    /// `met`, `partly met`, `not met`.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Status::Met => "met",
            Status::PartlyMet => "partly met",
            Status::NotMet => "not met",
        }
    }
}

/// The judgement of one target: what the parameter set gives, and every
/// part of the claim checked.
#[derive(Clone, Debug, PartialEq)]
pub struct Judgement {
    /// What the parameter set gives (the table's "reproduced" column).
    pub reproduced: String,
    /// Each part of the claim.
    pub checks: Vec<Check>,
}

impl Judgement {
    /// A judgement with no checks yet.
    #[must_use]
    pub fn new(reproduced: String) -> Self {
        Judgement {
            reproduced,
            checks: Vec::new(),
        }
    }

    /// Record one part.
    pub fn check(&mut self, ok: bool, what: impl Into<String>) -> &mut Self {
        self.checks.push(Check {
            what: what.into(),
            ok,
        });
        self
    }

    /// `value` within `tol` of `target`; `what` names it, `unit` its unit.
    pub fn near(&mut self, what: &str, value: f64, target: f64, tol: f64, unit: &str) -> &mut Self {
        let ok = (value - target).abs() <= tol;
        let text = if ok {
            format!("{what} {value:.1} {unit} (paper {target} +- {tol})")
        } else {
            format!(
                "{what} {value:.1} {unit}, off {target} by {:.1} (tolerance {tol})",
                (value - target).abs()
            )
        };
        self.check(ok, text)
    }

    /// The status from the checks.
    #[must_use]
    pub fn status(&self) -> Status {
        let ok = self.checks.iter().filter(|c| c.ok).count();
        if ok == self.checks.len() {
            Status::Met
        } else if ok == 0 {
            Status::NotMet
        } else {
            Status::PartlyMet
        }
    }

    /// All parts of the claim hold.
    #[must_use]
    pub fn met(&self) -> bool {
        self.status() == Status::Met
    }

    /// The parts that do not hold, joined.
    #[must_use]
    pub fn fails(&self) -> String {
        self.checks
            .iter()
            .filter(|c| !c.ok)
            .map(|c| c.what.as_str())
            .collect::<Vec<_>>()
            .join("; ")
    }
}

/// One row of the reproduction table.
#[derive(Clone, Debug, PartialEq)]
pub struct Target {
    /// `R1` … `R10`.
    pub id: &'static str,
    /// What the paper reports.
    pub paper: String,
    /// The criterion judged.
    pub criterion: &'static str,
    /// Its tolerance.
    pub tolerance: &'static str,
    /// What this design gives.
    pub reproduced: String,
    /// Met, partly met, not met.
    pub status: Status,
    /// All the row's claims hold within tolerance (`status == Met`).
    pub met: bool,
    /// The parts that hold, `passed` of `checks`.
    pub passed: usize,
    /// The number of parts checked.
    pub checks: usize,
    /// The parts that do not hold, with their residuals (empty when met).
    pub why_not: String,
}

impl Target {
    /// The row of `spec` with its judgement.
    #[must_use]
    pub fn new(spec: &TargetSpec, j: Judgement) -> Self {
        let status = j.status();
        Target {
            id: spec.id,
            paper: spec.claim.to_string(),
            criterion: spec.criterion,
            tolerance: spec.tolerance,
            status,
            met: status == Status::Met,
            passed: j.checks.iter().filter(|c| c.ok).count(),
            checks: j.checks.len(),
            why_not: j.fails(),
            reproduced: j.reproduced,
        }
    }
}

/// The reproduction table for `p`: every row of [`TARGETS`] judged on the
/// [`Evidence`] of `p`.
pub fn targets(p: &Params) -> Result<Vec<Target>, AnalysisError> {
    let e = Evidence::gather(p)?;
    Ok(TARGETS
        .iter()
        .map(|spec| Target::new(spec, (spec.evaluate)(&e)))
        .collect())
}
