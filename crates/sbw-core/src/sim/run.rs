//! Whole runs as time series (std).

use std::vec::Vec;

use std::string::String;

use super::closed_loop::{ClosedLoop, Sample, CHANNELS, N_SIGNALS};
use crate::Real;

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

/// Run `periods` periods, calling `progress(done, total)` every 1000
/// periods and `each(k, &mut loop)` before each period (to switch
/// controllers, inject events); returns the trace.
pub fn run<T: Real>(
    sim: &mut ClosedLoop<T>,
    periods: usize,
    mut each: impl FnMut(usize, &mut ClosedLoop<T>),
    mut progress: impl FnMut(usize, usize),
) -> Trace {
    let mut trace = Trace::with_capacity(periods);
    for k in 0..periods {
        each(k, sim);
        let s = sim.step();
        trace.push(&s);
        if k % 1000 == 999 {
            progress(k + 1, periods);
        }
    }
    progress(periods, periods);
    trace
}
