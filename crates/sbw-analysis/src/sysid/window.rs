//! Segment windows and detrending of the Welch estimator, in the conventions
//! of `scipy.signal` (`get_window`, `detrend`).

/// A data window applied to every Welch segment.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Window {
    /// The *periodic* ("DFT-even") Hann window of `scipy.signal.get_window("hann", n)`
    /// (`sym=False`, scipy's default for spectral analysis):
    /// `w[i] = 0.5 − 0.5 cos(2π i / n)`, `i = 0..n` — so `w[0] = 0` and the
    /// window is the first `n` points of the symmetric window of length
    /// `n + 1`.
    #[default]
    Hann,
    /// The rectangular window, `scipy.signal.get_window("boxcar", n)`.
    Boxcar,
}

impl Window {
    /// The `n` window values.
    ///
    /// Hann is evaluated exactly as scipy's `general_cosine` does it
    /// (`0.5 + 0.5 cos(φ)` on `φ = −π + i · 2π/n`, numpy's `linspace`
    /// arithmetic), so the two agree to the last few ulps.
    #[must_use]
    pub fn values(self, n: usize) -> Vec<f64> {
        match self {
            Window::Boxcar => vec![1.0; n],
            Window::Hann => {
                if n == 1 {
                    // scipy: a length-1 window is [1.0].
                    return vec![1.0];
                }
                let pi = core::f64::consts::PI;
                let step = 2.0 * pi / n as f64;
                (0..n)
                    .map(|i| 0.5 + 0.5 * libm::cos(i as f64 * step - pi))
                    .collect()
            }
        }
    }

    /// scipy's window name (`"hann"`, `"boxcar"`).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Window::Hann => "hann",
            Window::Boxcar => "boxcar",
        }
    }
}

/// Trend removed from every segment before windowing
/// (`scipy.signal.csd(..., detrend=...)`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Detrend {
    /// `detrend=False`: the segment is used as it is.
    None,
    /// `detrend="constant"` (scipy's default): the segment mean is removed.
    #[default]
    Constant,
    /// `detrend="linear"`: the least-squares straight line is removed.
    Linear,
}

impl Detrend {
    /// Remove the trend from `seg` in place.
    ///
    /// The linear fit is computed about the segment's centre (`t − t̄`), the
    /// numerically stable form of scipy's least-squares fit on `[t/n, 1]`;
    /// both give the same residual in exact arithmetic.
    pub fn apply(self, seg: &mut [f64]) {
        let n = seg.len();
        if n == 0 {
            return;
        }
        match self {
            Detrend::None => {}
            Detrend::Constant => {
                let mean = seg.iter().sum::<f64>() / n as f64;
                seg.iter_mut().for_each(|v| *v -= mean);
            }
            Detrend::Linear => {
                let mean = seg.iter().sum::<f64>() / n as f64;
                let tc = (n as f64 - 1.0) / 2.0;
                let (mut sxy, mut sxx) = (0.0, 0.0);
                for (i, v) in seg.iter().enumerate() {
                    let t = i as f64 - tc;
                    sxy += t * (v - mean);
                    sxx += t * t;
                }
                let slope = if sxx > 0.0 { sxy / sxx } else { 0.0 };
                for (i, v) in seg.iter_mut().enumerate() {
                    *v -= mean + slope * (i as f64 - tc);
                }
            }
        }
    }

    /// scipy's name (`"none"` stands for `False`).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Detrend::None => "none",
            Detrend::Constant => "constant",
            Detrend::Linear => "linear",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn periodic_hann_is_the_truncated_symmetric_window() {
        let n = 8;
        let w = Window::Hann.values(n);
        assert_eq!(w[0], 0.0);
        assert!((w[n / 2] - 1.0).abs() < 1e-15);
        for (i, v) in w.iter().enumerate() {
            let want = 0.5 - 0.5 * (2.0 * core::f64::consts::PI * i as f64 / n as f64).cos();
            assert!((v - want).abs() < 1e-15);
        }
        // Periodic: w[i] = w[n − i].
        for i in 1..n {
            assert!((w[i] - w[n - i]).abs() < 1e-15);
        }
        assert_eq!(Window::Hann.values(1), vec![1.0]);
    }

    #[test]
    fn detrending_removes_mean_and_line() {
        let mut c: Vec<f64> = (0..11).map(|i| 3.0 + 0.5 * i as f64).collect();
        let mut l = c.clone();
        Detrend::Constant.apply(&mut c);
        assert!(c.iter().sum::<f64>().abs() < 1e-12);
        Detrend::Linear.apply(&mut l);
        assert!(l.iter().all(|v| v.abs() < 1e-12));
        let mut one = [2.0];
        Detrend::Linear.apply(&mut one);
        assert_eq!(one, [0.0]);
    }
}
