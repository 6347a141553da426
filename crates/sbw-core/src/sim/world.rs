//! The simulated world: the plant in one of its three configurations,
//! stepped in `f64` by exact ZOH with `n` sub-steps per controller period,
//! and what drives it from the wheel side.

use crate::discretize::C2dError;
use crate::params::Params;
use crate::plant::{self, out, Config, OversampledPlant};

/// The true plant signals at one instant (not what a sensor reads).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlantState {
    /// Wheel angle θ_s \[rad\].
    pub theta_s: f64,
    /// Wheel rate ω_s \[rad/s\].
    pub omega_s: f64,
    /// Motor angle θ_mot \[rad\].
    pub theta_mot: f64,
    /// Motor rate ω_mot \[rad/s\].
    pub omega_mot: f64,
    /// Torsion-bar torque M_tb \[Nm\] (3).
    pub m_tb: f64,
}

/// The wheel-side input during one sub-step, by configuration:
/// `HandsOff`: external wheel torque `M_ext` \[Nm\]; `Rigid`: arm torque
/// `M_arm` \[Nm\]; `Impedance`: `θ_s,req` \[rad\] and `ω_s,req` \[rad/s\].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WheelInput {
    /// `M_ext`, `M_arm` or `θ_s,req`.
    pub primary: f64,
    /// `ω_s,req` (`Impedance` only).
    pub rate: f64,
}

/// A plant of any configuration behind one interface.
// The impedance variant is ~600 bytes larger (its period maps have a third
// input column); boxing it would need a heap, which this crate does not use.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug)]
pub enum World {
    /// `[M_ext, M_mot]` in, five outputs.
    HandsOff(OversampledPlant<f64, 2, 5>),
    /// `[M_arm, M_mot]` in, five outputs.
    Rigid(OversampledPlant<f64, 2, 5>),
    /// `[θ_s,req, ω_s,req, M_mot]` in, six outputs (M_arm last).
    Impedance(OversampledPlant<f64, 3, 6>),
}

impl World {
    /// Discretise the configuration's plant at `ts / n`.
    pub fn new(p: &Params, config: Config, n: u32) -> Result<Self, C2dError> {
        Ok(match config {
            Config::HandsOff => {
                World::HandsOff(OversampledPlant::new(&plant::hands_off(p), p.ts, n)?)
            }
            Config::Rigid => World::Rigid(OversampledPlant::new(&plant::rigid(p), p.ts, n)?),
            Config::Impedance => {
                World::Impedance(OversampledPlant::new(&plant::impedance(p), p.ts, n)?)
            }
        })
    }

    /// The plant state `[θ_s, ω_s, θ_mot, ω_mot]`.
    #[must_use]
    pub fn x(&self) -> [f64; 4] {
        let x = match self {
            World::HandsOff(w) | World::Rigid(w) => w.x(),
            World::Impedance(w) => w.x(),
        };
        [x[0], x[1], x[2], x[3]]
    }

    /// Set the plant state `[θ_s, ω_s, θ_mot, ω_mot]` (every configuration
    /// shares it, so a hands-on/off transition carries it over).
    pub fn set_x(&mut self, x: [f64; 4]) {
        let v = nalgebra::SVector::<f64, 4>::from(x);
        match self {
            World::HandsOff(w) | World::Rigid(w) => w.set_x(v),
            World::Impedance(w) => w.set_x(v),
        }
    }

    /// Sub-steps per period.
    #[must_use]
    pub fn substeps(&self) -> u32 {
        match self {
            World::HandsOff(w) | World::Rigid(w) => w.substeps(),
            World::Impedance(w) => w.substeps(),
        }
    }

    /// The true state now. `M_tb` and the angles have no feed-through, so
    /// they do not depend on the input about to be applied.
    #[must_use]
    pub fn state(&self) -> PlantState {
        let (x, c_row) = match self {
            World::HandsOff(w) | World::Rigid(w) => {
                (w.x(), w.model().c.row(out::M_TB).into_owned())
            }
            World::Impedance(w) => (w.x(), w.model().c.row(out::M_TB).into_owned()),
        };
        PlantState {
            theta_s: x[0],
            omega_s: x[1],
            theta_mot: x[2],
            omega_mot: x[3],
            m_tb: (c_row * x)[0],
        }
    }

    /// One controller period with `m_mot` held and the wheel-side input of
    /// sub-step `i` from `wheel(i)`. Returns the arm torque `M_arm` at the
    /// start of the period (the input for `Rigid`, eq. (4) for `Impedance`,
    /// 0 hands-off).
    pub fn step(&mut self, m_mot: f64, wheel: impl FnMut(u32) -> WheelInput) -> f64 {
        self.step_split(m_mot, m_mot, 0, wheel)
    }

    /// One controller period in which the motor torque changes after `k`
    /// sub-steps: `m_first` for sub-steps `0..k`, `m_rest` from `k` on (a
    /// drive that takes a new command `k` sub-steps into the period; `k`
    /// beyond the sub-step count holds `m_first` throughout). Returns
    /// `M_arm` as [`World::step`].
    pub fn step_split(
        &mut self,
        m_first: f64,
        m_rest: f64,
        k: u32,
        mut wheel: impl FnMut(u32) -> WheelInput,
    ) -> f64 {
        let m = |i: u32| if i < k { m_first } else { m_rest };
        match self {
            World::HandsOff(w) => {
                w.advance_with(|i| [wheel(i).primary, m(i)]);
                0.0
            }
            World::Rigid(w) => w.advance_with(|i| [wheel(i).primary, m(i)])[0],
            World::Impedance(w) => {
                // Only M_arm (4) is read: its row of C x + D u at the start.
                let x0 = w.x();
                let model = w.model();
                let (c, d) = (
                    model.c.row(out::M_ARM).into_owned(),
                    model.d.row(out::M_ARM).into_owned(),
                );
                let u0 = w.advance_with(|i| {
                    let u = wheel(i);
                    [u.primary, u.rate, m(i)]
                });
                (c * x0)[0] + (d * nalgebra::Vector3::from(u0))[0]
            }
        }
    }
}
