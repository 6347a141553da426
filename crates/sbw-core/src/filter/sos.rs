//! Cascades of second-order sections.

use nalgebra::Complex;

use super::biquad::{Df1, Df2t, Section, Svf};
use super::design::{BiquadCoeffs, FilterError};
use crate::Real;

/// An `f64` cascade design: `gain · Π sections[i]`.
///
/// Sections are kept at unit DC gain where they have one and the scalar
/// `gain` is applied at the output, so every internal signal of a
/// realisation stays of the size of the input (good for `f32`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SosDesign<const K: usize> {
    /// The sections, applied first to last.
    pub sections: [BiquadCoeffs; K],
    /// Output gain.
    pub gain: f64,
}

impl<const K: usize> SosDesign<K> {
    /// Frequency response at `θ = ω T` \[rad/sample\].
    #[must_use]
    pub fn response(&self, theta: f64) -> Complex<f64> {
        self.sections
            .iter()
            .fold(Complex::new(self.gain, 0.0), |acc, s| {
                acc * s.response(theta)
            })
    }

    /// DC gain.
    #[must_use]
    pub fn dc_gain(&self) -> f64 {
        self.sections
            .iter()
            .fold(self.gain, |acc, s| acc * s.dc_gain())
    }

    /// scipy's `sos` layout (`K × 6`), with the gain folded into the first
    /// section's numerator as `scipy.signal.zpk2sos` does.
    #[must_use]
    pub fn sos_array(&self) -> [[f64; 6]; K] {
        let mut out = [[0.0; 6]; K];
        for (i, (o, s)) in out.iter_mut().zip(&self.sections).enumerate() {
            let s = if i == 0 { s.scaled(self.gain) } else { *s };
            *o = s.sos_row();
        }
        out
    }

    /// Realise every section in transposed direct form II.
    #[must_use]
    pub fn df2t<T: Real>(&self) -> Sos<T, Df2t<T>, K> {
        Sos {
            sections: self.sections.map(|c| Df2t::new(&c)),
            gain: T::of(self.gain),
        }
    }

    /// Realise every section in direct form I.
    #[must_use]
    pub fn df1<T: Real>(&self) -> Sos<T, Df1<T>, K> {
        Sos {
            sections: self.sections.map(|c| Df1::new(&c)),
            gain: T::of(self.gain),
        }
    }

    /// Realise every section as a trapezoidal state-variable filter (the
    /// robust choice for poles near `z = 1` in `f32`).
    pub fn svf<T: Real>(&self) -> Result<Sos<T, Svf<T>, K>, FilterError> {
        let mut sections = [Svf::passthrough(); K];
        for (s, c) in sections.iter_mut().zip(&self.sections) {
            *s = Svf::new(c)?;
        }
        Ok(Sos {
            sections,
            gain: T::of(self.gain),
        })
    }
}

/// A realised cascade `gain · Π sections`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sos<T: Real, S: Section<T>, const K: usize> {
    /// The realised sections.
    pub sections: [S; K],
    /// Output gain.
    pub gain: T,
}

impl<T: Real, S: Section<T>, const K: usize> Sos<T, S, K> {
    /// Filter one sample. Allocation-free, O(K).
    #[inline]
    pub fn process(&mut self, x: T) -> T {
        let mut y = x;
        for s in &mut self.sections {
            y = s.process(y);
        }
        y * self.gain
    }

    /// Zero every state.
    pub fn reset(&mut self) {
        for s in &mut self.sections {
            s.reset();
        }
    }

    /// Steady state for a constant input `x` (bumpless start).
    pub fn settle(&mut self, x: T) {
        let mut u = x;
        for s in &mut self.sections {
            s.settle(u);
            u = s.dc_gain() * u;
        }
    }

    /// DC gain of the realisation.
    pub fn dc_gain(&self) -> T {
        self.sections
            .iter()
            .fold(self.gain, |acc, s| acc * s.dc_gain())
    }
}
