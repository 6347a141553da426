//! The latched fault of a controller or monitor as a C struct
//! ([`SbwFault`]); sbw-core's `Option<Fault>` with `NONE` for `None`.

use sbw_core::control::{Fault, FaultReason, Signal};

/// The signal a fault names.
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SbwSignal {
    /// No fault latched.
    None = 0,
    /// The measured motor angle θ_mot \[rad\].
    ThetaMot = 1,
    /// The measured torsion-bar torque M_tb \[Nm\] (3).
    MTb = 2,
    /// The motor torque command M_mot \[Nm\].
    Command = 3,
    /// The motor rate ω_mot as a drive reports it (not used by the
    /// controllers).
    OmegaMot = 4,
}

/// Why the signal was rejected.
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SbwFaultReason {
    /// No fault latched.
    None = 0,
    /// NaN or ±∞.
    NonFinite = 1,
    /// Beyond the plausibility range (`theta_max`, `m_tb_max` of
    /// `SbwLimits`).
    OutOfRange = 2,
    /// A sustained oscillation above the limit-cycle monitor's corner.
    LimitCycle = 3,
}

/// A latched fault: once latched the command ramps to zero at
/// `fault_slope` and stays 0 until `*_reset`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SbwFault {
    /// The offending signal (`SBW_SIGNAL_NONE`: no fault).
    pub signal: SbwSignal,
    /// What was wrong with it (`SBW_FAULT_REASON_NONE`: no fault).
    pub reason: SbwFaultReason,
}

impl From<Option<Fault>> for SbwFault {
    fn from(f: Option<Fault>) -> Self {
        let Some(f) = f else {
            return SbwFault {
                signal: SbwSignal::None,
                reason: SbwFaultReason::None,
            };
        };
        SbwFault {
            signal: match f.signal {
                Signal::ThetaMot => SbwSignal::ThetaMot,
                Signal::MTb => SbwSignal::MTb,
                Signal::Command => SbwSignal::Command,
                Signal::OmegaMot => SbwSignal::OmegaMot,
            },
            reason: match f.reason {
                FaultReason::NonFinite => SbwFaultReason::NonFinite,
                FaultReason::OutOfRange => SbwFaultReason::OutOfRange,
                FaultReason::LimitCycle => SbwFaultReason::LimitCycle,
            },
        }
    }
}
