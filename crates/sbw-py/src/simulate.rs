//! `simulate`: one closed-loop run of [`sbw_core::sim`] from Python
//! arguments, with the defaults and range checks of the CLI's
//! `sbw simulate` (`src/cli/simulate.rs`), so a Python run and a CLI run with
//! the same settings are the same run.
//!
//! Everything is parsed and validated here, with the GIL held, into a
//! [`Setup`]; [`Setup::build`] makes the [`ClosedLoop`] (its own
//! [`SimError`] becomes a `ValueError` with the simulator's message), and
//! [`run`] steps it with the GIL released, in chunks so Ctrl-C is honoured.
//! Messages name the argument (`argument `oversampling`: …`) or the
//! excitation key (`argument `excitation['hz']`: …`).

use core::str::FromStr;

use numpy::{PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::{PyOverflowError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyString};

use sbw_analysis::sim::{ClosedLoop, Law, Options, SimError, Trace};
use sbw_core::control::{Haptic, Kind, Limits};
use sbw_core::excitation::{Excitation, MAX_TONES};
use sbw_core::params::Params;
use sbw_core::plant::Config;
use sbw_core::sensor::Sensors;
use sbw_core::Real;

use crate::error::{one_of, ArgError};
use crate::sosfilt::Precision;

/// The control law of a run (the CLI's `--controller`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Controller {
    /// Open loop (9).
    Open,
    /// Torque control (13).
    Torque,
    /// Position control (25), (29).
    Position,
    /// Motor off (identification test a).
    Off,
    /// `M_mot = c_ref θ_mot + k_ref ω_mot` (identification test b).
    Reference,
    /// The excitation is the motor torque, hands off (identification test c).
    Motor,
}

impl Controller {
    /// Accepted names (`"open_loop"`, the [`Kind`] name, is an alias of
    /// `"open"`).
    pub const NAMES: &'static [&'static str] =
        &["open", "torque", "position", "none", "reference", "motor"];

    /// The haptic kind, for the three haptic controllers.
    #[must_use]
    pub fn kind(self) -> Option<Kind> {
        match self {
            Controller::Open => Some(Kind::OpenLoop),
            Controller::Torque => Some(Kind::Torque),
            Controller::Position => Some(Kind::Position),
            _ => None,
        }
    }
}

impl FromStr for Controller {
    type Err = ArgError;
    fn from_str(s: &str) -> Result<Self, ArgError> {
        Ok(match s {
            "open" | "open_loop" => Controller::Open,
            "torque" => Controller::Torque,
            "position" => Controller::Position,
            "none" => Controller::Off,
            "reference" => Controller::Reference,
            "motor" => Controller::Motor,
            _ => {
                return Err(ArgError::new(
                    "controller",
                    format!(
                        "unknown controller '{s}' (expected {})",
                        one_of(Controller::NAMES)
                    ),
                ))
            }
        })
    }
}

/// The driver manoeuvre (the CLI's `--excitation`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExcitationKind {
    /// Step at `t0`.
    Step,
    /// Sine at `hz`.
    Sine,
    /// Logarithmic chirp `f0 → f1` over `duration`.
    Chirp,
    /// Multisine in `[f0, f1]`, seeded phases.
    Multisine,
    /// Band-limited noise up to `cutoff_hz`.
    Noise,
}

impl ExcitationKind {
    /// Accepted names.
    pub const NAMES: &'static [&'static str] = &["step", "sine", "chirp", "multisine", "noise"];

    /// The keys a dict of this kind may hold besides `kind`, as the fields
    /// of [`Excitation`].
    #[must_use]
    pub fn fields(self) -> &'static [&'static str] {
        match self {
            ExcitationKind::Step => &["amplitude", "t0"],
            ExcitationKind::Sine => &["amplitude", "hz"],
            ExcitationKind::Chirp => &["amplitude", "f0", "f1", "duration"],
            ExcitationKind::Multisine => &["rms", "f0", "f1", "tones"],
            ExcitationKind::Noise => &["rms", "cutoff_hz"],
        }
    }
}

impl FromStr for ExcitationKind {
    type Err = ArgError;
    fn from_str(s: &str) -> Result<Self, ArgError> {
        Ok(match s {
            "step" => ExcitationKind::Step,
            "sine" => ExcitationKind::Sine,
            "chirp" => ExcitationKind::Chirp,
            "multisine" => ExcitationKind::Multisine,
            "noise" => ExcitationKind::Noise,
            _ => {
                return Err(ArgError::new(
                    "excitation",
                    format!(
                        "unknown excitation '{s}' (expected {})",
                        one_of(ExcitationKind::NAMES)
                    ),
                ))
            }
        })
    }
}

/// The CLI's defaults and ranges (`sbw simulate --help`).
pub mod defaults {
    /// Step time \[s\].
    pub const T0: f64 = 0.5;
    /// Sine frequency \[Hz\].
    pub const HZ: f64 = 2.0;
    /// Lowest excitation frequency \[Hz\].
    pub const F0: f64 = 0.2;
    /// Highest excitation frequency (and noise corner) \[Hz\].
    pub const F1: f64 = 10.0;
    /// Multisine components.
    pub const TONES: usize = 40;
    /// Amplitudes and RMS values: rad or Nm.
    pub const AMPLITUDE_RANGE: (f64, f64) = (-10.0, 10.0);
    /// Frequencies \[Hz\].
    pub const FREQUENCY_RANGE: (f64, f64) = (1e-3, 200.0);
    /// Simulated time (and chirp sweep time) \[s\].
    pub const DURATION_RANGE: (f64, f64) = (1e-3, 3600.0);
    /// Torque-sensor noise \[Nm\].
    pub const TORQUE_NOISE_RANGE: (f64, f64) = (0.0, 10.0);
    /// Encoder noise \[rad\] (not a CLI option).
    pub const ANGLE_NOISE_RANGE: (f64, f64) = (0.0, 1.0);
    /// Reference-law stiffness \[Nm/rad\].
    pub const C_REF_RANGE: (f64, f64) = (0.0, 1e4);
    /// Reference-law damping \[Nms/rad\].
    pub const K_REF_RANGE: (f64, f64) = (0.0, 1e3);
    /// Oversampling.
    pub const OVERSAMPLING_RANGE: (i128, i128) = (1, 1000);
    /// Periods per chunk between two checks for Ctrl-C.
    pub const CHUNK: usize = 50_000;
}

/// The default amplitude (RMS for multisine and noise): 0.3 Nm of motor
/// torque for the motor test, 0.05 rad of intended angle with the arm
/// impedance, 1 Nm of wheel torque otherwise (the CLI's `--amplitude`).
#[must_use]
pub fn default_amplitude(controller: Controller, config: Config) -> f64 {
    match (controller, config) {
        (Controller::Motor, _) => 0.3,
        (_, Config::Impedance) => 0.05,
        _ => 1.0,
    }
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

/// A real number in `[lo, hi]` (`ValueError` otherwise, also for NaN).
pub fn real_in(name: &str, obj: &Bound<'_, PyAny>, (lo, hi): (f64, f64)) -> PyResult<f64> {
    let v = real(name, obj)?;
    if v.is_finite() && v >= lo && v <= hi {
        Ok(v)
    } else {
        Err(value_error(
            name,
            format!("must be in [{lo}, {hi}], got {v}"),
        ))
    }
}

/// A finite real number `> 0`.
pub fn positive(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<f64> {
    let v = real(name, obj)?;
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(value_error(
            name,
            format!("must be finite and > 0, got {v}"),
        ))
    }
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

/// The fields of an excitation dict (or none, for a name), each falling
/// back to its default.
struct Fields<'py> {
    dict: Option<Bound<'py, PyDict>>,
}

impl<'py> Fields<'py> {
    fn get(&self, key: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
        match &self.dict {
            Some(d) => d.get_item(key),
            None => Ok(None),
        }
    }

    fn real_in(&self, key: &str, default: f64, range: (f64, f64)) -> PyResult<f64> {
        match self.get(key)? {
            Some(v) => real_in(&format!("excitation['{key}']"), &v, range),
            None => Ok(default),
        }
    }

    fn int_in(&self, key: &str, default: usize, range: (i128, i128)) -> PyResult<usize> {
        match self.get(key)? {
            // In range, so it fits.
            Some(v) => Ok(int_in(&format!("excitation['{key}']"), &v, range)? as usize),
            None => Ok(default),
        }
    }
}

/// The excitation from a name (the CLI's defaults) or a dict
/// `{"kind": name, field: value, …}` (missing fields take the defaults;
/// unknown keys are rejected). `amplitude` is the default amplitude / RMS,
/// `duration` the run's (the default chirp sweep time).
pub fn excitation(obj: &Bound<'_, PyAny>, amplitude: f64, duration: f64) -> PyResult<Excitation> {
    let (kind, fields) = if let Ok(s) = obj.cast::<PyString>() {
        let kind: ExcitationKind = s.to_cow()?.parse()?;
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
        let kind: ExcitationKind = string("excitation['kind']", &kind_obj)?.parse()?;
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
                        ExcitationKind::NAMES[kind as usize],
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
    use defaults::{AMPLITUDE_RANGE as AMP, DURATION_RANGE, FREQUENCY_RANGE as FREQ};
    let f = &fields;
    let range = |f0: f64, f1: f64| {
        if f1 < f0 {
            Err(value_error(
                "excitation",
                format!("f1 ({f1} Hz) must not be below f0 ({f0} Hz)"),
            ))
        } else {
            Ok(())
        }
    };
    let ex = match kind {
        ExcitationKind::Step => Excitation::Step {
            amplitude: f.real_in("amplitude", amplitude, AMP)?,
            t0: f.real_in("t0", defaults::T0, (0.0, DURATION_RANGE.1))?,
        },
        ExcitationKind::Sine => Excitation::Sine {
            amplitude: f.real_in("amplitude", amplitude, AMP)?,
            hz: f.real_in("hz", defaults::HZ, FREQ)?,
        },
        ExcitationKind::Chirp => {
            let amplitude = f.real_in("amplitude", amplitude, AMP)?;
            let f0 = f.real_in("f0", defaults::F0, FREQ)?;
            let f1 = f.real_in("f1", defaults::F1, FREQ)?;
            range(f0, f1)?;
            Excitation::Chirp {
                amplitude,
                f0,
                f1,
                duration: f.real_in("duration", duration, DURATION_RANGE)?,
            }
        }
        ExcitationKind::Multisine => {
            let rms = f.real_in("rms", amplitude, AMP)?;
            let f0 = f.real_in("f0", defaults::F0, FREQ)?;
            let f1 = f.real_in("f1", defaults::F1, FREQ)?;
            range(f0, f1)?;
            Excitation::Multisine {
                rms,
                f0,
                f1,
                tones: f.int_in("tones", defaults::TONES, (1, MAX_TONES as i128))?,
            }
        }
        ExcitationKind::Noise => Excitation::Noise {
            rms: f.real_in("rms", amplitude, AMP)?,
            cutoff_hz: f.real_in("cutoff_hz", defaults::F1, FREQ)?,
        },
    };
    // Everything is in range already; the generator's own check stays the
    // last word.
    ex.validate().map_err(|e| value_error("excitation", e))?;
    Ok(ex)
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
}

/// A validated run.
#[derive(Clone, Copy, Debug)]
pub struct Setup {
    /// The parameters.
    pub params: Params,
    /// The control law.
    pub controller: Controller,
    /// The plant configuration.
    pub config: Config,
    /// The driver manoeuvre.
    pub excitation: Excitation,
    /// Number of periods, `round(duration / ts)` (≥ 1).
    pub periods: usize,
    /// Seed of the excitation and sensor noise.
    pub seed: u64,
    /// Simulation options (limits included).
    pub options: Options,
    /// `(c_ref, k_ref)` for [`Controller::Reference`].
    pub reference: Option<(f64, f64)>,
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
    /// Parse and validate everything (module docs).
    pub fn parse(a: &RawArgs<'_, '_>, o: &RawOptions<'_, '_>) -> PyResult<Setup> {
        let controller: Controller = string("controller", a.controller)?.parse()?;
        let config = crate::parse_config(&string("config", a.config)?)?;
        if controller == Controller::Motor && config != Config::HandsOff {
            return Err(value_error(
                "config",
                format!(
                    "controller 'motor' is the hands-off motor-excitation test: \
                     use config 'hands_off', not '{}'",
                    config.name()
                ),
            ));
        }
        let duration = real_in("duration", a.duration, defaults::DURATION_RANGE)?;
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
            options.oversampling = int_in("oversampling", v, defaults::OVERSAMPLING_RANGE)? as u32;
        }
        if let Some(v) = o.delay_samples {
            options.delay_samples = int_in("delay_samples", v, (0, 1))? as u8;
        }
        if let Some(v) = o.drive_limit {
            options.drive_limit = positive("drive_limit", v)?;
        }
        let mut limits = Limits::default();
        if let Some(v) = o.m_max {
            limits.m_max = positive("m_max", v)?;
        }
        if let Some(v) = o.quantum {
            let q = positive("quantum", v)?;
            if q > limits.m_max {
                return Err(value_error(
                    "quantum",
                    format!("must not exceed m_max = {}, got {q}", limits.m_max),
                ));
            }
            limits.quantum = Some(q);
        }
        if let Some(v) = o.rate_max {
            limits.rate_max = Some(positive("rate_max", v)?);
        }
        options.limits = limits;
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
            sensors.torque_noise = real_in("torque_noise", v, defaults::TORQUE_NOISE_RANGE)?;
        }
        if let Some(v) = o.angle_noise {
            sensors.angle_noise = real_in("angle_noise", v, defaults::ANGLE_NOISE_RANGE)?;
        }
        options.sensors = sensors;
        let reference = if controller == Controller::Reference {
            let need = |name: &str, v: Option<&Bound<'_, PyAny>>, range| match v {
                Some(v) => real_in(name, v, range),
                None => Err(value_error(name, "is required with controller 'reference'")),
            };
            Some((
                need("c_ref", o.c_ref, defaults::C_REF_RANGE)?,
                need("k_ref", o.k_ref, defaults::K_REF_RANGE)?,
            ))
        } else {
            for (name, v) in [("c_ref", o.c_ref), ("k_ref", o.k_ref)] {
                if v.is_some() {
                    return Err(value_error(
                        name,
                        "is only used with controller 'reference'",
                    ));
                }
            }
            None
        };
        let precision: Precision = match o.dtype {
            Some(v) => string("dtype", v)?.parse()?,
            None => Precision::F64,
        };
        let periods = (duration / params.ts).round();
        if periods < 1.0 {
            return Err(value_error(
                "duration",
                format!(
                    "{duration} s is shorter than one controller period (ts = {} s)",
                    params.ts
                ),
            ));
        }
        Ok(Setup {
            params,
            controller,
            config,
            excitation,
            // ≤ 3600 s / ts: finite, and ts > 0 was validated.
            periods: periods as usize,
            seed,
            options,
            reference,
            precision,
        })
    }

    /// The closed loop at rest, the controller in `T`.
    pub fn build<T: Real>(&self) -> Result<ClosedLoop<T>, SimError> {
        let p = &self.params;
        let law = match (self.controller.kind(), self.reference) {
            (Some(kind), _) => Law::Haptic(Haptic::try_new(p, &self.options.limits, kind)?),
            (None, Some((c_ref, k_ref))) => Law::Reference { c_ref, k_ref },
            (None, None) if self.controller == Controller::Motor => Law::Motor,
            (None, None) => Law::Off,
        };
        ClosedLoop::new(
            p,
            self.config,
            law,
            self.excitation,
            self.seed,
            self.options,
        )
    }
}

/// A simulator error as a `ValueError` with the simulator's message.
pub fn sim_error(e: SimError) -> PyErr {
    PyValueError::new_err(format!("simulate: {e}"))
}

/// Run `periods` periods with the GIL released, in chunks of
/// [`defaults::CHUNK`] periods with a check for Ctrl-C (and other signals)
/// in between.
pub fn run<T: Real + Send>(
    py: Python<'_>,
    mut sim: ClosedLoop<T>,
    periods: usize,
) -> PyResult<Trace> {
    let mut trace = Trace::with_capacity(periods);
    let mut done = 0;
    while done < periods {
        let n = defaults::CHUNK.min(periods - done);
        py.detach(|| trace.record(&mut sim, n, |_, _| {}));
        done += n;
        py.check_signals()?;
    }
    Ok(trace)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_and_unknown_ones_name_the_argument() {
        for (i, name) in Controller::NAMES.iter().enumerate() {
            let c: Controller = name.parse().unwrap();
            assert_eq!(c as usize, i);
        }
        assert_eq!("open_loop".parse::<Controller>(), Ok(Controller::Open));
        let e = "pid".parse::<Controller>().unwrap_err();
        assert_eq!(e.arg, "controller");
        assert!(e.reason.contains("'pid'"), "{e}");
        for (i, name) in ExcitationKind::NAMES.iter().enumerate() {
            let k: ExcitationKind = name.parse().unwrap();
            assert_eq!(k as usize, i);
        }
        assert_eq!(
            "square".parse::<ExcitationKind>().unwrap_err().arg,
            "excitation"
        );
    }

    #[test]
    fn default_amplitudes_are_the_cli_ones() {
        assert_eq!(default_amplitude(Controller::Motor, Config::HandsOff), 0.3);
        assert_eq!(
            default_amplitude(Controller::Torque, Config::Impedance),
            0.05
        );
        assert_eq!(default_amplitude(Controller::Open, Config::Rigid), 1.0);
        assert_eq!(default_amplitude(Controller::Off, Config::HandsOff), 1.0);
    }
}
