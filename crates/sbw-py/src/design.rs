//! Discrete filter designs exported as scipy `sos` rows: the reference
//! cascades `G_ref` (7) and `G_ref⁻¹F` (8), and the filters F, F·s, F·s² of
//! (29), all by the bilinear transform at `params.ts` (see
//! `sbw_core::reference` for the factor pairing and pre-warp conventions).

use core::str::FromStr;

use sbw_core::filter::BiquadCoeffs;
use sbw_core::params::Params;
use sbw_core::reference::Reference;

use crate::error::{one_of, ArgError};

/// Which reference cascade.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReferenceSos {
    /// `G_ref`, torsion-bar torque → motor angle (7).
    GRef,
    /// `G_ref⁻¹F`, motor angle → reference torsion-bar torque (8).
    GRefInvF,
}

impl ReferenceSos {
    /// Accepted names.
    pub const NAMES: &'static [&'static str] = &["g_ref", "g_ref_inv_f"];
}

impl FromStr for ReferenceSos {
    type Err = ArgError;
    fn from_str(s: &str) -> Result<Self, ArgError> {
        match s {
            "g_ref" => Ok(ReferenceSos::GRef),
            "g_ref_inv_f" => Ok(ReferenceSos::GRefInvF),
            _ => Err(ArgError::new(
                "which",
                format!(
                    "unknown reference '{s}' (expected {})",
                    one_of(ReferenceSos::NAMES)
                ),
            )),
        }
    }
}

/// The single-section filters of the position law (29).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FilterSos {
    /// `F(s)`, pre-warped at ω_f.
    Lowpass,
    /// `F(s)·s`.
    LowpassDerivative,
    /// `F(s)·s²`.
    LowpassSecondDerivative,
}

impl FilterSos {
    /// Accepted names.
    pub const NAMES: &'static [&'static str] =
        &["lowpass", "lowpass_derivative", "lowpass_second_derivative"];
}

impl FromStr for FilterSos {
    type Err = ArgError;
    fn from_str(s: &str) -> Result<Self, ArgError> {
        match s {
            "lowpass" => Ok(FilterSos::Lowpass),
            "lowpass_derivative" => Ok(FilterSos::LowpassDerivative),
            "lowpass_second_derivative" => Ok(FilterSos::LowpassSecondDerivative),
            _ => Err(ArgError::new(
                "name",
                format!(
                    "unknown filter '{s}' (expected {})",
                    one_of(FilterSos::NAMES)
                ),
            )),
        }
    }
}

/// The reference cascade as two `sos` rows, the gain folded into the first
/// section's numerator (`SosDesign::sos_array`).
pub fn reference_sos(p: &Params, which: ReferenceSos) -> Result<[[f64; 6]; 2], ArgError> {
    let bad = |e: &dyn core::fmt::Display| ArgError::new("params", e.to_string());
    let r = Reference::new(&p.reference).map_err(|e| bad(&e))?;
    let design = match which {
        ReferenceSos::GRef => r.g_ref_sos(p.ts),
        ReferenceSos::GRefInvF => r.g_ref_inv_f_sos(p.ts),
    }
    .map_err(|e| bad(&e))?;
    Ok(design.sos_array())
}

/// One filter section as an `sos` row.
pub fn filter_sos(p: &Params, name: FilterSos) -> Result<[f64; 6], ArgError> {
    let (w, d, ts) = (p.reference.omega_f, p.reference.d_f, p.ts);
    let c = match name {
        FilterSos::Lowpass => BiquadCoeffs::lowpass(w, d, ts),
        FilterSos::LowpassDerivative => BiquadCoeffs::lowpass_derivative(w, d, ts),
        FilterSos::LowpassSecondDerivative => BiquadCoeffs::lowpass_second_derivative(w, d, ts),
    }
    .map_err(|e| ArgError::new("params", e.to_string()))?;
    Ok(c.sos_row())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_dc_gains() {
        let p = Params::start();
        let dc = |rows: &[[f64; 6]]| {
            rows.iter()
                .map(|r| (r[0] + r[1] + r[2]) / (r[3] + r[4] + r[5]))
                .product::<f64>()
        };
        let g = reference_sos(&p, ReferenceSos::GRef).unwrap();
        assert!((dc(&g) - 1.0 / p.reference.c_ref()).abs() < 1e-12);
        let gi = reference_sos(&p, ReferenceSos::GRefInvF).unwrap();
        assert!((dc(&gi) - p.reference.c_ref()).abs() < 1e-9);
        let f = filter_sos(&p, FilterSos::Lowpass).unwrap();
        assert!((dc(&[f]) - 1.0).abs() < 1e-12);
        assert_eq!("F".parse::<FilterSos>().unwrap_err().arg, "name");
    }
}
