//! The coin learner process: connect to the rig, run the episodes, report each to the
//! orchestrator.

use std::time::{Duration, Instant};

use anyhow::{Context, anyhow, bail};
use temper_protocol::control::{ActorKind, Phase, Report, ReportTopic};
use temper_runtime::ControlSender;
use temper_runtime::channel::Role;
use temper_runtime::{Actor, ActorArgs, RuntimeError};

use crate::config::CoinLearnerConfig;
use crate::episode::CoinLearner;
use crate::process_rig::{ProcessRig, Timing};
use crate::rig::RigError;

/// An episode that could not finish because of the rig; the message says which and why.
#[derive(Debug, thiserror::Error)]
// The cause is part of the message rather than a chained source, so one line says it all.
#[error("{} episode {episode} (seed {seed}) of run `{run_id}` failed: {cause}", phase_name(*.phase))]
pub struct EpisodeFailed {
    /// The run.
    pub run_id: String,
    /// Training or greedy.
    pub phase: Phase,
    /// Episode index within its phase.
    pub episode: u32,
    /// The episode seed (also its trace id).
    pub seed: u64,
    /// What the rig did.
    pub cause: RigError,
}

fn phase_name(phase: Phase) -> &'static str {
    match phase {
        Phase::Train => "training",
        Phase::Greedy => "greedy",
    }
}

fn interrupted_or(e: RuntimeError) -> anyhow::Error {
    match e {
        RuntimeError::Shutdown => anyhow!("interrupted"),
        // Propagated as is (no added context): a protocol mismatch names both versions itself.
        e => e.into(),
    }
}

fn report(tx: &ControlSender<ReportTopic>, msg: &Report) -> anyhow::Result<()> {
    let delivered = tx.send(msg).map_err(interrupted_or)?;
    if delivered == 0 {
        bail!("no orchestrator receives `control/reports` any more: the report was not delivered");
    }
    Ok(())
}

/// Runs one S1 coin learning run against rig `args.rig`: `episodes` training episodes, then
/// `greedy_episodes` greedy ones, one [`Report::Episode`] each, between `Started` and
/// `Finished`. Exits with an error on a rig fault, a lost orchestrator, or shutdown
/// ("interrupted").
pub fn run(args: &ActorArgs) -> anyhow::Result<()> {
    let config: CoinLearnerConfig = args.parse_config()?;
    let mut learner = CoinLearner::new(config.clone())?;
    let actor = Actor::start(ActorKind::Learner, args)?;
    let timing = Timing {
        connect: config.connect_timeout(),
        reply: config.reply_timeout(),
        spin: config.spin(),
    };
    // The rig first: a learner of another protocol version must fail here, naming both
    // versions, before it touches the orchestrator's services.
    let mut rig = ProcessRig::connect(&actor, timing).map_err(interrupted_or)?;
    let reports = ControlSender::<ReportTopic>::open(&actor, Role::Connect(timing.connect))
        .map_err(interrupted_or)?;
    tracing::info!(run = %config.run_id, rig = actor.rig(), "coin learner connected");

    report(
        &reports,
        &Report::Started {
            run_id: config.run_id.clone(),
            pid: std::process::id(),
        },
    )
    .context("sending Started")?;

    let schedule = [
        (Phase::Train, config.episodes),
        (Phase::Greedy, config.greedy_episodes),
    ];
    let mut sent = 0u32;
    for (phase, count) in schedule {
        for index in 0..count {
            if actor.shutdown_requested() {
                bail!("interrupted");
            }
            let seed = config.episode_seed(phase, index);
            let _span = tracing::info_span!("episode", trace = seed, ?phase, index).entered();
            let record = match learner.episode(&mut rig, phase, index) {
                Ok(r) => r,
                Err(RigError::Interrupted) => bail!("interrupted"),
                Err(cause) => {
                    return Err(EpisodeFailed {
                        run_id: config.run_id.clone(),
                        phase,
                        episode: index,
                        seed,
                        cause,
                    }
                    .into());
                }
            };
            tracing::debug!(
                ending = ?record.ending,
                actions = record.actions,
                episode_return = record.episode_return,
                "episode done"
            );
            report(&reports, &Report::Episode(record))?;
            sent += 1;
        }
    }

    report(
        &reports,
        &Report::Finished {
            run_id: config.run_id.clone(),
            episodes: sent,
        },
    )
    .context("sending Finished")?;
    wait_for_release(&actor);
    Ok(())
}

/// How long a finished learner waits for the orchestrator to release it.
///
/// iceoryx2 0.10 loses the samples of a publisher that is gone before the subscriber has
/// connected to it, so the learner keeps its report publisher until the orchestrator, having
/// journaled `Finished`, sends SIGTERM. Nothing learned is lost to a quick exit. Started by
/// hand with no orchestrator releasing it, the learner leaves after this time.
pub const RELEASE_TIMEOUT: Duration = Duration::from_secs(60);

fn wait_for_release(actor: &Actor) {
    let start = Instant::now();
    while start.elapsed() < RELEASE_TIMEOUT && !actor.shutdown_requested() {
        actor.heartbeat();
        std::thread::sleep(Duration::from_millis(5));
    }
    if !actor.shutdown_requested() {
        tracing::warn!("not released within {RELEASE_TIMEOUT:?} after Finished: leaving");
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rig::{Device, Verdict};

    #[test]
    fn a_failed_episode_says_which_and_carries_the_peer_reason() {
        let e = EpisodeFailed {
            run_id: "r9".into(),
            phase: Phase::Greedy,
            episode: 3,
            seed: 77,
            cause: RigError::Peer {
                device: Device::Arm,
                verdict: Verdict::Refused,
                reason: "target outside the envelope".into(),
            },
        };
        assert_eq!(
            e.to_string(),
            "greedy episode 3 (seed 77) of run `r9` failed: arm refused the goal: target outside the envelope"
        );
    }

    #[test]
    fn shutdown_becomes_interrupted_and_other_errors_pass_unchanged() {
        assert_eq!(
            interrupted_or(RuntimeError::Shutdown).to_string(),
            "interrupted"
        );
        let mismatch = RuntimeError::ProtocolMismatch {
            service: "rig0/scene/reset".into(),
            ours: 2,
            theirs: 1,
        };
        let text = mismatch.to_string();
        assert_eq!(interrupted_or(mismatch).to_string(), text);
    }
}
