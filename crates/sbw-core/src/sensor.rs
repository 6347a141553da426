//! Sensor models of the paper's rig (SPEC §2): the motor encoder quantised
//! to 0.009° and the torsion-bar torque sensor to 0.01 Nm, each with
//! optional seeded white noise added *before* quantisation (as in a real
//! converter, so noise smaller than one step dithers the reading).
//!
//! ```
//! use sbw_core::sensor::{Sensors, quantise};
//! let s = Sensors::rig(0);
//! assert_eq!(quantise(0.0149, 0.01), 0.01);
//! let (th, m) = { let mut s = s; s.measure(0.1, 1.234) };
//! assert!((m - 1.23).abs() < 1e-12);
//! assert!((th - 0.1).abs() <= 0.5 * 0.009_f64.to_radians());
//! ```

use crate::rng::SplitMix64;

/// Round to the nearest multiple of `step` (mid-tread); `step <= 0` passes
/// the value through.
#[must_use]
pub fn quantise(x: f64, step: f64) -> f64 {
    if step > 0.0 {
        crate::real::round(x / step) * step
    } else {
        x
    }
}

/// Encoder and torque-sensor models.
#[derive(Clone, Copy, Debug)]
pub struct Sensors {
    /// Motor-angle resolution \[rad\] (rig: 0.009°); 0 = ideal.
    pub angle_step: f64,
    /// Torsion-bar torque resolution \[Nm\] (rig: 0.01 Nm); 0 = ideal.
    pub torque_step: f64,
    /// Standard deviation of the angle noise \[rad\].
    pub angle_noise: f64,
    /// Standard deviation of the torque noise \[Nm\].
    pub torque_noise: f64,
    rng: SplitMix64,
}

impl Sensors {
    /// Ideal sensors (no quantisation, no noise).
    #[must_use]
    pub const fn ideal() -> Self {
        Sensors {
            angle_step: 0.0,
            torque_step: 0.0,
            angle_noise: 0.0,
            torque_noise: 0.0,
            rng: SplitMix64::new(0),
        }
    }

    /// The paper's rig: 0.009° encoder, 0.01 Nm torque sensor, no noise;
    /// `seed` seeds the noise stream should noise be switched on.
    #[must_use]
    pub fn rig(seed: u64) -> Self {
        Sensors {
            angle_step: 0.009_f64.to_radians(),
            torque_step: 0.01,
            angle_noise: 0.0,
            torque_noise: 0.0,
            rng: SplitMix64::new(seed),
        }
    }

    /// Restart the noise stream from `seed`.
    pub fn reseed(&mut self, seed: u64) {
        self.rng = SplitMix64::new(seed);
    }

    /// Read `(θ_mot, M_tb)`.
    pub fn measure(&mut self, theta_mot: f64, m_tb: f64) -> (f64, f64) {
        let mut th = theta_mot;
        let mut m = m_tb;
        if self.angle_noise > 0.0 {
            th += self.angle_noise * self.rng.normal();
        }
        if self.torque_noise > 0.0 {
            m += self.torque_noise * self.rng.normal();
        }
        (quantise(th, self.angle_step), quantise(m, self.torque_step))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantisation_error_is_bounded_by_half_a_step() {
        let mut s = Sensors::rig(1);
        let q = s.angle_step;
        for k in 0..10_000 {
            let x = (k as f64) * 1.2345e-5 - 0.05;
            let (th, m) = s.measure(x, 3.0 * x);
            assert!((th - x).abs() <= 0.5 * q + 1e-15);
            assert!((m - 3.0 * x).abs() <= 0.005 + 1e-15);
            // On the grid.
            assert!(((th / q) - libm::round(th / q)).abs() < 1e-9);
        }
    }

    #[test]
    fn noise_dithers_with_the_requested_spread() {
        let mut s = Sensors::ideal();
        s.torque_noise = 0.02;
        let n = 100_000;
        let v: f64 = (0..n)
            .map(|_| s.measure(0.0, 1.0).1 - 1.0)
            .map(|e| e * e)
            .sum::<f64>()
            / n as f64;
        assert!((v.sqrt() - 0.02).abs() < 0.02 * 0.02, "{}", v.sqrt());
    }
}
