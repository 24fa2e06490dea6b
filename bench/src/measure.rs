//! The measuring loop and its statistics: every round trip is timed on its own and recorded
//! in an HdrHistogram (3 significant digits); nothing is trimmed.

use std::time::Instant;

use hdrhistogram::Histogram;

use crate::BenchError;

/// One way of doing a request and its reply; the harness times each call.
///
/// An implementation opens everything (services, ports, sockets, buffers) before the first
/// call: a call does the per-message work only, with no allocation.
pub trait RoundTrip {
    /// Request `seq`: write its payload, send it, wait for the reply, read and verify it.
    fn round_trip(&mut self, seq: u64) -> Result<(), BenchError>;

    /// Untimed work before request `seq` (a reset of the peer's state, say).
    fn prepare(&mut self, _seq: u64) -> Result<(), BenchError> {
        Ok(())
    }

    /// Tells the peer to stop after the last round trip.
    fn finish(&mut self) -> Result<(), BenchError> {
        Ok(())
    }
}

/// The highest latency the histogram holds exactly (60 s, ns); longer ones saturate there.
const HIGHEST_NS: u64 = 60_000_000_000;

/// The distribution of one path's round trips, ns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Summary {
    /// Timed round trips.
    pub samples: u64,
    /// Median.
    pub p50: u64,
    /// 90th percentile.
    pub p90: u64,
    /// 99th percentile.
    pub p99: u64,
    /// 99.9th percentile.
    pub p999: u64,
    /// The slowest round trip, exact.
    pub max: u64,
}

impl Summary {
    /// The percentiles of `h` (HdrHistogram's value at each quantile) and the exact `max`.
    /// A percentile is its bucket's highest value, up to 0.1 % above the samples in it, so it
    /// is capped at the exact maximum.
    pub fn of(h: &Histogram<u64>, max: u64) -> Self {
        let at = |q| h.value_at_quantile(q).min(max);
        Self {
            samples: h.len(),
            p50: at(0.5),
            p90: at(0.9),
            p99: at(0.99),
            p999: at(0.999),
            max,
        }
    }

    /// The five statistics in table order (p50, p90, p99, p99.9, max), ns.
    pub fn values(&self) -> [u64; 5] {
        [self.p50, self.p90, self.p99, self.p999, self.max]
    }
}

/// The statistics' names in [`Summary::values`] order.
pub const STAT_NAMES: [&str; 5] = ["p50", "p90", "p99", "p99.9", "max"];

/// An empty histogram of round-trip times.
pub fn histogram() -> Result<Histogram<u64>, BenchError> {
    Histogram::new_with_bounds(1, HIGHEST_NS, 3).map_err(|e| BenchError::Histogram(e.to_string()))
}

/// Runs `warmup` untimed round trips, then `samples` timed ones (seqs continue), then
/// [`RoundTrip::finish`].
pub fn measure(
    rt: &mut (impl RoundTrip + ?Sized),
    warmup: usize,
    samples: usize,
) -> Result<Summary, BenchError> {
    let mut h = histogram()?;
    let mut max = 0;
    let mut seq = 0u64;
    for _ in 0..warmup {
        seq += 1;
        rt.prepare(seq)?;
        rt.round_trip(seq)?;
    }
    for _ in 0..samples {
        seq += 1;
        rt.prepare(seq)?;
        let t = Instant::now();
        rt.round_trip(seq)?;
        let ns = u64::try_from(t.elapsed().as_nanos())
            .unwrap_or(u64::MAX)
            .max(1);
        h.saturating_record(ns);
        max = max.max(ns);
    }
    rt.finish()?;
    Ok(Summary::of(&h, max))
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Counting {
        seqs: Vec<u64>,
        finished: bool,
    }

    impl RoundTrip for Counting {
        fn round_trip(&mut self, seq: u64) -> Result<(), BenchError> {
            self.seqs.push(seq);
            Ok(())
        }
        fn finish(&mut self) -> Result<(), BenchError> {
            self.finished = true;
            Ok(())
        }
    }

    #[test]
    fn measures_every_sample_after_the_warmup_with_fresh_seqs() {
        let mut rt = Counting {
            seqs: Vec::new(),
            finished: false,
        };
        let s = measure(&mut rt, 3, 10).unwrap();
        assert_eq!(s.samples, 10);
        assert_eq!(rt.seqs, (1..=13).collect::<Vec<_>>());
        assert!(rt.finished);
        assert!(s.p50 <= s.p90 && s.p90 <= s.p99 && s.p99 <= s.p999);
        assert!(s.p999 <= s.max && s.max >= 1);
    }

    #[test]
    fn percentiles_come_from_every_sample_untrimmed() {
        let mut h = histogram().unwrap();
        for v in 1..=1000u64 {
            h.record(v * 1000).unwrap();
        }
        let s = Summary::of(&h, 1_000_000);
        assert_eq!(s.samples, 1000);
        // 3 significant digits: each value within 0.1 % of the true percentile.
        for (got, want) in [(s.p50, 500_000), (s.p90, 900_000), (s.p99, 990_000)] {
            assert!(got.abs_diff(want) <= want / 1000, "{got} vs {want}");
        }
        assert!(s.p999.abs_diff(999_000) <= 1000);
        assert_eq!(s.max, 1_000_000);
        // A bucket's highest value never shows above the exact maximum.
        let capped = Summary::of(&h, 999_100);
        assert!(capped.values().iter().all(|&v| v <= 999_100));
    }

    #[test]
    fn prepare_runs_before_every_round_trip_with_its_seq() {
        struct Log(Vec<(char, u64)>);
        impl RoundTrip for Log {
            fn prepare(&mut self, seq: u64) -> Result<(), BenchError> {
                self.0.push(('p', seq));
                Ok(())
            }
            fn round_trip(&mut self, seq: u64) -> Result<(), BenchError> {
                self.0.push(('r', seq));
                Ok(())
            }
        }
        let mut log = Log(Vec::new());
        measure(&mut log, 1, 2).unwrap();
        let want: Vec<(char, u64)> = (1..=3).flat_map(|s| [('p', s), ('r', s)]).collect();
        assert_eq!(log.0, want);
    }

    #[test]
    fn an_error_in_a_round_trip_stops_the_measurement() {
        struct Failing;
        impl RoundTrip for Failing {
            fn round_trip(&mut self, seq: u64) -> Result<(), BenchError> {
                if seq == 5 {
                    return Err(BenchError::Peer("gone".into()));
                }
                Ok(())
            }
        }
        assert!(measure(&mut Failing, 2, 10).is_err());
    }
}
