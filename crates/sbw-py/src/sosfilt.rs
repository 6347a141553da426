//! `sosfilt` through sbw's own biquad realisations, for any number of
//! sections (a `Vec` of sections: host only, the firmware uses the
//! fixed-size `sbw_core::filter::Sos`).
//!
//! The sections are applied one after the other over the whole signal
//! (section-major). Each section performs exactly the same floating-point
//! operations, in the same order, as when the cascade is stepped sample by
//! sample, so the result is bit-identical to `Sos::process` and cache-friendly.

use core::str::FromStr;

use sbw_core::filter::{BiquadCoeffs, Df1, Df2t, FilterError, Section, Svf};
use sbw_core::Real;

use crate::error::{one_of, ArgError};

/// Which realisation steps the sections.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Realisation {
    /// Transposed direct form II ([`Df2t`]).
    Df2t,
    /// Direct form I ([`Df1`]).
    Df1,
    /// Trapezoidal state-variable filter ([`Svf`]); stable sections only.
    Svf,
}

impl Realisation {
    /// Accepted names.
    pub const NAMES: &'static [&'static str] = &["df2t", "df1", "svf"];
}

impl FromStr for Realisation {
    type Err = ArgError;
    fn from_str(s: &str) -> Result<Self, ArgError> {
        match s {
            "df2t" => Ok(Realisation::Df2t),
            "df1" => Ok(Realisation::Df1),
            "svf" => Ok(Realisation::Svf),
            _ => Err(ArgError::new(
                "realisation",
                format!(
                    "unknown realisation '{s}' (expected {})",
                    one_of(Realisation::NAMES)
                ),
            )),
        }
    }
}

/// The arithmetic the filter runs in (and the output dtype).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Precision {
    /// `float64`.
    F64,
    /// `float32`: coefficients rounded once from the `f64` design, as on a
    /// single-precision FPU.
    F32,
}

impl Precision {
    /// Accepted names (NumPy dtype names).
    pub const NAMES: &'static [&'static str] = &["float64", "float32"];
}

impl FromStr for Precision {
    type Err = ArgError;
    fn from_str(s: &str) -> Result<Self, ArgError> {
        match s {
            "float64" => Ok(Precision::F64),
            "float32" => Ok(Precision::F32),
            _ => Err(ArgError::new(
                "dtype",
                format!(
                    "unknown dtype '{s}' (expected {})",
                    one_of(Precision::NAMES)
                ),
            )),
        }
    }
}

/// scipy `sos` rows `[b0, b1, b2, a0, a1, a2]` as designs; `a0` must be
/// exactly 1 (scipy's `sosfilt` requires the same) and every entry finite.
pub fn coeffs_from_rows(rows: &[[f64; 6]]) -> Result<Vec<BiquadCoeffs>, ArgError> {
    if rows.is_empty() {
        return Err(ArgError::new("sos", "must have at least one section"));
    }
    rows.iter()
        .enumerate()
        .map(|(i, r)| {
            if r.iter().any(|v| !v.is_finite()) {
                return Err(ArgError::new(
                    "sos",
                    format!("row {i} contains non-finite values"),
                ));
            }
            let [b0, b1, b2, a0, a1, a2] = *r;
            #[allow(clippy::float_cmp)]
            if a0 != 1.0 {
                return Err(ArgError::new(
                    "sos",
                    format!("row {i} has a0 = {a0}; sections must be normalised to a0 = 1"),
                ));
            }
            Ok(BiquadCoeffs {
                b: [b0, b1, b2],
                a: [a1, a2],
            })
        })
        .collect()
}

fn run<T: Real, S: Section<T>>(sections: Vec<S>, y: &mut [T]) {
    for mut s in sections {
        for v in y.iter_mut() {
            *v = s.process(*v);
        }
    }
}

/// Filter `x` (zero initial state) through the cascade realised as `r`,
/// computing in `T`. Fails only for [`Realisation::Svf`] with a section that
/// is not strictly stable.
pub fn sosfilt<T: Real>(
    coeffs: &[BiquadCoeffs],
    r: Realisation,
    x: &[f64],
) -> Result<Vec<T>, ArgError> {
    let mut y: Vec<T> = x.iter().map(|&v| T::of(v)).collect();
    match r {
        Realisation::Df2t => run(coeffs.iter().map(Df2t::<T>::new).collect(), &mut y),
        Realisation::Df1 => run(coeffs.iter().map(Df1::<T>::new).collect(), &mut y),
        Realisation::Svf => {
            let sections = coeffs
                .iter()
                .enumerate()
                .map(|(i, c)| {
                    Svf::<T>::new(c).map_err(|e| match e {
                        FilterError::Unstable => ArgError::new(
                            "sos",
                            format!(
                                "row {i} is not strictly stable (|a2| < 1 and |a1| < 1 + a2 \
                                 fail); the 'svf' realisation needs stable sections"
                            ),
                        ),
                        e => ArgError::new("sos", format!("row {i}: {e}")),
                    })
                })
                .collect::<Result<Vec<_>, _>>()?;
            run(sections, &mut y);
        }
    }
    Ok(y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use sbw_core::filter::sos::SosDesign;

    #[test]
    fn matches_the_fixed_size_cascade_bit_for_bit() {
        let c1 = BiquadCoeffs::lowpass(200.0, 1.0, 1e-3).unwrap();
        let c2 = BiquadCoeffs::bilinear([1.0, 3.0, 50.0], [1.0, 5.0, 40.0], 1e-3, None).unwrap();
        let design = SosDesign {
            sections: [c1, c2],
            gain: 1.0,
        };
        let x: Vec<f64> = (0..200)
            .map(|k| ((k * 37 % 11) as f64 - 5.0) * 0.3)
            .collect();
        for r in [Realisation::Df2t, Realisation::Df1, Realisation::Svf] {
            let y = sosfilt::<f32>(&[c1, c2], r, &x).unwrap();
            let want: Vec<f32> = match r {
                Realisation::Df2t => {
                    let mut s = design.df2t::<f32>();
                    x.iter().map(|&v| s.process(v as f32)).collect()
                }
                Realisation::Df1 => {
                    let mut s = design.df1::<f32>();
                    x.iter().map(|&v| s.process(v as f32)).collect()
                }
                Realisation::Svf => {
                    let mut s = design.svf::<f32>().unwrap();
                    x.iter().map(|&v| s.process(v as f32)).collect()
                }
            };
            assert_eq!(y, want, "{r:?}");
        }
    }

    #[test]
    fn rejects_bad_rows() {
        assert_eq!(coeffs_from_rows(&[]).unwrap_err().arg, "sos");
        let e = coeffs_from_rows(&[[1.0, 0.0, 0.0, 2.0, 0.0, 0.0]]).unwrap_err();
        assert!(e.reason.contains("a0 = 2"), "{e}");
        let unstable = coeffs_from_rows(&[[1.0, 0.0, 0.0, 1.0, -2.0, 1.0]]).unwrap();
        let e = sosfilt::<f64>(&unstable, Realisation::Svf, &[1.0]).unwrap_err();
        assert!(e.reason.contains("row 0"), "{e}");
        // The direct forms realise unstable sections too (as scipy does).
        assert!(sosfilt::<f64>(&unstable, Realisation::Df2t, &[1.0]).is_ok());
    }
}
