//! The reproduction targets R1–R8: the paper's claims (SPEC §7) judged on
//! a parameter set, the table `sbw analyze` prints and writes to
//! `docs/reproduction.md`.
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
//! assert!(rows.iter().all(|t| t.met), "{rows:#?}");
//! ```

use sbw_core::params::Params;

use crate::AnalysisError;

mod measure;
mod table;

#[cfg(test)]
pub(crate) use measure::stable;
pub use measure::{
    contact_pms, metrics, r2_departure, tracking_deviation, with_fig5_gains, Metrics,
    TrackingDeviation, R2_DB, R2_HZ, R8_HIGH_HZ, R8_HZ,
};
pub use table::TARGETS;

/// One reproduction target: a claim of the paper and how it is judged.
#[derive(Clone, Copy, Debug)]
pub struct TargetSpec {
    /// `R1` … `R8`.
    pub id: &'static str,
    /// What the paper reports (the table's "paper" column).
    pub claim: &'static str,
    /// Where in the paper: the equations and figures the claim rests on.
    pub source: &'static str,
    /// What is checked.
    pub criterion: &'static str,
    /// The tolerance of the check.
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
}

impl<'a> Evidence<'a> {
    /// Evaluate everything the targets use on `p`.
    pub fn gather(p: &'a Params) -> Result<Self, AnalysisError> {
        let metrics = metrics(p, true)?;
        let contact = contact_pms(p)?;
        let r2 = r2_departure(p)?;
        let r8 = tracking_deviation(p, R8_HZ)?;
        let r8_high = tracking_deviation(p, R8_HIGH_HZ)?;
        Ok(Evidence {
            params: p,
            metrics,
            contact,
            r2,
            r8,
            r8_high,
        })
    }
}

/// The judgement of one target.
#[derive(Clone, Debug, PartialEq)]
pub struct Judgement {
    /// What the parameter set gives (the table's "reproduced" column).
    pub reproduced: String,
    /// Every part of the claim that does not hold (empty: met).
    pub fails: Vec<String>,
}

impl Judgement {
    /// Bundle the two.
    #[must_use]
    pub fn new(reproduced: String, fails: Vec<String>) -> Self {
        Judgement { reproduced, fails }
    }

    /// All parts of the claim hold.
    #[must_use]
    pub fn met(&self) -> bool {
        self.fails.is_empty()
    }
}

/// One row of the reproduction table.
#[derive(Clone, Debug, PartialEq)]
pub struct Target {
    /// `R1` … `R8`.
    pub id: &'static str,
    /// What the paper reports.
    pub paper: String,
    /// What this design gives.
    pub reproduced: String,
    /// All the row's claims hold within tolerance.
    pub met: bool,
    /// Why not (empty when met).
    pub why_not: String,
}

impl Target {
    /// The row of `spec` with its judgement.
    #[must_use]
    pub fn new(spec: &TargetSpec, j: Judgement) -> Self {
        Target {
            id: spec.id,
            paper: spec.claim.to_string(),
            met: j.met(),
            why_not: j.fails.join("; "),
            reproduced: j.reproduced,
        }
    }
}

/// The reproduction table R1–R8 for `p`: every row of [`TARGETS`] judged
/// on the [`Evidence`] of `p`.
pub fn targets(p: &Params) -> Result<Vec<Target>, AnalysisError> {
    let e = Evidence::gather(p)?;
    Ok(TARGETS
        .iter()
        .map(|spec| Target::new(spec, (spec.evaluate)(&e)))
        .collect())
}
