//! Closed-loop bandwidth (SPEC §5): the first frequency where
//! `|T(jω)|` drops below `|T(0)|/√2` (−3.01 dB), `T = L/(1 + L)` of the
//! loop named. The controller bandwidths are those of the inner loops:
//! torque control `L_in,M` (20), position control `L_in,θ` (35).
//!
//! `T(0)` is the static gain of the closed-loop state space itself
//! (`T(1)` discrete), so a loop with integrators (a pole of `L` at the
//! origin) needs no special case: `T(0) = 1` comes out of the solve. The
//! drop is bracketed on the grid of [`super::grid`] and refined by Brent's
//! method on `ln |T| − ln(|T(0)|/√2)`.
//!
//! python-control's `bandwidth(sys, dbdrop=-3)` uses −3 dB exactly
//! (0.7079 rather than 1/√2 = 0.7071); pass `dbdrop = 20 log₁₀(1/√2)` to
//! compare. (Its version 0.10 evaluates a discrete system at `z = jω`
//! when refining, so it is wrong for discrete systems.)

use core::f64::consts::{FRAC_1_SQRT_2, PI};

use super::grid;
use super::loops::{self, Loop, LoopSpec};
use super::lti::Lti;
use super::roots::brent;
use super::{AnalysisError, Arm, Domain};
use sbw_core::params::Params;

/// The bandwidth of a closed-loop SISO system `t` [rad/s]: `None` when
/// `|T(0)|` is zero or infinite, or `|T|` never drops by 3 dB below the
/// Nyquist frequency (discrete) or `10⁹` rad/s.
pub fn bandwidth_of(t: &Lti) -> Result<Option<f64>, AnalysisError> {
    if t.n_inputs() != 1 || t.n_outputs() != 1 {
        return Err(AnalysisError::Shape);
    }
    let t = &t.balanced();
    let t0 = match t.dc_gain() {
        Ok(g) => g[(0, 0)].norm(),
        Err(AnalysisError::AtPole) => return Ok(None),
        Err(e) => return Err(e),
    };
    if !(t0 > 0.0) || !t0.is_finite() {
        return Ok(None);
    }
    let level = (t0 * FRAC_1_SQRT_2).ln();
    let s = grid::sample(t, &t.poles()?)?;
    let Some(i) = s.value.iter().position(|g| g.norm().ln() < level) else {
        return Ok(None);
    };
    if i == 0 {
        return Ok(Some(s.omega[0]));
    }
    let f = |u: f64| grid::eval_siso(t, u.exp()).map_or(f64::NAN, |g| g.norm().ln() - level);
    Ok(brent(f, s.omega[i - 1].ln(), s.omega[i].ln(), 1e-13).map(f64::exp))
}

/// The bandwidth of loop `spec`: of `T = L/(1 + L)` \[Hz\].
pub fn loop_bandwidth_hz(p: &Params, spec: &LoopSpec) -> Result<Option<f64>, AnalysisError> {
    let t = loops::closed_loop(p, spec)?;
    Ok(bandwidth_of(&t)?.map(|w| w / (2.0 * PI)))
}

/// Which controller a bandwidth belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Controller {
    /// Torque control: the inner loop `L_in,M`.
    Torque,
    /// Position control: the inner loop `L_in,θ`.
    Position,
}

impl Controller {
    /// `"torque"` or `"position"`.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Controller::Torque => "torque",
            Controller::Position => "position",
        }
    }

    /// The inner loop that defines the controller's bandwidth.
    #[must_use]
    pub const fn inner_loop(self) -> Loop {
        match self {
            Controller::Torque => Loop::InM,
            Controller::Position => Loop::InTheta,
        }
    }
}

/// An unknown controller name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UnknownController;

impl core::fmt::Display for UnknownController {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("unknown controller (expected torque or position)")
    }
}

impl std::error::Error for UnknownController {}

impl core::str::FromStr for Controller {
    type Err = UnknownController;
    /// Accepts the [`Controller::name`]s, `torque` and `position`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        [Controller::Torque, Controller::Position]
            .into_iter()
            .find(|c| c.name() == s)
            .ok_or(UnknownController)
    }
}

/// One controller bandwidth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bandwidth {
    /// Controller.
    pub controller: Controller,
    /// Arm setting.
    pub arm: Arm,
    /// Domain.
    pub domain: Domain,
    /// Samples of command delay.
    pub delay_samples: u32,
    /// Bandwidth \[Hz\]; `None` when it does not exist (see [`bandwidth_of`]).
    pub hz: Option<f64>,
}

/// The controller bandwidth of `controller` in one setting.
pub fn controller_bandwidth(
    p: &Params,
    controller: Controller,
    arm: Arm,
    domain: Domain,
    delay_samples: u32,
) -> Result<Bandwidth, AnalysisError> {
    let spec = LoopSpec::new(controller.inner_loop(), arm, domain, delay_samples);
    Ok(Bandwidth {
        controller,
        arm,
        domain,
        delay_samples,
        hz: loop_bandwidth_hz(p, &spec)?,
    })
}

/// Both controllers × both arm settings, continuous.
pub fn controller_bandwidths(p: &Params) -> Result<Vec<Bandwidth>, AnalysisError> {
    let mut out = Vec::new();
    for c in [Controller::Torque, Controller::Position] {
        for arm in Arm::ALL {
            out.push(controller_bandwidth(p, c, arm, Domain::Continuous, 0)?);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn controller_names_parse_back() {
        for c in [Controller::Torque, Controller::Position] {
            assert_eq!(c.name().parse::<Controller>(), Ok(c));
        }
        let e = "speed".parse::<Controller>().unwrap_err().to_string();
        assert!(e.contains("torque") && e.contains("position"), "{e}");
    }

    #[test]
    fn first_order_lag_has_its_corner() {
        // T = a/(s + a): bandwidth a.
        let t = Lti::quadratic([0.0, 0.0, 7.0], [0.0, 1.0, 7.0], None).unwrap();
        let w = bandwidth_of(&t).unwrap().unwrap();
        assert!((w - 7.0).abs() < 1e-11, "{w}");
        // Loop with an integrator: L = a/s ⇒ T = a/(s + a).
        let l = Lti::quadratic([0.0, 0.0, 7.0], [0.0, 1.0, 0.0], None).unwrap();
        let w = bandwidth_of(&l.unity_feedback().unwrap()).unwrap().unwrap();
        assert!((w - 7.0).abs() < 1e-11, "{w}");
    }

    #[test]
    fn second_order_resonance_is_passed_over() {
        // ω_n² / (s² + 2ζω_n s + ω_n²), ζ = 0.2: the 3 dB point lies above
        // the resonant peak, at ω_n √(1 − 2ζ² + √((1 − 2ζ²)² + 1)).
        let (wn, z) = (10.0, 0.2);
        let t = Lti::quadratic([0.0, 0.0, wn * wn], [1.0, 2.0 * z * wn, wn * wn], None).unwrap();
        let a = 1.0 - 2.0 * z * z;
        let want = wn * (a + (a * a + 1.0).sqrt()).sqrt();
        let w = bandwidth_of(&t).unwrap().unwrap();
        assert!((w - want).abs() < 1e-10 * want);
    }
}
