//! Why a controller could not be built ([`ControlError`]): the error of
//! every `try_new` in this module, from the parameters, the reference, a
//! filter design or the [`Limits`](super::Limits).

use core::fmt;

use crate::filter::FilterError;
use crate::params::ParamError;
use crate::reference::ReferenceError;

/// Why a controller could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ControlError {
    /// The parameters are invalid.
    Param(ParamError),
    /// The reference could not be factored or realised.
    Reference(ReferenceError),
    /// A filter section could not be designed or realised.
    Filter(FilterError),
    /// A limit is not finite or not > 0 (`ts` when the period is bad).
    BadLimit {
        /// Offending [`Limits`](super::Limits) field.
        field: &'static str,
    },
    /// The quantisation step exceeds the torque limit.
    QuantumAboveLimit,
    /// A runtime-safety setting (limit-cycle monitor, soft start) is out of
    /// its range.
    BadSafety {
        /// The setting, as its TOML key (`limit_cycle.corner_hz`, …).
        field: &'static str,
        /// The range it must lie in.
        expected: &'static str,
    },
}

impl fmt::Display for ControlError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ControlError::Param(e) => e.fmt(f),
            ControlError::Reference(e) => e.fmt(f),
            ControlError::Filter(e) => write!(f, "controller filter: {e}"),
            ControlError::BadLimit { field } => {
                write!(f, "limit `{field}` must be finite and > 0")
            }
            ControlError::QuantumAboveLimit => {
                f.write_str("limit `quantum` must not exceed `m_max`")
            }
            ControlError::BadSafety { field, expected } => {
                write!(f, "safety setting `{field}` must be {expected}")
            }
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for ControlError {}

impl From<ParamError> for ControlError {
    fn from(e: ParamError) -> Self {
        ControlError::Param(e)
    }
}

impl From<ReferenceError> for ControlError {
    fn from(e: ReferenceError) -> Self {
        ControlError::Reference(e)
    }
}

impl From<FilterError> for ControlError {
    fn from(e: FilterError) -> Self {
        ControlError::Filter(e)
    }
}
