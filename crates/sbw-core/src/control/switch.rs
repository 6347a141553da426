//! Bumpless switching among the three controllers at run time (hands-on /
//! hands-off transitions, the paper's motivation; SPEC §4).
//!
//! [`Haptic`] holds all three controllers, built once outside the loop. It
//! steps the active one and lets the two inactive ones **track**
//! ([`Controller::track`]): their reference filters (and the position
//! controller's derivative section) are fed the same measurements, so they
//! hold the dynamic state of the running signals. [`Haptic::switch_to`]
//! then hands the outgoing controller's last command `M_mot` and the current
//! measurement to the incoming controller's [`Controller::prepare_switch`],
//! which
//!
//! 1. keeps the tracked filter states (a controller that was not tracked
//!    settles its filters on the current sample instead);
//! 2. fades its present control error `e₀` in: the law acts on
//!    `e − e₀ λᵏ`, so its proportional and integral parts start from zero;
//! 3. loads its integrator with `M_mot` (minus the derivative term), and
//!    puts what the integrator cannot hold — everything when there is none
//!    (open loop; `K_i = 0`, the default position gains), or the part beyond
//!    `±M_max` — into a command offset `o₀ λᵏ`;
//! 4. continues the rate limiter and the fault ramp from `M_mot`.
//!
//! Both offsets decay with `λ = exp(−T_s/τ)`, `τ = Limits::transfer_tau`
//! ([`TransferOffset`](crate::control::TransferOffset)). The first command
//! after the switch, for the same measurement, is exactly the handed-over
//! one, and the incoming law moves to its own operating point within ~3τ
//! (with the default position gains `K_i,θ = 0` that point differs
//! statically from the other two: see [`crate::control::position`]).
//!
//! **Why tracking and not only `settle`.** Settling a filter puts it in the
//! steady state of a *constant* input. In steady steering the motor angle is
//! moving, and `G_ref⁻¹F` has a large high-frequency gain (its inertia term
//! `J_ref s²` filtered by F): restarted from the constant-input state it
//! answers the running ramp with an inertia kick, measured at 0.48 Nm per
//! period in the first 20 ms after an open-loop → torque switch (torque
//! control with K_p,M = 0.7, command quantised to 0.03 Nm, 0.3 rad /
//! 0.25 Hz steering; the test `bumpless_switch_in_steady_steering`).
//! Tracking removes it (0.03 Nm, one quantum); fading the error in removes
//! the jump of the incoming law's proportional and integral parts (e.g.
//! position → torque, unquantised: 0.040 → 0.009 Nm per period). The tracking
//! costs two more controllers' filters per period (still O(1), a few dozen
//! multiply-adds).
//!
//! **Tracking off.** A run that never switches gains nothing from it:
//! [`Haptic::set_tracking`]`(false)` steps the active controller alone.
//! The active controller's commands and signals are bit for bit the same —
//! the inactive controllers' filters feed nothing else (a test checks it) —
//! and a switch still works: the incoming controller, not tracked, settles
//! its filters on the switch's sample (with the inertia kick measured
//! above). Tracking is on by default; `sbw.simulate`, which has no way to
//! switch, turns it off.
//!
//! A switch while a fault is latched is refused — the fault ramp carries on
//! and only `reset()` clears it. Call [`Haptic::switch_to`] with the
//! measurement of the current period, then [`Controller::step`] with the
//! same one.
//!
//! ```
//! use sbw_core::control::{Controller, Haptic, Kind, Limits, Measurement};
//! use sbw_core::params::Params;
//!
//! let p = Params::start();
//! let mut h = Haptic::<f32>::try_new(&p, &Limits::default(), Kind::Torque).unwrap();
//! let m = Measurement::new(0.05, 0.6);
//! let mut u = 0.0;
//! for _ in 0..100 {
//!     u = h.step(&m);
//! }
//! h.switch_to(Kind::Position, &m).unwrap();
//! assert_eq!(h.active(), Kind::Position);
//! assert!((h.step(&m) - u).abs() < 1e-5); // continuous
//! ```

use core::fmt;
use core::str::FromStr;

use super::controller::Controller;
use super::error::ControlError;
use super::limits::Limits;
use super::measurement::{Fault, Measurement, Signals};
use super::open_loop::OpenLoop;
use super::position::PositionControl;
use super::torque::TorqueControl;
use crate::params::Params;
use crate::Real;

/// Which haptic controller (paper Fig. 3).
///
/// [`Kind::name`] (also its [`Display`](fmt::Display)) is the snake_case
/// name; [`FromStr`] accepts it and the names of the command line's
/// `--controller` ([`Kind::NAMES`]).
///
/// ```
/// use sbw_core::control::Kind;
///
/// for k in Kind::ALL {
///     assert_eq!(k.name().parse(), Ok(k));
///     assert_eq!(k.to_string(), k.name());
/// }
/// assert_eq!("open".parse(), Ok(Kind::OpenLoop));
/// assert_eq!(Kind::OpenLoop.name(), "open_loop");
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Kind {
    /// Open loop (9), Fig. 3(a).
    OpenLoop,
    /// Torque control (13), Fig. 3(b).
    Torque,
    /// Position control (25), (29), Fig. 3(c).
    Position,
}

impl Kind {
    /// All three.
    pub const ALL: [Kind; 3] = [Kind::OpenLoop, Kind::Torque, Kind::Position];

    /// The names [`FromStr`] accepts: `open`, `torque`, `position` (the
    /// command line's `--controller`) and `open_loop` ([`Kind::name`] of
    /// the open loop).
    pub const NAMES: [&'static str; 4] = ["open", "open_loop", "torque", "position"];

    /// The snake_case name used in files, logs and the Python API.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Kind::OpenLoop => "open_loop",
            Kind::Torque => "torque",
            Kind::Position => "position",
        }
    }
}

impl fmt::Display for Kind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A controller name that is none of [`Kind::NAMES`].
///
/// ```
/// use sbw_core::control::{Kind, UnknownKind};
///
/// assert_eq!("pid".parse::<Kind>(), Err(UnknownKind));
/// assert_eq!(
///     UnknownKind.to_string(),
///     "unknown controller (expected open, open_loop, torque or position)"
/// );
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UnknownKind;

impl fmt::Display for UnknownKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("unknown controller (expected ")?;
        let n = Kind::NAMES.len();
        for (i, name) in Kind::NAMES.iter().enumerate() {
            let sep = match i {
                0 => "",
                _ if i + 1 == n => " or ",
                _ => ", ",
            };
            write!(f, "{sep}{name}")?;
        }
        f.write_str(")")
    }
}

#[cfg(feature = "std")]
impl std::error::Error for UnknownKind {}

impl FromStr for Kind {
    type Err = UnknownKind;
    /// Accepts `open` / `open_loop`, `torque`, `position` (exact, lower
    /// case).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "open" | "open_loop" => Ok(Kind::OpenLoop),
            "torque" => Ok(Kind::Torque),
            "position" => Ok(Kind::Position),
            _ => Err(UnknownKind),
        }
    }
}

/// All three controllers with one active (module docs).
#[derive(Clone, Copy, Debug)]
pub struct Haptic<T: Real> {
    open_loop: OpenLoop<T>,
    torque: TorqueControl<T>,
    position: PositionControl<T>,
    active: Kind,
    /// The inactive controllers are tracked ([`Haptic::set_tracking`]).
    tracking: bool,
}

impl<T: Real> Haptic<T> {
    /// Build all three from the same parameters and limits, `initial`
    /// active.
    pub fn try_new(p: &Params, l: &Limits, initial: Kind) -> Result<Self, ControlError> {
        Ok(Haptic {
            open_loop: OpenLoop::try_new(p, l)?,
            torque: TorqueControl::try_new(p, l)?,
            position: PositionControl::try_new(p, l)?,
            active: initial,
            tracking: true,
        })
    }

    /// Track the inactive controllers in every [`Controller::step`] (`true`,
    /// the default) or not (module docs: for a run that never switches,
    /// the same commands for less work). With tracking off, a switch settles
    /// the incoming controller's filters on the switch's sample.
    pub fn set_tracking(&mut self, on: bool) {
        self.tracking = on;
    }

    /// Whether the inactive controllers are tracked.
    #[must_use]
    pub fn tracking(&self) -> bool {
        self.tracking
    }

    /// The active controller.
    #[must_use]
    pub fn active(&self) -> Kind {
        self.active
    }

    /// Make `kind` active, bumplessly (module docs). `m` is the measurement
    /// of the current period: call this, then [`Controller::step`] with the
    /// same `m`. Returns `Err(fault)` when a fault is latched — the switch is
    /// refused if it was latched before, and the incoming controller latches
    /// it itself if `m` fails the plausibility check; either way the command
    /// ramps to zero. Switching to the active kind does nothing.
    pub fn switch_to(&mut self, kind: Kind, m: &Measurement<T>) -> Result<(), Fault> {
        if let Some(f) = self.signals().fault {
            return Err(f);
        }
        if kind == self.active {
            return Ok(());
        }
        let m_mot = self.signals().command;
        self.active = kind;
        if !self.tracking {
            // Tracked before tracking was turned off, its states are stale.
            match kind {
                Kind::OpenLoop => self.open_loop.untrack(),
                Kind::Torque => self.torque.untrack(),
                Kind::Position => self.position.untrack(),
            }
        }
        let c = self.active_mut();
        c.prepare_switch(m, m_mot);
        match c.signals().fault {
            Some(f) => Err(f),
            None => Ok(()),
        }
    }

    /// The open-loop controller.
    #[must_use]
    pub fn open_loop(&self) -> &OpenLoop<T> {
        &self.open_loop
    }

    /// The torque controller.
    #[must_use]
    pub fn torque(&self) -> &TorqueControl<T> {
        &self.torque
    }

    /// The position controller.
    #[must_use]
    pub fn position(&self) -> &PositionControl<T> {
        &self.position
    }

    fn active_mut(&mut self) -> &mut dyn Controller<T> {
        match self.active {
            Kind::OpenLoop => &mut self.open_loop,
            Kind::Torque => &mut self.torque,
            Kind::Position => &mut self.position,
        }
    }
}

impl<T: Real> Controller<T> for Haptic<T> {
    /// Step the active controller and track the two inactive ones (unless
    /// tracking is off, [`Haptic::set_tracking`]).
    #[inline]
    fn step(&mut self, m: &Measurement<T>) -> T {
        // A `match` per call, so each arm is statically dispatched and inlined.
        let track = self.tracking;
        match self.active {
            Kind::OpenLoop => {
                let u = self.open_loop.step(m);
                if track {
                    self.torque.track(m);
                    self.position.track(m);
                }
                u
            }
            Kind::Torque => {
                let u = self.torque.step(m);
                if track {
                    self.open_loop.track(m);
                    self.position.track(m);
                }
                u
            }
            Kind::Position => {
                let u = self.position.step(m);
                if track {
                    self.open_loop.track(m);
                    self.torque.track(m);
                }
                u
            }
        }
    }

    /// Track all three.
    fn track(&mut self, m: &Measurement<T>) {
        self.open_loop.track(m);
        self.torque.track(m);
        self.position.track(m);
    }

    /// Reset all three (faults cleared); the active kind is kept.
    fn reset(&mut self) {
        self.open_loop.reset();
        self.torque.reset();
        self.position.reset();
    }

    fn signals(&self) -> Signals<T> {
        match self.active {
            Kind::OpenLoop => self.open_loop.signals(),
            Kind::Torque => self.torque.signals(),
            Kind::Position => self.position.signals(),
        }
    }

    fn prepare_switch(&mut self, m: &Measurement<T>, m_mot: T) {
        self.active_mut().prepare_switch(m, m_mot);
    }

    /// Prime all three: the inactive ones' filters start tracking from the
    /// steady state of `m` too, not from zero (a switch soon after the
    /// start would otherwise inherit their start-up transient).
    fn prime(&mut self, m: &Measurement<T>, m_mot: T) {
        self.open_loop.prime(m, m_mot);
        self.torque.prime(m, m_mot);
        self.position.prime(m, m_mot);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{FaultReason, Signal};

    #[test]
    fn switch_semantics() {
        let p = Params::start();
        let mut h = Haptic::<f64>::try_new(&p, &Limits::default(), Kind::OpenLoop).unwrap();
        let m = Measurement::new(0.1, 1.0);
        for _ in 0..20_000 {
            h.step(&m);
        }
        let u = h.signals().command;
        assert!((u - 1.2).abs() < 1e-9); // settled: c_ref θ_mot
                                         // To the active kind: nothing happens.
        assert_eq!(h.switch_to(Kind::OpenLoop, &m), Ok(()));
        assert!((h.step(&m) - u).abs() < 1e-12);
        // A bad sample at the switch: switched, the incoming controller
        // latched the fault and ramps from the handed-over command.
        let bad = Measurement::new(0.1, f64::INFINITY);
        let f = h.switch_to(Kind::Position, &bad).unwrap_err();
        assert_eq!((f.signal, f.reason), (Signal::MTb, FaultReason::NonFinite));
        assert_eq!(h.active(), Kind::Position);
        let v = h.step(&m);
        assert!((v - (u - 0.1)).abs() < 1e-12, "{v} vs {u}");
        // Refused while faulted; reset clears and keeps the active kind.
        assert_eq!(h.switch_to(Kind::Torque, &m), Err(f));
        h.reset();
        assert_eq!(h.active(), Kind::Position);
        assert_eq!(h.signals().fault, None);
        assert_eq!(h.switch_to(Kind::Torque, &m), Ok(()));
        assert_eq!(Kind::Torque.to_string(), "torque");
    }

    #[test]
    fn every_accepted_name_parses_and_nothing_else() {
        for name in Kind::NAMES {
            let k: Kind = name.parse().unwrap();
            assert!(k.name() == name || (name == "open" && k == Kind::OpenLoop));
        }
        for bad in [
            "",
            "Open",
            "torque ",
            "open-loop",
            "none",
            "reference",
            "motor",
        ] {
            assert_eq!(bad.parse::<Kind>(), Err(UnknownKind), "{bad:?}");
        }
    }
}
