//! The limits every controller obeys ([`Limits`]: torque saturation,
//! quantisation, rate limit, plausibility ranges, fault-ramp slope, transfer
//! time constant), the side on which a command was limited
//! ([`Saturation`]) and the clamp the output stage and the integrators use.
//!
//! ```
//! use sbw_core::control::Limits;
//!
//! let l = Limits { quantum: Some(Limits::SENSO_QUANTUM), ..Limits::default() };
//! assert_eq!(l.validate(), Ok(()));
//! assert!((l.level_max() - 7.5).abs() < 1e-12); // the largest 0.03 Nm level
//! assert_eq!(l.fault_ramp_slope(), 100.0);
//! ```

use super::error::ControlError;
use crate::Real;

/// Actuator and supervision settings shared by all controllers (f64 design
/// values, SI units). Checked once by [`Limits::validate`] in the
/// controllers' `try_new`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Torque saturation M_max \[Nm\], > 0: `|M_mot| ≤ m_max` always
    /// (default 7.5, the rig's rated torque).
    pub m_max: f64,
    /// Command quantisation step q \[Nm\], `0 < q ≤ m_max`, or `None` (the
    /// default: the drive quantises itself). [`Limits::SENSO_QUANTUM`] is the
    /// rig's 0.03 Nm.
    pub quantum: Option<f64>,
    /// Torque-rate limit r \[Nm/s\], > 0, or `None` (the default).
    pub rate_max: Option<f64>,
    /// Plausibility range of the motor angle, `|θ_mot| ≤ theta_max` \[rad\]
    /// (default 8π: four turns, beyond any steering end stop).
    pub theta_max: f64,
    /// Plausibility range of the torsion-bar torque, `|M_tb| ≤ m_tb_max`
    /// \[Nm\] (default 30, beyond what a driver applies).
    pub m_tb_max: f64,
    /// Slope of the ramp to zero after a fault \[Nm/s\] (default 100: 75 ms
    /// from full torque). The rate limit, when set and smaller, wins.
    pub fault_slope: f64,
    /// Time constant of the bumpless-transfer offset \[s\] (default 0.05):
    /// how fast a controller without integrator forgets the command it took
    /// over (see [`crate::control::TransferOffset`]).
    pub transfer_tau: f64,
}

impl Limits {
    /// The SENSO-Wheel's command resolution \[Nm\] (SPEC §2).
    pub const SENSO_QUANTUM: f64 = 0.03;

    /// Check every field: all finite and > 0, and `quantum ≤ m_max`.
    pub fn validate(&self) -> Result<(), ControlError> {
        fn pos(field: &'static str, v: f64) -> Result<(), ControlError> {
            // `!(v > 0)` also rejects NaN.
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ControlError::BadLimit { field })
            }
        }
        pos("m_max", self.m_max)?;
        if let Some(q) = self.quantum {
            pos("quantum", q)?;
            if q > self.m_max {
                return Err(ControlError::QuantumAboveLimit);
            }
        }
        if let Some(r) = self.rate_max {
            pos("rate_max", r)?;
        }
        pos("theta_max", self.theta_max)?;
        pos("m_tb_max", self.m_tb_max)?;
        pos("fault_slope", self.fault_slope)?;
        pos("transfer_tau", self.transfer_tau)
    }

    /// The slope the fault ramp actually uses \[Nm/s\]: `fault_slope`, or the
    /// rate limit when that is smaller (every output obeys the rate limit).
    #[must_use]
    pub fn fault_ramp_slope(&self) -> f64 {
        match self.rate_max {
            Some(r) if r < self.fault_slope => r,
            _ => self.fault_slope,
        }
    }

    /// The largest quantised level `q ⌊M_max/q⌋` (or `M_max` unquantised).
    #[must_use]
    pub fn level_max(&self) -> f64 {
        match self.quantum {
            None => self.m_max,
            Some(q) => {
                // 7.5 / 0.03 may evaluate to 249.99999999999997: tolerate the
                // rounding of the division, then never exceed m_max.
                let n = libm::floor(self.m_max / q * (1.0 + 1e-12));
                (n * q).min(self.m_max)
            }
        }
    }
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            m_max: 7.5,
            quantum: None,
            rate_max: None,
            theta_max: 8.0 * core::f64::consts::PI,
            m_tb_max: 30.0,
            fault_slope: 100.0,
            transfer_tau: 0.05,
        }
    }
}

/// On which side the last command was limited (by saturation or the rate
/// limit; quantisation does not count). The anti-windup of the integrators
/// reads it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Saturation {
    /// Not limited.
    #[default]
    None,
    /// The raw command was above what was output.
    High,
    /// The raw command was below what was output.
    Low,
}

/// `lo ≤ clamp(x) ≤ hi` for finite `x` (callers guarantee `lo ≤ hi`).
#[inline(always)]
pub(crate) fn clamp<T: Real>(x: T, lo: T, hi: T) -> T {
    if x > hi {
        hi
    } else if x < lo {
        lo
    } else {
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_are_validated() {
        let ok = Limits::default();
        assert_eq!(ok.validate(), Ok(()));
        let cases: [(Limits, ControlError); 6] = [
            (
                Limits { m_max: 0.0, ..ok },
                ControlError::BadLimit { field: "m_max" },
            ),
            (
                Limits {
                    quantum: Some(f64::NAN),
                    ..ok
                },
                ControlError::BadLimit { field: "quantum" },
            ),
            (
                Limits {
                    quantum: Some(8.0),
                    ..ok
                },
                ControlError::QuantumAboveLimit,
            ),
            (
                Limits {
                    rate_max: Some(-1.0),
                    ..ok
                },
                ControlError::BadLimit { field: "rate_max" },
            ),
            (
                Limits {
                    fault_slope: f64::INFINITY,
                    ..ok
                },
                ControlError::BadLimit {
                    field: "fault_slope",
                },
            ),
            (
                Limits {
                    transfer_tau: 0.0,
                    ..ok
                },
                ControlError::BadLimit {
                    field: "transfer_tau",
                },
            ),
        ];
        for (l, e) in cases {
            assert_eq!(l.validate(), Err(e));
        }
        assert_eq!(
            ControlError::BadLimit { field: "m_max" }.to_string(),
            "limit `m_max` must be finite and > 0"
        );
        let slow = Limits {
            rate_max: Some(20.0),
            ..ok
        };
        assert_eq!(slow.fault_ramp_slope(), 20.0);
        assert_eq!(ok.fault_ramp_slope(), 100.0);
    }
}
