//! A fixed-bucket latency histogram: allocated once, O(1) per sample, no
//! heap afterwards, so it can record inside the 1 kHz loop.

use core::fmt;
use std::time::Duration;

use super::RuntimeError;

/// Counts of durations in equal-width buckets `[i·w, (i+1)·w)`, plus an
/// overflow count and the exact maximum.
///
/// Quantiles are reported as the *upper* edge of the bucket that holds
/// them (capped at the exact maximum), so a reported p99 is never below
/// the true one: the error is at most one bucket width, on the safe side.
///
/// ```
/// use std::time::Duration;
/// use sbw_can::runtime::Histogram;
///
/// let mut h = Histogram::new(Duration::from_micros(1), 100).unwrap();
/// for us in 1..=100 {
///     h.record(Duration::from_micros(us));
/// }
/// h.record(Duration::from_millis(5)); // beyond the last bucket
/// assert_eq!(h.count(), 101);
/// assert_eq!(h.overflow(), 2); // 100 µs sits at the upper edge: overflow too
/// assert_eq!(h.quantile(0.5), Duration::from_micros(52));
/// assert_eq!(h.max(), Duration::from_millis(5));
/// ```
#[derive(Clone, Debug)]
pub struct Histogram {
    width_ns: u64,
    counts: Box<[u64]>,
    overflow: u64,
    count: u64,
    max_ns: u64,
    sum_ns: u128,
}

fn nanos(d: Duration) -> u64 {
    u64::try_from(d.as_nanos()).unwrap_or(u64::MAX)
}

impl Histogram {
    /// `buckets` buckets of width `width` (both non-zero); the range is
    /// `width · buckets`, beyond which samples count as overflow (their
    /// maximum is still exact).
    pub fn new(width: Duration, buckets: usize) -> Result<Self, RuntimeError> {
        let width_ns = nanos(width);
        if width_ns == 0 || buckets == 0 {
            return Err(RuntimeError::Histogram { width, buckets });
        }
        Ok(Histogram {
            width_ns,
            counts: vec![0; buckets].into_boxed_slice(),
            overflow: 0,
            count: 0,
            max_ns: 0,
            sum_ns: 0,
        })
    }

    /// Forget every sample (keeps the buckets' memory).
    pub fn reset(&mut self) {
        self.counts.fill(0);
        self.overflow = 0;
        self.count = 0;
        self.max_ns = 0;
        self.sum_ns = 0;
    }

    /// Add one sample. Never allocates.
    pub fn record(&mut self, d: Duration) {
        let ns = nanos(d);
        let i = ns / self.width_ns;
        match usize::try_from(i).ok().and_then(|i| self.counts.get_mut(i)) {
            Some(c) => *c += 1,
            None => self.overflow += 1,
        }
        self.count += 1;
        self.max_ns = self.max_ns.max(ns);
        self.sum_ns += u128::from(ns);
    }

    /// Samples recorded.
    #[must_use]
    pub fn count(&self) -> u64 {
        self.count
    }

    /// Samples beyond the last bucket.
    #[must_use]
    pub fn overflow(&self) -> u64 {
        self.overflow
    }

    /// The largest sample (zero when empty).
    #[must_use]
    pub fn max(&self) -> Duration {
        Duration::from_nanos(self.max_ns)
    }

    /// The mean sample (zero when empty).
    #[must_use]
    pub fn mean(&self) -> Duration {
        if self.count == 0 {
            return Duration::ZERO;
        }
        Duration::from_nanos(
            u64::try_from(self.sum_ns / u128::from(self.count)).unwrap_or(u64::MAX),
        )
    }

    /// The bucket width.
    #[must_use]
    pub fn bucket_width(&self) -> Duration {
        Duration::from_nanos(self.width_ns)
    }

    /// The number of buckets.
    #[must_use]
    pub fn buckets(&self) -> usize {
        self.counts.len()
    }

    /// The `q`-quantile (`q` in \[0, 1\], clamped): the upper edge of the
    /// bucket holding the `⌈q·n⌉`-th smallest sample, at most the maximum;
    /// the maximum if that sample overflowed; zero when empty.
    #[must_use]
    pub fn quantile(&self, q: f64) -> Duration {
        if self.count == 0 {
            return Duration::ZERO;
        }
        let q = if q.is_nan() { 1.0 } else { q.clamp(0.0, 1.0) };
        // The rank of the sample, 1-based; `as` saturates and the clamp
        // keeps it in 1..=count.
        let rank = ((q * self.count as f64).ceil() as u64).clamp(1, self.count);
        let mut seen = 0u64;
        for (i, &c) in self.counts.iter().enumerate() {
            seen += c;
            if seen >= rank {
                let edge = (i as u64 + 1).saturating_mul(self.width_ns);
                return Duration::from_nanos(edge.min(self.max_ns));
            }
        }
        self.max()
    }

    /// p50, p99, p99.9 and max in one value.
    #[must_use]
    pub fn quantiles(&self) -> Quantiles {
        Quantiles {
            count: self.count,
            p50: self.quantile(0.5),
            p99: self.quantile(0.99),
            p999: self.quantile(0.999),
            max: self.max(),
            mean: self.mean(),
            overflow: self.overflow,
        }
    }

    /// The non-empty buckets as (lower edge, count), in order; overflow is
    /// not included (see [`overflow`](Self::overflow)).
    pub fn nonempty_buckets(&self) -> impl Iterator<Item = (Duration, u64)> + '_ {
        let w = self.width_ns;
        self.counts
            .iter()
            .enumerate()
            .filter(|(_, &c)| c > 0)
            .map(move |(i, &c)| (Duration::from_nanos((i as u64).saturating_mul(w)), c))
    }
}

/// The figures of a [`Histogram`] a run summary quotes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Quantiles {
    /// Samples.
    pub count: u64,
    /// Median.
    pub p50: Duration,
    /// 99th percentile.
    pub p99: Duration,
    /// 99.9th percentile.
    pub p999: Duration,
    /// Maximum (exact).
    pub max: Duration,
    /// Mean (exact).
    pub mean: Duration,
    /// Samples beyond the histogram's range.
    pub overflow: u64,
}

impl fmt::Display for Quantiles {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "p50 {:?}, p99 {:?}, p99.9 {:?}, max {:?} (mean {:?}, {} samples",
            self.p50, self.p99, self.p999, self.max, self.mean, self.count
        )?;
        if self.overflow > 0 {
            write!(f, ", {} beyond the histogram", self.overflow)?;
        }
        f.write_str(")")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn us(n: u64) -> Duration {
        Duration::from_micros(n)
    }

    #[test]
    fn quantiles_are_upper_bucket_edges_capped_at_the_max() {
        let mut h = Histogram::new(us(10), 10).unwrap();
        for _ in 0..990 {
            h.record(us(3)); // bucket 0
        }
        for _ in 0..9 {
            h.record(us(47)); // bucket 4
        }
        h.record(us(85)); // bucket 8
        assert_eq!(h.quantile(0.5), us(10));
        assert_eq!(h.quantile(0.99), us(10)); // rank 990 is still bucket 0
        assert_eq!(h.quantile(0.991), us(50));
        assert_eq!(h.quantile(0.999), us(50));
        assert_eq!(h.quantile(1.0), us(85)); // edge 90 capped at the max
        assert_eq!(h.max(), us(85));
        assert_eq!(h.overflow(), 0);
    }

    #[test]
    fn overflow_reports_the_exact_max() {
        let mut h = Histogram::new(us(1), 4).unwrap();
        h.record(us(1));
        h.record(us(100));
        assert_eq!(h.overflow(), 1);
        assert_eq!(h.quantile(1.0), us(100));
        assert_eq!(h.quantile(0.5), us(2)); // upper edge of [1, 2) µs
        assert_eq!(h.mean(), Duration::from_nanos(50_500));
        let b: Vec<_> = h.nonempty_buckets().collect();
        assert_eq!(b, vec![(us(1), 1)]);
    }

    #[test]
    fn empty_and_zero_samples() {
        let mut h = Histogram::new(us(1), 4).unwrap();
        assert_eq!(h.quantiles(), Quantiles::default());
        h.record(Duration::ZERO);
        assert_eq!(h.quantile(0.999), Duration::ZERO);
        h.reset();
        assert_eq!(h.count(), 0);
        assert!(Histogram::new(Duration::ZERO, 4).is_err());
        assert!(Histogram::new(us(1), 0).is_err());
    }
}
