//! Shape-generic discretisation of `(A, B, C, D)`: checks that name the
//! argument, then `sbw_core::discretize::{zoh, tustin}` on `DMatrix` (the
//! same code the firmware runs on fixed-size matrices).

use core::str::FromStr;

use nalgebra::DMatrix;
use sbw_core::discretize::{self, C2dError};

use crate::error::{one_of, ArgError};

/// A state-space model with dynamic dimensions.
#[derive(Clone, Debug, PartialEq)]
pub struct DynSs {
    /// State matrix `n × n`.
    pub a: DMatrix<f64>,
    /// Input matrix `n × m`.
    pub b: DMatrix<f64>,
    /// Output matrix `p × n`.
    pub c: DMatrix<f64>,
    /// Feed-through `p × m`.
    pub d: DMatrix<f64>,
}

/// Discretisation method.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Exact zero-order hold (`scipy.signal.cont2discrete(method="zoh")`).
    Zoh,
    /// Bilinear / Tustin, optionally pre-warped (`method="bilinear"`).
    Tustin,
}

impl Method {
    /// Accepted names.
    pub const NAMES: &'static [&'static str] = &["zoh", "tustin"];
}

impl FromStr for Method {
    type Err = ArgError;
    fn from_str(s: &str) -> Result<Self, ArgError> {
        match s {
            "zoh" => Ok(Method::Zoh),
            "tustin" => Ok(Method::Tustin),
            _ => Err(ArgError::new(
                "method",
                format!("unknown method '{s}' (expected {})", one_of(Method::NAMES)),
            )),
        }
    }
}

impl DynSs {
    /// Check `A: n×n, B: n×m, C: p×n, D: p×m` with `n ≥ 1`.
    pub fn check_shapes(&self) -> Result<(), ArgError> {
        let (n, na) = self.a.shape();
        if n != na {
            return Err(ArgError::new("A", format!("must be square, got {n}x{na}")));
        }
        if n == 0 {
            return Err(ArgError::new("A", "must have at least one state (got 0x0)"));
        }
        let (nb, m) = self.b.shape();
        if nb != n {
            return Err(ArgError::new(
                "B",
                format!("must have {n} rows (A is {n}x{n}), got {nb}x{m}"),
            ));
        }
        let (p, nc) = self.c.shape();
        if nc != n {
            return Err(ArgError::new(
                "C",
                format!("must have {n} columns (A is {n}x{n}), got {p}x{nc}"),
            ));
        }
        let (pd, md) = self.d.shape();
        if (pd, md) != (p, m) {
            return Err(ArgError::new(
                "D",
                format!("must be {p}x{m} (rows of C x columns of B), got {pd}x{md}"),
            ));
        }
        Ok(())
    }
}

fn c2d_error(e: C2dError) -> ArgError {
    match e {
        C2dError::BadStep => ArgError::new("dt", e.to_string()),
        C2dError::BadPrewarp => ArgError::new("prewarp", e.to_string()),
        // Shapes and finiteness are checked before, per argument.
        C2dError::NonFinite | C2dError::Singular | C2dError::Shape => {
            ArgError::new("A", e.to_string())
        }
    }
}

/// Discretise at sample time `dt`. `prewarp` (rad/s) applies to Tustin only.
///
/// ZOH leaves `C` and `D` unchanged (scipy returns them unchanged too).
pub fn discretize(
    ss: &DynSs,
    dt: f64,
    method: Method,
    prewarp: Option<f64>,
) -> Result<DynSs, ArgError> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(ArgError::new(
            "dt",
            format!("sample time must be finite and > 0, got {dt}"),
        ));
    }
    ss.check_shapes()?;
    match method {
        Method::Zoh => {
            if prewarp.is_some() {
                return Err(ArgError::new(
                    "prewarp",
                    "applies only to method='tustin' (ZOH is exact at every frequency)",
                ));
            }
            let (a, b) = discretize::zoh(&ss.a, &ss.b, dt).map_err(c2d_error)?;
            Ok(DynSs {
                a,
                b,
                c: ss.c.clone(),
                d: ss.d.clone(),
            })
        }
        Method::Tustin => {
            let (a, b, c, d) =
                discretize::tustin(&ss.a, &ss.b, &ss.c, &ss.d, dt, prewarp).map_err(c2d_error)?;
            Ok(DynSs { a, b, c, d })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn first_order() -> DynSs {
        DynSs {
            a: DMatrix::from_element(1, 1, -2.0),
            b: DMatrix::from_element(1, 1, 1.0),
            c: DMatrix::from_element(1, 1, 1.0),
            d: DMatrix::zeros(1, 1),
        }
    }

    #[test]
    fn zoh_first_order_closed_form() {
        let d = discretize(&first_order(), 0.1, Method::Zoh, None).unwrap();
        let e = (-0.2f64).exp();
        assert!((d.a[(0, 0)] - e).abs() < 1e-15);
        assert!((d.b[(0, 0)] - (1.0 - e) / 2.0).abs() < 1e-15);
    }

    #[test]
    fn errors_name_the_argument() {
        let ss = first_order();
        let arg = |r: Result<DynSs, ArgError>| r.unwrap_err().arg;
        assert_eq!(arg(discretize(&ss, 0.0, Method::Zoh, None)), "dt");
        assert_eq!(arg(discretize(&ss, f64::NAN, Method::Tustin, None)), "dt");
        assert_eq!(arg(discretize(&ss, 0.1, Method::Zoh, Some(1.0))), "prewarp");
        assert_eq!(
            arg(discretize(&ss, 0.1, Method::Tustin, Some(100.0))),
            "prewarp"
        );
        let mut bad = ss.clone();
        bad.b = DMatrix::zeros(2, 1);
        assert_eq!(arg(discretize(&bad, 0.1, Method::Zoh, None)), "B");
        let mut bad = ss.clone();
        bad.d = DMatrix::zeros(1, 2);
        assert_eq!(arg(discretize(&bad, 0.1, Method::Zoh, None)), "D");
        assert_eq!("bilinear".parse::<Method>().unwrap_err().arg, "method");
    }
}
