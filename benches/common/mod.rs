//! What the benchmarks share: the machine they ran on and nearest-rank percentiles.

// Not every benchmark uses every helper.
#![allow(dead_code)]

use std::time::Duration;

/// The q-quantile of sorted samples by nearest rank: the smallest sample with at least q·n
/// samples at or below it (q = 1 is the maximum).
pub fn nearest_rank(sorted: &[Duration], q: f64) -> f64 {
    let n = sorted.len();
    let rank = ((q * n as f64).ceil() as usize).clamp(1, n);
    sorted[rank - 1].as_secs_f64() * 1e6
}

/// The machine a benchmark ran on (temper-bench's probe: CPU model, cores, kernel, load).
pub type Machine = temper_bench::Machine;

/// The machine, probed now, not pinned.
pub fn machine() -> Machine {
    Machine::probe(None)
}
