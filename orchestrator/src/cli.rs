//! The `temper` command line.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use clap::{Parser, Subcommand};
use temper_protocol::PROTOCOL_VERSION;
use temper_protocol::control::ActorKind;
use temper_runtime::ActorArgs;
use temper_runtime::shutdown::Shutdown;

use crate::deployment::{self, Outcome};
use crate::experiment::Experiment;
use crate::report;

/// temper: many grasp learners on pooled simulated or real rigs, over zero-copy iceoryx2.
#[derive(Debug, Parser)]
#[command(name = "temper", version)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run an experiment file (or, without one, the embedded default: the S1 paper experiment).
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
    /// Regenerate the S0 reproduction fixtures (SPEC §2: exactly 84 / 116 / 92 grasp pairs for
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
    /// Run one actor process (the orchestrator starts these; a lab host may start them by hand).
    Actor {
        /// Which actor: simulator, gripper-driver, arm-driver, camera, perception,
        /// grasp-planning or learner.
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
enum RigAction {
    /// Ping every servo, read its position and load, switch the torque on, move each servo a
    /// few degrees within its limits and back, switch the torque off; print one line per check
    /// and PASS or FAIL (exit status 1).
    Check {
        /// A bus file (TOML): `[bus]` port, baud, protocol; `[[servos]]` id, name,
        /// limits = [min, max] in counts; optional move_counts, tolerance_counts,
        /// move_timeout_s. With --rig: an experiment file, whose real rig's sections give the
        /// buses, servos and limits.
        file: PathBuf,
        /// Check this real rig of the experiment FILE (every bus it has: S1's gripper; S0's
        /// arm, then its gripper).
        #[arg(long)]
        rig: Option<String>,
        /// With --rig: check only this bus, `gripper` or `arm`.
        #[arg(long, requires = "rig")]
        bus: Option<String>,
        /// Use this port instead of the file's (e.g. an emulated bus's /dev/pts/N); with
        /// --rig, for a rig with one bus or with --bus.
        #[arg(long)]
        port: Option<String>,
    },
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
    temper_runtime::logging::init();
    match run_command(cli.command) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("temper: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run_actor(kind: ActorKind, args: &ActorArgs) -> anyhow::Result<()> {
    match kind {
        ActorKind::Simulator => temper_simulator::run(args),
        ActorKind::GripperDriver => temper_gripper_driver::run(args),
        ActorKind::ArmDriver => temper_arm_driver::run(args),
        ActorKind::Camera => temper_camera::run(args),
        ActorKind::Learner => temper_learner::run(args),
        ActorKind::Perception => temper_perception::run(args),
        ActorKind::GraspPlanning => temper_grasp_planning::run(args),
        ActorKind::Orchestrator => {
            anyhow::bail!("`orchestrator` is the control plane, not an actor: use `temper run`")
        }
    }
}

fn run_command(command: Command) -> anyhow::Result<ExitCode> {
    match command {
        Command::Actor {
            kind,
            domain,
            rig,
            config,
            spin_us,
            as_protocol_version,
        } => {
            let args = ActorArgs {
                domain,
                rig,
                config,
                protocol_version: as_protocol_version,
                spin: Duration::from_micros(spin_us),
            };
            // Handlers first, so a stop request is seen however early it comes.
            let _ = Shutdown::install();
            match run_actor(kind, &args) {
                // Stopped by SIGINT/SIGTERM, possibly in the middle of starting: a clean stop.
                Err(e) if Shutdown::signalled() => {
                    tracing::info!("{kind} of {} stopped: {e:#}", args.rig);
                    Ok(ExitCode::SUCCESS)
                }
                result => {
                    result.map_err(|e| e.context(format!("actor {kind} of {}", args.rig)))?;
                    Ok(ExitCode::SUCCESS)
                }
            }
        }
        Command::Run {
            experiment,
            out,
            resume,
        } => {
            let exp = match (&experiment, &resume) {
                // A name that is not a file: a built-in experiment (`temper run impulsiveness-sweep`).
                (Some(path), _) if !path.exists() => {
                    match path.to_str().and_then(Experiment::built_in) {
                        Some(e) => e,
                        None => Experiment::load(path)?,
                    }
                }
                (Some(path), _) => Experiment::load(path)?,
                (None, Some(dir)) => Experiment::load(&dir.join("experiment.toml"))?,
                (None, None) => Experiment::default_experiment(),
            };
            let out = resume
                .clone()
                .or(out)
                .or_else(|| exp.output.clone())
                .unwrap_or_else(|| deployment::default_output(&exp));
            let what = match (&experiment, &resume) {
                (Some(p), _) => p.display().to_string(),
                (None, Some(d)) => d.join("experiment.toml").display().to_string(),
                (None, None) => "the embedded default experiment".to_string(),
            };
            println!(
                "temper: running {what} ({}), outputs in {}",
                exp.name,
                out.display()
            );
            let runtime = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()?;
            let outcome = runtime.block_on(deployment::run(&exp, &out, resume.is_some()))?;
            let outputs = report::write_outputs(&out, &exp)?;
            println!("\n{}", outputs.tables);
            println!("outputs: {}", out.display());
            for f in &outputs.files {
                println!("  {}", out.join(f).display());
            }
            Ok(match outcome {
                Outcome::Complete => ExitCode::SUCCESS,
                Outcome::Failed(why) => {
                    eprintln!("temper: the experiment failed: {why}");
                    ExitCode::FAILURE
                }
                Outcome::Interrupted => {
                    eprintln!(
                        "temper: interrupted; every process stopped, the journal keeps what finished"
                    );
                    ExitCode::from(130)
                }
            })
        }
        Command::Report { dir } => {
            let exp = Experiment::load(&dir.join("experiment.toml"))?;
            println!("{}", report::write_outputs(&dir, &exp)?.tables);
            Ok(ExitCode::SUCCESS)
        }
        Command::Perceive { file } => {
            let pcd = temper_perception::pcd::read_pcd_file(&file)?;
            let c = &pcd.cloud;
            let scene = temper_perception::perceive(
                c.points(),
                c.width(),
                c.height(),
                &temper_perception::PerceptionConfig::default(),
            )
            .map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))?;
            println!(
                "{}: {}×{} points ({:?})",
                file.display(),
                c.width(),
                c.height(),
                pcd.encoding
            );
            print!("{}", temper_perception::describe(&scene));
            Ok(ExitCode::SUCCESS)
        }
        Command::Fixtures { out } => {
            let generated_by = crate::fixtures::regeneration_command(out.as_deref());
            let dir = out.unwrap_or_else(|| PathBuf::from(crate::fixtures::DEFAULT_DIR));
            println!("temper: generating the S0 fixtures in {}", dir.display());
            for (built, path) in crate::fixtures::write_all(&dir, &generated_by)? {
                println!("  {}", crate::fixtures::summary_line(&built, &path));
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Capture {
            pcd,
            domain,
            rig,
            present,
            encoding,
        } => {
            let encoding = match encoding.as_str() {
                "ascii" => temper_perception::pcd::DataEncoding::Ascii,
                "binary" => temper_perception::pcd::DataEncoding::Binary,
                "binary-compressed" => temper_perception::pcd::DataEncoding::BinaryCompressed,
                other => anyhow::bail!(
                    "unknown PCD encoding `{other}`: use ascii, binary or binary-compressed"
                ),
            };
            let present = match present.as_deref() {
                None => None,
                Some(name) => Some((
                    temper_protocol::s0_world::ObjectKind::ALL
                        .into_iter()
                        .find(|k| k.name() == name)
                        .ok_or_else(|| {
                            anyhow::anyhow!("unknown object `{name}`: use cube, pin or ball")
                        })?,
                    1,
                )),
            };
            let req = crate::capture::CaptureRequest {
                domain: &domain,
                rig: &rig,
                present,
                encoding,
                timeout: std::time::Duration::from_secs(20),
            };
            let (w, h) = crate::capture::capture(&req, &pcd)?;
            println!("wrote a {w}×{h} frame of {rig} to {}", pcd.display());
            Ok(ExitCode::SUCCESS)
        }
        Command::Cleanup => {
            let n = deployment::clean_stale_domains();
            println!("removed {n} leftover iceoryx2 file(s) of crashed runs");
            Ok(ExitCode::SUCCESS)
        }
        Command::Rig {
            action:
                RigAction::Check {
                    file,
                    rig,
                    bus,
                    port,
                },
        } => {
            let checks =
                crate::rig_check::checks_from(&file, rig.as_deref(), bus.as_deref(), port)?;
            let mut passed = true;
            for cfg in &checks {
                let report = crate::rig_check::check(cfg);
                print!("{}", report.render());
                passed &= report.passed();
            }
            Ok(if passed {
                ExitCode::SUCCESS
            } else {
                ExitCode::FAILURE
            })
        }
        Command::Bench { args } => {
            let temper = std::env::current_exe()?;
            Ok(temper_bench::main_with(
                args,
                PathBuf::from("results/bench-latency"),
                Some(temper),
            ))
        }
        Command::Status { dir } => {
            print!("{}", crate::status::status(&dir)?);
            Ok(ExitCode::SUCCESS)
        }
        Command::DefaultExperiment { name } => {
            let name = name.as_deref().unwrap_or("papers");
            match crate::experiment::BUILT_IN.iter().find(|(n, _)| *n == name) {
                Some((_, text)) => {
                    print!("{text}");
                    Ok(ExitCode::SUCCESS)
                }
                None => anyhow::bail!(
                    "no built-in experiment `{name}`: there are {}",
                    crate::experiment::BUILT_IN.map(|(n, _)| n).join(", ")
                ),
            }
        }
    }
}
