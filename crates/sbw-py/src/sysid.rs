//! System identification (SPEC §6, paper §II.C–D) from Python: Welch
//! spectra in scipy's conventions, the H1 estimate and the weighted
//! gain/phase fit of `J_mot`, `b_mot` of [`sbw_analysis::sysid`].
//!
//! Argument names follow `scipy.signal.csd` (`fs`, `nperseg`, `noverlap`,
//! `nfft`, `window`, `detrend`, `scaling`); [`SysIdError`]s become
//! `ValueError`s naming the argument they concern.

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyString};

use sbw_analysis::sysid::{
    Criterion, Detrend, FitOptions, InputHold, Model, Rate, ReferenceLaw, Scaling, SysIdError,
    Welch, WheelSide, Window,
};

use crate::error::ArgError;

/// A [`SysIdError`] as a `ValueError` naming the argument: `x`, `y` are
/// the Python names of the two signals (`"x", "y"` for the spectra,
/// `"u", "y"` for H1 and the fit).
pub fn sysid_error(e: SysIdError, x: &'static str, y: &'static str) -> PyErr {
    let arg = match e {
        SysIdError::TooShort { .. } => "nperseg",
        SysIdError::LengthMismatch { .. } => y,
        SysIdError::NonFinite { signal, .. } => {
            if signal == "output" {
                y
            } else {
                x
            }
        }
        SysIdError::InvalidOption { field, .. } => field,
        SysIdError::TooFewBins { .. } => "coherence_min",
        SysIdError::Singular
        | SysIdError::NoConvergence { .. }
        | SysIdError::NonPhysical { .. } => {
            return PyValueError::new_err(format!("identification failed: {e}"));
        }
    };
    // The core's messages for a non-finite sample say "input"/"output".
    let msg = match e {
        SysIdError::NonFinite { index, .. } => format!("sample {index} is not finite"),
        other => other.to_string(),
    };
    ArgError::new(arg, msg).into()
}

/// The Welch settings from the scipy-like arguments.
#[allow(clippy::too_many_arguments)]
pub fn welch_config(
    fs: f64,
    nperseg: usize,
    noverlap: Option<usize>,
    nfft: Option<usize>,
    window: &str,
    detrend: &Bound<'_, PyAny>,
    scaling: &str,
) -> PyResult<Welch> {
    let mut w = Welch::new(fs, nperseg);
    w.noverlap = noverlap;
    w.nfft = nfft;
    w.window = match window {
        "hann" | "hanning" => Window::Hann,
        "boxcar" | "rectangular" | "rect" => Window::Boxcar,
        _ => {
            return Err(ArgError::new(
                "window",
                format!("unsupported window '{window}' (expected 'hann', 'boxcar')"),
            )
            .into())
        }
    };
    w.detrend = parse_detrend(detrend)?;
    w.scaling = match scaling {
        "density" => Scaling::Density,
        "spectrum" => Scaling::Spectrum,
        _ => {
            return Err(ArgError::new(
                "scaling",
                format!("unknown scaling '{scaling}' (expected 'density', 'spectrum')"),
            )
            .into())
        }
    };
    w.validate().map_err(|e| sysid_error(e, "x", "y"))?;
    Ok(w)
}

/// `detrend=`: `"constant"`, `"linear"`, `False` (or `"none"`).
fn parse_detrend(obj: &Bound<'_, PyAny>) -> PyResult<Detrend> {
    if let Ok(b) = obj.cast::<PyBool>() {
        return if b.is_true() {
            Err(ArgError::new("detrend", "True is not a detrend type (use 'constant')").into())
        } else {
            Ok(Detrend::None)
        };
    }
    let Ok(s) = obj.cast::<PyString>() else {
        return Err(PyTypeError::new_err(
            "argument `detrend`: must be 'constant', 'linear' or False",
        ));
    };
    match s.to_cow()?.as_ref() {
        "constant" => Ok(Detrend::Constant),
        "linear" => Ok(Detrend::Linear),
        "none" => Ok(Detrend::None),
        other => Err(ArgError::new(
            "detrend",
            format!("unknown detrend '{other}' (expected 'constant', 'linear', False)"),
        )
        .into()),
    }
}

/// Which identification test (the `test` argument).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TestName {
    /// (a) passive.
    Passive,
    /// (b) known reference law.
    Reference,
    /// (c) hands-off motor excitation.
    Motor,
}

impl TestName {
    /// Parse `test`.
    pub fn parse(name: &str) -> Result<Self, ArgError> {
        match name {
            "passive" => Ok(TestName::Passive),
            "reference" => Ok(TestName::Reference),
            "motor" => Ok(TestName::Motor),
            _ => Err(ArgError::new(
                "test",
                format!("unknown test '{name}' (expected 'passive', 'reference', 'motor')"),
            )),
        }
    }
}

/// The model options of [`build_model`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelArgs {
    /// `c_ref`, `k_ref` of test (b).
    pub reference: Option<(f64, f64)>,
    /// `rate=` of test (b).
    pub rate: Rate,
    /// `k_tb=` of test (b) (bar damping of the sampled sensor; 0 neglects it).
    pub k_tb: f64,
    /// `wheel=` of test (c) (with the wheel side known).
    pub wheel: Option<WheelSide>,
    /// `hold=`: `None` takes the test's default.
    pub hold: Option<InputHold>,
}

/// The model of a test with its options, cross-checked.
pub fn build_model(test: TestName, a: &ModelArgs) -> Result<Model, ArgError> {
    let only = |what: &'static str, set: bool, test_name: &str| {
        if set {
            Err(ArgError::new(
                what,
                format!("is only used with test='{test_name}'"),
            ))
        } else {
            Ok(())
        }
    };
    if test != TestName::Reference {
        only("c_ref", a.reference.is_some(), "reference")?;
        only("k_tb", a.k_tb != 0.0, "reference")?;
        only("rate", a.rate != Rate::Instantaneous, "reference")?;
    }
    if test != TestName::Motor {
        only("wheel", a.wheel.is_some(), "motor")?;
    }
    let model = match test {
        TestName::Passive => Model::passive(),
        TestName::Reference => {
            let (c, k) = a
                .reference
                .ok_or_else(|| ArgError::new("c_ref", "test='reference' needs c_ref and k_ref"))?;
            Model::reference_law(
                ReferenceLaw::new(c, k)
                    .with_rate(a.rate)
                    .with_bar_damping(a.k_tb),
            )
        }
        TestName::Motor => match a.wheel {
            Some(w) => Model::motor_with_wheel(w),
            None => Model::motor(),
        },
    };
    let model = match a.hold {
        Some(h) => model.with_hold(h),
        None => model,
    };
    model.validate().map_err(|e| match e {
        SysIdError::InvalidOption { field, reason } => {
            let arg = if field.starts_with("c_ref") {
                "c_ref"
            } else {
                "wheel"
            };
            ArgError::new(arg, format!("{field}: {reason}"))
        }
        other => ArgError::new("test", other.to_string()),
    })?;
    Ok(model)
}

/// `wheel=`: a dict with exactly `j_s`, `b_s`, `c_tb`, `k_tb`.
pub fn parse_wheel(obj: &Bound<'_, PyAny>) -> PyResult<WheelSide> {
    let d = obj
        .cast::<PyDict>()
        .map_err(|_| PyTypeError::new_err("argument `wheel`: must be a dict"))?;
    const KEYS: [&str; 4] = ["j_s", "b_s", "c_tb", "k_tb"];
    for k in d.keys() {
        let k: String = k
            .extract()
            .map_err(|_| PyTypeError::new_err("argument `wheel`: keys must be str"))?;
        if !KEYS.contains(&k.as_str()) {
            return Err(ArgError::new(
                "wheel",
                format!("unknown key '{k}' (expected j_s, b_s, c_tb, k_tb)"),
            )
            .into());
        }
    }
    let get = |k: &str| -> PyResult<f64> {
        let v = d
            .get_item(k)?
            .ok_or_else(|| ArgError::new("wheel", format!("missing key '{k}'")))?;
        crate::simulate::real(&format!("wheel['{k}']"), &v)
    };
    Ok(WheelSide {
        j_s: get("j_s")?,
        b_s: get("b_s")?,
        c_tb: get("c_tb")?,
        k_tb: get("k_tb")?,
    })
}

/// `rate=` of test (b).
pub fn parse_rate(name: &str) -> Result<Rate, ArgError> {
    match name {
        "instantaneous" => Ok(Rate::Instantaneous),
        "backward_difference" => Ok(Rate::BackwardDifference),
        _ => Err(ArgError::new(
            "rate",
            format!("unknown rate '{name}' (expected 'instantaneous', 'backward_difference')"),
        )),
    }
}

/// `hold=`: `"sampled"` or `"zoh"` (with `delay_samples`).
pub fn parse_hold(name: Option<&str>, delay_samples: u32) -> Result<Option<InputHold>, ArgError> {
    match name {
        None if delay_samples == 0 => Ok(None),
        None | Some("zoh") => Ok(Some(InputHold::Zoh { delay_samples })),
        Some("sampled") if delay_samples == 0 => Ok(Some(InputHold::Sampled)),
        Some("sampled") => Err(ArgError::new(
            "delay_samples",
            "is only used with hold='zoh'",
        )),
        Some(other) => Err(ArgError::new(
            "hold",
            format!("unknown hold '{other}' (expected 'sampled', 'zoh')"),
        )),
    }
}

/// `criterion=`.
pub fn parse_criterion(name: &str) -> Result<Criterion, ArgError> {
    match name {
        "gain_phase" => Ok(Criterion::GainPhase),
        "linear" => Ok(Criterion::Linear),
        _ => Err(ArgError::new(
            "criterion",
            format!("unknown criterion '{name}' (expected 'gain_phase', 'linear')"),
        )),
    }
}

/// The fit options, checked.
pub fn fit_options(
    coherence_min: f64,
    min_bins: usize,
    f_min: f64,
    f_max: f64,
    criterion: Criterion,
    max_iter: usize,
    weight_smoothing: usize,
) -> Result<FitOptions, ArgError> {
    let o = FitOptions {
        coherence_min,
        min_bins,
        f_min,
        f_max,
        criterion,
        max_iter,
        weight_smoothing,
    };
    o.validate().map_err(|e| match e {
        SysIdError::InvalidOption { field, reason } => {
            let arg = if field == "f_min/f_max" {
                "f_min"
            } else {
                field
            };
            ArgError::new(arg, reason)
        }
        other => ArgError::new("coherence_min", other.to_string()),
    })?;
    Ok(o)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn model_options_are_cross_checked() {
        let base = ModelArgs {
            reference: None,
            rate: Rate::Instantaneous,
            k_tb: 0.0,
            wheel: None,
            hold: None,
        };
        assert_eq!(
            build_model(TestName::Passive, &base).unwrap(),
            Model::passive()
        );
        assert_eq!(
            build_model(TestName::Reference, &base).unwrap_err().arg,
            "c_ref"
        );
        let with_ref = ModelArgs {
            reference: Some((12.0, 0.2)),
            ..base
        };
        assert_eq!(
            build_model(TestName::Passive, &with_ref).unwrap_err().arg,
            "c_ref"
        );
        assert!(build_model(TestName::Reference, &with_ref).is_ok());
        let bad = ModelArgs {
            reference: Some((-1.0, 0.2)),
            ..base
        };
        assert_eq!(
            build_model(TestName::Reference, &bad).unwrap_err().arg,
            "c_ref"
        );
        assert_eq!(
            parse_hold(Some("sampled"), 1).unwrap_err().arg,
            "delay_samples"
        );
        assert_eq!(TestName::parse("x").unwrap_err().arg, "test");
        assert_eq!(
            fit_options(1.5, 10, 0.0, f64::INFINITY, Criterion::GainPhase, 100, 4)
                .unwrap_err()
                .arg,
            "coherence_min"
        );
    }
}
