//! The one error type of the plain-Rust layer: a bad argument, named.
//!
//! Every check that can fail on user input returns an [`ArgError`]; the
//! `#[pyfunction]` wrappers turn it into `ValueError("argument `A`: …")`.
//! Nothing in this crate panics on user input (no `unwrap` on data paths), so
//! pyo3's `PanicException` is never what a caller sees.

use std::fmt;

use pyo3::exceptions::PyValueError;
use pyo3::PyErr;

/// A rejected argument: which one and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ArgError {
    /// The Python argument name (`A`, `dt`, `sos`, `realisation`, …).
    pub arg: &'static str,
    /// Why it was rejected.
    pub reason: String,
}

impl ArgError {
    /// An error for argument `arg`.
    pub fn new(arg: &'static str, reason: impl Into<String>) -> Self {
        ArgError {
            arg,
            reason: reason.into(),
        }
    }
}

impl fmt::Display for ArgError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "argument `{}`: {}", self.arg, self.reason)
    }
}

impl std::error::Error for ArgError {}

impl From<ArgError> for PyErr {
    fn from(e: ArgError) -> Self {
        PyValueError::new_err(e.to_string())
    }
}

/// Join names for "expected one of" messages.
pub(crate) fn one_of(names: &[&str]) -> String {
    names
        .iter()
        .map(|n| format!("'{n}'"))
        .collect::<Vec<_>>()
        .join(", ")
}
