//! Control-loop latency (`cargo bench --bench latency [-- --quick] [-- --pin]`): the iceoryx2
//! floor in three wait modes, the one-process, Unix-socket and UDP baselines, large payloads
//! loaned in place (written and read, or only handed off) against copied through a socket,
//! temper's S1 step and S0 trial (per stage) through `temper actor` processes, and S1 / S0
//! throughput against one process, all in one run, every path between real processes (this
//! binary re-executes itself as the peer).
//!
//! The harness is the `temper-bench` crate; this is its thin entry point. Results go to
//! `target/bench-latency/` (`--out DIR` or `TEMPER_BENCH_OUT` to change): `latency.csv`,
//! `throughput.csv`, `latency.md` (with the control-loop targets checked) and `latency.svg`, with the
//! machine they ran on.

use std::process::ExitCode;

fn main() -> ExitCode {
    let default_out = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench-latency");
    // Cargo builds the `temper` binary for benches: temper's hops run through its actors.
    let temper = std::path::PathBuf::from(env!("CARGO_BIN_EXE_temper"));
    temper_bench::main_with(std::env::args().skip(1), default_out, Some(temper))
}
