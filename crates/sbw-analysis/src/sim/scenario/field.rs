//! The checked values of a run: their defaults and ranges ([`defaults`]),
//! the [`Field`] that names each and checks it, and [`ScenarioError`], why a
//! scenario was rejected.

use core::fmt;

use sbw_core::control::ControlError;
use sbw_core::excitation::{ExcitationError, MAX_TONES};
use sbw_core::plant::Config;

#[cfg(doc)]
use super::{ControllerChoice, ExcitationSpec};
use crate::sim::SimError;

/// The defaults and ranges of a run (those of `sbw simulate --help`).
pub mod defaults {
    /// Simulated time \[s\].
    pub const DURATION: f64 = 60.0;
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
    /// Reference-law stiffness `c_ref` \[Nm/rad\] of `sbw simulate`.
    pub const C_REF: f64 = 10.0;
    /// Reference-law damping `k_ref` \[Nms/rad\] of `sbw simulate`.
    pub const K_REF: f64 = 0.5;
    /// Amplitudes and RMS values: rad or Nm.
    pub const AMPLITUDE_RANGE: (f64, f64) = (-10.0, 10.0);
    /// Frequencies \[Hz\].
    pub const FREQUENCY_RANGE: (f64, f64) = (1e-3, 200.0);
    /// Simulated time (and chirp sweep time) \[s\].
    pub const DURATION_RANGE: (f64, f64) = (1e-3, 3600.0);
    /// Step time \[s\].
    pub const T0_RANGE: (f64, f64) = (0.0, 3600.0);
    /// Torque-sensor noise \[Nm\].
    pub const TORQUE_NOISE_RANGE: (f64, f64) = (0.0, 10.0);
    /// Encoder noise \[rad\].
    pub const ANGLE_NOISE_RANGE: (f64, f64) = (0.0, 1.0);
    /// Reference-law stiffness \[Nm/rad\].
    pub const C_REF_RANGE: (f64, f64) = (0.0, 1e4);
    /// Reference-law damping \[Nms/rad\].
    pub const K_REF_RANGE: (f64, f64) = (0.0, 1e3);
    /// ZOH sub-steps per period.
    pub const OVERSAMPLING_RANGE: (f64, f64) = (1.0, 1000.0);
    /// Transport delay \[periods\].
    pub const DELAY_RANGE: (f64, f64) = (0.0, 1.0);
}

/// A value of a run that is checked, named in [`ScenarioError`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Field {
    /// Simulated time \[s\].
    Duration,
    /// ZOH sub-steps per period.
    Oversampling,
    /// Transport delay \[periods\].
    DelaySamples,
    /// The drive's torque limit \[Nm\].
    DriveLimit,
    /// The controller's saturation \[Nm\].
    MMax,
    /// The command quantisation step \[Nm\].
    Quantum,
    /// The torque-rate limit \[Nm/s\].
    RateMax,
    /// Torque-sensor noise \[Nm\].
    TorqueNoise,
    /// Encoder noise \[rad\].
    AngleNoise,
    /// Reference-law stiffness \[Nm/rad\].
    CRef,
    /// Reference-law damping \[Nms/rad\].
    KRef,
    /// Excitation amplitude (step, sine, chirp).
    Amplitude,
    /// Excitation RMS (multisine, noise).
    Rms,
    /// Step time \[s\].
    T0,
    /// Sine frequency \[Hz\].
    Hz,
    /// Lowest frequency \[Hz\].
    F0,
    /// Highest frequency \[Hz\].
    F1,
    /// Chirp sweep time \[s\].
    SweepDuration,
    /// Multisine components.
    Tones,
    /// Noise corner frequency \[Hz\].
    CutoffHz,
}

impl Field {
    /// The snake-case name: the Python argument, or the key of the
    /// excitation dict for the excitation's fields.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Field::Duration | Field::SweepDuration => "duration",
            Field::Oversampling => "oversampling",
            Field::DelaySamples => "delay_samples",
            Field::DriveLimit => "drive_limit",
            Field::MMax => "m_max",
            Field::Quantum => "quantum",
            Field::RateMax => "rate_max",
            Field::TorqueNoise => "torque_noise",
            Field::AngleNoise => "angle_noise",
            Field::CRef => "c_ref",
            Field::KRef => "k_ref",
            Field::Amplitude => "amplitude",
            Field::Rms => "rms",
            Field::T0 => "t0",
            Field::Hz => "hz",
            Field::F0 => "f0",
            Field::F1 => "f1",
            Field::Tones => "tones",
            Field::CutoffHz => "cutoff_hz",
        }
    }

    /// A field of the excitation (of [`ExcitationSpec`]).
    #[must_use]
    pub fn is_excitation(self) -> bool {
        matches!(
            self,
            Field::Amplitude
                | Field::Rms
                | Field::T0
                | Field::Hz
                | Field::F0
                | Field::F1
                | Field::SweepDuration
                | Field::Tones
                | Field::CutoffHz
        )
    }

    /// The closed range `[lo, hi]` of the value, or `None` for the values
    /// that need only be finite and `> 0` (the limits).
    #[must_use]
    pub fn range(self) -> Option<(f64, f64)> {
        use defaults::*;
        Some(match self {
            Field::Duration | Field::SweepDuration => DURATION_RANGE,
            Field::Oversampling => OVERSAMPLING_RANGE,
            Field::DelaySamples => DELAY_RANGE,
            Field::DriveLimit | Field::MMax | Field::Quantum | Field::RateMax => return None,
            Field::TorqueNoise => TORQUE_NOISE_RANGE,
            Field::AngleNoise => ANGLE_NOISE_RANGE,
            Field::CRef => C_REF_RANGE,
            Field::KRef => K_REF_RANGE,
            Field::Amplitude | Field::Rms => AMPLITUDE_RANGE,
            Field::T0 => T0_RANGE,
            Field::Hz | Field::F0 | Field::F1 | Field::CutoffHz => FREQUENCY_RANGE,
            Field::Tones => (1.0, MAX_TONES as f64),
        })
    }

    /// `v` if it is in [`range`](Self::range) (finite and `> 0` for the
    /// limits); NaN is never in range.
    pub fn check(self, v: f64) -> Result<f64, ScenarioError> {
        match self.range() {
            Some((lo, hi)) if v.is_finite() && v >= lo && v <= hi => Ok(v),
            Some((lo, hi)) => Err(ScenarioError::Range {
                field: self,
                lo,
                hi,
                got: v,
            }),
            None if v.is_finite() && v > 0.0 => Ok(v),
            None => Err(ScenarioError::NotPositive {
                field: self,
                got: v,
            }),
        }
    }
}

/// Why a scenario was rejected.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ScenarioError {
    /// `field` is outside `[lo, hi]` (or not finite).
    Range {
        /// The value.
        field: Field,
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
        /// What was given.
        got: f64,
    },
    /// `field` is not finite and `> 0`.
    NotPositive {
        /// The value.
        field: Field,
        /// What was given.
        got: f64,
    },
    /// The excitation's band is inverted, `f1 < f0`.
    Band {
        /// Lowest frequency \[Hz\].
        f0: f64,
        /// Highest frequency \[Hz\].
        f1: f64,
    },
    /// The quantisation step exceeds the saturation.
    QuantumAboveMMax {
        /// The step \[Nm\].
        quantum: f64,
        /// The saturation \[Nm\].
        m_max: f64,
    },
    /// [`ControllerChoice::Motor`] with a plant that is not hands off.
    MotorNeedsHandsOff {
        /// The configuration given.
        config: Config,
    },
    /// A gain of [`ControllerChoice::Reference`] is missing.
    ReferenceGainMissing(Field),
    /// A reference-law gain given with another controller.
    ReferenceGainUnused(Field),
    /// The run is shorter than one controller period.
    TooShort {
        /// Simulated time \[s\].
        duration: f64,
        /// Controller period \[s\].
        ts: f64,
    },
    /// The excitation generator rejected the resolved excitation.
    Excitation(ExcitationError),
    /// The haptic controller could not be built.
    Control(ControlError),
    /// The simulator rejected the run.
    Sim(SimError),
}

impl ScenarioError {
    /// The field the error is about, if it is about one.
    #[must_use]
    pub fn field(&self) -> Option<Field> {
        match *self {
            ScenarioError::Range { field, .. }
            | ScenarioError::NotPositive { field, .. }
            | ScenarioError::ReferenceGainMissing(field)
            | ScenarioError::ReferenceGainUnused(field) => Some(field),
            ScenarioError::QuantumAboveMMax { .. } => Some(Field::Quantum),
            ScenarioError::TooShort { .. } => Some(Field::Duration),
            _ => None,
        }
    }
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            ScenarioError::Range { field, lo, hi, got } => {
                write!(f, "`{}` must be in [{lo}, {hi}], got {got}", field.name())
            }
            ScenarioError::NotPositive { field, got } => {
                write!(f, "`{}` must be finite and > 0, got {got}", field.name())
            }
            ScenarioError::Band { f0, f1 } => {
                write!(f, "f1 ({f1} Hz) must not be below f0 ({f0} Hz)")
            }
            ScenarioError::QuantumAboveMMax { quantum, m_max } => {
                write!(
                    f,
                    "`quantum` must not exceed m_max = {m_max}, got {quantum}"
                )
            }
            ScenarioError::MotorNeedsHandsOff { config } => write!(
                f,
                "controller 'motor' is the hands-off motor-excitation test, not '{}'",
                config.name()
            ),
            ScenarioError::ReferenceGainMissing(field) => write!(
                f,
                "`{}` is required with controller 'reference'",
                field.name()
            ),
            ScenarioError::ReferenceGainUnused(field) => write!(
                f,
                "`{}` is only used with controller 'reference'",
                field.name()
            ),
            ScenarioError::TooShort { duration, ts } => write!(
                f,
                "{duration} s is shorter than one controller period (ts = {ts} s)"
            ),
            ScenarioError::Excitation(e) => e.fmt(f),
            ScenarioError::Control(e) => e.fmt(f),
            ScenarioError::Sim(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for ScenarioError {}
