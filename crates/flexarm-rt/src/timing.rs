//! The loop's timing record: a log-linear histogram of durations (wake-up
//! lateness, compute time, round trips) that records in constant time
//! without allocating, and its percentiles.
//!
//! Buckets: one per nanosecond below 32 ns, then 16 per power of two, so a
//! percentile is reported to within 1/16 (6.25 %) of the true value, from
//! nanoseconds to centuries in 976 counters.

use serde::Serialize;

const LINEAR: usize = 32;
const SUB_BUCKETS: usize = 16;
const BUCKETS: usize = LINEAR + (64 - 5) * SUB_BUCKETS;

/// Durations in nanoseconds, bucketed.
#[derive(Debug, Clone)]
pub struct Histogram {
    counts: Box<[u64; BUCKETS]>,
    total: u64,
    max_ns: u64,
}

impl Default for Histogram {
    fn default() -> Self {
        Histogram {
            counts: Box::new([0; BUCKETS]),
            total: 0,
            max_ns: 0,
        }
    }
}

/// A histogram's summary, in microseconds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TimingSummary {
    pub count: u64,
    pub p50_us: f64,
    pub p99_us: f64,
    pub p999_us: f64,
    pub max_us: f64,
}

fn bucket(ns: u64) -> usize {
    if ns < LINEAR as u64 {
        return ns as usize;
    }
    let exponent = 63 - ns.leading_zeros() as usize;
    let sub = ((ns >> (exponent - 4)) & (SUB_BUCKETS as u64 - 1)) as usize;
    LINEAR + (exponent - 5) * SUB_BUCKETS + sub
}

/// The largest duration bucket `index` holds (ns).
fn upper_bound_ns(index: usize) -> u64 {
    if index < LINEAR {
        return index as u64;
    }
    let exponent = (index - LINEAR) / SUB_BUCKETS + 5;
    let sub = ((index - LINEAR) % SUB_BUCKETS) as u64;
    let low = (1u64 << exponent) + (sub << (exponent - 4));
    low.saturating_add((1u64 << (exponent - 4)) - 1)
}

impl Histogram {
    /// Records one duration (ns).
    pub fn record(&mut self, ns: u64) {
        self.counts[bucket(ns)] += 1;
        self.total += 1;
        self.max_ns = self.max_ns.max(ns);
    }

    pub fn count(&self) -> u64 {
        self.total
    }

    /// The duration (ns) below which a fraction `q` (0-1) of the records
    /// lie, as its bucket's upper bound (never above the largest record);
    /// `None` without records.
    pub fn quantile_ns(&self, q: f64) -> Option<u64> {
        if self.total == 0 {
            return None;
        }
        let rank = ((q.clamp(0.0, 1.0) * self.total as f64).ceil() as u64).max(1);
        let mut seen = 0;
        for (index, &count) in self.counts.iter().enumerate() {
            seen += count;
            if seen >= rank {
                return Some(upper_bound_ns(index).min(self.max_ns));
            }
        }
        Some(self.max_ns)
    }

    /// p50, p99, p99.9 and the maximum (µs); `None` without records.
    pub fn summary(&self) -> Option<TimingSummary> {
        let us = |q: f64| self.quantile_ns(q).map(|ns| ns as f64 / 1e3);
        Some(TimingSummary {
            count: self.total,
            p50_us: us(0.5)?,
            p99_us: us(0.99)?,
            p999_us: us(0.999)?,
            max_us: self.max_ns as f64 / 1e3,
        })
    }

    /// The non-empty buckets as (upper bound ns, count), for a plot or a CSV.
    pub fn buckets(&self) -> impl Iterator<Item = (u64, u64)> + '_ {
        self.counts
            .iter()
            .enumerate()
            .filter(|(_, c)| **c > 0)
            .map(|(i, c)| (upper_bound_ns(i), *c))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every duration falls in a bucket whose upper bound is at most 1/16
    /// above it, and bucket bounds increase.
    #[test]
    fn buckets_hold_their_durations_within_a_sixteenth() {
        for ns in (0..5000u64).chain([1 << 20, (1 << 20) + 12345, u64::MAX / 3, u64::MAX]) {
            let b = bucket(ns);
            let upper = upper_bound_ns(b);
            assert!(upper >= ns, "{ns} in bucket {b} up to {upper}");
            assert!(upper - ns <= ns / 16, "{ns}: bucket up to {upper}");
        }
        assert!((1..BUCKETS).all(|i| upper_bound_ns(i) > upper_bound_ns(i - 1)));
    }

    /// Percentiles of a known sample (a pseudo-random spread over 1 µs-10 ms)
    /// against the sorted sample's order statistics: within 1/16.
    #[test]
    fn percentiles_match_the_sorted_sample() {
        let mut h = Histogram::default();
        let mut x = 12345u64;
        let mut sample = Vec::new();
        for _ in 0..100_000 {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let ns = 1_000 + (x >> 33) % 10_000_000;
            sample.push(ns);
            h.record(ns);
        }
        sample.sort_unstable();
        for q in [0.5, 0.99, 0.999] {
            let exact = sample[(q * sample.len() as f64).ceil() as usize - 1];
            let got = h.quantile_ns(q).unwrap();
            assert!(
                got >= exact && got - exact <= exact / 16,
                "q {q}: {got} against {exact}"
            );
        }
        assert_eq!(h.summary().unwrap().max_us, *sample.last().unwrap() as f64 / 1e3);
        assert_eq!(Histogram::default().summary(), None);
    }
}
