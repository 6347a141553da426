//! `simulate`: one closed-loop run from Python arguments, as the
//! [`Scenario`] of `sbw_analysis::sim::scenario` that `sbw simulate` also
//! runs, so a Python run and a CLI run with the same settings are the same
//! run (`tests/python/test_same_run.py` checks it trace for trace).
//!
//! Everything is parsed and validated here, with the GIL held, into a
//! [`Setup`]: each argument is type-checked as it is read and then checked
//! by the scenario's own [`Field::check`] and combination checks; a
//! [`ScenarioError`] becomes a `ValueError` naming the argument
//! (`argument `oversampling`: …`) or the excitation key
//! (`argument `excitation['hz']`: …`) in [`scenario_error`].
//! [`Setup::build`] makes the [`ClosedLoop`] (an error of the controller or
//! the simulator becomes a `ValueError` with its message), and [`run`] steps
//! it with the GIL released, in chunks so Ctrl-C is honoured.
//!
//! ## Speed
//!
//! [`run_rows`] is what `sbw.simulate` runs. Two things make it faster than
//! [`run`], neither changing a value (tests: `record_rows_is_record` in
//! `sbw_analysis::sim::run`, `tracking_off_changes_no_signal_of_a_run_without_a_switch`
//! in `sbw_core::control`, and `test_simulate.py`'s golden checks):
//!
//! - **No tracking.** A run here cannot switch controllers (a [`Scenario`]
//!   has no switch), so the inactive controllers' filters, which only a
//!   switch would read, are not stepped ([`Haptic::set_tracking`]). Users
//!   who switch do so from Rust (`ClosedLoop::switch_to`), where tracking
//!   stays on by default.
//! - **One table, written in place.** The result is one NumPy array of
//!   `ROWS × periods` (`t` and the 17 signals), filled while the GIL is
//!   released; the dict's arrays are its rows (views, no copy). NumPy asks
//!   the kernel for huge pages for an array of 4 MB or more
//!   (`madvise(MADV_HUGEPAGE)`), which removes most of the page faults that
//!   17 separately grown `Vec`s took on first touch (8 MB for 60 000
//!   periods).
//!
//! [`Haptic::set_tracking`]: sbw_core::control::Haptic::set_tracking

use numpy::{PyArray2, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::{PyOverflowError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyString};

use sbw_analysis::sim::scenario::{
    check_motor_config, check_quantum, default_amplitude, ControllerChoice, ExcitationKind,
    ExcitationSpec, Field, ScenarioError,
};
use sbw_analysis::sim::{record_rows, ClosedLoop, Options, Scenario, SimError, Trace, ROWS};
use sbw_core::control::Limits;
use sbw_core::excitation::Excitation;
use sbw_core::params::Params;
use sbw_core::sensor::Sensors;
use sbw_core::Real;

use crate::error::{one_of, ArgError};
use crate::sosfilt::Precision;

/// Periods per chunk between two checks for Ctrl-C.
pub const CHUNK: usize = 50_000;

/// A controller name (`ValueError` naming `controller` otherwise).
pub fn parse_controller(name: &str) -> Result<ControllerChoice, ArgError> {
    name.parse()
        .map_err(|e: sbw_analysis::sim::scenario::UnknownName| {
            ArgError::new("controller", e.to_string())
        })
}

/// An excitation name (`ValueError` naming `excitation` otherwise).
pub fn parse_excitation_kind(name: &str) -> Result<ExcitationKind, ArgError> {
    name.parse()
        .map_err(|e: sbw_analysis::sim::scenario::UnknownName| {
            ArgError::new("excitation", e.to_string())
        })
}

/// The Python name of a field: the argument, or `excitation['key']`.
fn py_name(field: Field) -> String {
    if field.is_excitation() {
        format!("excitation['{}']", field.name())
    } else {
        field.name().to_owned()
    }
}

/// The integer range of a field with a range.
fn int_range(field: Field) -> (i128, i128) {
    // Every integer field has a range of whole numbers.
    let (lo, hi) = field.range().unwrap_or((0.0, 0.0));
    (lo as i128, hi as i128)
}

/// A rejected scenario as a `ValueError` naming the argument.
pub fn scenario_error(e: ScenarioError) -> PyErr {
    match e {
        ScenarioError::Range { field, lo, hi, got } => value_error(
            &py_name(field),
            format!("must be in [{lo}, {hi}], got {got}"),
        ),
        ScenarioError::NotPositive { field, got } => value_error(
            &py_name(field),
            format!("must be finite and > 0, got {got}"),
        ),
        ScenarioError::Band { f0, f1 } => value_error(
            "excitation",
            format!("f1 ({f1} Hz) must not be below f0 ({f0} Hz)"),
        ),
        ScenarioError::QuantumAboveMMax { quantum, m_max } => value_error(
            "quantum",
            format!("must not exceed m_max = {m_max}, got {quantum}"),
        ),
        ScenarioError::MotorNeedsHandsOff { config } => value_error(
            "config",
            format!(
                "controller 'motor' is the hands-off motor-excitation test: \
                 use config 'hands_off', not '{}'",
                config.name()
            ),
        ),
        ScenarioError::ReferenceGainMissing(field) => {
            value_error(field.name(), "is required with controller 'reference'")
        }
        ScenarioError::ReferenceGainUnused(field) => {
            value_error(field.name(), "is only used with controller 'reference'")
        }
        ScenarioError::TooShort { duration, ts } => value_error(
            "duration",
            format!("{duration} s is shorter than one controller period (ts = {ts} s)"),
        ),
        ScenarioError::Excitation(e) => value_error("excitation", e),
        ScenarioError::Control(e) => sim_error(SimError::Control(e)),
        ScenarioError::Sim(e) => sim_error(e),
    }
}

/// A Python error on the way through [`ExcitationSpec::resolve_with`].
struct Fail(PyErr);

impl From<ScenarioError> for Fail {
    fn from(e: ScenarioError) -> Self {
        Fail(scenario_error(e))
    }
}

/// A real argument checked by the scenario (`field`'s range, or finite and
/// `> 0`).
fn checked(field: Field, obj: &Bound<'_, PyAny>) -> PyResult<f64> {
    field
        .check(real(&py_name(field), obj)?)
        .map_err(scenario_error)
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map_or_else(|_| "<unknown type>".to_owned(), |n| n.to_string())
}

fn value_error(name: &str, reason: impl core::fmt::Display) -> PyErr {
    PyValueError::new_err(format!("argument `{name}`: {reason}"))
}

fn type_error(name: &str, reason: impl core::fmt::Display) -> PyErr {
    PyTypeError::new_err(format!("argument `{name}`: {reason}"))
}

/// A real number: `float`, `int`, NumPy scalars and 0-d arrays, not `bool`
/// nor an array with dimensions (`TypeError` naming `name`).
pub fn real(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<f64> {
    let wrong = || {
        type_error(
            name,
            format!("must be a real number, got {}", type_name(obj)),
        )
    };
    if obj.is_instance_of::<PyBool>() {
        return Err(wrong());
    }
    if let Ok(a) = obj.cast::<PyUntypedArray>() {
        if a.ndim() != 0 {
            return Err(wrong());
        }
    }
    obj.extract::<f64>().map_err(|e| {
        if e.is_instance_of::<PyTypeError>(obj.py()) {
            wrong()
        } else {
            value_error(name, e)
        }
    })
}

/// An integer (`int`, NumPy integers; not `bool`, not `float`) in
/// `[lo, hi]`.
pub fn int_in(name: &str, obj: &Bound<'_, PyAny>, (lo, hi): (i128, i128)) -> PyResult<i128> {
    let wrong = || type_error(name, format!("must be an int, got {}", type_name(obj)));
    if obj.is_instance_of::<PyBool>() || obj.is_instance_of::<PyFloat>() {
        return Err(wrong());
    }
    let out_of_range = || value_error(name, format!("must be in [{lo}, {hi}], got {obj}"));
    match obj.extract::<i128>() {
        Ok(v) if (lo..=hi).contains(&v) => Ok(v),
        Ok(_) => Err(out_of_range()),
        Err(e) if e.is_instance_of::<PyOverflowError>(obj.py()) => Err(out_of_range()),
        Err(e) if e.is_instance_of::<PyTypeError>(obj.py()) => Err(wrong()),
        Err(e) => Err(e),
    }
}

/// A `str` argument (`TypeError` naming it otherwise).
pub fn string(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<String> {
    obj.cast::<PyString>()
        .map_err(|_| type_error(name, format!("must be a str, got {}", type_name(obj))))?
        .to_cow()
        .map(|s| s.into_owned())
}

/// The fields of an excitation dict (or none, for a name).
struct Fields<'py> {
    dict: Option<Bound<'py, PyDict>>,
}

impl<'py> Fields<'py> {
    /// The value of `field`'s key, type-checked (`tones` also range-checked,
    /// as an integer), or `None` if the key is absent.
    fn get(&self, field: Field) -> PyResult<Option<f64>> {
        let Some(v) = (match &self.dict {
            Some(d) => d.get_item(field.name())?,
            None => None,
        }) else {
            return Ok(None);
        };
        let name = py_name(field);
        Ok(Some(if field == Field::Tones {
            // In [1, MAX_TONES]: exact as f64.
            int_in(&name, &v, int_range(field))? as f64
        } else {
            real(&name, &v)?
        }))
    }
}

/// The excitation from a name (the defaults) or a dict
/// `{"kind": name, field: value, …}` (missing fields take the defaults;
/// unknown keys are rejected), resolved by [`ExcitationSpec::resolve_with`].
/// `amplitude` is the default amplitude / RMS, `duration` the run's (the
/// default chirp sweep time).
pub fn excitation(obj: &Bound<'_, PyAny>, amplitude: f64, duration: f64) -> PyResult<Excitation> {
    let (kind, fields) = if let Ok(s) = obj.cast::<PyString>() {
        let kind = parse_excitation_kind(&s.to_cow()?)?;
        (kind, Fields { dict: None })
    } else if let Ok(d) = obj.cast::<PyDict>() {
        let kind_obj = d.get_item("kind")?.ok_or_else(|| {
            value_error(
                "excitation",
                format!(
                    "missing key 'kind' (one of {})",
                    one_of(ExcitationKind::NAMES)
                ),
            )
        })?;
        let kind = parse_excitation_kind(&string("excitation['kind']", &kind_obj)?)?;
        for key in d.keys() {
            let name = key.cast::<PyString>().map_err(|_| {
                type_error(
                    "excitation",
                    format!("keys must be str, got {}", type_name(&key)),
                )
            })?;
            let name = name.to_cow()?;
            if name != "kind" && !kind.fields().contains(&name.as_ref()) {
                return Err(value_error(
                    "excitation",
                    format!(
                        "unknown key '{name}' for kind '{}' (expected 'kind', {})",
                        kind.name(),
                        one_of(kind.fields())
                    ),
                ));
            }
        }
        (
            kind,
            Fields {
                dict: Some(d.clone()),
            },
        )
    } else {
        return Err(type_error(
            "excitation",
            format!("must be a str or a dict, got {}", type_name(obj)),
        ));
    };
    ExcitationSpec::resolve_with(kind, amplitude, duration, |field| {
        fields.get(field).map_err(Fail)
    })
    .map_err(|Fail(e)| e)
}

/// The keyword options of `simulate`, as Python objects (`None`: not given
/// or `None`, i.e. the default).
#[derive(Default)]
pub struct RawOptions<'a, 'py> {
    /// `oversampling` (int, default 10).
    pub oversampling: Option<&'a Bound<'py, PyAny>>,
    /// `delay_samples` (0 or 1, default 0).
    pub delay_samples: Option<&'a Bound<'py, PyAny>>,
    /// `drive_limit` \[Nm\] (default 7.5).
    pub drive_limit: Option<&'a Bound<'py, PyAny>>,
    /// `m_max` \[Nm\] (default 7.5).
    pub m_max: Option<&'a Bound<'py, PyAny>>,
    /// `quantum` \[Nm\] (default none).
    pub quantum: Option<&'a Bound<'py, PyAny>>,
    /// `rate_max` \[Nm/s\] (default none).
    pub rate_max: Option<&'a Bound<'py, PyAny>>,
    /// `sensors`: `"rig"` (default) or `"ideal"`.
    pub sensors: Option<&'a Bound<'py, PyAny>>,
    /// `torque_noise` \[Nm\] (default 0).
    pub torque_noise: Option<&'a Bound<'py, PyAny>>,
    /// `angle_noise` \[rad\] (default 0).
    pub angle_noise: Option<&'a Bound<'py, PyAny>>,
    /// `c_ref` \[Nm/rad\] (`"reference"` only).
    pub c_ref: Option<&'a Bound<'py, PyAny>>,
    /// `k_ref` \[Nms/rad\] (`"reference"` only).
    pub k_ref: Option<&'a Bound<'py, PyAny>>,
    /// `dtype`: `"float64"` (default) or `"float32"`.
    pub dtype: Option<&'a Bound<'py, PyAny>>,
    /// `limit_cycle`: the limit-cycle monitor (bool, default `True`).
    pub limit_cycle: Option<&'a Bound<'py, PyAny>>,
}

/// A validated run.
#[derive(Clone, Copy, Debug)]
pub struct Setup {
    /// The parameters.
    pub params: Params,
    /// The run.
    pub scenario: Scenario,
    /// Number of periods, `round(duration / ts)` (≥ 1).
    pub periods: usize,
    /// The haptic controller's arithmetic.
    pub precision: Precision,
}

/// The positional arguments of `simulate`, as Python objects.
pub struct RawArgs<'a, 'py> {
    /// Params dict.
    pub params: &'a Bound<'py, PyAny>,
    /// Controller name.
    pub controller: &'a Bound<'py, PyAny>,
    /// Configuration name.
    pub config: &'a Bound<'py, PyAny>,
    /// Excitation name or dict.
    pub excitation: &'a Bound<'py, PyAny>,
    /// Duration \[s\].
    pub duration: &'a Bound<'py, PyAny>,
    /// Seed (default 0).
    pub seed: Option<&'a Bound<'py, PyAny>>,
}

impl Setup {
    /// Parse and validate everything, each argument as it is read (module
    /// docs).
    pub fn parse(a: &RawArgs<'_, '_>, o: &RawOptions<'_, '_>) -> PyResult<Setup> {
        let controller = parse_controller(&string("controller", a.controller)?)?;
        let config = crate::parse_config(&string("config", a.config)?)?;
        check_motor_config(controller, config).map_err(scenario_error)?;
        let duration = checked(Field::Duration, a.duration)?;
        let excitation = excitation(
            a.excitation,
            default_amplitude(controller, config),
            duration,
        )?;
        let seed = match a.seed {
            Some(s) => int_in("seed", s, (0, i128::from(u64::MAX)))? as u64,
            None => 0,
        };
        let params = crate::params::parse(a.params)?;

        let mut options = Options::default();
        if let Some(v) = o.oversampling {
            options.oversampling =
                int_in("oversampling", v, int_range(Field::Oversampling))? as u32;
        }
        if let Some(v) = o.delay_samples {
            options.delay_samples =
                int_in("delay_samples", v, int_range(Field::DelaySamples))? as u8;
        }
        if let Some(v) = o.drive_limit {
            options.drive_limit = checked(Field::DriveLimit, v)?;
        }
        let mut limits = Limits::default();
        if let Some(v) = o.m_max {
            limits.m_max = checked(Field::MMax, v)?;
        }
        if let Some(v) = o.quantum {
            limits.quantum = Some(checked(Field::Quantum, v)?);
            check_quantum(&limits).map_err(scenario_error)?;
        }
        if let Some(v) = o.rate_max {
            limits.rate_max = Some(checked(Field::RateMax, v)?);
        }
        options.limits = limits;
        if let Some(v) = o.limit_cycle {
            let on: bool = v.extract().map_err(|_| {
                pyo3::exceptions::PyTypeError::new_err("limit_cycle must be True or False")
            })?;
            if !on {
                options.safety = sbw_core::control::SafetyConfig::OFF;
            }
        }
        let mut sensors = match o.sensors {
            None => Sensors::rig(0),
            Some(v) => match string("sensors", v)?.as_str() {
                "rig" => Sensors::rig(0),
                "ideal" => Sensors::ideal(),
                other => {
                    return Err(value_error(
                        "sensors",
                        format!("unknown sensors '{other}' (expected 'rig', 'ideal')"),
                    ))
                }
            },
        };
        if let Some(v) = o.torque_noise {
            sensors.torque_noise = checked(Field::TorqueNoise, v)?;
        }
        if let Some(v) = o.angle_noise {
            sensors.angle_noise = checked(Field::AngleNoise, v)?;
        }
        options.sensors = sensors;
        let (c_ref, k_ref) = if controller == ControllerChoice::Reference {
            let need = |field: Field, v: Option<&Bound<'_, PyAny>>| match v {
                Some(v) => checked(field, v).map(Some),
                None => Err(scenario_error(ScenarioError::ReferenceGainMissing(field))),
            };
            (need(Field::CRef, o.c_ref)?, need(Field::KRef, o.k_ref)?)
        } else {
            for (field, v) in [(Field::CRef, o.c_ref), (Field::KRef, o.k_ref)] {
                if v.is_some() {
                    return Err(scenario_error(ScenarioError::ReferenceGainUnused(field)));
                }
            }
            (None, None)
        };
        let precision: Precision = match o.dtype {
            Some(v) => string("dtype", v)?.parse()?,
            None => Precision::F64,
        };
        let scenario = Scenario {
            controller,
            config,
            excitation: ExcitationSpec::from(excitation),
            duration,
            seed,
            options,
            c_ref,
            k_ref,
        };
        // ts > 0 was validated with the parameters.
        let periods = scenario
            .checked_periods(params.ts)
            .map_err(scenario_error)?;
        Ok(Setup {
            params,
            scenario,
            periods,
            precision,
        })
    }

    /// The closed loop at rest, the controller in `T` ([`Scenario::build`]).
    pub fn build<T: Real>(&self) -> PyResult<ClosedLoop<T>> {
        self.scenario.build(&self.params).map_err(scenario_error)
    }
}

/// A simulator error as a `ValueError` with the simulator's message.
pub fn sim_error(e: SimError) -> PyErr {
    PyValueError::new_err(format!("simulate: {e}"))
}

/// Run `periods` periods with the GIL released, in chunks of
/// [`CHUNK`] periods with a check for Ctrl-C (and other signals)
/// in between.
pub fn run<T: Real + Send>(
    py: Python<'_>,
    mut sim: ClosedLoop<T>,
    periods: usize,
) -> PyResult<Trace> {
    let mut trace = Trace::with_capacity(periods);
    let mut done = 0;
    while done < periods {
        let n = CHUNK.min(periods - done);
        py.detach(|| trace.record(&mut sim, n, |_, _| {}));
        done += n;
        py.check_signals()?;
    }
    Ok(trace)
}

/// Run `periods` periods as [`run`] does, into one `ROWS × periods` NumPy
/// table (row 0 `t`, then the [`Trace::names`] columns), with the
/// inactive controllers not tracked (module docs: the same values).
pub fn run_rows<'py, T: Real + Send>(
    py: Python<'py>,
    mut sim: ClosedLoop<T>,
    periods: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    if let Some(h) = sim.haptic_mut() {
        h.set_tracking(false);
    }
    // `numpy.empty`, not `zeros`: every element is written below (all rows
    // of every period), so the memset of a reused heap block is saved
    // (~0.5 ms of a 60 s run); on an error the array is dropped unseen.
    let table = py
        .import("numpy")?
        .getattr("empty")?
        .call1(((ROWS, periods),))?
        .cast_into::<PyArray2<f64>>()?;
    {
        let mut rw = table.readwrite();
        // A fresh C-contiguous array: always a slice.
        let rows = rw
            .as_slice_mut()
            .map_err(|e| PyValueError::new_err(format!("simulate: {e}")))?;
        let mut done = 0;
        while done < periods {
            let n = CHUNK.min(periods - done);
            py.detach(|| record_rows(&mut sim, rows, periods, done, n));
            done += n;
            py.check_signals()?;
        }
    }
    Ok(table)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_names_name_the_argument() {
        assert_eq!(parse_controller("open_loop"), Ok(ControllerChoice::Open));
        let e = parse_controller("pid").unwrap_err();
        assert_eq!(e.arg, "controller");
        assert!(e.reason.contains("'pid'"), "{e}");
        assert_eq!(parse_excitation_kind("noise"), Ok(ExcitationKind::Noise));
        assert_eq!(
            parse_excitation_kind("square").unwrap_err().arg,
            "excitation"
        );
    }

    #[test]
    fn excitation_fields_are_named_as_dict_keys() {
        assert_eq!(py_name(Field::CutoffHz), "excitation['cutoff_hz']");
        assert_eq!(py_name(Field::DelaySamples), "delay_samples");
        assert_eq!(int_range(Field::Oversampling), (1, 1000));
    }
}
