//! One controller period of the closed loop: sensors → control law →
//! (optional one-sample transport delay) → drive saturation → plant, with
//! the virtual driver acting on the wheel side. Allocation-free and `no_std`;
//! the controller runs in `T`, the world in `f64`.

use core::fmt;

use super::world::{PlantState, WheelInput, World};
use crate::control::{
    ControlError, Controller, Guard, Haptic, Kind, LimitCycleConfig, Limits, Measurement,
    SafetyConfig,
};
use crate::discretize::C2dError;
use crate::excitation::{Excitation, ExcitationError, VirtualDriver};
use crate::params::{ParamError, Params};
use crate::plant::Config;
use crate::sensor::Sensors;
use crate::Real;

/// What computes the motor torque.
#[derive(Clone, Copy, Debug)]
pub enum Law<T: Real> {
    /// Motor off, `M_mot = 0` (passive system; identification test (a)).
    Off,
    /// The haptic controllers, one active, switchable bumplessly.
    Haptic(Haptic<T>),
    /// A known reference `M_mot = c_ref θ_mot + k_ref ω_mot` (identification
    /// test (b), eq. (6)); ω_mot is the drive's rate signal.
    Reference {
        /// Stiffness \[Nm/rad\].
        c_ref: f64,
        /// Damping \[Nms/rad\].
        k_ref: f64,
    },
    /// The excitation is the motor torque \[Nm\] (identification test (c));
    /// the wheel side gets no input.
    Motor,
}

/// Simulation options beyond the parameters.
#[derive(Clone, Copy, Debug)]
pub struct Options {
    /// ZOH sub-steps per controller period (default 10).
    pub oversampling: u32,
    /// Transport delay between command and actuation: 0 or 1 period.
    pub delay_samples: u8,
    /// Sub-period latency: the command reaching the motor this period acts
    /// from sub-step `latency_substeps` on (the previous one before it),
    /// `0..=oversampling` (default 0). A drive whose current loop takes a
    /// CAN command at its next internal cycle has a latency of about one
    /// sub-step; `latency_substeps = oversampling` is one full period, the
    /// same as `delay_samples = 1`.
    pub latency_substeps: u32,
    /// The drive's own torque limit \[Nm\] applied to what reaches the motor
    /// (default 7.5, the rated torque).
    pub drive_limit: f64,
    /// Sensor models (default: the rig's quantisation, no noise).
    pub sensors: Sensors,
    /// Controller limits (saturation, quantisation, rate limit, faults).
    pub limits: Limits,
    /// Runtime safety around the haptic controllers ([`Guard`]): default
    /// [`Options::SAFETY`], the limit-cycle monitor without a soft start
    /// (the simulated loop starts at rest, its states consistent).
    pub safety: SafetyConfig,
}

impl Options {
    /// The simulator's default runtime safety: the limit-cycle monitor on
    /// (a run that limit-cycles latches [`FaultReason::LimitCycle`] and
    /// ramps to zero), no soft start (a healthy run is bit for bit the
    /// unguarded one).
    ///
    /// [`FaultReason::LimitCycle`]: crate::control::FaultReason::LimitCycle
    pub const SAFETY: SafetyConfig = SafetyConfig {
        soft_start: None,
        limit_cycle: Some(LimitCycleConfig::DEFAULT),
    };
}

impl Default for Options {
    fn default() -> Self {
        Options {
            oversampling: 10,
            delay_samples: 0,
            latency_substeps: 0,
            drive_limit: 7.5,
            sensors: Sensors::rig(0),
            limits: Limits::default(),
            safety: Options::SAFETY,
        }
    }
}

/// Why a simulation could not be set up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SimError {
    /// Invalid parameters.
    Param(ParamError),
    /// The plant could not be discretised.
    Discretize(C2dError),
    /// The controller could not be built.
    Control(ControlError),
    /// Invalid excitation.
    Excitation(ExcitationError),
    /// An option is out of range (named).
    BadOption(&'static str),
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::Param(e) => e.fmt(f),
            SimError::Discretize(e) => write!(f, "plant discretisation: {e}"),
            SimError::Control(e) => write!(f, "controller: {e}"),
            SimError::Excitation(e) => e.fmt(f),
            SimError::BadOption(name) => write!(f, "simulation option `{name}` is out of range"),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for SimError {}

impl From<ParamError> for SimError {
    fn from(e: ParamError) -> Self {
        SimError::Param(e)
    }
}
impl From<C2dError> for SimError {
    fn from(e: C2dError) -> Self {
        SimError::Discretize(e)
    }
}
impl From<ControlError> for SimError {
    fn from(e: ControlError) -> Self {
        SimError::Control(e)
    }
}
impl From<ExcitationError> for SimError {
    fn from(e: ExcitationError) -> Self {
        SimError::Excitation(e)
    }
}

/// Everything that happened in one period (SI units). Field order is the
/// order of [`CHANNELS`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sample {
    /// Time at the start of the period \[s\].
    pub t: f64,
    /// Measured motor angle \[rad\].
    pub theta_mot: f64,
    /// Measured torsion-bar torque \[Nm\].
    pub m_tb: f64,
    /// Commanded motor torque \[Nm\].
    pub m_mot: f64,
    /// Motor torque reaching the motor this period (after delay and the
    /// drive's limit) \[Nm\].
    pub m_mot_applied: f64,
    /// Controller reference (`M_tb,ref` \[Nm\] or `θ_mot,ref` \[rad\]).
    pub reference: f64,
    /// Controller error.
    pub error: f64,
    /// Integrator state \[Nm\].
    pub integrator: f64,
    /// 1 when the command was limited.
    pub saturated: f64,
    /// 1 when a fault is latched.
    pub fault: f64,
    /// Driver's excitation value at the start of the period (`θ_s,req`
    /// \[rad\] for `Impedance`, a torque \[Nm\] otherwise).
    pub excitation: f64,
    /// `ω_s,req` \[rad/s\] (`Impedance`).
    pub excitation_rate: f64,
    /// Arm torque at the start of the period \[Nm\].
    pub m_arm: f64,
    /// True plant signals at the start of the period.
    pub plant: PlantState,
}

/// The logged signals after `t`, grouped by topic, in [`Sample::values`]
/// order. Topics are the MCAP channels; `topic.field` (without the slash) is
/// the CSV column and the key of the Python `simulate` result.
pub const CHANNELS: [(&str, &[&str]); 5] = [
    ("/measurement", &["theta_mot", "m_tb"]),
    ("/command", &["m_mot", "m_mot_applied"]),
    (
        "/controller",
        &["reference", "error", "integrator", "saturated", "fault"],
    ),
    ("/excitation", &["value", "rate", "m_arm"]),
    (
        "/plant",
        &["theta_s", "omega_s", "theta_mot", "omega_mot", "m_tb"],
    ),
];

/// Number of logged signals (the sum of the [`CHANNELS`] field counts).
pub const N_SIGNALS: usize = 17;

impl Sample {
    /// The signals in [`CHANNELS`] order.
    #[must_use]
    pub fn values(&self) -> [f64; N_SIGNALS] {
        let p = &self.plant;
        [
            self.theta_mot,
            self.m_tb,
            self.m_mot,
            self.m_mot_applied,
            self.reference,
            self.error,
            self.integrator,
            self.saturated,
            self.fault,
            self.excitation,
            self.excitation_rate,
            self.m_arm,
            p.theta_s,
            p.omega_s,
            p.theta_mot,
            p.omega_mot,
            p.m_tb,
        ]
    }
}

/// VirtualDriver samples taken per call of [`VirtualDriver::sample_many`] (the default
/// 10 sub-steps are one call).
const DRIVER_CHUNK: usize = 16;

/// The closed loop, stepped one controller period at a time.
#[derive(Clone, Copy, Debug)]
pub struct ClosedLoop<T: Real> {
    world: World,
    config: Config,
    driver: VirtualDriver,
    sensors: Sensors,
    law: Law<T>,
    /// Soft start and limit-cycle monitor around a haptic law.
    guard: Guard<T>,
    options: Options,
    ts: f64,
    k: u64,
    pending: f64,
    /// The torque applied at the end of the previous period (held for the
    /// first `latency_substeps` sub-steps).
    applied_before: f64,
    muted: bool,
    /// A one-period replacement of the sensor reading (fault injection).
    forced: Option<(f64, f64)>,
    seed: u64,
    driver_dt: f64,
    params: Params,
}

impl<T: Real> ClosedLoop<T> {
    /// Validate everything and build the loop at rest.
    pub fn new(
        p: &Params,
        config: Config,
        law: Law<T>,
        excitation: Excitation,
        seed: u64,
        options: Options,
    ) -> Result<Self, SimError> {
        p.validate()?;
        if options.oversampling == 0 || options.oversampling > 1000 {
            return Err(SimError::BadOption("oversampling"));
        }
        if options.delay_samples > 1 {
            return Err(SimError::BadOption("delay_samples"));
        }
        if options.latency_substeps > options.oversampling {
            return Err(SimError::BadOption("latency_substeps"));
        }
        if !(options.drive_limit > 0.0) || !options.drive_limit.is_finite() {
            return Err(SimError::BadOption("drive_limit"));
        }
        options.limits.validate()?;
        let guard = Guard::new(&options.safety, &options.limits, p.ts)?;
        // The motor-excitation law samples the driver once per period; the
        // wheel-side driver is sampled at every sub-step.
        let driver_dt = match law {
            Law::Motor => p.ts,
            _ => p.ts / f64::from(options.oversampling),
        };
        let mut sensors = options.sensors;
        // Decorrelate the sensor noise from the driver's random stream.
        sensors.reseed(seed ^ 0x5EED_5E45_0000_0001);
        Ok(ClosedLoop {
            world: World::new(p, config, options.oversampling)?,
            config,
            driver: VirtualDriver::new(excitation, seed, driver_dt)?,
            sensors,
            law,
            guard,
            options,
            ts: p.ts,
            k: 0,
            pending: 0.0,
            applied_before: 0.0,
            muted: false,
            forced: None,
            seed,
            driver_dt,
            params: *p,
        })
    }

    /// The haptic controllers, when that is the law (to switch them).
    pub fn haptic_mut(&mut self) -> Option<&mut Haptic<T>> {
        match &mut self.law {
            Law::Haptic(h) => Some(h),
            _ => None,
        }
    }

    /// The runtime-safety guard of a haptic law (its monitor's estimates,
    /// its fault).
    #[must_use]
    pub fn guard(&self) -> &Guard<T> {
        &self.guard
    }

    /// Silence the driver from the next period on: the excitation reads 0
    /// (the driver's intent returns to centre and stays there, or the
    /// external torque stops), so a run can end with a quiet tail in which
    /// a stable loop comes to rest. Its random stream is left untouched.
    pub fn mute_driver(&mut self) {
        self.muted = true;
    }

    /// Change the manoeuvre from the next period on (a scripted sequence
    /// such as hold, shove, hold): a new driver for `excitation` with the
    /// run's seed, its time still the simulation time. Un-mutes the driver.
    pub fn set_excitation(&mut self, excitation: Excitation) -> Result<(), SimError> {
        self.driver = VirtualDriver::new(excitation, self.seed, self.driver_dt)?;
        self.muted = false;
        Ok(())
    }

    /// A hands-on/off transition from the next period on: the plant
    /// switches to `config` (re-discretised; `Law::Motor` keeps the wheel
    /// side undriven) and keeps its state `[θ_s, ω_s, θ_mot, ω_mot]` — the
    /// hand grabs the wheel at its present angle and rate, or lets go. The
    /// driver is unchanged, and its value is read in the new
    /// configuration's units (`θ_s,req` \[rad\] hands on with impedance, a
    /// torque \[Nm\] otherwise), so a transition is usually paired with
    /// [`ClosedLoop::set_excitation`] or [`ClosedLoop::mute_driver`].
    pub fn set_config(&mut self, config: Config) -> Result<(), SimError> {
        let x = self.world.x();
        let mut world = World::new(&self.params, config, self.world.substeps())?;
        world.set_x(x);
        self.world = world;
        self.config = config;
        Ok(())
    }

    /// The configuration the plant is in.
    #[must_use]
    pub fn config(&self) -> Config {
        self.config
    }

    /// The true plant signals now (before the next period).
    #[must_use]
    pub fn plant_state(&self) -> PlantState {
        self.world.state()
    }

    /// Replace the next period's sensor reading `(θ_mot, M_tb)` (SI units)
    /// by the given values — NaN, out of range, a jump — to inject a
    /// measurement fault; the plant is unaffected. Applies once.
    pub fn force_measurement(&mut self, theta_mot: f64, m_tb: f64) {
        self.forced = Some((theta_mot, m_tb));
    }

    /// Switch the active haptic controller bumplessly at the current
    /// measurement; `false` when the law is not haptic or a fault is latched.
    pub fn switch_to(&mut self, kind: Kind) -> bool {
        if self.guard.fault().is_some() {
            return false;
        }
        let s = self.world.state();
        let m = Measurement::new(T::of(s.theta_mot), T::of(s.m_tb));
        match &mut self.law {
            Law::Haptic(h) => h.switch_to(kind, &m).is_ok(),
            _ => false,
        }
    }

    /// One controller period.
    pub fn step(&mut self) -> Sample {
        let t = self.k as f64 * self.ts;
        self.k += 1;
        let s = self.world.state();
        // Measured even when forced, so the sensor-noise stream stays aligned.
        let measured = self.sensors.measure(s.theta_mot, s.m_tb);
        let (theta_meas, m_tb_meas) = self.forced.take().unwrap_or(measured);

        let mut out = Sample {
            t,
            theta_mot: theta_meas,
            m_tb: m_tb_meas,
            plant: s,
            ..Sample::default()
        };
        let mut motor_excitation = 0.0;
        if let Law::Motor = self.law {
            motor_excitation = if self.muted {
                0.0
            } else {
                self.driver.sample(t).0
            };
            out.excitation = motor_excitation;
        }
        let command = match &mut self.law {
            Law::Off => 0.0,
            Law::Reference { c_ref, k_ref } => *c_ref * theta_meas + *k_ref * s.omega_mot,
            Law::Motor => motor_excitation,
            Law::Haptic(h) => {
                let m = Measurement::new(T::of(theta_meas), T::of(m_tb_meas));
                let u = self.guard.step(h, &m).to_f64();
                let sig = self.guard.signals(h.signals());
                out.reference = sig.reference.to_f64();
                out.error = sig.error.to_f64();
                out.integrator = sig.integrator.to_f64();
                out.saturated = if sig.saturated { 1.0 } else { 0.0 };
                out.fault = if sig.fault.is_some() { 1.0 } else { 0.0 };
                u
            }
        };
        out.m_mot = command;
        let applied = if self.options.delay_samples == 1 {
            core::mem::replace(&mut self.pending, command)
        } else {
            command
        };
        // The drive's own limit; NaN never reaches the plant.
        let lim = self.options.drive_limit;
        let applied = if applied.is_finite() {
            applied.clamp(-lim, lim)
        } else {
            0.0
        };
        out.m_mot_applied = applied;

        let n = self.world.substeps();
        let dt = self.ts / f64::from(n);
        let with_rate = matches!(self.config, Config::Impedance);
        let wheel_driven = !matches!(self.law, Law::Motor) && !self.muted;
        let driver = &mut self.driver;
        let before = core::mem::replace(&mut self.applied_before, applied);
        let latency = self.options.latency_substeps;
        // The driver is sampled a chunk of sub-steps at a time
        // (`VirtualDriver::sample_many`: the same values as one call per sub-step).
        let mut chunk = [(0.0, 0.0); DRIVER_CHUNK];
        let mut first = (0.0, 0.0);
        let m_arm = self.world.step_split(before, applied, latency, |i| {
            if !wheel_driven {
                return WheelInput::default();
            }
            let j = i as usize % DRIVER_CHUNK;
            if j == 0 {
                let len = (n.saturating_sub(i) as usize).min(DRIVER_CHUNK);
                driver.sample_many(t, dt, i, &mut chunk[..len]);
                if i == 0 {
                    first = chunk[0];
                }
            }
            let (v, r) = chunk[j];
            WheelInput {
                primary: v,
                rate: if with_rate { r } else { 0.0 },
            }
        });
        if wheel_driven {
            out.excitation = first.0;
            out.excitation_rate = if with_rate { first.1 } else { 0.0 };
        }
        out.m_arm = m_arm;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::Kind;

    fn lp(law: Law<f64>, config: Config, ex: Excitation, options: Options) -> ClosedLoop<f64> {
        ClosedLoop::new(&Params::start(), config, law, ex, 3, options).unwrap()
    }

    const SINE: Excitation = Excitation::Sine {
        amplitude: 0.05,
        hz: 2.0,
    };

    #[test]
    fn a_hands_off_transition_keeps_the_state_and_frees_the_wheel() {
        let p = Params::start();
        let h = Haptic::<f64>::try_new(&p, &Limits::default(), Kind::OpenLoop).unwrap();
        let mut sim = lp(Law::Haptic(h), Config::Impedance, SINE, Options::default());
        for _ in 0..700 {
            sim.step();
        }
        let before = sim.plant_state();
        assert!(before.omega_s.abs() > 1e-3, "the wheel must be moving");
        sim.set_config(Config::HandsOff).unwrap();
        sim.mute_driver();
        assert_eq!(sim.config(), Config::HandsOff);
        assert_eq!(sim.plant_state(), before);
        // Hands off, the arm's stiffness no longer acts: the wheel keeps
        // turning the way it went for the next period.
        let s = sim.step();
        assert_eq!(s.m_arm, 0.0);
        assert!((sim.plant_state().theta_s - before.theta_s) * before.omega_s > 0.0);
        // And back: the impedance plant continues from the hands-off state.
        let mid = sim.plant_state();
        sim.set_config(Config::Impedance).unwrap();
        assert_eq!(sim.plant_state(), mid);
    }

    #[test]
    fn a_full_period_of_latency_is_the_one_sample_delay() {
        let p = Params::start();
        let run = |delay: u8, latency: u32| {
            let h = Haptic::<f64>::try_new(&p, &Limits::default(), Kind::Position).unwrap();
            let o = Options {
                delay_samples: delay,
                latency_substeps: latency,
                ..Options::default()
            };
            let mut sim = lp(Law::Haptic(h), Config::Impedance, SINE, o);
            (0..800)
                .map(|_| sim.step().plant)
                .collect::<std::vec::Vec<_>>()
        };
        assert_eq!(run(0, 10), run(1, 0));
        assert_eq!(run(0, 0), run(0, 0));
        // One sub-step of latency sits between the two, closer to none.
        let (a, b, c) = (run(0, 0), run(0, 1), run(1, 0));
        let d = |x: &[PlantState], y: &[PlantState]| {
            x.iter()
                .zip(y)
                .map(|(u, v)| (u.theta_mot - v.theta_mot).abs())
                .fold(0.0, f64::max)
        };
        assert!(
            d(&a, &b) > 0.0 && d(&a, &b) < 0.3 * d(&a, &c),
            "{} {}",
            d(&a, &b),
            d(&a, &c)
        );
        let bad = Options {
            latency_substeps: 11,
            ..Options::default()
        };
        let h = Haptic::<f64>::try_new(&p, &Limits::default(), Kind::Position).unwrap();
        assert_eq!(
            ClosedLoop::new(&p, Config::Impedance, Law::Haptic(h), SINE, 0, bad).unwrap_err(),
            SimError::BadOption("latency_substeps")
        );
    }

    #[test]
    fn channel_table_counts_every_signal() {
        let n: usize = CHANNELS.iter().map(|(_, f)| f.len()).sum();
        assert_eq!(n, N_SIGNALS);
    }

    #[test]
    fn one_sample_delay_applies_the_previous_command() {
        let p = Params::start();
        let h = Haptic::<f64>::try_new(&p, &Limits::default(), Kind::OpenLoop).unwrap();
        // The start open loop limit-cycles with one sample of delay (the
        // monitor would latch it and ramp to zero): the monitor off here,
        // this test is about the delay line.
        let opts = Options {
            delay_samples: 1,
            safety: SafetyConfig::OFF,
            ..Options::default()
        };
        let mut sim = lp(Law::Haptic(h), Config::Impedance, SINE, opts);
        let mut prev = 0.0;
        for _ in 0..500 {
            let s = sim.step();
            assert_eq!(s.m_mot_applied, prev);
            prev = s.m_mot;
        }
        assert!(prev.abs() > 1e-3, "the run must command something: {prev}");
    }

    #[test]
    fn drive_limit_clips_what_reaches_the_motor() {
        let opts = Options {
            drive_limit: 0.5,
            ..Options::default()
        };
        let ex = Excitation::Sine {
            amplitude: 2.0,
            hz: 1.0,
        };
        let mut sim = lp(Law::Motor, Config::HandsOff, ex, opts);
        let (mut max_cmd, mut max_applied) = (0.0f64, 0.0f64);
        for _ in 0..2000 {
            let s = sim.step();
            max_cmd = max_cmd.max(s.m_mot.abs());
            max_applied = max_applied.max(s.m_mot_applied.abs());
        }
        assert!(
            max_cmd > 1.9 && max_applied == 0.5,
            "{max_cmd} {max_applied}"
        );
    }

    #[test]
    fn reference_law_holds_the_known_static_stiffness() {
        // M_mot = c θ_mot + k ω_mot; hands on with the arm impedance pulled
        // to a step θ_req. In steady state M_arm = M_tb = M_mot = c θ_mot and
        // the torsion bar adds its compliance: θ_s = M (1/c + 1/c_tb), so
        // θ_s = c_arm θ_req s/(1 + c_arm s) with s = 1/c + 1/c_tb.
        let (c, k) = (30.0, 0.5);
        let ex = Excitation::Step {
            amplitude: 0.1,
            t0: 0.0,
        };
        let opts = Options {
            sensors: crate::sensor::Sensors::ideal(),
            ..Options::default()
        };
        let mut sim = lp(
            Law::Reference { c_ref: c, k_ref: k },
            Config::Impedance,
            ex,
            opts,
        );
        let mut s = sim.step();
        for _ in 0..5000 {
            s = sim.step();
        }
        let p = Params::start();
        let (c_arm, compliance) = (p.arm.c_arm, 1.0 / c + 1.0 / p.plant.c_tb);
        let want = c_arm * 0.1 * compliance / (1.0 + c_arm * compliance);
        assert!(
            (s.plant.theta_s - want).abs() < 1e-4 * want,
            "{} vs {want}",
            s.plant.theta_s
        );
        assert!((s.m_mot - s.plant.m_tb).abs() < 1e-6);
    }

    #[test]
    fn deterministic_for_a_seed() {
        let ex = Excitation::Noise {
            rms: 0.05,
            cutoff_hz: 5.0,
        };
        let run = |seed| {
            let p = Params::start();
            let h = Haptic::<f64>::try_new(&p, &Limits::default(), Kind::Torque).unwrap();
            let mut opts = Options::default();
            opts.sensors.torque_noise = 0.01;
            let mut sim =
                ClosedLoop::new(&p, Config::Impedance, Law::Haptic(h), ex, seed, opts).unwrap();
            let mut acc = [0.0; N_SIGNALS];
            for _ in 0..2000 {
                for (a, v) in acc.iter_mut().zip(sim.step().values()) {
                    *a += v;
                }
            }
            acc
        };
        assert_eq!(run(5), run(5));
        assert_ne!(run(5), run(6));
    }

    #[test]
    fn bad_options_are_named() {
        let p = Params::start();
        let bad =
            |o: Options| ClosedLoop::<f64>::new(&p, Config::Rigid, Law::Off, SINE, 0, o).err();
        assert_eq!(
            bad(Options {
                oversampling: 0,
                ..Options::default()
            }),
            Some(SimError::BadOption("oversampling"))
        );
        assert_eq!(
            bad(Options {
                delay_samples: 2,
                ..Options::default()
            }),
            Some(SimError::BadOption("delay_samples"))
        );
        assert_eq!(
            bad(Options {
                drive_limit: f64::NAN,
                ..Options::default()
            }),
            Some(SimError::BadOption("drive_limit"))
        );
        let mut q = p;
        q.plant.j_mot = -1.0;
        let e =
            ClosedLoop::<f64>::new(&q, Config::Rigid, Law::Off, SINE, 0, Options::default()).err();
        assert_eq!(
            e,
            Some(SimError::Param(ParamError::NotPositive { field: "j_mot" }))
        );
    }
}
