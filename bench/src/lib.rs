//! temper-bench: the control-loop latency harness.
//!
//! Every path is a round trip (request with a payload written by the sender and read in
//! full by the receiver, 64 B reply) between two real OS processes: the harness re-executes
//! its own binary as the peer ([`peer`]), in an iceoryx2 domain of its own that it removes
//! afterwards. Paths, all measured in one run ([`path::plan`]):
//! - *floor*: raw iceoryx2 pub-sub ping-pong, busy-poll, spin-then-block, blocking on a WaitSet;
//! - *baselines*: one-process function call, Unix socket with bincode framing, UDP loopback;
//! - *large payloads*: 64 B … 4 MiB and a 640×480 depth frame, an iceoryx2 slice loaned and
//!   written in place, the same slice handed off (header and one byte per page, [`iox`]),
//!   and the same bytes through a Unix socket;
//! - *temper's hops* (given the `temper` binary): the S1 epoch step learner → gripper-driver →
//!   simulator and back ([`s1`]), and one S0 trial through the rig's six actor processes,
//!   broken down per stage from the headers' timestamps ([`s0`], [`s0_stages`]);
//! - *throughput* ([`throughput`]): S1 epochs and S0 trials per second through the processes,
//!   and S1 epochs in one process ([`s1_inprocess`]).
//!
//! Output ([`write`]): `latency.csv` (ns), `throughput.csv`, `latency.md` (µs, with the control loop's
//! targets checked: [`targets`]) and `latency.svg`, with the machine ([`machine`]).
//! `benches/latency.rs` and a `temper bench` subcommand call the same [`main_with`]; temper's
//! own hops plug in at [`path::Transport`] and [`connect`].
//!
//! Dependencies: `iceoryx2` (the transport under test), `temper-runtime` (its `Domain`: the
//! run's prefix and iceoryx2's own dead-node cleanup; its channels for temper's hops),
//! `temper-protocol` (the messages of the S1 step and the S0 trial), `temper-learner` (the S0
//! learner's own `ProcessTrialRig` and `run_trial`, so the bench sends the trial an experiment
//! sends), `temper-gripper-driver` and `temper-simulator` (their pure logic, called directly
//! for the one-process S1 baseline), `serde_json` (actor configurations), `hdrhistogram`
//! (percentiles with a bounded error over every sample, no trimming), `bincode` + `serde` (the
//! socket baselines' framing, the workspace's codec), `plotters` (the SVG, as the
//! orchestrator's plots), `libc` (CPU pinning and the peer's parent-death signal), `thiserror`
//! (the error enum).

#![warn(missing_docs)]

pub mod actor_process;
pub mod breakdown;
pub mod error;
pub mod framing;
pub mod inprocess;
pub mod iox;
pub mod machine;
pub mod measure;
pub mod options;
pub mod path;
pub mod payload;
pub mod peer;
pub mod placement;
pub mod plot;
pub mod report;
pub mod run;
pub mod s0;
pub mod s0_stages;
pub mod s1;
pub mod s1_inprocess;
pub mod socket;
pub mod targets;
pub mod throughput;
pub mod wait_mode;

pub use error::BenchError;
pub use machine::Machine;
pub use measure::{RoundTrip, Summary};
pub use options::Options;
pub use path::{Group, PathSpec, S0Stage, Transport, WaitMode};
pub use peer::serve_if_peer;
pub use report::{Report, Row};
pub use run::{Context, Written, connect, main_with, run, run_paths, write};
pub use throughput::{Through, Throughput, ThroughputSpec, Work};
