//! The `temper` command line: its commands and their options (clap). What each command does
//! is in `commands`.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use temper_protocol::PROTOCOL_VERSION;
use temper_protocol::control::ActorKind;

/// temper: many grasp learners on pooled simulated or real rigs, over zero-copy iceoryx2.
#[derive(Debug, Parser)]
#[command(name = "temper", version)]
pub(crate) struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
pub(crate) enum Command {
    /// Run an experiment file (or, without one, the embedded default: both papers, S0 then S1).
    Run {
        /// The experiment TOML file, or a built-in experiment's name (`impulsiveness-sweep`).
        experiment: Option<PathBuf>,
        /// Output folder (default: the file's `output`, else results/<name>-<UTC time>).
        #[arg(long, conflicts_with = "resume")]
        out: Option<PathBuf>,
        /// Take up the experiment in this folder again: finished runs are skipped, the rest
        /// run; with an experiment file, runs it adds (more seeds, grid points) run too.
        #[arg(long, value_name = "DIR")]
        resume: Option<PathBuf>,
        /// Record every message between each rig's actors into
        /// `<out>/recordings/<rig>/<run>.mcap` (the file's `[record]` with its defaults, if it
        /// has none).
        #[arg(long)]
        record: bool,
    },
    /// Rewrite summary.csv, the figures and report.md of a finished run from its journal.
    Report {
        /// The run's output folder.
        dir: PathBuf,
    },
    /// Find the table and the objects in an organized PCD file (PCL's ascii, binary or
    /// binary_compressed), as S0 perception does, and print them in the table frame.
    Perceive {
        /// The PCD file.
        file: PathBuf,
    },
    /// Regenerate the S0 reproduction fixtures (science §2.7: exactly 84 / 116 / 92 grasp pairs for
    /// cube / pin / ball) by rendering, perceiving and planning each object in this process.
    Fixtures {
        /// Output folder (default: fixtures/, run from the repository root).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Take one depth frame from a running rig's camera and write it as a PCD file.
    Capture {
        /// The PCD file to write.
        #[arg(long)]
        pcd: PathBuf,
        /// The deployment's iceoryx2 domain (as its actors were started with).
        #[arg(long)]
        domain: String,
        /// The rig.
        #[arg(long, default_value = "rig0")]
        rig: String,
        /// On a sim rig, present this object first: cube, pin or ball.
        #[arg(long)]
        present: Option<String>,
        /// PCD encoding: ascii, binary or binary-compressed (PCL's default for organized clouds).
        #[arg(long, default_value = "binary-compressed")]
        encoding: String,
    },
    /// Show a running or finished experiment: runs done, in flight and queued; rigs; failures.
    Status {
        /// The experiment's output folder.
        dir: PathBuf,
    },
    /// Remove the shared-memory leftovers of crashed runs (every `temper run` does this first).
    Cleanup,
    /// Measure this machine's control-loop latency (the `cargo bench --bench latency` report):
    /// `temper bench [--quick] [--pin] [--out DIR] [--spin-us N] [PATH-FILTER]`.
    Bench {
        /// The benchmark's options, passed on.
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
    /// Replay one actor from a recording: start it as a real process in a fresh domain, feed
    /// it the recorded inputs in recorded order, compare each output with the recorded one.
    /// Exit 0: byte-identical; 1: the first difference is printed; 2: no replay was made.
    Replay {
        /// The MCAP file.
        file: PathBuf,
        /// perception, grasp-planning, learner, gripper-driver or arm-driver.
        #[arg(long, value_parser = parse_kind, required_unless_present = "into")]
        actor: Option<ActorKind>,
        /// Instead: play the recorded depth frames into this live rig in place of its camera
        /// (each frame request answered with the next recorded frame), until Ctrl-C.
        #[arg(long, requires = "domain", conflicts_with = "actor")]
        into: Option<String>,
        /// With --into: the live rig's iceoryx2 domain.
        #[arg(long)]
        domain: Option<String>,
        /// 1 = the recorded pace, 2 = twice as fast, 0 = as fast as the actor answers.
        #[arg(long, default_value_t = 0.0)]
        rate: f64,
        /// Replay again and again until Ctrl-C (a fresh actor each pass).
        #[arg(long = "loop")]
        repeat: bool,
        /// The longest wait for one output, s.
        #[arg(long, default_value_t = 30.0)]
        timeout_s: f64,
    },
    /// Look into a recording (`<out>/recordings/<rig>/<run>.mcap`).
    Record {
        #[command(subcommand)]
        action: RecordAction,
    },
    /// Check a rig's Dynamixel bus before an experiment.
    Rig {
        #[command(subcommand)]
        action: RigAction,
    },
    /// Print the embedded default experiment file, or the built-in experiment NAME
    /// (`papers`, `impulsiveness-sweep`).
    DefaultExperiment {
        /// A built-in experiment's name.
        name: Option<String>,
    },
    /// Serve a lab's orchestrator on this host: register, then start the processes it asks
    /// for (their control loops stay on this host), until SIGINT or SIGTERM.
    Agent {
        /// The orchestrator's endpoint, `tcp/<ip>:<port>` (its `[cluster] listen`); repeat for
        /// several.
        #[arg(long, required = true, value_parser = parse_endpoint)]
        connect: Vec<temper_cluster::Endpoint>,
        /// This host's name in the lab (what rigs' `host = "…"` names).
        #[arg(long)]
        name: String,
        /// What this host offers, comma-separated (`sim,cyton`): rigs with `labels` go to a
        /// host that has them all.
        #[arg(long, value_delimiter = ',')]
        labels: Vec<String>,
        /// The real rigs wired to this host: a TOML file of `[[rigs]]` tables, each with the
        /// `id` the experiment's `kind = "real"` rig has (its `host` names this agent).
        #[arg(long)]
        rigs: Option<PathBuf>,
        /// The lab's name (the experiment's `[cluster] lab`).
        #[arg(long, default_value = "temper")]
        lab: String,
        /// The link lease, s: the orchestrator unheard of this long is gone, and what this
        /// agent started is stopped.
        #[arg(long, default_value_t = 1.0)]
        lease_s: f64,
        /// Where the files of the processes it runs are kept (default: a folder under the
        /// temporary directory, named for the host).
        #[arg(long)]
        work_dir: Option<PathBuf>,
        /// The lab's credentials file (`user:password` lines; the first is this agent's), as
        /// the experiment's `[cluster] credentials` names it on the orchestrator's host.
        #[arg(long)]
        credentials: Option<PathBuf>,
        /// Benchmarks only: start no process, and play each one the orchestrator asks for with
        /// a stand-in (rig actors that only send heartbeats, self-tests that pass, coin
        /// learners that send a synthetic episode every this many ms).
        #[arg(long)]
        stand_in_record_ms: Option<f64>,
        /// Claim another protocol version, as a build of other sources would (interop tests).
        #[arg(long, hide = true, default_value_t = PROTOCOL_VERSION)]
        as_protocol_version: u32,
    },
    /// Run one actor process (the orchestrator starts these; a lab host may start them by hand).
    Actor {
        /// Which actor: simulator, gripper-driver, arm-driver, camera, perception,
        /// grasp-planning, learner or presenter.
        #[arg(value_parser = parse_kind)]
        kind: ActorKind,
        /// The iceoryx2 domain (prefix) of the deployment.
        #[arg(long)]
        domain: String,
        /// The rig this actor belongs to, or the rig a learner drives.
        #[arg(long)]
        rig: String,
        /// The actor's configuration as JSON (default: its defaults).
        #[arg(long)]
        config: Option<String>,
        /// Spin this many µs on an input before blocking (in the serving loop and on peers'
        /// replies): lower latency for a control loop, at the price of a busy core.
        #[arg(long, default_value_t = 0)]
        spin_us: u64,
        /// Speak another protocol version, as a build of other sources would (interop tests).
        #[arg(long, hide = true, default_value_t = PROTOCOL_VERSION)]
        as_protocol_version: u32,
    },
}

#[derive(Debug, Subcommand)]
pub(crate) enum RecordAction {
    /// Channels, message counts, time span, lost samples, and whether the file was cut off.
    Info {
        /// The MCAP file.
        file: PathBuf,
    },
    /// Write a JSON channel's numeric fields as CSV on stdout (one row per message).
    Export {
        /// The MCAP file.
        file: PathBuf,
        /// The channel (`arm/s0_status`, `gripper/status`, `learner/reports`).
        #[arg(long)]
        topic: String,
        /// CSV output (the one format there is; say it, so a later one can be added).
        #[arg(long, required = true)]
        csv: bool,
    },
}

#[derive(Debug, Subcommand)]
pub(crate) enum RigAction {
    /// Ping every servo, read its position and load, switch the torque on, move each servo a
    /// few degrees within its limits and back, switch the torque off; print one line per check
    /// and PASS or FAIL (exit status 1).
    Check {
        /// A bus file (TOML): `[bus]` port, baud, protocol; `[[servos]]` id, name,
        /// limits = [min, max] in counts; optional move_counts, tolerance_counts,
        /// move_timeout_s. With --rig: an experiment file, whose real rig's sections give the
        /// buses, servos and limits.
        file: PathBuf,
        /// Check this real rig of the experiment FILE (every bus it has: S1's gripper, then
        /// its IRB 140 over EGM; S0's arm, then its gripper).
        #[arg(long)]
        rig: Option<String>,
        /// With --rig: check only this bus, `gripper` or `arm` (S1's arm: its EGM link).
        #[arg(long, requires = "rig")]
        bus: Option<String>,
        /// Use this port instead of the file's (e.g. an emulated bus's /dev/pts/N); with
        /// --rig, for a rig with one bus or with --bus.
        #[arg(long)]
        port: Option<String>,
    },
}

fn parse_endpoint(s: &str) -> Result<temper_cluster::Endpoint, String> {
    s.parse()
        .map_err(|e: temper_cluster::EndpointError| e.to_string())
}

fn parse_kind(name: &str) -> Result<ActorKind, String> {
    ActorKind::from_name(name).ok_or_else(|| {
        let names: Vec<&str> = ActorKind::STARTABLE.iter().map(|k| k.name()).collect();
        format!("unknown actor `{name}`; one of: {}", names.join(", "))
    })
}

/// The binary's entry point.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    temper_runtime::logging::init_with(temper_cluster::refusals::layer());
    match crate::commands::run_command(cli.command) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("temper: error: {}", told_once(&e));
            ExitCode::FAILURE
        }
    }
}

/// The error and its causes, each told once: many errors print their source in their own
/// message (`"grasp pair: {0}"`), so a cause whose text is already there is not repeated.
pub(crate) fn told_once(e: &anyhow::Error) -> String {
    let mut told = e.to_string();
    for cause in e.chain().skip(1) {
        let cause = cause.to_string();
        if !told.contains(&cause) {
            told.push_str(": ");
            told.push_str(&cause);
        }
    }
    told
}

#[cfg(test)]
mod tests {
    use super::told_once;

    #[derive(Debug, thiserror::Error)]
    enum Outer {
        #[error("grasp pair: {0}")]
        Pair(#[from] Inner),
        #[error("grasp pair")]
        Bare(#[source] Inner),
    }

    #[derive(Debug, thiserror::Error)]
    #[error("width 9 cm exceeds the aperture")]
    struct Inner;

    #[test]
    fn a_cause_the_message_already_holds_is_told_once_and_one_it_does_not_is_told() {
        let e = anyhow::Error::from(Outer::Pair(Inner)).context("trial 3");
        assert_eq!(
            told_once(&e),
            "trial 3: grasp pair: width 9 cm exceeds the aperture"
        );
        let e = anyhow::Error::from(Outer::Bare(Inner));
        assert_eq!(told_once(&e), "grasp pair: width 9 cm exceeds the aperture");
    }
}
