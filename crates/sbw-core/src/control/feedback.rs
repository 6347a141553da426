//! The optional filter `H` on the measured torsion-bar torque of torque
//! control, [`FeedbackFilter`] (**beyond the paper**: its law (13) is the
//! plain PI on `M_tb,ref − M_tb`).
//!
//! The design is the bilinear transform of `H(s)` with both numerator and
//! denominator pre-warped at the filter's `ω` ([`design`]), so a notch or
//! corner placed at the torsion-bar mode lands exactly there in the 1 kHz
//! implementation. It is stepped as a trapezoidal state-variable filter
//! ([`Svf`]), which keeps its `f32` round-off small, and the analysis
//! (`sbw_analysis::blocks::torque_feedback`) uses the same coefficients.
//!
//! ```
//! use sbw_core::control::feedback::design;
//! use sbw_core::params::FeedbackFilter;
//!
//! let h = FeedbackFilter::Notch { omega: 430.0, zeta_z: 0.05, zeta_p: 0.5 };
//! let c = design(&h, 1e-3).unwrap();
//! assert!((c.dc_gain() - 1.0).abs() < 1e-12); // H(0) = 1: the paper's statics
//! // Depth ζ_z/ζ_p = 0.1 exactly at ω (pre-warped).
//! assert!((c.response(430.0 * 1e-3).norm() - 0.1).abs() < 1e-9);
//! ```

use crate::filter::{BiquadCoeffs, FilterError, Section, Svf};
use crate::params::FeedbackFilter;
use crate::Real;

/// The z-domain coefficients of `h` at the period `ts` (module docs).
pub fn design(h: &FeedbackFilter, ts: f64) -> Result<BiquadCoeffs, FilterError> {
    let (num, den) = h.polynomials();
    BiquadCoeffs::bilinear(num, den, ts, Some(h.omega()))
}

/// `H` realised for stepping, or nothing (the paper's `H = 1`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct MtbFilter<T: Real> {
    section: Option<Svf<T>>,
}

impl<T: Real> MtbFilter<T> {
    /// Realise `h` at `ts` (`None`: pass `M_tb` through untouched).
    pub(crate) fn new(h: Option<&FeedbackFilter>, ts: f64) -> Result<Self, FilterError> {
        let section = match h {
            Some(h) => Some(Svf::new(&design(h, ts)?)?),
            None => None,
        };
        Ok(MtbFilter { section })
    }

    /// Filter one sample of `M_tb` \[Nm\] (the identity without a filter,
    /// bit for bit).
    #[inline(always)]
    pub(crate) fn process(&mut self, m_tb: T) -> T {
        match &mut self.section {
            Some(s) => s.process(m_tb),
            None => m_tb,
        }
    }

    /// The steady state of a constant `m_tb`.
    pub(crate) fn settle(&mut self, m_tb: T) {
        if let Some(s) = &mut self.section {
            s.settle(m_tb);
        }
    }

    /// Zero the state.
    pub(crate) fn reset(&mut self) {
        if let Some(s) = &mut self.section {
            s.reset();
        }
    }
}
