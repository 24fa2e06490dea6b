//! What each `temper` command does: run an actor, an experiment, a report, a tool, the bench.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use temper_orchestrator::cluster::agent::{self as cluster_agent, AgentError, AgentOptions};
use temper_orchestrator::deployment::{self, Outcome};
use temper_orchestrator::experiment::Experiment;
use temper_orchestrator::reports;
use temper_runtime::ActorArgs;

use crate::cli::{Command, RecordAction, RigAction};

pub(crate) fn run_command(command: Command) -> anyhow::Result<ExitCode> {
    match command {
        Command::Agent {
            connect,
            name,
            labels,
            rigs,
            lab,
            lease_s,
            work_dir,
            credentials,
            stand_in_record_ms,
            as_protocol_version,
        } => agent(AgentOptions {
            connect,
            work_dir: work_dir
                .unwrap_or_else(|| std::env::temp_dir().join(format!("temper-agent-{name}"))),
            name,
            labels,
            real_rigs: rigs
                .as_deref()
                .map(cluster_agent::read_rigs_file)
                .transpose()?
                .unwrap_or_default(),
            lab,
            lease: temper_protocol::Seconds::new(lease_s)
                .map_err(|e| anyhow::anyhow!("--lease-s: {e}"))?
                .duration(),
            credentials,
            protocol_version: as_protocol_version,
            instance: AgentOptions::new_instance(),
            stand_in: stand_in_record_ms
                .map(|ms| {
                    temper_protocol::Seconds::new(ms / 1000.0)
                        .map(|s| s.duration())
                        .map_err(|e| anyhow::anyhow!("--stand-in-record-ms: {e}"))
                })
                .transpose()?,
        }),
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
            deployment::actor::serve_actor(kind, &args)?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Run {
            experiment,
            out,
            resume,
            record,
        } => {
            let mut exp = match (&experiment, &resume) {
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
            if record && exp.record.is_none() {
                exp.record = Some(Default::default());
            }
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
            let ended = runtime.block_on(deployment::run(&exp, &out, resume.is_some()))?;
            let (outcome, outputs) = (ended.outcome, ended.outputs);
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
        Command::Replay {
            file,
            into: Some(rig),
            domain: Some(domain),
            repeat,
            ..
        } => {
            let played = temper_recorder::replay::into::into_rig(&file, &rig, &domain, repeat)?;
            println!(
                "temper replay: {} recorded frames played into {rig}; {} requests refused",
                played.frames, played.refused
            );
            Ok(ExitCode::SUCCESS)
        }
        Command::Replay {
            file,
            actor,
            rate,
            repeat,
            timeout_s,
            ..
        } => {
            let actor = actor.ok_or_else(|| anyhow::anyhow!("--actor or --into is needed"))?;
            let timeout = temper_protocol::Seconds::new(timeout_s)
                .map_err(|e| anyhow::anyhow!("--timeout-s: {e}"))?
                .duration();
            if !(rate >= 0.0 && rate.is_finite()) {
                anyhow::bail!("--rate {rate}: must be 0 (as fast as it goes) or more");
            }
            let opts = temper_recorder::replay::ReplayOptions {
                file,
                actor,
                rate,
                repeat,
                exe: std::env::current_exe()?,
                timeout,
            };
            let mut each_pass = |pass: &temper_recorder::replay::Pass| {
                if repeat {
                    println!("temper replay {actor}: {pass}");
                }
            };
            Ok(
                match temper_recorder::replay::replay(&opts, &mut each_pass) {
                    Ok(outcome @ temper_recorder::replay::Outcome::Identical { .. }) => {
                        println!("temper replay {actor}: {outcome}");
                        ExitCode::SUCCESS
                    }
                    Ok(outcome) => {
                        println!("temper replay {actor}: {outcome}");
                        ExitCode::from(1)
                    }
                    Err(e) => {
                        eprintln!("temper replay {actor}: {e}");
                        ExitCode::from(2)
                    }
                },
            )
        }
        Command::Record {
            action: RecordAction::Info { file },
        } => {
            print!("{}", temper_recording::info(&file)?);
            Ok(ExitCode::SUCCESS)
        }
        Command::Record {
            action:
                RecordAction::Export {
                    file,
                    topic,
                    csv: _,
                },
        } => {
            let recording = temper_recording::read(&file)?;
            let rows = temper_recording::export_csv(&recording, &topic, std::io::stdout().lock())?;
            eprintln!("temper: {rows} rows of `{topic}`");
            Ok(ExitCode::SUCCESS)
        }
        Command::Report { dir } => {
            let exp = Experiment::load(&dir.join("experiment.toml"))?;
            println!("{}", reports::write_outputs(&dir, &exp)?.tables);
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
            let generated_by =
                temper_orchestrator::tools::fixtures::regeneration_command(out.as_deref());
            let dir = out.unwrap_or_else(|| {
                PathBuf::from(temper_orchestrator::tools::fixtures::DEFAULT_DIR)
            });
            println!("temper: generating the S0 fixtures in {}", dir.display());
            for (built, path) in
                temper_orchestrator::tools::fixtures::write_all(&dir, &generated_by)?
            {
                println!(
                    "  {}",
                    temper_orchestrator::tools::fixtures::summary_line(&built, &path)
                );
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
            let req = temper_orchestrator::tools::capture::CaptureRequest {
                domain: &domain,
                rig: &rig,
                present,
                encoding,
                timeout: std::time::Duration::from_secs(20),
            };
            let (w, h) = temper_orchestrator::tools::capture::capture(&req, &pcd)?;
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
            let checks = temper_orchestrator::tools::rig_check::checks_from(
                &file,
                rig.as_deref(),
                bus.as_deref(),
                port,
            )?;
            let arm = temper_orchestrator::tools::rig_check::arm_check_from(
                &file,
                rig.as_deref(),
                bus.as_deref(),
            )?;
            let mut passed = true;
            for cfg in &checks {
                let report = temper_orchestrator::tools::rig_check::check(cfg);
                print!("{}", report.render());
                passed &= report.passed();
            }
            if let (Some(arm), Some(id)) = (&arm, rig.as_deref()) {
                let report = temper_orchestrator::tools::rig_check::check_egm(id, arm);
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
            print!("{}", temper_orchestrator::record::status::status(&dir)?);
            Ok(ExitCode::SUCCESS)
        }
        Command::DefaultExperiment { name } => {
            let name = name.as_deref().unwrap_or("papers");
            match temper_orchestrator::experiment::BUILT_IN
                .iter()
                .find(|(n, _)| *n == name)
            {
                Some((_, text)) => {
                    print!("{text}");
                    Ok(ExitCode::SUCCESS)
                }
                None => anyhow::bail!(
                    "no built-in experiment `{name}`: there are {}",
                    temper_orchestrator::experiment::BUILT_IN
                        .map(|(n, _)| n)
                        .join(", ")
                ),
            }
        }
    }
}

/// `temper agent`: exit 0 on SIGINT or SIGTERM, 2 when the orchestrator refused this host.
fn agent(opts: AgentOptions) -> anyhow::Result<ExitCode> {
    temper_cluster::settings::check_name(&opts.name).map_err(|e| anyhow::anyhow!("--name {e}"))?;
    temper_cluster::settings::check_name(&opts.lab).map_err(|e| anyhow::anyhow!("--lab {e}"))?;
    if let Some(e) = opts.connect.iter().find(|e| e.is_unspecified()) {
        anyhow::bail!("--connect {e}: an agent dials the orchestrator's own address, not 0.0.0.0");
    }
    // zenoh needs tokio's multi-thread scheduler; one worker is enough for an agent.
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()?;
    match runtime.block_on(cluster_agent::run(opts)) {
        Ok(()) => Ok(ExitCode::SUCCESS),
        Err(e @ AgentError::Refused { .. }) => {
            eprintln!("temper: error: {e}");
            Ok(ExitCode::from(2))
        }
        Err(AgentError::Cluster(e)) => Err(e),
    }
}
