//! The latency run without the `temper` package (`cargo run --release -p temper-bench
//! --example latency -- [--quick] [--pin]`): the same entry point as `benches/latency.rs`,
//! for a build that skips the orchestrator and the actors.

use std::process::ExitCode;

fn main() -> ExitCode {
    let default_out =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/bench-latency");
    temper_bench::main_with(std::env::args().skip(1), default_out, None)
}
