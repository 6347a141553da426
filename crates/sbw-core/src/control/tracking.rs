//! The filters in front of a feedback law, and their tracking while the
//! controller is inactive — what makes a switch into it bumpless (see
//! [`switch`](super::switch)).
//!
//! - [`Filters`]: the reference filter (and, for position control, the
//!   derivative section) that turn a [`Measurement`] into the law's
//!   [`Inputs`]: the higher-level reference, the control error and the
//!   filtered-derivative term. [`TorqueReference`] is the higher level (9)
//!   of the open loop and torque control; position control has its own.
//! - [`Tracking`]: the filters plus whether they have seen every sample
//!   through the previous period, and the last inputs (the logged
//!   signals). It feeds the filters in the active controller's step, while
//!   the controller is inactive ([`Controller::track`]), and at a switch
//!   ([`Controller::prepare_switch`]) computes what the next step will
//!   compute, on a copy of the filters: the real filters take that sample in
//!   that step.
//!
//! All of it is `Copy` state with `#[inline]` steps: no heap, no panics, a
//! fixed number of operations per call.
//!
//! [`Controller::track`]: super::Controller::track
//! [`Controller::prepare_switch`]: super::Controller::prepare_switch

use super::measurement::{Measurement, Signals};
use super::stage::Stage;
use crate::reference::ReferenceFilter;
use crate::Real;

/// What a law's filters give it for one measurement; a controller's
/// [`Signals`] report these.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Inputs<T> {
    /// `M_tb,ref` \[Nm\] (open loop, torque control) or `θ_mot,ref` \[rad\]
    /// (position control).
    pub(crate) reference: T,
    /// `M_tb,ref − M_tb` \[Nm\] or `θ_mot − θ_mot,ref` \[rad\].
    pub(crate) error: T,
    /// The filtered-derivative term \[Nm\] (position control; 0 otherwise).
    pub(crate) derivative: T,
}

impl<T: Real> Inputs<T> {
    fn zero() -> Self {
        Inputs {
            reference: T::zero(),
            error: T::zero(),
            derivative: T::zero(),
        }
    }
}

/// The filters in front of a feedback law (module docs).
pub(crate) trait Filters<T: Real>: Copy {
    /// Feed one measurement and return the law's inputs.
    fn process(&mut self, m: &Measurement<T>) -> Inputs<T>;
    /// Put the filters in the steady state of the constant measurement `m`
    /// ([`crate::filter::Section::settle`]).
    fn settle(&mut self, m: &Measurement<T>);
    /// Zero the states.
    fn reset(&mut self);
}

/// [`Filters`] with the tracking for bumpless switching (module docs).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Tracking<T: Real, F: Filters<T>> {
    filters: F,
    /// The inputs of the last step, track or switch.
    last: Inputs<T>,
    /// The filters have seen every sample through the previous period while
    /// inactive ([`Controller::track`](super::Controller::track)).
    tracked: bool,
}

impl<T: Real, F: Filters<T>> Tracking<T, F> {
    /// The filters `filters`, at rest and not tracked.
    pub(crate) fn new(filters: F) -> Self {
        Tracking {
            filters,
            last: Inputs::zero(),
            tracked: false,
        }
    }

    /// The active controller's period (after its fault guard): feed `m`.
    #[inline]
    pub(crate) fn step(&mut self, m: &Measurement<T>) -> Inputs<T> {
        self.tracked = false;
        self.last = self.filters.process(m);
        self.last
    }

    /// An inactive controller's period: feed `m` unless `stage` has a fault
    /// latched or `m` is implausible (then the filters are no longer
    /// tracked).
    #[inline]
    pub(crate) fn track(&mut self, stage: &Stage<T>, m: &Measurement<T>) {
        if !stage.may_track(m) {
            self.tracked = false;
            return;
        }
        self.last = self.filters.process(m);
        self.tracked = true;
    }

    /// Mark the filters as not tracked: a controller that stops being
    /// tracked while inactive ([`Haptic::set_tracking`]) settles on the
    /// sample of its next switch instead of keeping stale states.
    ///
    /// [`Haptic::set_tracking`]: super::Haptic::set_tracking
    #[inline]
    pub(crate) fn untrack(&mut self) {
        self.tracked = false;
    }

    /// A switch into this controller with the handed-over command `m_mot`:
    /// `None` when the fault ramp takes over ([`Stage::hand_over`]; the
    /// filters are left alone). Otherwise untracked filters are settled on
    /// `m`, and the result is what the next `step(m)` will compute,
    /// computed on a copy.
    pub(crate) fn prepare(
        &mut self,
        stage: &mut Stage<T>,
        m: &Measurement<T>,
        m_mot: T,
    ) -> Option<Inputs<T>> {
        // A fault ramp, if any, continues from the handed-over command.
        if !stage.hand_over(m, m_mot) {
            return None;
        }
        if !self.tracked {
            // Not tracked: start from the steady state of the current sample.
            self.filters.settle(m);
        }
        self.last = {
            let mut f = self.filters;
            f.process(m)
        };
        Some(self.last)
    }

    /// The logged signals: the last inputs with `stage`'s offset, saturation
    /// and fault, and the integral term `integrator` \[Nm\].
    #[inline]
    pub(crate) fn signals(&self, stage: &Stage<T>, integrator: T) -> Signals<T> {
        let x = self.last;
        stage.signals(x.reference, x.error, integrator, x.derivative)
    }

    /// Zero the filters and the inputs; not tracked.
    pub(crate) fn reset(&mut self) {
        self.filters.reset();
        self.last = Inputs::zero();
        self.tracked = false;
    }
}

/// The higher level (9) of the open loop and torque control,
/// `M_tb,ref = G_ref⁻¹F θ_mot`, and the torque error `M_tb,ref − M_tb`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct TorqueReference<T: Real> {
    /// `G_ref⁻¹F` (the reference module's state-variable cascade).
    g_inv_f: ReferenceFilter<T>,
}

impl<T: Real> TorqueReference<T> {
    /// From the realised `G_ref⁻¹F`.
    pub(crate) fn new(g_inv_f: ReferenceFilter<T>) -> Self {
        TorqueReference { g_inv_f }
    }
}

impl<T: Real> Filters<T> for TorqueReference<T> {
    #[inline]
    fn process(&mut self, m: &Measurement<T>) -> Inputs<T> {
        let m_ref = self.g_inv_f.process(m.theta_mot);
        Inputs {
            reference: m_ref,
            error: m_ref - m.m_tb,
            derivative: T::zero(),
        }
    }

    fn settle(&mut self, m: &Measurement<T>) {
        self.g_inv_f.settle(m.theta_mot);
    }

    fn reset(&mut self) {
        self.g_inv_f.reset();
    }
}
