//! The interface of a haptic controller ([`Controller`]): one period's
//! measurement in, the saturated motor torque command out, plus the hooks
//! for logging and bumpless switching.

use super::measurement::{Measurement, Signals};
use crate::Real;

/// A haptic controller: measurement in, saturated motor torque out.
pub trait Controller<T: Real> {
    /// One period: the final, saturated (and, if configured, rate-limited
    /// and quantised) motor torque command `M_mot` \[Nm\]. Infallible,
    /// allocation-free, O(1); a bad measurement latches a fault (see
    /// [`control`](super)).
    fn step(&mut self, m: &Measurement<T>) -> T;

    /// Back to rest: zero states, zero command, fault cleared.
    fn reset(&mut self);

    /// Read-only internals after the last step, for logging.
    fn signals(&self) -> Signals<T>;

    /// While inactive: feed the measurement of this period to the reference
    /// and derivative filters only (no command, integrator untouched), so
    /// they hold the dynamic state of the running signals when the
    /// controller takes over. Call it every period while inactive, or not at
    /// all ([`Haptic`](super::Haptic) does this for its inactive controllers).
    fn track(&mut self, m: &Measurement<T>);

    /// Initialise the internal states from the current measurement `m` and
    /// the command `m_mot` currently applied, so the next `step(m)` returns
    /// `m_mot` (bumpless switch; see [`control`](super)). Filters tracked up to the
    /// previous period ([`Controller::track`]) are kept, otherwise they are
    /// settled on `m`. A latched fault is kept.
    fn prepare_switch(&mut self, m: &Measurement<T>, m_mot: T);

    /// Soft start: initialise every state from the first measurement `m`
    /// after a start or reset, as a bumpless switch from a drive applying
    /// `m_mot` (the guard hands over `M_tb`, the holding torque of (2) at
    /// rest), so the next `step(m)` returns `m_mot` and no filter starts
    /// from a zero state ([`Guarded`](super::Guarded)). The default is
    /// [`Controller::prepare_switch`]; [`Haptic`](super::Haptic) primes
    /// its inactive controllers too.
    fn prime(&mut self, m: &Measurement<T>, m_mot: T) {
        self.prepare_switch(m, m_mot);
    }
}
