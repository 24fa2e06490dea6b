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

/// CPU model, logical cores and kernel, from /proc (and "unknown" where that is unreadable).
pub struct Machine {
    /// The CPU model.
    pub cpu: String,
    /// Logical cores on the machine.
    pub cores: usize,
    /// Cores this process may use.
    pub usable_cores: usize,
    /// The kernel release.
    pub kernel: String,
    /// /proc/loadavg's 1-, 5- and 15-minute load when the benchmark started: other work on a
    /// shared machine shows in the tail.
    pub load: String,
}

impl Machine {
    /// Reads it all from /proc.
    pub fn probe() -> Self {
        let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
        let cpu = cpuinfo
            .lines()
            .find_map(|l| l.strip_prefix("model name")?.split_once(':'))
            .map_or_else(|| "unknown".to_owned(), |(_, v)| v.trim().to_owned());
        let cores = cpuinfo
            .lines()
            .filter(|l| l.split(':').next().is_some_and(|k| k.trim() == "processor"))
            .count();
        let usable_cores = std::thread::available_parallelism().map_or(0, usize::from);
        let kernel = std::fs::read_to_string("/proc/sys/kernel/osrelease")
            .map_or_else(|_| "unknown".to_owned(), |s| s.trim().to_owned());
        let load = std::fs::read_to_string("/proc/loadavg").map_or_else(
            |_| "unknown".to_owned(),
            |s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "),
        );
        Self {
            cpu,
            cores,
            usable_cores,
            kernel,
            load,
        }
    }
}
