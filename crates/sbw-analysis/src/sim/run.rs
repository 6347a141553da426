//! Whole runs as time series (std).

use std::vec::Vec;

use std::string::String;

use sbw_core::sim::closed_loop::{ClosedLoop, Sample, CHANNELS, N_SIGNALS};
use sbw_core::Real;

/// The time series of one run: `t` and one column per signal of
/// [`CHANNELS`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    /// Period start times \[s\].
    pub t: Vec<f64>,
    /// One column per signal, in [`CHANNELS`] order.
    pub columns: Vec<Vec<f64>>,
}

impl Trace {
    /// An empty trace with room for `n` periods.
    #[must_use]
    pub fn with_capacity(n: usize) -> Self {
        Trace {
            t: Vec::with_capacity(n),
            columns: (0..N_SIGNALS).map(|_| Vec::with_capacity(n)).collect(),
        }
    }

    /// Append one period.
    pub fn push(&mut self, s: &Sample) {
        self.t.push(s.t);
        for (col, v) in self.columns.iter_mut().zip(s.values()) {
            col.push(v);
        }
    }

    /// The column names `topic.field` (e.g. `measurement.theta_mot`), in
    /// column order.
    #[must_use]
    pub fn names() -> Vec<String> {
        CHANNELS
            .iter()
            .flat_map(|(topic, fields)| {
                fields
                    .iter()
                    .map(move |f| std::format!("{}.{f}", topic.trim_start_matches('/')))
            })
            .collect()
    }

    /// The column named `topic.field`.
    #[must_use]
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        Self::names()
            .iter()
            .position(|n| n == name)
            .map(|i| self.columns[i].as_slice())
    }

    /// Number of periods.
    #[must_use]
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// `true` when no period was recorded.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

/// Periods buffered as rows before they are appended column by column.
const BLOCK: usize = 128;

impl Trace {
    /// Step `sim` for `periods` periods and append them, calling
    /// `each(k, &mut loop)` before period `k` (counted from 0 in this call).
    ///
    /// The same trace as [`Trace::push`] after each step (a test checks it),
    /// but the periods are staged as rows of a fixed block on the stack and
    /// appended to the columns a block at a time: one capacity check and one
    /// length update per column per block instead of per period, and each
    /// column written as a contiguous run.
    pub fn record<T: Real>(
        &mut self,
        sim: &mut ClosedLoop<T>,
        periods: usize,
        mut each: impl FnMut(usize, &mut ClosedLoop<T>),
    ) {
        let mut t = [0.0; BLOCK];
        let mut rows = [[0.0; N_SIGNALS]; BLOCK];
        let mut k = 0;
        while k < periods {
            let n = BLOCK.min(periods - k);
            for (j, (tj, row)) in t.iter_mut().zip(rows.iter_mut()).take(n).enumerate() {
                each(k + j, sim);
                let s = sim.step();
                *tj = s.t;
                *row = s.values();
            }
            self.t.extend_from_slice(&t[..n]);
            for (c, col) in self.columns.iter_mut().enumerate() {
                col.extend(rows[..n].iter().map(|r| r[c]));
            }
            k += n;
        }
    }
}

/// Rows of [`record_rows`]: `t`, then the [`CHANNELS`] signals.
pub const ROWS: usize = 1 + N_SIGNALS;

/// Step `sim` for `n` periods into columns `start..start + n` of `rows`, a
/// row-major `ROWS × width` table: row 0 the period start times, row
/// `1 + i` signal `i` of [`CHANNELS`] — the values of [`Trace::record`]
/// (a test checks it bit for bit), written into a caller's buffer (e.g. a
/// NumPy array: `sbw.simulate` hands its rows out without a copy).
///
/// The periods are staged as rows of a block on the stack, as in
/// [`Trace::record`], and each row of the table written a block at a time.
///
/// # Panics
///
/// If `rows` is not `ROWS × width` or `start + n > width` (a caller's
/// error, checked once before the first period).
pub fn record_rows<T: Real>(
    sim: &mut ClosedLoop<T>,
    rows: &mut [f64],
    width: usize,
    start: usize,
    n: usize,
) {
    assert_eq!(rows.len(), ROWS * width, "rows must be ROWS x width");
    assert!(start <= width && n <= width - start, "periods beyond width");
    let mut t = [0.0; BLOCK];
    let mut block = [[0.0; N_SIGNALS]; BLOCK];
    let mut k = 0;
    while k < n {
        let m = BLOCK.min(n - k);
        for (tj, row) in t.iter_mut().zip(block.iter_mut()).take(m) {
            let s = sim.step();
            *tj = s.t;
            *row = s.values();
        }
        let at = start + k;
        rows[at..at + m].copy_from_slice(&t[..m]);
        for (c, out) in rows[width..].chunks_exact_mut(width).enumerate() {
            for (o, r) in out[at..at + m].iter_mut().zip(&block[..m]) {
                *o = r[c];
            }
        }
        k += m;
    }
}

/// Run `periods` periods, calling `progress(done, total)` every 1000
/// periods and `each(k, &mut loop)` before each period (to switch
/// controllers, inject events); returns the trace.
pub fn run<T: Real>(
    sim: &mut ClosedLoop<T>,
    periods: usize,
    mut each: impl FnMut(usize, &mut ClosedLoop<T>),
    mut progress: impl FnMut(usize, usize),
) -> Trace {
    const PROGRESS: usize = 1000;
    let mut trace = Trace::with_capacity(periods);
    let mut done = 0;
    while done < periods {
        let n = PROGRESS.min(periods - done);
        trace.record(sim, n, |k, sim| each(done + k, sim));
        done += n;
        if done % PROGRESS == 0 {
            progress(done, periods);
        }
    }
    progress(periods, periods);
    trace
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{Law, Options};
    use sbw_core::control::{Haptic, Kind, Limits};
    use sbw_core::excitation::Excitation;
    use sbw_core::params::Params;
    use sbw_core::plant::Config;

    /// `record_rows` in uneven chunks against `Trace::record`, bit for bit.
    #[test]
    fn record_rows_is_record() {
        let p = Params::start();
        let h = Haptic::<f64>::try_new(&p, &Limits::default(), Kind::Position).unwrap();
        let ex = Excitation::Noise {
            rms: 0.05,
            cutoff_hz: 10.0,
        };
        let mut o = Options::default();
        o.sensors.torque_noise = 0.01;
        let sim0 = ClosedLoop::new(&p, Config::Impedance, Law::Haptic(h), ex, 3, o).unwrap();
        let n = 3 * BLOCK + 17 + 2000;
        let mut a = sim0;
        let mut want = Trace::with_capacity(n);
        want.record(&mut a, n, |_, _| {});
        let mut b = sim0;
        let mut rows = std::vec![f64::NAN; ROWS * n];
        let mut done = 0;
        for m in [1, BLOCK - 1, 1000, n - 1000 - BLOCK] {
            record_rows(&mut b, &mut rows, n, done, m);
            done += m;
        }
        assert_eq!(done, n);
        let bits = |c: &[f64]| c.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert!(bits(&rows[..n]) == bits(&want.t));
        for (c, col) in want.columns.iter().enumerate() {
            assert!(
                bits(&rows[(c + 1) * n..(c + 2) * n]) == bits(col),
                "column {c}"
            );
        }
    }

    /// `record` (and `run` on it) against one `push` per step, with an
    /// event in `each`, over a length that is not a multiple of the block.
    #[test]
    fn record_is_push_per_step() {
        let p = Params::start();
        let h = Haptic::<f64>::try_new(&p, &Limits::default(), Kind::Torque).unwrap();
        let ex = Excitation::Noise {
            rms: 0.05,
            cutoff_hz: 10.0,
        };
        let sim0 = ClosedLoop::new(
            &p,
            Config::Impedance,
            Law::Haptic(h),
            ex,
            3,
            Options::default(),
        )
        .unwrap();
        let n = 3 * BLOCK + 17 + 2000;
        let event = |k: usize, sim: &mut ClosedLoop<f64>| {
            if k == 1234 {
                sim.force_measurement(f64::NAN, 0.0);
            }
        };
        let mut a = sim0;
        let mut want = Trace::with_capacity(n);
        for k in 0..n {
            event(k, &mut a);
            want.push(&a.step());
        }
        let mut b = sim0;
        let mut calls = 0;
        let got = run(&mut b, n, event, |_, _| calls += 1);
        // Bit for bit (the forced reading is a NaN, which `==` refuses).
        let bits = |tr: &Trace| -> Vec<Vec<u64>> {
            core::iter::once(&tr.t)
                .chain(&tr.columns)
                .map(|c| c.iter().map(|v| v.to_bits()).collect())
                .collect()
        };
        assert!(
            bits(&got) == bits(&want),
            "record differs from push per step"
        );
        assert_eq!(calls, n / 1000 + 1);
        assert!(want.columns[8].contains(&1.0), "the event latched a fault");
    }
}
