//! The physical side of the rig: plant, human driver and sensors from
//! sbw-core, stepped one period at a time with the motor torque coming from
//! outside (from a virtual drive) instead of from a control law.
//!
//! This is [`sbw_core::sim::ClosedLoop`] with the law cut out: the same
//! [`World`], [`VirtualDriver`] and [`Sensors`], built and sampled in the same
//! order (driver sampled at every ZOH sub-step, sensor noise reseeded from
//! the seed the same way), so a closed loop through the bus can be compared
//! with the direct simulation sample for sample.

use sbw_core::excitation::{Excitation, VirtualDriver};
use sbw_core::params::Params;
use sbw_core::plant::Config;
use sbw_core::sensor::{quantise, Sensors};
use sbw_core::sim::{Options, PlantState, SimError, WheelInput, World};

/// Plant + human driver + sensors, driven by an external motor torque.
#[derive(Clone, Copy, Debug)]
pub struct PlantSim {
    world: World,
    config: Config,
    driver: VirtualDriver,
    sensors: Sensors,
    drive_limit: f64,
    ts: f64,
    k: u64,
    m_arm: f64,
    excitation: (f64, f64),
}

impl PlantSim {
    /// Validate and build at rest. `options` as for
    /// [`ClosedLoop::new`](sbw_core::sim::ClosedLoop::new); its
    /// `delay_samples` and `limits` are the host's business and ignored
    /// here (the bus adds the delay).
    pub fn new(
        p: &Params,
        config: Config,
        excitation: Excitation,
        seed: u64,
        options: &Options,
    ) -> Result<Self, SimError> {
        p.validate()?;
        if options.oversampling == 0 || options.oversampling > 1000 {
            return Err(SimError::BadOption("oversampling"));
        }
        if !(options.drive_limit > 0.0) || !options.drive_limit.is_finite() {
            return Err(SimError::BadOption("drive_limit"));
        }
        let mut sensors = options.sensors;
        // The same decorrelation as ClosedLoop::new, so the noise streams of
        // the two simulations are the same for one seed.
        sensors.reseed(seed ^ 0x5EED_5E45_0000_0001);
        Ok(PlantSim {
            world: World::new(p, config, options.oversampling)?,
            config,
            driver: VirtualDriver::new(excitation, seed, p.ts / f64::from(options.oversampling))?,
            sensors,
            drive_limit: options.drive_limit,
            ts: p.ts,
            k: 0,
            m_arm: 0.0,
            excitation: (0.0, 0.0),
        })
    }

    /// The true plant signals now.
    #[must_use]
    pub fn state(&self) -> PlantState {
        self.world.state()
    }

    /// Time since the plant started \[s\].
    #[must_use]
    pub fn time(&self) -> f64 {
        self.k as f64 * self.ts
    }

    /// Periods stepped.
    #[must_use]
    pub fn steps(&self) -> u64 {
        self.k
    }

    /// The arm torque at the start of the last period \[Nm\].
    #[must_use]
    pub fn m_arm(&self) -> f64 {
        self.m_arm
    }

    /// The drive's own torque limit \[Nm\].
    #[must_use]
    pub fn drive_limit(&self) -> f64 {
        self.drive_limit
    }

    /// Read the sensors `(θ_mot, M_tb)` on the present state, advancing the
    /// noise stream: call exactly once per [`step`](Self::step).
    pub fn measure(&mut self) -> (f64, f64) {
        let s = self.world.state();
        self.sensors.measure(s.theta_mot, s.m_tb)
    }

    /// The sensors' quantisation of the present state without noise and
    /// without advancing any stream (for readings while the plant waits).
    #[must_use]
    pub fn quiet_reading(&self) -> (f64, f64) {
        let s = self.world.state();
        (
            quantise(s.theta_mot, self.sensors.angle_step),
            quantise(s.m_tb, self.sensors.torque_step),
        )
    }

    /// One period with motor torque `m_mot` (paper sign, eq. 2) held,
    /// clipped to the drive limit (non-finite → 0, as in `ClosedLoop`).
    /// Returns the torque applied.
    pub fn step(&mut self, m_mot: f64) -> f64 {
        self.step_split(m_mot, m_mot, 0)
    }

    /// One period whose motor torque changes after `k` sub-steps:
    /// `m_first` before, `m_rest` from sub-step `k` on (a drive taking a new
    /// command mid-period), each clipped as in [`step`](Self::step).
    /// Returns the torque applied at the end of the period.
    pub fn step_split(&mut self, m_first: f64, m_rest: f64, k: u32) -> f64 {
        let lim = self.drive_limit;
        let clip = |m: f64| {
            if m.is_finite() {
                m.clamp(-lim, lim)
            } else {
                0.0
            }
        };
        let (first, applied) = (clip(m_first), clip(m_rest));
        let t = self.time();
        self.k += 1;
        let dt = self.ts / f64::from(self.world.substeps());
        let config = self.config;
        let driver = &mut self.driver;
        let mut at_start = (0.0, 0.0);
        self.m_arm = self.world.step_split(first, applied, k, |i| {
            let (v, r) = driver.sample(t + f64::from(i) * dt);
            if i == 0 {
                at_start = (v, r);
            }
            match config {
                Config::Impedance => WheelInput {
                    primary: v,
                    rate: r,
                },
                _ => WheelInput {
                    primary: v,
                    rate: 0.0,
                },
            }
        });
        self.excitation = at_start;
        applied
    }

    /// The driver's excitation at the start of the last period stepped:
    /// `(θ_s,req, ω_s,req)` with the arm impedance, `(torque, 0)` otherwise.
    #[must_use]
    pub fn excitation(&self) -> (f64, f64) {
        self.excitation
    }
}
