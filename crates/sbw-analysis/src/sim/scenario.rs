//! One closed-loop run as data: [`Scenario`] holds the control law, the
//! plant configuration, the driver's manoeuvre, the duration, the seed and
//! the simulation [`Options`]; [`Scenario::build`] validates it and makes the
//! [`ClosedLoop`]. `sbw simulate`, `sbw demo` and Python's `sbw.simulate`
//! each turn their arguments into a `Scenario`, so the same settings are the
//! same run.
//!
//! What a run may be is defined here once: the names ([`ControllerChoice`],
//! [`ExcitationKind`], both [`FromStr`]), the defaults ([`defaults`],
//! [`default_amplitude`]), the range of every value ([`Field::range`]) and
//! the checks of combinations. A rejected value is a [`ScenarioError`] that
//! names its [`Field`]; each front end words it in its own syntax (`--f0` on
//! the command line, `excitation['f0']` in Python).
//!
//! Every check is a function of the value alone ([`Field::check`]) or of a
//! named combination ([`check_motor_config`], [`check_quantum`]), so a front
//! end can run them in the order it reads its arguments;
//! [`Scenario::check`] runs all of them in one fixed order.

use core::fmt;
use core::str::FromStr;

use sbw_core::control::{ControlError, Haptic, Kind, Limits};
use sbw_core::excitation::{Excitation, ExcitationError, MAX_TONES};
use sbw_core::params::Params;
use sbw_core::plant::Config;
use sbw_core::Real;

use super::{ClosedLoop, Law, Options, SimError};

/// A name that is not one of the accepted ones.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownName {
    /// What was named (`"controller"`, `"excitation"`).
    pub what: &'static str,
    /// The name given.
    pub got: String,
    /// The accepted names.
    pub expected: &'static [&'static str],
}

impl fmt::Display for UnknownName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "unknown {} '{}' (expected ", self.what, self.got)?;
        for (i, n) in self.expected.iter().enumerate() {
            if i > 0 {
                f.write_str(", ")?;
            }
            write!(f, "'{n}'")?;
        }
        f.write_str(")")
    }
}

impl std::error::Error for UnknownName {}

/// The control law of a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ControllerChoice {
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

impl ControllerChoice {
    /// All six, in the order of [`NAMES`](Self::NAMES).
    pub const ALL: [ControllerChoice; 6] = [
        ControllerChoice::Open,
        ControllerChoice::Torque,
        ControllerChoice::Position,
        ControllerChoice::Off,
        ControllerChoice::Reference,
        ControllerChoice::Motor,
    ];

    /// The three haptic controllers.
    pub const HAPTIC: [ControllerChoice; 3] = [
        ControllerChoice::Open,
        ControllerChoice::Torque,
        ControllerChoice::Position,
    ];

    /// Accepted names (`"open_loop"`, the [`Kind`] name, is also accepted
    /// for `"open"`).
    pub const NAMES: &'static [&'static str] =
        &["open", "torque", "position", "none", "reference", "motor"];

    /// The name (`"open"`, …, `"none"`, …).
    #[must_use]
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// A one-line description, with the paper's equation numbers.
    #[must_use]
    pub fn describe(self) -> &'static str {
        match self {
            ControllerChoice::Open => "Open loop (9)",
            ControllerChoice::Torque => "Torque control (13)",
            ControllerChoice::Position => "Position control (25), (29)",
            ControllerChoice::Off => "Motor off (identification test a)",
            ControllerChoice::Reference => {
                "M_mot = c_ref θ_mot + k_ref ω_mot (identification test b)"
            }
            ControllerChoice::Motor => {
                "The excitation is the motor torque, hands off (identification test c)"
            }
        }
    }

    /// The haptic kind, for the three haptic controllers.
    #[must_use]
    pub fn kind(self) -> Option<Kind> {
        match self {
            ControllerChoice::Open => Some(Kind::OpenLoop),
            ControllerChoice::Torque => Some(Kind::Torque),
            ControllerChoice::Position => Some(Kind::Position),
            _ => None,
        }
    }
}

impl FromStr for ControllerChoice {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<Self, UnknownName> {
        if s == "open_loop" {
            return Ok(ControllerChoice::Open);
        }
        Self::ALL
            .into_iter()
            .find(|c| c.name() == s)
            .ok_or_else(|| UnknownName {
                what: "controller",
                got: s.to_owned(),
                expected: Self::NAMES,
            })
    }
}

/// The kind of the driver's manoeuvre.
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
    /// All five, in the order of [`NAMES`](Self::NAMES).
    pub const ALL: [ExcitationKind; 5] = [
        ExcitationKind::Step,
        ExcitationKind::Sine,
        ExcitationKind::Chirp,
        ExcitationKind::Multisine,
        ExcitationKind::Noise,
    ];

    /// Accepted names.
    pub const NAMES: &'static [&'static str] = &["step", "sine", "chirp", "multisine", "noise"];

    /// The name.
    #[must_use]
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// The fields of this kind, as the fields of [`Excitation`] (and the keys
    /// of a Python excitation dict).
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

    /// The field that holds the size of the excitation: `amplitude`, or
    /// `rms` for multisine and noise.
    #[must_use]
    pub fn size_field(self) -> Field {
        match self {
            ExcitationKind::Multisine | ExcitationKind::Noise => Field::Rms,
            _ => Field::Amplitude,
        }
    }
}

impl FromStr for ExcitationKind {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<Self, UnknownName> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| UnknownName {
                what: "excitation",
                got: s.to_owned(),
                expected: Self::NAMES,
            })
    }
}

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

/// The default amplitude (RMS for multisine and noise): 0.3 Nm of motor
/// torque for the motor test, 0.05 rad of intended angle with the arm
/// impedance, 1 Nm of wheel torque otherwise.
#[must_use]
pub fn default_amplitude(controller: ControllerChoice, config: Config) -> f64 {
    match (controller, config) {
        (ControllerChoice::Motor, _) => 0.3,
        (_, Config::Impedance) => 0.05,
        _ => 1.0,
    }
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

/// [`ControllerChoice::Motor`] drives the wheel alone: `config` must be
/// [`Config::HandsOff`].
pub fn check_motor_config(
    controller: ControllerChoice,
    config: Config,
) -> Result<(), ScenarioError> {
    if controller == ControllerChoice::Motor && config != Config::HandsOff {
        Err(ScenarioError::MotorNeedsHandsOff { config })
    } else {
        Ok(())
    }
}

/// The quantisation step, if any, must not exceed the saturation.
pub fn check_quantum(limits: &Limits) -> Result<(), ScenarioError> {
    match limits.quantum {
        Some(q) if q > limits.m_max => Err(ScenarioError::QuantumAboveMMax {
            quantum: q,
            m_max: limits.m_max,
        }),
        _ => Ok(()),
    }
}

/// The driver's manoeuvre before the defaults: a kind and the fields that
/// were given (`amplitude` holds the RMS of multisine and noise).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExcitationSpec {
    /// The kind.
    pub kind: ExcitationKind,
    /// Amplitude or RMS (default [`default_amplitude`]).
    pub amplitude: Option<f64>,
    /// Step time \[s\] (default [`defaults::T0`]).
    pub t0: Option<f64>,
    /// Sine frequency \[Hz\] (default [`defaults::HZ`]).
    pub hz: Option<f64>,
    /// Lowest frequency \[Hz\] (default [`defaults::F0`]).
    pub f0: Option<f64>,
    /// Highest frequency \[Hz\] (default [`defaults::F1`]).
    pub f1: Option<f64>,
    /// Chirp sweep time \[s\] (default: the run's duration).
    pub duration: Option<f64>,
    /// Multisine components (default [`defaults::TONES`]).
    pub tones: Option<usize>,
    /// Noise corner \[Hz\] (default [`defaults::F1`]).
    pub cutoff_hz: Option<f64>,
}

impl ExcitationSpec {
    /// `kind` with every field at its default.
    #[must_use]
    pub fn new(kind: ExcitationKind) -> Self {
        ExcitationSpec {
            kind,
            amplitude: None,
            t0: None,
            hz: None,
            f0: None,
            f1: None,
            duration: None,
            tones: None,
            cutoff_hz: None,
        }
    }

    fn get(&self, field: Field) -> Option<f64> {
        match field {
            Field::Amplitude | Field::Rms => self.amplitude,
            Field::T0 => self.t0,
            Field::Hz => self.hz,
            Field::F0 => self.f0,
            Field::F1 => self.f1,
            Field::SweepDuration => self.duration,
            Field::Tones => self.tones.map(|n| n as f64),
            Field::CutoffHz => self.cutoff_hz,
            _ => None,
        }
    }

    /// The excitation with the defaults filled in, every given field
    /// checked against its range (`f0 ≤ f1` included, also when the kind
    /// does not use them) and the generator's own check last.
    pub fn resolve(
        &self,
        default_amplitude: f64,
        run_duration: f64,
    ) -> Result<Excitation, ScenarioError> {
        Self::resolve_with(self.kind, default_amplitude, run_duration, |f| {
            Ok(self.get(f))
        })
    }

    /// [`resolve`](Self::resolve) with the fields read through `get` (`None`:
    /// not given) at the moment each is checked: size, `t0`, `f0`, `f1`,
    /// the band, `hz`, the sweep `duration`, `tones` (a whole number),
    /// `cutoff_hz`. The size is asked for as [`Field::Rms`] for multisine and
    /// noise, [`Field::Amplitude`] otherwise.
    pub fn resolve_with<E: From<ScenarioError>>(
        kind: ExcitationKind,
        default_amplitude: f64,
        run_duration: f64,
        mut get: impl FnMut(Field) -> Result<Option<f64>, E>,
    ) -> Result<Excitation, E> {
        let mut value = |field: Field, default: f64| -> Result<f64, E> {
            match get(field)? {
                Some(v) => Ok(field.check(v)?),
                None => Ok(default),
            }
        };
        let amp = value(kind.size_field(), default_amplitude)?;
        let t0 = value(Field::T0, defaults::T0)?;
        let f0 = value(Field::F0, defaults::F0)?;
        let f1 = value(Field::F1, defaults::F1)?;
        if f1 < f0 {
            return Err(ScenarioError::Band { f0, f1 }.into());
        }
        let hz = value(Field::Hz, defaults::HZ)?;
        let duration = value(Field::SweepDuration, run_duration)?;
        // In [1, MAX_TONES], so a whole number that fits.
        let tones = value(Field::Tones, defaults::TONES as f64)? as usize;
        let cutoff_hz = value(Field::CutoffHz, defaults::F1)?;
        let ex = match kind {
            ExcitationKind::Step => Excitation::Step { amplitude: amp, t0 },
            ExcitationKind::Sine => Excitation::Sine { amplitude: amp, hz },
            ExcitationKind::Chirp => Excitation::Chirp {
                amplitude: amp,
                f0,
                f1,
                duration,
            },
            ExcitationKind::Multisine => Excitation::Multisine {
                rms: amp,
                f0,
                f1,
                tones,
            },
            ExcitationKind::Noise => Excitation::Noise {
                rms: amp,
                cutoff_hz,
            },
        };
        ex.validate().map_err(ScenarioError::Excitation)?;
        Ok(ex)
    }
}

impl From<Excitation> for ExcitationSpec {
    /// A resolved excitation as a spec with each of its fields given.
    fn from(ex: Excitation) -> Self {
        match ex {
            Excitation::Step { amplitude, t0 } => ExcitationSpec {
                amplitude: Some(amplitude),
                t0: Some(t0),
                ..ExcitationSpec::new(ExcitationKind::Step)
            },
            Excitation::Sine { amplitude, hz } => ExcitationSpec {
                amplitude: Some(amplitude),
                hz: Some(hz),
                ..ExcitationSpec::new(ExcitationKind::Sine)
            },
            Excitation::Chirp {
                amplitude,
                f0,
                f1,
                duration,
            } => ExcitationSpec {
                amplitude: Some(amplitude),
                f0: Some(f0),
                f1: Some(f1),
                duration: Some(duration),
                ..ExcitationSpec::new(ExcitationKind::Chirp)
            },
            Excitation::Multisine { rms, f0, f1, tones } => ExcitationSpec {
                amplitude: Some(rms),
                f0: Some(f0),
                f1: Some(f1),
                tones: Some(tones),
                ..ExcitationSpec::new(ExcitationKind::Multisine)
            },
            Excitation::Noise { rms, cutoff_hz } => ExcitationSpec {
                amplitude: Some(rms),
                cutoff_hz: Some(cutoff_hz),
                ..ExcitationSpec::new(ExcitationKind::Noise)
            },
        }
    }
}

/// One closed-loop run with a virtual driver.
#[derive(Clone, Copy, Debug)]
pub struct Scenario {
    /// The control law.
    pub controller: ControllerChoice,
    /// The plant configuration.
    pub config: Config,
    /// The driver's manoeuvre.
    pub excitation: ExcitationSpec,
    /// Simulated time \[s\].
    pub duration: f64,
    /// Seed of the excitation and the sensor noise.
    pub seed: u64,
    /// Oversampling, delay, drive limit, sensors and the controllers'
    /// output limits.
    pub options: Options,
    /// `c_ref` \[Nm/rad\]: required with [`ControllerChoice::Reference`],
    /// rejected otherwise.
    pub c_ref: Option<f64>,
    /// `k_ref` \[Nms/rad\]: likewise.
    pub k_ref: Option<f64>,
}

impl Default for Scenario {
    /// `sbw simulate` without options: torque control (13), the arm
    /// impedance (4), a 40-tone multisine 0.2–10 Hz, 60 s, seed 0,
    /// [`Options::default`].
    fn default() -> Self {
        Scenario {
            controller: ControllerChoice::Torque,
            config: Config::Impedance,
            excitation: ExcitationSpec::new(ExcitationKind::Multisine),
            duration: defaults::DURATION,
            seed: 0,
            options: Options::default(),
            c_ref: None,
            k_ref: None,
        }
    }
}

impl Scenario {
    /// Check everything but the excitation (see [`excitation`](Self::excitation))
    /// and what depends on the parameters, in this order: duration, delay,
    /// oversampling, torque and angle noise, drive limit, `m_max`, quantum,
    /// rate limit, the reference-law gains, the motor test's configuration.
    pub fn check(&self) -> Result<(), ScenarioError> {
        let o = &self.options;
        Field::Duration.check(self.duration)?;
        Field::DelaySamples.check(f64::from(o.delay_samples))?;
        Field::Oversampling.check(f64::from(o.oversampling))?;
        Field::TorqueNoise.check(o.sensors.torque_noise)?;
        Field::AngleNoise.check(o.sensors.angle_noise)?;
        Field::DriveLimit.check(o.drive_limit)?;
        Field::MMax.check(o.limits.m_max)?;
        if let Some(q) = o.limits.quantum {
            Field::Quantum.check(q)?;
        }
        check_quantum(&o.limits)?;
        if let Some(r) = o.limits.rate_max {
            Field::RateMax.check(r)?;
        }
        self.reference_gains()?;
        check_motor_config(self.controller, self.config)
    }

    /// `(c_ref, k_ref)` for [`ControllerChoice::Reference`] (both required
    /// and in range), `None` for the others (neither may be given).
    pub fn reference_gains(&self) -> Result<Option<(f64, f64)>, ScenarioError> {
        let gains = [(Field::CRef, self.c_ref), (Field::KRef, self.k_ref)];
        if self.controller == ControllerChoice::Reference {
            let need = |(field, v): (Field, Option<f64>)| match v {
                Some(v) => field.check(v),
                None => Err(ScenarioError::ReferenceGainMissing(field)),
            };
            Ok(Some((need(gains[0])?, need(gains[1])?)))
        } else {
            match gains.into_iter().find(|(_, v)| v.is_some()) {
                Some((field, _)) => Err(ScenarioError::ReferenceGainUnused(field)),
                None => Ok(None),
            }
        }
    }

    /// The excitation, resolved with [`default_amplitude`] and the run's
    /// duration as the defaults ([`ExcitationSpec::resolve`]).
    pub fn excitation(&self) -> Result<Excitation, ScenarioError> {
        self.excitation.resolve(
            default_amplitude(self.controller, self.config),
            self.duration,
        )
    }

    /// Number of periods, `round(duration / ts)` (halves up).
    #[must_use]
    pub fn periods(&self, ts: f64) -> usize {
        (self.duration / ts).round() as usize
    }

    /// [`periods`](Self::periods), at least one
    /// ([`ScenarioError::TooShort`] otherwise).
    pub fn checked_periods(&self, ts: f64) -> Result<usize, ScenarioError> {
        let n = (self.duration / ts).round();
        if n >= 1.0 {
            Ok(n as usize)
        } else {
            Err(ScenarioError::TooShort {
                duration: self.duration,
                ts,
            })
        }
    }

    /// The closed loop at rest on `p`, the haptic controller in `T`:
    /// [`check`](Self::check), the law (the haptic controller built with
    /// the options' limits), the excitation, then [`ClosedLoop::new`].
    pub fn build<T: Real>(&self, p: &Params) -> Result<ClosedLoop<T>, ScenarioError> {
        self.check()?;
        let law = match (self.controller.kind(), self.reference_gains()?) {
            (Some(kind), _) => Law::Haptic(
                Haptic::try_new(p, &self.options.limits, kind).map_err(ScenarioError::Control)?,
            ),
            (None, Some((c_ref, k_ref))) => Law::Reference { c_ref, k_ref },
            (None, None) if self.controller == ControllerChoice::Motor => Law::Motor,
            (None, None) => Law::Off,
        };
        let excitation = self.excitation()?;
        ClosedLoop::new(p, self.config, law, excitation, self.seed, self.options)
            .map_err(ScenarioError::Sim)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_and_unknown_ones_say_what_is_accepted() {
        for (i, c) in ControllerChoice::ALL.iter().enumerate() {
            assert_eq!(c.name().parse::<ControllerChoice>(), Ok(*c));
            assert_eq!(*c as usize, i);
        }
        assert_eq!(
            "open_loop".parse::<ControllerChoice>(),
            Ok(ControllerChoice::Open)
        );
        let e = "pid".parse::<ControllerChoice>().unwrap_err();
        assert_eq!(
            e.to_string(),
            "unknown controller 'pid' (expected 'open', 'torque', 'position', 'none', \
             'reference', 'motor')"
        );
        for k in ExcitationKind::ALL {
            assert_eq!(k.name().parse::<ExcitationKind>(), Ok(k));
        }
        assert_eq!(
            "square".parse::<ExcitationKind>().unwrap_err().what,
            "excitation"
        );
    }

    #[test]
    fn default_amplitudes() {
        use ControllerChoice as C;
        assert_eq!(default_amplitude(C::Motor, Config::HandsOff), 0.3);
        assert_eq!(default_amplitude(C::Torque, Config::Impedance), 0.05);
        assert_eq!(default_amplitude(C::Open, Config::Rigid), 1.0);
        assert_eq!(default_amplitude(C::Off, Config::HandsOff), 1.0);
    }

    #[test]
    fn errors_name_the_field() {
        let s = Scenario {
            duration: 0.0,
            ..Scenario::default()
        };
        assert_eq!(s.check().unwrap_err().field(), Some(Field::Duration));
        let s = Scenario {
            controller: ControllerChoice::Reference,
            c_ref: Some(1.0),
            ..Scenario::default()
        };
        assert_eq!(
            s.check().unwrap_err(),
            ScenarioError::ReferenceGainMissing(Field::KRef)
        );
        let mut spec = ExcitationSpec::new(ExcitationKind::Sine);
        spec.hz = Some(0.0);
        assert_eq!(spec.resolve(1.0, 1.0).unwrap_err().field(), Some(Field::Hz));
        spec.hz = None;
        spec.f0 = Some(5.0);
        spec.f1 = Some(1.0);
        assert_eq!(
            spec.resolve(1.0, 1.0),
            Err(ScenarioError::Band { f0: 5.0, f1: 1.0 })
        );
    }

    #[test]
    fn a_resolved_excitation_resolves_to_itself() {
        for kind in ExcitationKind::ALL {
            let ex = ExcitationSpec::new(kind).resolve(0.05, 2.0).unwrap();
            assert_eq!(ExcitationSpec::from(ex).resolve(1.0, 9.0), Ok(ex));
        }
    }
}
