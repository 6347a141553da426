//! `dict` ⇄ [`Params`], with the snake_case keys of the TOML files
//! (`sbw_core::params::file`): plant and arm constants at the top level,
//! then `reference`, `gains.torque`, `gains.position`.
//!
//! ```text
//! {"j_s", "b_s", "c_tb", "k_tb", "j_mot", "b_mot", "j_arm", "c_arm", "k_arm",
//!  "reference": {"num": [b2, b1, b0], "den": [a4, a3, a2, a1, a0], "omega_f", "d_f"},
//!  "gains": {"torque": {"kp", "ki"}, "position": {"kp", "kd", "ki", "kd2"}},
//!  "ts"}
//! ```
//!
//! Parsing is strict, so a typo never silently falls back to a default:
//! every key is required, unknown keys are rejected (`ValueError` naming the
//! dotted key, e.g. `gains.torque.kI`), a value of the wrong type raises
//! `TypeError` naming the key, and the parsed set must pass
//! [`Params::validate`] (`ValueError` with the [`ParamError`] message, which
//! names the field).
//!
//! [`ParamError`]: sbw_core::params::ParamError

use numpy::{PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyList, PyString};

use sbw_core::params::{
    ArmParams, FeedbackFilter, Gains, Params, PlantParams, PositionGains, ReferenceParams,
    TorqueGains,
};

const TOP_KEYS: &[&str] = &[
    "j_s",
    "b_s",
    "c_tb",
    "k_tb",
    "j_mot",
    "b_mot",
    "j_arm",
    "c_arm",
    "k_arm",
    "reference",
    "gains",
    "ts",
];
const REFERENCE_KEYS: &[&str] = &["num", "den", "omega_f", "d_f"];
const GAINS_KEYS: &[&str] = &["torque", "position"];
const TORQUE_KEYS: &[&str] = &["kp", "ki", "filter"];
const FILTER_KEYS: &[&str] = &["kind", "omega", "zeta", "zeta_z", "zeta_p"];
const POSITION_KEYS: &[&str] = &["kp", "kd", "ki", "kd2"];

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map_or_else(|_| "<unknown type>".to_owned(), |n| n.to_string())
}

/// One level of the nested dict, with its dotted prefix for messages.
struct Table<'py> {
    dict: Bound<'py, PyDict>,
    prefix: &'static str,
}

impl<'py> Table<'py> {
    /// Check that `obj` is a dict holding only `keys`.
    fn new(obj: &Bound<'py, PyAny>, prefix: &'static str, keys: &[&str]) -> PyResult<Self> {
        let dict = obj.cast::<PyDict>().map_err(|_| {
            let what = if prefix.is_empty() {
                "params".to_owned()
            } else {
                format!("params key `{prefix}`")
            };
            PyTypeError::new_err(format!("{what} must be a dict, got {}", type_name(obj)))
        })?;
        for key in dict.keys() {
            let Ok(k) = key.cast::<PyString>() else {
                return Err(PyTypeError::new_err(format!(
                    "params keys must be str, got {}",
                    type_name(&key)
                )));
            };
            let k = k.to_cow()?;
            if !keys.contains(&k.as_ref()) {
                return Err(PyValueError::new_err(format!(
                    "params: unknown key `{}` (expected {})",
                    join(prefix, &k),
                    crate::error::one_of(keys)
                )));
            }
        }
        Ok(Table {
            dict: dict.clone(),
            prefix,
        })
    }

    fn get(&self, key: &str) -> PyResult<Bound<'py, PyAny>> {
        self.dict.get_item(key)?.ok_or_else(|| {
            PyValueError::new_err(format!("params: missing key `{}`", join(self.prefix, key)))
        })
    }

    fn float(&self, key: &str) -> PyResult<f64> {
        real(&self.get(key)?, &join(self.prefix, key))
    }

    fn coeffs<const N: usize>(&self, key: &str) -> PyResult<[f64; N]> {
        let path = join(self.prefix, key);
        let obj = self.get(key)?;
        let wrong_type = || {
            PyTypeError::new_err(format!(
                "params key `{path}` must be a sequence of {N} real numbers, got {}",
                type_name(&obj)
            ))
        };
        if obj.is_instance_of::<PyString>() || obj.is_instance_of::<PyBytes>() {
            return Err(wrong_type());
        }
        let iter = obj.try_iter().map_err(|_| wrong_type())?;
        let mut out = [0.0; N];
        let mut n = 0usize;
        for item in iter {
            let item = item?;
            if let Some(slot) = out.get_mut(n) {
                *slot = real(&item, &format!("{path}[{n}]"))?;
            }
            n += 1;
        }
        if n != N {
            return Err(PyValueError::new_err(format!(
                "params key `{path}` must have {N} coefficients, got {n} (highest power first)"
            )));
        }
        Ok(out)
    }

    /// `key` is present (and not `None`).
    fn has(&self, key: &str) -> PyResult<bool> {
        Ok(self.dict.get_item(key)?.is_some_and(|v| !v.is_none()))
    }

    /// The nested table under `key`; `prefix` is its dotted path.
    fn table(&self, key: &str, prefix: &'static str, keys: &[&str]) -> PyResult<Self> {
        Table::new(&self.get(key)?, prefix, keys)
    }
}

fn join(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_owned()
    } else {
        format!("{prefix}.{key}")
    }
}

/// A real number: `float`, `int` or anything with `__float__` / `__index__`
/// (NumPy scalars, 0-d arrays), but not `bool`, which is almost always a
/// mistake here, nor an array with dimensions.
fn real(obj: &Bound<'_, PyAny>, path: &str) -> PyResult<f64> {
    let wrong_type = || {
        PyTypeError::new_err(format!(
            "params key `{path}` must be a real number, got {}",
            type_name(obj)
        ))
    };
    if obj.is_instance_of::<PyBool>() {
        return Err(wrong_type());
    }
    // A size-1 array would convert through `__float__` (deprecated by NumPy
    // for ndim > 0): a nested list where a number belongs is a type error.
    if let Ok(a) = obj.cast::<PyUntypedArray>() {
        if a.ndim() != 0 {
            return Err(wrong_type());
        }
    }
    obj.extract::<f64>().map_err(|e| {
        if e.is_instance_of::<PyTypeError>(obj.py()) {
            wrong_type()
        } else {
            // e.g. OverflowError for an int beyond f64's range.
            PyValueError::new_err(format!("params key `{path}`: {e}"))
        }
    })
}

/// `Struct { field: table.float("field")?, .. }`: each field read from the
/// key of the same name, in the order written.
macro_rules! floats {
    ($table:expr => $ty:ident { $($field:ident),+ $(,)? }) => {
        $ty {
            $($field: $table.float(stringify!($field))?,)+
        }
    };
}

/// The optional `gains.torque.filter` dict: `{"kind": "lowpass", "omega",
/// "zeta"}` or `{"kind": "notch", "omega", "zeta_z", "zeta_p"}`.
fn feedback_filter(torque: &Table<'_>) -> PyResult<Option<FeedbackFilter>> {
    if !torque.has("filter")? {
        return Ok(None);
    }
    let t = torque.table("filter", "gains.torque.filter", FILTER_KEYS)?;
    let kind_obj = t.get("kind")?;
    let kind: String = kind_obj.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "params key `gains.torque.filter.kind` must be a str, got {}",
            type_name(&kind_obj)
        ))
    })?;
    let stray: &[&str] = match kind.as_str() {
        "lowpass" => &["zeta_z", "zeta_p"],
        "notch" => &["zeta"],
        other => {
            return Err(PyValueError::new_err(format!(
                "params key `gains.torque.filter.kind`: unknown kind {other:?} (expected \"lowpass\" or \"notch\")"
            )))
        }
    };
    for k in stray {
        if t.has(k)? {
            return Err(PyValueError::new_err(format!(
                "params key `gains.torque.filter.{k}` does not belong to kind {kind:?}"
            )));
        }
    }
    let omega = t.float("omega")?;
    Ok(Some(if kind == "lowpass" {
        FeedbackFilter::LowPass {
            omega,
            zeta: t.float("zeta")?,
        }
    } else {
        FeedbackFilter::Notch {
            omega,
            zeta_z: t.float("zeta_z")?,
            zeta_p: t.float("zeta_p")?,
        }
    }))
}

/// Parse a params dict without validating it (see the module docs).
pub fn parse_unchecked(obj: &Bound<'_, PyAny>) -> PyResult<Params> {
    let top = Table::new(obj, "", TOP_KEYS)?;
    let reference = top.table("reference", "reference", REFERENCE_KEYS)?;
    let gains = top.table("gains", "gains", GAINS_KEYS)?;
    let torque = gains.table("torque", "gains.torque", TORQUE_KEYS)?;
    let position = gains.table("position", "gains.position", POSITION_KEYS)?;
    Ok(Params {
        plant: floats!(top => PlantParams { j_s, b_s, c_tb, k_tb, j_mot, b_mot }),
        arm: floats!(top => ArmParams { j_arm, c_arm, k_arm }),
        reference: ReferenceParams {
            num: reference.coeffs::<3>("num")?,
            den: reference.coeffs::<5>("den")?,
            omega_f: reference.float("omega_f")?,
            d_f: reference.float("d_f")?,
        },
        gains: Gains {
            torque: TorqueGains {
                kp: torque.float("kp")?,
                ki: torque.float("ki")?,
                filter: feedback_filter(&torque)?,
            },
            position: floats!(position => PositionGains { kp, kd, ki, kd2 }),
        },
        ts: top.float("ts")?,
    })
}

/// Parse and validate a params dict (see the module docs).
pub fn parse(obj: &Bound<'_, PyAny>) -> PyResult<Params> {
    let p = parse_unchecked(obj)?;
    p.validate()
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(p)
}

/// The dict of a parameter set (the inverse of [`parse`]).
pub fn to_dict<'py>(py: Python<'py>, p: &Params) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let pl = &p.plant;
    for (k, v) in [
        ("j_s", pl.j_s),
        ("b_s", pl.b_s),
        ("c_tb", pl.c_tb),
        ("k_tb", pl.k_tb),
        ("j_mot", pl.j_mot),
        ("b_mot", pl.b_mot),
        ("j_arm", p.arm.j_arm),
        ("c_arm", p.arm.c_arm),
        ("k_arm", p.arm.k_arm),
    ] {
        d.set_item(k, v)?;
    }
    let r = PyDict::new(py);
    r.set_item("num", PyList::new(py, p.reference.num)?)?;
    r.set_item("den", PyList::new(py, p.reference.den)?)?;
    r.set_item("omega_f", p.reference.omega_f)?;
    r.set_item("d_f", p.reference.d_f)?;
    d.set_item("reference", r)?;
    let torque = PyDict::new(py);
    torque.set_item("kp", p.gains.torque.kp)?;
    torque.set_item("ki", p.gains.torque.ki)?;
    if let Some(h) = &p.gains.torque.filter {
        let f = PyDict::new(py);
        f.set_item("kind", h.kind())?;
        f.set_item("omega", h.omega())?;
        let (zeta, zeta_z, zeta_p) = h.zetas();
        for (k, v) in [("zeta", zeta), ("zeta_z", zeta_z), ("zeta_p", zeta_p)] {
            if let Some(v) = v {
                f.set_item(k, v)?;
            }
        }
        torque.set_item("filter", f)?;
    }
    let pos = &p.gains.position;
    let position = PyDict::new(py);
    for (k, v) in [
        ("kp", pos.kp),
        ("kd", pos.kd),
        ("ki", pos.ki),
        ("kd2", pos.kd2),
    ] {
        position.set_item(k, v)?;
    }
    let gains = PyDict::new(py);
    gains.set_item("torque", torque)?;
    gains.set_item("position", position)?;
    d.set_item("gains", gains)?;
    d.set_item("ts", p.ts)?;
    Ok(d)
}
