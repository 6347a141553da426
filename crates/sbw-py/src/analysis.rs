//! Linear analysis (SPEC §5) from Python: the loop transfer functions of
//! [`sbw_analysis::loops`] and the contact loop `L_d` (24) of
//! [`sbw_analysis::closedloop`], their frequency responses, state
//! spaces, margins and closed-loop bandwidths, and the tracking functions.
//!
//! Names are parsed here into plain Rust values ([`LoopName`], [`Arm`],
//! [`Domain`], [`Kind`]), each failure an [`ArgError`] naming the argument;
//! the analysis itself is `sbw_core`'s, run with the GIL released.

use nalgebra::Complex;
use pyo3::exceptions::PyValueError;
use pyo3::PyErr;

use sbw_analysis::bandwidth::{bandwidth_of, Controller};
use sbw_analysis::closedloop::{self, HapticLoop, Tracking};
use sbw_analysis::loops::{self, Loop, LoopSpec, MAX_DELAY_SAMPLES};
use sbw_analysis::margins::{self, Margins};
use sbw_analysis::{AnalysisError, Arm, Domain, Lti};
use sbw_core::control::Kind;
use sbw_core::params::Params;

use crate::error::{one_of, ArgError};

/// An analysis failure as a `ValueError` (the message of
/// [`AnalysisError`], which names the parameter for invalid parameters).
pub fn analysis_error(e: AnalysisError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A loop of SPEC §5 by its JSON name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LoopName {
    /// One of the five loops broken at the motor-torque command.
    Main(Loop),
    /// `L_d` (24) of one controller (continuous only).
    Contact(Kind),
}

/// Names accepted for `loop`: the names of the five main loops
/// ([`Loop::name`]), then of `L_d` (24) of each controller
/// ([`closedloop::contact_loop_name`]).
pub const LOOP_NAMES: &[&str] = &{
    let mut names = [""; Loop::ALL.len() + Kind::ALL.len()];
    let mut i = 0;
    while i < Loop::ALL.len() {
        names[i] = Loop::ALL[i].name();
        i += 1;
    }
    let mut k = 0;
    while k < Kind::ALL.len() {
        names[i + k] = closedloop::contact_loop_name(Kind::ALL[k]);
        k += 1;
    }
    names
};

impl LoopName {
    /// Parse a `loop` argument.
    pub fn parse(name: &str) -> Result<Self, ArgError> {
        if let Ok(l) = name.parse::<Loop>() {
            return Ok(LoopName::Main(l));
        }
        match name {
            "L_d_open_loop" | "L_d_open" => Ok(LoopName::Contact(Kind::OpenLoop)),
            "L_d_torque" => Ok(LoopName::Contact(Kind::Torque)),
            "L_d_position" => Ok(LoopName::Contact(Kind::Position)),
            "L_d" => Err(ArgError::new(
                "loop",
                "'L_d' (24) closes a controller first: name it, 'L_d_open_loop', \
                 'L_d_torque' or 'L_d_position'",
            )),
            _ => Err(ArgError::new(
                "loop",
                format!("unknown loop '{name}' (expected {})", one_of(LOOP_NAMES)),
            )),
        }
    }

    /// The JSON name.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            LoopName::Main(l) => l.name(),
            LoopName::Contact(k) => closedloop::contact_loop_name(k),
        }
    }
}

/// Parse an `arm` argument.
pub fn parse_arm(name: &str) -> Result<Arm, ArgError> {
    Arm::ALL
        .into_iter()
        .find(|a| a.name() == name)
        .ok_or_else(|| {
            ArgError::new(
                "arm",
                format!("unknown arm setting '{name}' (expected 'none', 'rigid')"),
            )
        })
}

/// Parse a `domain` argument.
pub fn parse_domain(name: &str) -> Result<Domain, ArgError> {
    match name {
        "continuous" => Ok(Domain::Continuous),
        "discrete" => Ok(Domain::Discrete),
        _ => Err(ArgError::new(
            "domain",
            format!("unknown domain '{name}' (expected 'continuous', 'discrete')"),
        )),
    }
}

/// Parse a haptic `controller` argument (`"open"` is an alias of
/// `"open_loop"`, as in `simulate`).
pub fn parse_kind(name: &str) -> Result<Kind, ArgError> {
    match name {
        "open" | "open_loop" => Ok(Kind::OpenLoop),
        "torque" => Ok(Kind::Torque),
        "position" => Ok(Kind::Position),
        _ => Err(ArgError::new(
            "controller",
            format!("unknown controller '{name}' (expected 'open_loop', 'torque', 'position')"),
        )),
    }
}

/// Parse the `controller` of a bandwidth (the inner loop that defines it).
pub fn parse_bandwidth_controller(name: &str) -> Result<Controller, ArgError> {
    match name {
        "torque" => Ok(Controller::Torque),
        "position" => Ok(Controller::Position),
        _ => Err(ArgError::new(
            "controller",
            format!("unknown controller '{name}' (expected 'torque', 'position')"),
        )),
    }
}

/// Check `delay_samples` against the domain.
pub fn check_delay(domain: Domain, delay_samples: u32) -> Result<(), ArgError> {
    if domain == Domain::Continuous && delay_samples != 0 {
        return Err(ArgError::new(
            "delay_samples",
            "must be 0 in the continuous domain (the delay is z^-n, discrete only)",
        ));
    }
    if delay_samples > MAX_DELAY_SAMPLES {
        return Err(ArgError::new(
            "delay_samples",
            format!("must be <= {MAX_DELAY_SAMPLES}"),
        ));
    }
    Ok(())
}

/// One loop in one setting.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Setting {
    /// The loop.
    pub name: LoopName,
    /// Arm setting.
    pub arm: Arm,
    /// Domain.
    pub domain: Domain,
    /// Samples of command delay.
    pub delay_samples: u32,
}

impl Setting {
    /// Parse and cross-check the four arguments.
    pub fn parse(
        loop_: &str,
        arm: &str,
        domain: &str,
        delay_samples: u32,
    ) -> Result<Self, ArgError> {
        let name = LoopName::parse(loop_)?;
        let arm = parse_arm(arm)?;
        let domain = parse_domain(domain)?;
        check_delay(domain, delay_samples)?;
        if matches!(name, LoopName::Contact(_)) && domain != Domain::Continuous {
            return Err(ArgError::new(
                "domain",
                "L_d (24) is continuous only (the arm is a continuous system: a loop \
                 broken at M_arm has no z-domain transfer function)",
            ));
        }
        Ok(Setting {
            name,
            arm,
            domain,
            delay_samples,
        })
    }

    /// The SISO return ratio `L` (validates `p`).
    pub fn system(&self, p: &Params) -> Result<Lti, AnalysisError> {
        match self.name {
            LoopName::Main(l) => loops::loop_system(
                p,
                &LoopSpec::new(l, self.arm, self.domain, self.delay_samples),
            ),
            LoopName::Contact(k) => closedloop::contact_loop(p, k, self.arm),
        }
    }

    /// Margins of `L` (SPEC §5 definitions, [`margins::margins`]).
    pub fn margins(&self, p: &Params) -> Result<Margins, AnalysisError> {
        margins::margins(&self.system(p)?)
    }

    /// Bandwidth of `T = L/(1 + L)` \[Hz\].
    pub fn bandwidth_hz(&self, p: &Params) -> Result<Option<f64>, AnalysisError> {
        let t = self.system(p)?.unity_feedback()?;
        Ok(bandwidth_of(&t)?.map(|w| w / (2.0 * core::f64::consts::PI)))
    }
}

/// `L(jω)` (or `L(e^{jωT})`) at every `omega` \[rad/s\]; a frequency at a
/// pole is an error naming `omega`.
pub fn freqresp(l: &Lti, omega: &[f64]) -> Result<Vec<Complex<f64>>, ArgError> {
    omega
        .iter()
        .map(|&w| {
            if !w.is_finite() {
                return Err(ArgError::new(
                    "omega",
                    "contains non-finite values (NaN or inf)",
                ));
            }
            l.freqresp_siso(w).map_err(|e| match e {
                AnalysisError::AtPole => {
                    ArgError::new("omega", format!("{w} rad/s is a pole of the loop"))
                }
                other => ArgError::new("omega", other.to_string()),
            })
        })
        .collect()
}

/// The three tracking functions at every `omega`, one vector each:
/// `(haptic, θ_mot/M_tb, ω_mot/M_tb)`.
pub fn tracking(hl: &HapticLoop, omega: &[f64]) -> Result<[Vec<Complex<f64>>; 3], ArgError> {
    let mut out: [Vec<Complex<f64>>; 3] = Default::default();
    for &w in omega {
        if !w.is_finite() {
            return Err(ArgError::new(
                "omega",
                "contains non-finite values (NaN or inf)",
            ));
        }
        let t: Tracking = hl
            .tracking(w)
            .map_err(|e| ArgError::new("omega", format!("at {w} rad/s: {e}")))?;
        out[0].push(t.haptic);
        out[1].push(t.theta_per_m_tb);
        out[2].push(t.omega_per_m_tb);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_and_errors_name_the_argument() {
        for n in LOOP_NAMES {
            assert_eq!(LoopName::parse(n).unwrap().name(), *n);
        }
        assert_eq!(LoopName::parse("L_x").unwrap_err().arg, "loop");
        assert!(LoopName::parse("L_d")
            .unwrap_err()
            .reason
            .contains("L_d_torque"));
        assert_eq!(parse_arm("loose").unwrap_err().arg, "arm");
        assert_eq!(parse_domain("z").unwrap_err().arg, "domain");
        assert_eq!(parse_kind("pid").unwrap_err().arg, "controller");
        assert_eq!(
            Setting::parse("L_O", "none", "continuous", 1)
                .unwrap_err()
                .arg,
            "delay_samples"
        );
        assert_eq!(
            Setting::parse("L_d_torque", "rigid", "discrete", 0)
                .unwrap_err()
                .arg,
            "domain"
        );
    }

    #[test]
    fn a_pole_on_the_axis_is_an_argument_error() {
        // L_in_M has the integrator's pole at s = 0.
        let p = Params::start();
        let s = Setting::parse("L_in_M", "none", "continuous", 0).unwrap();
        let l = s.system(&p).unwrap();
        let e = freqresp(&l, &[1.0, 0.0]).unwrap_err();
        assert_eq!(e.arg, "omega");
    }
}
