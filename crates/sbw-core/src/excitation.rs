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
//! use sbw_core::excitation::{Excitation, VirtualDriver};
//! let mut d = VirtualDriver::new(Excitation::Sine { amplitude: 0.1, hz: 2.0 }, 1, 1e-4).unwrap();
//! let (th, om) = d.sample(0.125); // a quarter period of 2 Hz
//! assert!((th - 0.1).abs() < 1e-12 && om.abs() < 1e-9);
//! ```

use core::f64::consts::PI;
use core::fmt;

use nalgebra::{Matrix2, Vector2};

use crate::discretize::zoh;
use crate::rng::SplitMix64;

/// Most components a multisine may have (fixed storage, no heap).
pub const MAX_TONES: usize = 64;

/// The multisine phasors are recomputed from the direct `sin`/`cos` at every
/// multiple of this many driver steps (see [`VirtualDriver::sample`]).
pub const MULTISINE_ANCHOR: u64 = 1024;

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

/// A driver evaluating an [`Excitation`] at increasing times.
#[derive(Clone, Copy, Debug)]
pub struct VirtualDriver {
    excitation: Excitation,
    rng: SplitMix64,
    phases: [f64; MAX_TONES],
    tone_amp: f64,
    // Multisine phasor recursion, one array per quantity so the per-tone
    // loops vectorise: ω = 2π f, the rotation (cos ω dt, sin ω dt) and the
    // phasor (cos φ, sin φ) at driver step `phasor_k`.
    dt: f64,
    omega: [f64; MAX_TONES],
    rot_c: [f64; MAX_TONES],
    rot_s: [f64; MAX_TONES],
    ph_c: [f64; MAX_TONES],
    ph_s: [f64; MAX_TONES],
    phasor_k: Option<u64>,
    // Noise filter: discrete model, input gain, state (position, velocity).
    noise_a: Matrix2<f64>,
    noise_b: Vector2<f64>,
    noise: Vector2<f64>,
    // Noise input: the generator's normal draws made `NORMAL_BATCH` at a
    // time, in stream order (independent draws overlap in the CPU, one per
    // period does not); `normals[next_normal..]` are still to be used.
    normals: [f64; NORMAL_BATCH],
    next_normal: usize,
}

/// Normal draws made at a time for the noise excitation (a power of two).
const NORMAL_BATCH: usize = 32;

impl VirtualDriver {
    /// A driver for `excitation` sampled every `dt` seconds, with random
    /// streams seeded by `seed`.
    pub fn new(excitation: Excitation, seed: u64, dt: f64) -> Result<Self, ExcitationError> {
        excitation.validate()?;
        check("dt", dt, true)?;
        let mut rng = SplitMix64::new(seed);
        let mut freqs = [0.0; MAX_TONES];
        let mut phases = [0.0; MAX_TONES];
        let mut tone_amp = 0.0;
        let mut omega = [0.0; MAX_TONES];
        let (mut rot_c, mut rot_s) = ([1.0; MAX_TONES], [0.0; MAX_TONES]);
        if let Excitation::Sine { amplitude, hz } = excitation {
            // One tone of zero phase: the sine shares the multisine's phasor
            // recursion on the driver's grid (see `sample`).
            omega[0] = 2.0 * PI * hz;
            rot_c[0] = libm::cos(omega[0] * dt);
            rot_s[0] = libm::sin(omega[0] * dt);
            tone_amp = amplitude;
        }
        if let Excitation::Multisine { rms, f0, f1, tones } = excitation {
            for i in 0..tones {
                let frac = if tones > 1 {
                    i as f64 / (tones - 1) as f64
                } else {
                    0.0
                };
                freqs[i] = f0 * libm::pow(f1 / f0, frac);
                phases[i] = 2.0 * PI * rng.uniform();
                omega[i] = 2.0 * PI * freqs[i];
                rot_c[i] = libm::cos(omega[i] * dt);
                rot_s[i] = libm::sin(omega[i] * dt);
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
        Ok(VirtualDriver {
            excitation,
            rng,
            phases,
            tone_amp,
            dt,
            omega,
            rot_c,
            rot_s,
            ph_c: [1.0; MAX_TONES],
            ph_s: [0.0; MAX_TONES],
            phasor_k: None,
            noise_a,
            noise_b,
            noise: Vector2::zeros(),
            normals: [0.0; NORMAL_BATCH],
            next_normal: NORMAL_BATCH,
        })
    }

    /// `(θ_s,req, ω_s,req)` at time `t` \[s\]. Call once per driver step `dt`
    /// with increasing `t`: the noise generator advances one step per call.
    ///
    /// The multisine, and the sine as a multisine of one tone, are evaluated
    /// on the driver's grid `t = k dt` by a phasor
    /// recursion: each tone's `(cos φ, sin φ)` is rotated by the constant
    /// `(cos ω dt, sin ω dt)` from one step to the next (four multiplies per
    /// tone instead of a `sin` and a `cos`). The phasors are recomputed
    /// directly at every multiple of [`MULTISINE_ANCHOR`] steps, so the
    /// rounding of the recursion never accumulates over more than that many
    /// rotations, and the value at `k dt` is a function of `k` alone — the
    /// same whatever order or subset of times was sampled before. Over 60 s
    /// at 0.1 ms the recursion and the direct sum agree to 5e-13 (angle) and
    /// 1e-12 (rate) of the peak, the size of the direct sum's own rounding of
    /// the phase `ω t` (tests). Times off the grid are evaluated by the
    /// direct sum.
    pub fn sample(&mut self, t: f64) -> (f64, f64) {
        match self.excitation {
            Excitation::Step { amplitude, t0 } => (if t >= t0 { amplitude } else { 0.0 }, 0.0),
            Excitation::Sine { .. } => self.on_grid_or_direct(t, 1),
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
            Excitation::Multisine { tones, .. } => self.on_grid_or_direct(t, tones),
            Excitation::Noise { .. } => {
                let y = (self.noise[0], self.noise[1]);
                let n = self.next_normal();
                self.noise = self.noise_a * self.noise + self.noise_b * n;
                y
            }
        }
    }

    /// `(θ_s,req, ω_s,req)` at the times `t + (first + k) dt` for
    /// `k = 0..out.len()`, into `out`: the same values, bit for bit, as
    /// [`VirtualDriver::sample`] called at each of those times in order (a test
    /// checks it), with one dispatch on the excitation for the whole run of
    /// samples instead of one per sample. The closed loop samples a period's
    /// sub-steps this way.
    pub fn sample_many(&mut self, t: f64, dt: f64, first: u32, out: &mut [(f64, f64)]) {
        // `first + k` summed in f64: exact for integers, so the same time as
        // `t + f64::from(first + k) * dt`, without an overflow check.
        let first = f64::from(first);
        let at = |k: usize| t + (first + k as f64) * dt;
        match self.excitation {
            Excitation::Step { amplitude, t0 } => {
                for (k, o) in out.iter_mut().enumerate() {
                    *o = (if at(k) >= t0 { amplitude } else { 0.0 }, 0.0);
                }
            }
            _ => {
                for (k, o) in out.iter_mut().enumerate() {
                    *o = self.sample(at(k));
                }
            }
        }
    }

    /// The next normal draw of the noise input: the same stream as one
    /// `rng.normal()` per call, drawn [`NORMAL_BATCH`] at a time.
    #[inline]
    fn next_normal(&mut self) -> f64 {
        if self.next_normal >= NORMAL_BATCH {
            for v in &mut self.normals {
                *v = self.rng.normal();
            }
            self.next_normal = 0;
        }
        // In range by the refill above; the mask keeps the index check (and
        // its panic path) out of the step.
        let n = self.normals[self.next_normal & (NORMAL_BATCH - 1)];
        self.next_normal += 1;
        n
    }

    /// A sum of `tones` phasors at `t`: by the recursion on the driver's
    /// grid, by the direct sum off it (see [`VirtualDriver::sample`]).
    #[inline]
    fn on_grid_or_direct(&mut self, t: f64, tones: usize) -> (f64, f64) {
        let kf = t / self.dt;
        let k = crate::real::round(kf);
        // On the grid (to far better than the grid's own rounding) and
        // within the exactly representable step counts.
        if k >= 0.0 && (kf - k).abs() <= 1e-6 && k < 4.0e15 {
            self.multisine_on_grid(k as u64, tones)
        } else {
            self.multisine_direct(t, tones)
        }
    }

    /// The multisine by the direct sum of its tones at `t`.
    fn multisine_direct(&self, t: f64, tones: usize) -> (f64, f64) {
        let (mut th, mut om) = (0.0, 0.0);
        for i in 0..tones {
            let w = self.omega[i];
            let ph = w * t + self.phases[i];
            th += libm::sin(ph);
            om += w * libm::cos(ph);
        }
        (self.tone_amp * th, self.tone_amp * om)
    }

    /// The multisine at grid step `k` by the phasor recursion (see
    /// [`VirtualDriver::sample`]).
    fn multisine_on_grid(&mut self, k: u64, tones: usize) -> (f64, f64) {
        match self.phasor_k {
            Some(j) if j == k => {}
            Some(j) if j + 1 == k && !k.is_multiple_of(MULTISINE_ANCHOR) => self.rotate(tones),
            _ => {
                // Re-anchor at the last multiple of MULTISINE_ANCHOR, then
                // rotate forward: the same arithmetic as the sequential path.
                let a = k - k % MULTISINE_ANCHOR;
                let ta = a as f64 * self.dt;
                for i in 0..tones {
                    let ph = self.omega[i] * ta + self.phases[i];
                    self.ph_c[i] = libm::cos(ph);
                    self.ph_s[i] = libm::sin(ph);
                }
                for _ in a..k {
                    self.rotate(tones);
                }
            }
        }
        self.phasor_k = Some(k);
        let (mut th, mut om) = (0.0, 0.0);
        for ((s, c), w) in self.ph_s[..tones]
            .iter()
            .zip(&self.ph_c[..tones])
            .zip(&self.omega[..tones])
        {
            th += s;
            om += w * c;
        }
        (self.tone_amp * th, self.tone_amp * om)
    }

    /// Advance every tone's phasor by one driver step:
    /// `(c, s) ← (c cos ωdt − s sin ωdt, s cos ωdt + c sin ωdt)`.
    #[inline]
    fn rotate(&mut self, tones: usize) {
        let n = tones.min(MAX_TONES);
        let (pc, ps) = (&mut self.ph_c[..n], &mut self.ph_s[..n]);
        for (((c, s), rc), rs) in pc
            .iter_mut()
            .zip(ps.iter_mut())
            .zip(&self.rot_c[..n])
            .zip(&self.rot_s[..n])
        {
            let (c0, s0) = (*c, *s);
            *c = c0 * rc - s0 * rs;
            *s = s0 * rc + c0 * rs;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rms(d: &mut VirtualDriver, n: usize, dt: f64) -> f64 {
        let s2: f64 = (0..n).map(|k| d.sample(k as f64 * dt).0.powi(2)).sum();
        (s2 / n as f64).sqrt()
    }

    #[test]
    fn multisine_rms_and_rate() {
        let dt = 1e-4;
        let mut d = VirtualDriver::new(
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

    fn forty_tones(dt: f64) -> VirtualDriver {
        let ex = Excitation::Multisine {
            rms: 0.05,
            f0: 0.1,
            f1: 30.0,
            tones: 40,
        };
        VirtualDriver::new(ex, 11, dt).unwrap()
    }

    #[test]
    fn multisine_recursion_matches_the_direct_sum() {
        // 60 s at the simulator's 0.1 ms sub-step: the phasor recursion
        // against the direct sum of sines at the same grid times.
        let dt = 1e-4;
        let mut d = forty_tones(dt);
        let (mut e_th, mut e_om, mut max_th, mut max_om) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for k in 0..600_000u64 {
            let t = k as f64 * dt;
            let (th, om) = d.sample(t);
            let (th0, om0) = d.multisine_direct(t, 40);
            e_th = e_th.max((th - th0).abs());
            e_om = e_om.max((om - om0).abs());
            max_th = max_th.max(th0.abs());
            max_om = max_om.max(om0.abs());
        }
        std::println!(
            "phasor recursion vs direct sum: θ {:.1e}, ω {:.1e} (relative to the peak)",
            e_th / max_th,
            e_om / max_om
        );
        // Both are within rounding of the exact sum: the direct sum's own
        // phase argument ω t carries ~1e-13 rad of rounding at t = 60 s.
        assert!(e_th <= 1e-11 * max_th, "θ: {e_th:e} of {max_th:e}");
        assert!(e_om <= 1e-11 * max_om, "ω: {e_om:e} of {max_om:e}");
    }

    #[test]
    fn multisine_value_depends_on_the_time_alone() {
        // The simulator samples k T_s + i T_s/N; a fresh driver sampled at
        // scattered times must give bit-identical values on the grid.
        let dt = 1e-4;
        let mut seq = forty_tones(dt);
        let want: Vec<(f64, f64)> = (0..5000u64)
            .map(|k| seq.sample((k / 10) as f64 * 1e-3 + (k % 10) as f64 * dt))
            .collect();
        let mut jump = forty_tones(dt);
        for k in [4999usize, 17, 1023, 1024, 1025, 3000, 0, 2047, 2048] {
            let t = (k / 10) as f64 * 1e-3 + (k % 10) as f64 * dt;
            assert_eq!(jump.sample(t), want[k], "k = {k}");
        }
        // Off the grid: the direct sum.
        let t = 0.123_456_7;
        assert_eq!(jump.sample(t), jump.multisine_direct(t, 40));
    }

    #[test]
    fn sine_recursion_matches_sin_and_cos() {
        // 60 s at 0.1 ms: the one-tone phasor against the closed form.
        let (dt, a, hz) = (1e-4, 0.05, 2.0);
        let mut d = VirtualDriver::new(Excitation::Sine { amplitude: a, hz }, 0, dt).unwrap();
        let w = 2.0 * PI * hz;
        let (mut e_th, mut e_om) = (0.0f64, 0.0f64);
        for k in 0..600_000u64 {
            let t = k as f64 * dt;
            let (th, om) = d.sample(t);
            e_th = e_th.max((th - a * libm::sin(w * t)).abs());
            e_om = e_om.max((om - a * w * libm::cos(w * t)).abs());
        }
        std::println!(
            "sine phasor vs sin/cos: θ {:.1e}, ω {:.1e} (relative to the peak)",
            e_th / a,
            e_om / (a * w)
        );
        // The closed form's own phase ω t rounds by ~1e-16 · 750 rad.
        assert!(
            e_th <= 1e-12 * a && e_om <= 1e-12 * a * w,
            "{e_th:e} {e_om:e}"
        );
    }

    #[test]
    fn sample_many_is_sample_in_order() {
        let excitations = [
            Excitation::Step {
                amplitude: 0.1,
                t0: 0.01234,
            },
            Excitation::Sine {
                amplitude: 0.1,
                hz: 3.0,
            },
            Excitation::Chirp {
                amplitude: 0.1,
                f0: 0.5,
                f1: 8.0,
                duration: 1.0,
            },
            Excitation::Multisine {
                rms: 0.05,
                f0: 0.2,
                f1: 10.0,
                tones: 7,
            },
            Excitation::Noise {
                rms: 0.05,
                cutoff_hz: 10.0,
            },
        ];
        let (ts, n) = (1e-3, 10u32);
        let dt = ts / f64::from(n);
        for ex in excitations {
            let mut one = VirtualDriver::new(ex, 5, dt).unwrap();
            let mut many = one;
            let mut buf = [(0.0, 0.0); 4];
            for k in 0..3000u64 {
                let t = k as f64 * ts;
                // Chunks of 4, 4, 2: as the closed loop fills a period.
                for first in [0u32, 4, 8] {
                    let len = (n - first).min(4) as usize;
                    many.sample_many(t, dt, first, &mut buf[..len]);
                    for (j, got) in buf[..len].iter().enumerate() {
                        let want = one.sample(t + f64::from(first + j as u32) * dt);
                        assert_eq!(
                            *got,
                            want,
                            "{ex:?} at period {k}, sub-step {}",
                            first + j as u32
                        );
                    }
                }
            }
        }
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
        let mut d = VirtualDriver::new(ex, 0, dt).unwrap();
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

    /// The batched normal draws are the stream of one `rng.normal()` per
    /// sample, through the same filter: bit for bit, across batch edges.
    #[test]
    fn noise_batches_draw_the_same_stream() {
        let ex = Excitation::Noise {
            rms: 0.05,
            cutoff_hz: 10.0,
        };
        let mut d = VirtualDriver::new(ex, 11, 1e-4).unwrap();
        let (mut rng, a, b) = (d.rng, d.noise_a, d.noise_b);
        let mut x: Vector2<f64> = Vector2::zeros();
        for k in 0..(5 * NORMAL_BATCH + 7) {
            let (v, r) = d.sample(k as f64 * 1e-4);
            assert_eq!(
                (v.to_bits(), r.to_bits()),
                (x[0].to_bits(), x[1].to_bits()),
                "{k}"
            );
            x = a * x + b * rng.normal();
        }
    }

    #[test]
    fn noise_is_seeded_and_has_the_requested_rms() {
        let dt = 1e-3;
        let ex = Excitation::Noise {
            rms: 0.1,
            cutoff_hz: 5.0,
        };
        let mut a = VirtualDriver::new(ex, 42, dt).unwrap();
        let mut b = VirtualDriver::new(ex, 42, dt).unwrap();
        let mut c = VirtualDriver::new(ex, 43, dt).unwrap();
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
            assert_eq!(VirtualDriver::new(ex, 0, 1e-3).err(), Some(want));
        }
        let ok = Excitation::Step {
            amplitude: 0.1,
            t0: 0.5,
        };
        assert_eq!(
            VirtualDriver::new(ok, 0, 0.0).err(),
            Some(ExcitationError::NotPositive("dt"))
        );
    }
}
