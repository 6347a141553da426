//! One closed-loop run as data: [`Scenario`] holds the control law, the
//! plant configuration, the driver's manoeuvre, the duration, the seed and
//! the simulation [`Options`]; [`Scenario::build`] validates it and makes the
//! [`ClosedLoop`]. `sbw simulate`, `sbw demo` and Python's `sbw.simulate`
//! each turn their arguments into a `Scenario`, so the same settings are the
//! same run.
//!
//! What a run may be is defined here once: the names ([`ControllerChoice`],
//! [`ExcitationKind`], both `FromStr`), the defaults ([`defaults`],
//! [`default_amplitude`]), the range of every value ([`Field::range`]) and
//! the checks of combinations. A rejected value is a [`ScenarioError`] that
//! names its [`Field`]; each front end words it in its own syntax (`--f0` on
//! the command line, `excitation['f0']` in Python).
//!
//! Every check is a function of the value alone ([`Field::check`]) or of a
//! named combination ([`check_motor_config`], [`check_quantum`]), so a front
//! end can run them in the order it reads its arguments;
//! [`Scenario::check`] runs all of them in one fixed order.
//!
//! The names are in `names.rs`, the fields, ranges and errors in
//! `field.rs`; both are re-exported here.

mod field;
mod names;

use sbw_core::control::{Haptic, Limits};
use sbw_core::excitation::Excitation;
use sbw_core::params::Params;
use sbw_core::plant::Config;
use sbw_core::Real;

use super::{ClosedLoop, Law, Options};

pub use field::{defaults, Field, ScenarioError};
pub use names::{ControllerChoice, ExcitationKind, UnknownName};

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
