//! What a controller reads each period ([`Measurement`]), the plausibility
//! check applied to it ([`Plausibility`]), the fault it latches when the check
//! fails ([`Fault`]) and the read-only internals it reports for logging
//! ([`Signals`]).
//!
//! ```
//! use sbw_core::control::{Fault, FaultReason, Limits, Measurement, Plausibility, Signal};
//!
//! let check = Plausibility::<f32>::new(&Limits::default());
//! assert_eq!(check.check(&Measurement::new(0.1, 2.0)), Ok(()));
//! assert_eq!(
//!     check.check(&Measurement::new(0.1, f32::NAN)),
//!     Err(Fault { signal: Signal::MTb, reason: FaultReason::NonFinite })
//! );
//! assert_eq!(
//!     check.check(&Measurement::new(100.0, 0.0)).unwrap_err().to_string(),
//!     "theta_mot out of range"
//! );
//! ```

use core::fmt;

use super::limits::Limits;
use crate::Real;

/// One sample of the sensors a haptic controller uses (SI units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement<T> {
    /// Feedback-motor angle θ_mot \[rad\] (≡ the EPAS pinion angle, §III.A).
    pub theta_mot: T,
    /// Torsion-bar (torque-sensor) torque M_tb \[Nm\], eq. (3): positive when
    /// the wheel leads the motor, `θ_s > θ_mot`.
    pub m_tb: T,
}

impl<T> Measurement<T> {
    /// A measurement from motor angle \[rad\] and torsion-bar torque \[Nm\].
    #[must_use]
    pub const fn new(theta_mot: T, m_tb: T) -> Self {
        Measurement { theta_mot, m_tb }
    }
}

/// The signal a [`Fault`] names.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Signal {
    /// The measured motor angle θ_mot.
    ThetaMot,
    /// The measured torsion-bar torque M_tb.
    MTb,
    /// The computed or handed-over motor torque command M_mot (only ever
    /// non-finite, and only if a caller hands a non-finite command to
    /// `prepare_switch` or the internal state was corrupted).
    Command,
    /// The motor rate ω_mot as a drive reports it (the controllers do not
    /// read it; the CAN side's supervisor checks it).
    OmegaMot,
}

impl Signal {
    /// The snake_case name used in logs.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Signal::ThetaMot => "theta_mot",
            Signal::MTb => "m_tb",
            Signal::Command => "m_mot",
            Signal::OmegaMot => "omega_mot",
        }
    }
}

/// Why a signal was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FaultReason {
    /// NaN or ±∞.
    NonFinite,
    /// Finite but beyond its plausibility range ([`Limits::theta_max`],
    /// [`Limits::m_tb_max`]).
    OutOfRange,
    /// A sustained high-frequency oscillation: the energy above the
    /// corner of [`LimitCycleMonitor`](super::LimitCycleMonitor) stayed
    /// above its threshold (the loop limit-cycles).
    LimitCycle,
}

/// A latched controller fault: which signal, and why.
///
/// Once latched, the controller ramps its command to zero at
/// [`Limits::fault_slope`] and then outputs 0 until `reset()`; see the
/// module docs of [`crate::control`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Fault {
    /// The offending signal.
    pub signal: Signal,
    /// What was wrong with it.
    pub reason: FaultReason,
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let why = match self.reason {
            FaultReason::NonFinite => "is not finite",
            FaultReason::OutOfRange => "out of range",
            FaultReason::LimitCycle => "limit cycle (sustained oscillation)",
        };
        write!(f, "{} {why}", self.signal.name())
    }
}

#[cfg(feature = "std")]
impl std::error::Error for Fault {}

/// The plausibility ranges of a [`Measurement`], rounded once to `T`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plausibility<T> {
    theta_max: T,
    m_tb_max: T,
}

impl<T: Real> Plausibility<T> {
    /// From [`Limits::theta_max`] and [`Limits::m_tb_max`] (not re-validated
    /// here: the controllers' `try_new` validates the limits once).
    #[must_use]
    pub fn new(l: &Limits) -> Self {
        Plausibility {
            theta_max: T::of(l.theta_max),
            m_tb_max: T::of(l.m_tb_max),
        }
    }

    /// `Ok` when both signals are finite and within range. The motor angle
    /// is checked first: when both are bad the fault names θ_mot.
    #[inline]
    pub fn check(&self, m: &Measurement<T>) -> Result<(), Fault> {
        check_one(m.theta_mot, self.theta_max, Signal::ThetaMot)?;
        check_one(m.m_tb, self.m_tb_max, Signal::MTb)
    }
}

#[inline(always)]
fn check_one<T: Real>(x: T, max: T, signal: Signal) -> Result<(), Fault> {
    if !x.finite() {
        Err(Fault {
            signal,
            reason: FaultReason::NonFinite,
        })
    } else if x.abs() > max {
        Err(Fault {
            signal,
            reason: FaultReason::OutOfRange,
        })
    } else {
        Ok(())
    }
}

/// Read-only internals of a controller after its last `step`, for logging.
/// Signals a controller does not have read 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Signals<T> {
    /// The higher-level reference: `M_tb,ref` \[Nm\] (open loop, torque
    /// control) or `θ_mot,ref` \[rad\] (position control).
    pub reference: T,
    /// The control error: `M_tb,ref − M_tb` \[Nm\] (torque control; also
    /// reported, unused, by the open loop) or `θ_mot − θ_mot,ref` \[rad\]
    /// (position control).
    pub error: T,
    /// The integral term \[Nm\] (the integrator state).
    pub integrator: T,
    /// The filtered-derivative term `F(s)(K_d s + K_d2 s²) e` \[Nm\]
    /// (position control).
    pub derivative: T,
    /// The bumpless-transfer offset still added to the command \[Nm\].
    pub offset: T,
    /// The command before saturation, rate limit and quantisation \[Nm\].
    pub unsaturated: T,
    /// The last command `M_mot` actually output \[Nm\].
    pub command: T,
    /// `true` when the last command was limited (saturation or rate limit).
    pub saturated: bool,
    /// The latched fault, if any.
    pub fault: Option<Fault>,
}
