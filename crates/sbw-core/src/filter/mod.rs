//! Biquad filters: design by the bilinear transform ([`design`]),
//! per-sample realisations ([`biquad`]) and cascades ([`sos`]).
//!
//! The *design* is a set of `f64` z-domain coefficients
//! [`BiquadCoeffs`] `(b0 + b1 z⁻¹ + b2 z⁻²) / (1 + a1 z⁻¹ + a2 z⁻²)`, the
//! layout of one row of scipy's `sos` array. A *realisation* turns a design
//! into a stepper in `f32` or `f64`:
//!
//! | realisation | use |
//! |---|---|
//! | [`Df2t`] transposed direct form II | the default for `f64`; two states, five multiplies |
//! | [`Df1`] direct form I | where coefficients are retuned live: its states are past inputs and outputs, so a coefficient swap never jolts the state |
//! | [`Svf`] trapezoidal state-variable filter | poles near `z = 1` in `f32` (the reference's 1–3 Hz modes at 1 kHz) |
//!
//! All three realise exactly the same transfer function; the tests check
//! that they agree with each other and with `scipy.signal.sosfilt`.

pub mod biquad;
pub mod design;
pub mod sos;

pub use biquad::{Df1, Df2t, Section, Svf};
pub use design::{BiquadCoeffs, FilterError};
pub use sos::Sos;
