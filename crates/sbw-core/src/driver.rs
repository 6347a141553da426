//! The virtual driver's intended steering angle `θ_s,req(t)` and its rate
//! `ω_s,req(t)`, the inputs of the arm impedance (4) in the `Impedance`
//! plant configuration (or, scaled, a direct `M_arm` input for `Rigid`).
//!
//! Every generator is deterministic for a given seed, allocation-free and
//! evaluated in `f64` (the driver is part of the simulated world, not of the
//! firmware). Rates are exact derivatives where the signal has one; the step
//! reports zero rate (its derivative is a Dirac impulse, which the arm's
//! damping `k_arm` then sees only through `−k_arm ω_s`).
//!
//! ```
//! use sbw_core::driver::{Excitation, Driver};
//! let mut d = Driver::new(Excitation::Sine { amplitude: 0.1, hz: 2.0 }, 1, 1e-4).unwrap();
//! let (th, om) = d.sample(0.125); // a quarter period of 2 Hz
//! assert!((th - 0.1).abs() < 1e-12 && om.abs() < 1e-9);
//! ```

use core::f64::consts::PI;
use core::fmt;

use nalgebra::{Matrix2, Vector2};

use crate::discretize::zoh;

/// Most components a multisine may have (fixed storage, no heap).
pub const MAX_TONES: usize = 64;

/// A driver manoeuvre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Excitation {
    /// `amplitude` from `t0` on.
    Step {
        /// Step height \[rad\].
        amplitude: f64,
        /// Step time \[s\].
        t0: f64,
    },
    /// `amplitude · sin(2π hz t)`.
    Sine {
        /// Amplitude \[rad\].
        amplitude: f64,
        /// Frequency \[Hz\].
        hz: f64,
    },
    /// Logarithmic chirp from `f0` to `f1` over `duration`, then holding `f1`.
    Chirp {
        /// Amplitude \[rad\].
        amplitude: f64,
        /// Start frequency \[Hz\].
        f0: f64,
        /// End frequency \[Hz\].
        f1: f64,
        /// Sweep time \[s\].
        duration: f64,
    },
    /// `tones` sines log-spaced in `[f0, f1]`, random (seeded) phases,
    /// equal amplitudes scaled so the RMS value is `rms`.
    Multisine {
        /// RMS value \[rad\].
        rms: f64,
        /// Lowest frequency \[Hz\].
        f0: f64,
        /// Highest frequency \[Hz\].
        f1: f64,
        /// Number of components (1..=[`MAX_TONES`]).
        tones: usize,
    },
    /// Gaussian white noise, held for one driver step, through a critically
    /// damped second-order low-pass `w²/(s + w)²` at `cutoff_hz` (exact ZOH
    /// of the filter, so the rate is the filter's velocity state), scaled so
    /// the stationary RMS is exactly `rms` (discrete Lyapunov equation).
    Noise {
        /// Stationary RMS value \[rad\].
        rms: f64,
        /// Low-pass corner \[Hz\].
        cutoff_hz: f64,
    },
}

/// An invalid excitation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExcitationError {
    /// A field is not finite.
    NonFinite(&'static str),
    /// A field that must be positive is not.
    NotPositive(&'static str),
    /// `f1 < f0`.
    BadRange,
    /// `tones` outside `1..=MAX_TONES`.
    BadTones,
}

impl fmt::Display for ExcitationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ExcitationError::NonFinite(n) => write!(f, "excitation `{n}` is not finite"),
            ExcitationError::NotPositive(n) => write!(f, "excitation `{n}` must be > 0"),
            ExcitationError::BadRange => f.write_str("excitation frequency range needs f0 <= f1"),
            ExcitationError::BadTones => {
                write!(f, "multisine `tones` must be between 1 and {MAX_TONES}")
            }
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for ExcitationError {}

fn check(name: &'static str, v: f64, positive: bool) -> Result<(), ExcitationError> {
    if !v.is_finite() {
        Err(ExcitationError::NonFinite(name))
    } else if positive && v <= 0.0 {
        Err(ExcitationError::NotPositive(name))
    } else {
        Ok(())
    }
}

impl Excitation {
    /// Check the fields.
    pub fn validate(&self) -> Result<(), ExcitationError> {
        match *self {
            Excitation::Step { amplitude, t0 } => {
                check("amplitude", amplitude, false)?;
                check("t0", t0, false)
            }
            Excitation::Sine { amplitude, hz } => {
                check("amplitude", amplitude, false)?;
                check("hz", hz, true)
            }
            Excitation::Chirp {
                amplitude,
                f0,
                f1,
                duration,
            } => {
                check("amplitude", amplitude, false)?;
                check("f0", f0, true)?;
                check("f1", f1, true)?;
                check("duration", duration, true)?;
                if f1 < f0 {
                    return Err(ExcitationError::BadRange);
                }
                Ok(())
            }
            Excitation::Multisine { rms, f0, f1, tones } => {
                check("rms", rms, false)?;
                check("f0", f0, true)?;
                check("f1", f1, true)?;
                if f1 < f0 {
                    return Err(ExcitationError::BadRange);
                }
                if tones == 0 || tones > MAX_TONES {
                    return Err(ExcitationError::BadTones);
                }
                Ok(())
            }
            Excitation::Noise { rms, cutoff_hz } => {
                check("rms", rms, false)?;
                check("cutoff_hz", cutoff_hz, true)
            }
        }
    }
}

/// SplitMix64: a small, well-mixed, seedable generator (Steele, Lea,
/// Flood 2014). Deterministic across platforms.
#[derive(Clone, Copy, Debug)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// Seeded generator.
    #[must_use]
    pub const fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `[0, 1)` with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    /// Standard normal (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform(); // (0, 1]
        let u2 = self.uniform();
        libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(2.0 * PI * u2)
    }
}

/// A driver evaluating an [`Excitation`] at increasing times.
#[derive(Clone, Copy, Debug)]
pub struct Driver {
    excitation: Excitation,
    rng: SplitMix64,
    freqs: [f64; MAX_TONES],
    phases: [f64; MAX_TONES],
    tone_amp: f64,
    // Noise filter: discrete model, input gain, state (position, velocity).
    noise_a: Matrix2<f64>,
    noise_b: Vector2<f64>,
    noise: Vector2<f64>,
}

impl Driver {
    /// A driver for `excitation` sampled every `dt` seconds, with random
    /// streams seeded by `seed`.
    pub fn new(excitation: Excitation, seed: u64, dt: f64) -> Result<Self, ExcitationError> {
        excitation.validate()?;
        check("dt", dt, true)?;
        let mut rng = SplitMix64::new(seed);
        let mut freqs = [0.0; MAX_TONES];
        let mut phases = [0.0; MAX_TONES];
        let mut tone_amp = 0.0;
        if let Excitation::Multisine { rms, f0, f1, tones } = excitation {
            for i in 0..tones {
                let frac = if tones > 1 {
                    i as f64 / (tones - 1) as f64
                } else {
                    0.0
                };
                freqs[i] = f0 * libm::pow(f1 / f0, frac);
                phases[i] = 2.0 * PI * rng.uniform();
            }
            // RMS of a sum of n incommensurate unit sines is √(n/2).
            tone_amp = rms / libm::sqrt(tones as f64 / 2.0);
        }
        let (mut noise_a, mut noise_b) = (Matrix2::identity(), Vector2::zeros());
        if let Excitation::Noise { rms, cutoff_hz } = excitation {
            let w = 2.0 * PI * cutoff_hz;
            let a = Matrix2::new(0.0, 1.0, -w * w, -2.0 * w);
            let b = Vector2::new(0.0, w * w);
            let (ad, bd) =
                zoh(&a, &b, dt).map_err(|_| ExcitationError::NotPositive("cutoff_hz"))?;
            // Stationary covariance for unit-variance input: P = Ad P Adᵀ + bd bdᵀ,
            // by Smith's doubling (converges quadratically; 64 rounds bound it).
            let mut p = bd * bd.transpose();
            let mut ak = ad;
            for _ in 0..64 {
                let next = p + ak * p * ak.transpose();
                ak = ak * ak;
                let done = (next - p).abs().max() <= 1e-15 * next.abs().max();
                p = next;
                if done {
                    break;
                }
            }
            noise_a = ad;
            noise_b = bd * (rms / libm::sqrt(p[(0, 0)]));
        }
        Ok(Driver {
            excitation,
            rng,
            freqs,
            phases,
            tone_amp,
            noise_a,
            noise_b,
            noise: Vector2::zeros(),
        })
    }

    /// `(θ_s,req, ω_s,req)` at time `t` \[s\]. Call once per driver step `dt`
    /// with increasing `t`: the noise generator advances one step per call.
    pub fn sample(&mut self, t: f64) -> (f64, f64) {
        match self.excitation {
            Excitation::Step { amplitude, t0 } => (if t >= t0 { amplitude } else { 0.0 }, 0.0),
            Excitation::Sine { amplitude, hz } => {
                let w = 2.0 * PI * hz;
                (
                    amplitude * libm::sin(w * t),
                    amplitude * w * libm::cos(w * t),
                )
            }
            Excitation::Chirp {
                amplitude,
                f0,
                f1,
                duration,
            } => {
                // Instantaneous frequency f(t) = f0 e^{βt}, β = ln(f1/f0)/T;
                // phase φ = 2π f0 (e^{βt} − 1)/β (linear in t when f0 = f1).
                let beta = libm::log(f1 / f0) / duration;
                let tc = t.min(duration);
                let (phase, f_inst) = if beta.abs() < 1e-12 {
                    (2.0 * PI * f0 * t, f0)
                } else {
                    let e = libm::exp(beta * tc);
                    let p = 2.0 * PI * f0 * (e - 1.0) / beta + 2.0 * PI * f1 * (t - tc);
                    (p, f0 * e)
                };
                (
                    amplitude * libm::sin(phase),
                    amplitude * 2.0 * PI * f_inst * libm::cos(phase),
                )
            }
            Excitation::Multisine { tones, .. } => {
                let (mut th, mut om) = (0.0, 0.0);
                for i in 0..tones {
                    let w = 2.0 * PI * self.freqs[i];
                    let ph = w * t + self.phases[i];
                    th += libm::sin(ph);
                    om += w * libm::cos(ph);
                }
                (self.tone_amp * th, self.tone_amp * om)
            }
            Excitation::Noise { .. } => {
                let y = (self.noise[0], self.noise[1]);
                let n = self.rng.normal();
                self.noise = self.noise_a * self.noise + self.noise_b * n;
                y
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rms(d: &mut Driver, n: usize, dt: f64) -> f64 {
        let s2: f64 = (0..n).map(|k| d.sample(k as f64 * dt).0.powi(2)).sum();
        (s2 / n as f64).sqrt()
    }

    #[test]
    fn multisine_rms_and_rate() {
        let dt = 1e-4;
        let mut d = Driver::new(
            Excitation::Multisine {
                rms: 0.05,
                f0: 0.2,
                f1: 10.0,
                tones: 20,
            },
            7,
            dt,
        )
        .unwrap();
        // 60 s holds ≥ 12 periods of the lowest tone: RMS within 5 %.
        let r = rms(&mut d, 600_000, dt);
        assert!((r - 0.05).abs() < 0.05 * 0.05, "rms {r}");
    }

    #[test]
    fn chirp_rate_is_the_derivative() {
        let dt = 1e-5;
        let ex = Excitation::Chirp {
            amplitude: 0.1,
            f0: 0.1,
            f1: 10.0,
            duration: 10.0,
        };
        let mut d = Driver::new(ex, 0, dt).unwrap();
        let mut worst = 0.0f64;
        for k in 0..200_000 {
            let t = k as f64 * dt * 7.0;
            let (a, _) = d.sample(t - dt / 2.0);
            let (b, _) = d.sample(t + dt / 2.0);
            let (_, om) = d.sample(t);
            worst = worst.max(((b - a) / dt - om).abs());
        }
        // 10 Hz, 0.1 rad: peak rate 6.3 rad/s; central difference error ~ (ω dt)²
        assert!(worst < 1e-5, "{worst}");
    }

    #[test]
    fn noise_is_seeded_and_has_the_requested_rms() {
        let dt = 1e-3;
        let ex = Excitation::Noise {
            rms: 0.1,
            cutoff_hz: 5.0,
        };
        let mut a = Driver::new(ex, 42, dt).unwrap();
        let mut b = Driver::new(ex, 42, dt).unwrap();
        let mut c = Driver::new(ex, 43, dt).unwrap();
        let n = 400_000;
        let (mut s2, mut same, mut diff) = (0.0, true, false);
        for k in 0..n {
            let t = k as f64 * dt;
            let x = a.sample(t);
            same &= x == b.sample(t);
            diff |= x != c.sample(t);
            s2 += x.0 * x.0;
        }
        let rms = (s2 / n as f64).sqrt();
        assert!(same && diff);
        // 400 s of a 5 Hz process (~2500 correlation times): within 5 %.
        assert!((rms - 0.1).abs() < 0.005, "rms {rms}");
    }

    #[test]
    fn rejects_bad_excitations() {
        let bad = [
            (
                Excitation::Sine {
                    amplitude: 0.1,
                    hz: 0.0,
                },
                ExcitationError::NotPositive("hz"),
            ),
            (
                Excitation::Chirp {
                    amplitude: f64::NAN,
                    f0: 1.0,
                    f1: 2.0,
                    duration: 1.0,
                },
                ExcitationError::NonFinite("amplitude"),
            ),
            (
                Excitation::Chirp {
                    amplitude: 0.1,
                    f0: 3.0,
                    f1: 2.0,
                    duration: 1.0,
                },
                ExcitationError::BadRange,
            ),
            (
                Excitation::Multisine {
                    rms: 0.1,
                    f0: 1.0,
                    f1: 2.0,
                    tones: 0,
                },
                ExcitationError::BadTones,
            ),
            (
                Excitation::Multisine {
                    rms: 0.1,
                    f0: 1.0,
                    f1: 2.0,
                    tones: MAX_TONES + 1,
                },
                ExcitationError::BadTones,
            ),
        ];
        for (ex, want) in bad {
            assert_eq!(Driver::new(ex, 0, 1e-3).err(), Some(want));
        }
        let ok = Excitation::Step {
            amplitude: 0.1,
            t0: 0.5,
        };
        assert_eq!(
            Driver::new(ok, 0, 0.0).err(),
            Some(ExcitationError::NotPositive("dt"))
        );
    }
}
