//! The paper's three identification experiments (§II.D, Fig. 2) as ready
//! plans: which logged signals are the input and output, which model of
//! [`super::models`] fits them, and the Welch and band settings, so that a
//! log of `sbw simulate` (or a rig run with the same channels) is identified
//! by one call.
//!
//! | [`TestKind`] | input → output (log channel) | model | reports |
//! |---|---|---|---|
//! | `Passive` (a) | `/measurement.m_tb` → `/measurement.theta_mot` | (5), input sampled | `J_mot`, `b_mot` |
//! | `Reference` (b) | `/command.m_mot` → `/measurement.m_tb` | (6) with the sampled-law terms, input held | `J_mot`, `b_mot` |
//! | `Motor` (c) | `/command.m_mot` → `/measurement.theta_mot` | `−1/(J s² + b s + Q)`, wheel side known, input held | `J_mot`, `b_mot` |
//! | `Motor`, [`MotorModel::Lumped`] | same | the paper's `−1/(J s² + b s)` | `J − J_s`, `b − b_s` |
//!
//! Default bands: the lowest bins carry the window's leakage bias (about
//! `1/k²` relative at bin `k` for the double integrator), so the band starts
//! at bin 20 (passive), 8 (reference, whose (6) has no pole at 0) or 40
//! (motor); it ends at 60 Hz (passive, motor) or 30 Hz (reference: above it
//! the sensor noise fed back through the law biases H1 in closed loop). The
//! lumped form of (c) is only valid far below the torsion mode; its band
//! ends at [`super::lumped_band_limit`] for a 0.5 % error.
//!
//! ```
//! use sbw_analysis::sysid::plan::{Plan, TestKind};
//! let plan = Plan::passive(1000.0);
//! assert_eq!(plan.kind, TestKind::Passive);
//! assert_eq!(plan.input.channel(), "/measurement.m_tb");
//! assert_eq!(plan.welch.nperseg, 8192);
//! assert!((plan.options.f_min - 20.0 * 1000.0 / 8192.0).abs() < 1e-12);
//! ```

use core::fmt;

use super::fit::{Estimate, Fit, FitOptions};
use super::frf::Frf;
use super::models::{lumped_band_limit, InputHold, Model, Rate, ReferenceLaw, WheelSide};
use super::welch::Welch;
use super::SysIdError;

/// Which of the paper's three tests.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TestKind {
    /// (a) passive, `M_mot = 0`, driver excitation: (5).
    Passive,
    /// (b) known reference law, driver excitation: (6).
    Reference,
    /// (c) hands-off motor excitation.
    Motor,
}

impl TestKind {
    /// The name used on the command line.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            TestKind::Passive => "passive",
            TestKind::Reference => "reference",
            TestKind::Motor => "motor",
        }
    }
}

impl fmt::Display for TestKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// How test (c) is modelled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum MotorModel {
    /// `−1/(J s² + b s + Q(s))` with the wheel side known: `J_mot`, `b_mot`
    /// at every frequency.
    #[default]
    Wheel,
    /// The paper's `−1/(J s² + b s)`, valid far below the torsion mode where
    /// it measures `J_mot + J_s`, `b_mot + b_s`; the known `J_s`, `b_s` are
    /// subtracted.
    Lumped,
}

/// A logged signal: topic and field (the channels of
/// [`crate::sim::CHANNELS`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Signal {
    /// Topic, e.g. `/measurement`.
    pub topic: &'static str,
    /// Field, e.g. `m_tb`.
    pub field: &'static str,
}

impl Signal {
    /// Measured torsion-bar torque `M_tb`.
    pub const M_TB: Signal = Signal {
        topic: "/measurement",
        field: "m_tb",
    };
    /// Measured motor angle `θ_mot`.
    pub const THETA_MOT: Signal = Signal {
        topic: "/measurement",
        field: "theta_mot",
    };
    /// Commanded motor torque `M_mot`.
    pub const M_MOT: Signal = Signal {
        topic: "/command",
        field: "m_mot",
    };

    /// `topic.field`.
    #[must_use]
    pub fn channel(&self) -> String {
        format!("{}.{}", self.topic, self.field)
    }
}

/// An identification plan: signals, model, spectra and fit settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plan {
    /// The test.
    pub kind: TestKind,
    /// The model fitted.
    pub model: Model,
    /// Input signal of the H1 estimate.
    pub input: Signal,
    /// Output signal.
    pub output: Signal,
    /// Welch settings.
    pub welch: Welch,
    /// Fit settings (coherence gate, band).
    pub options: FitOptions,
    /// Known `(J_s, b_s)` subtracted from a lumped fit (zero otherwise).
    pub offset: (f64, f64),
    /// First bin of the default band (kept so [`Plan::with_nperseg`] moves
    /// the band's lower edge with the resolution).
    min_bin: usize,
}

/// Default Welch segment: 8192 samples (0.12 Hz at 1 kHz).
pub const DEFAULT_NPERSEG: usize = 8192;

/// The result of a plan: the H1 estimate, the fit, and `J_mot`, `b_mot`.
#[derive(Clone, Debug, PartialEq)]
pub struct Identified {
    /// The H1 estimate with its coherence.
    pub frf: Frf,
    /// The fit (for a lumped motor fit, of `J_mot + J_s`, `b_mot + b_s`).
    pub fit: Fit,
    /// Identified motor inertia \[kg m²\] with its 95 % interval.
    pub j_mot: Estimate,
    /// Identified motor damping \[Nms/rad\] with its 95 % interval.
    pub b_mot: Estimate,
}

impl Plan {
    fn new(
        kind: TestKind,
        model: Model,
        input: Signal,
        output: Signal,
        fs: f64,
        min_bin: usize,
        f_max: f64,
    ) -> Self {
        let welch = Welch::new(fs, DEFAULT_NPERSEG);
        Plan {
            kind,
            model,
            input,
            output,
            welch,
            options: FitOptions::default()
                .with_band(min_bin as f64 * fs / DEFAULT_NPERSEG as f64, f_max),
            offset: (0.0, 0.0),
            min_bin,
        }
    }

    /// Test (a) at sampling rate `fs` \[Hz\]: `θ_mot / M_tb = 1/(J s² + b s)`
    /// (5), both signals sampled together.
    #[must_use]
    pub fn passive(fs: f64) -> Self {
        Self::new(
            TestKind::Passive,
            Model::passive(),
            Signal::M_TB,
            Signal::THETA_MOT,
            fs,
            20,
            60.0,
        )
    }

    /// Test (b): `M_tb / M_mot` (6) for the law `M_mot = c_ref θ_mot +
    /// k_ref ω_mot` computed from the drive's instantaneous rate, the
    /// command held for the period after `delay` periods, with the
    /// sampled-sensor term of the bar damping `k_tb` (see
    /// [`super::models`]).
    #[must_use]
    pub fn reference(fs: f64, c_ref: f64, k_ref: f64, k_tb: f64, delay: u32) -> Self {
        let law = ReferenceLaw::new(c_ref, k_ref)
            .with_rate(Rate::Instantaneous)
            .with_bar_damping(k_tb);
        Self::new(
            TestKind::Reference,
            Model::reference_law(law).with_hold(InputHold::Zoh {
                delay_samples: delay,
            }),
            Signal::M_MOT,
            Signal::M_TB,
            fs,
            8,
            30.0,
        )
    }

    /// Test (c): `θ_mot / M_mot`, hands off, the command held after `delay`
    /// periods; the wheel side `wheel` is known (parameters of the log).
    #[must_use]
    pub fn motor(fs: f64, wheel: WheelSide, delay: u32, how: MotorModel) -> Self {
        let hold = InputHold::Zoh {
            delay_samples: delay,
        };
        match how {
            MotorModel::Wheel => Self::new(
                TestKind::Motor,
                Model::motor_with_wheel(wheel).with_hold(hold),
                Signal::M_MOT,
                Signal::THETA_MOT,
                fs,
                40,
                60.0,
            ),
            MotorModel::Lumped => {
                // Band limit from the smallest motor of the SPEC §7 ranges
                // (J_mot 0.002, b_mot 0.01): the tightest bound.
                let f_max = lumped_band_limit(&wheel, wheel.j_s + 0.002, wheel.b_s + 0.01, 0.005);
                let mut p = Self::new(
                    TestKind::Motor,
                    Model::motor().with_hold(hold),
                    Signal::M_MOT,
                    Signal::THETA_MOT,
                    fs,
                    40,
                    f_max,
                );
                p.offset = (wheel.j_s, wheel.b_s);
                p
            }
        }
    }

    /// The same plan with Welch segments of `nperseg` samples; a default
    /// lower band edge moves with the resolution.
    #[must_use]
    pub fn with_nperseg(mut self, nperseg: usize) -> Self {
        let old = self.min_bin as f64 * self.welch.fs / self.welch.nperseg as f64;
        self.welch = Welch::new(self.welch.fs, nperseg);
        if self.options.f_min == old {
            self.options.f_min = self.min_bin as f64 * self.welch.fs / nperseg as f64;
        }
        self
    }

    /// The same plan with coherence gate `threshold`.
    #[must_use]
    pub fn with_coherence(mut self, threshold: f64) -> Self {
        self.options.coherence_min = threshold;
        self
    }

    /// The same plan fitted over `f_min ..= f_max` \[Hz\].
    #[must_use]
    pub fn with_band(mut self, f_min: f64, f_max: f64) -> Self {
        self.options.f_min = f_min;
        self.options.f_max = f_max;
        self
    }

    /// H1 of `(input, output)`, the coherence gate and the weighted fit;
    /// `J_mot`, `b_mot` with their 95 % intervals.
    ///
    /// Errors: those of [`super::h1`] and [`super::fit()`] (too short, NaN,
    /// too few coherent bins, …).
    pub fn identify(&self, input: &[f64], output: &[f64]) -> Result<Identified, SysIdError> {
        let (frf, fit) = super::identify(input, output, &self.welch, &self.model, &self.options)?;
        let j_mot = fit.j.offset(-self.offset.0);
        let b_mot = fit.b.offset(-self.offset.1);
        if !(j_mot.value > 0.0) {
            return Err(SysIdError::NonPhysical {
                j: j_mot.value,
                b: b_mot.value,
            });
        }
        Ok(Identified {
            frf,
            fit,
            j_mot,
            b_mot,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sbw_core::params::Params;

    #[test]
    fn plans_pick_the_papers_signals_and_move_the_band_with_resolution() {
        let p = Params::start();
        let wheel = WheelSide::from_plant(&p.plant);
        let r = Plan::reference(1000.0, 12.0, 0.2, 0.5, 1);
        assert_eq!((r.input, r.output), (Signal::M_MOT, Signal::M_TB));
        assert_eq!(r.model.hold, InputHold::Zoh { delay_samples: 1 });
        let m = Plan::motor(1000.0, wheel, 0, MotorModel::Wheel);
        assert_eq!((m.input, m.output), (Signal::M_MOT, Signal::THETA_MOT));
        let l = Plan::motor(1000.0, wheel, 0, MotorModel::Lumped);
        assert_eq!(l.offset, (p.plant.j_s, p.plant.b_s));
        assert!(l.options.f_max < 0.1 * wheel.torsion_mode_hz(0.03));
        let a = Plan::passive(1000.0).with_nperseg(2048);
        assert!((a.options.f_min - 20.0 * 1000.0 / 2048.0).abs() < 1e-12);
        // An explicit band is kept.
        let b = Plan::passive(1000.0)
            .with_band(3.0, 40.0)
            .with_nperseg(2048);
        assert_eq!((b.options.f_min, b.options.f_max), (3.0, 40.0));
    }
}
