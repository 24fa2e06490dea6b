//! The coin learner process: connect to the S1 rig, run the episodes, report each to the
//! orchestrator.

use anyhow::{Context, bail};
use temper_coin::{CoinLearner, CoinState};
use temper_protocol::control::{ActorKind, Phase, Report};
use temper_runtime::{Actor, ActorArgs};

use super::config::CoinLearnerConfig;
use super::process_rig::ProcessRig;
use crate::reporting::{
    Reports, checkpoint_and_report, interrupted_or, report, report_aborted, restore,
    wait_for_release, yield_lease,
};
use crate::rig_error::RigError;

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

/// Runs one S1 coin learning run against rig `args.rig`: `episodes` training episodes, then
/// `greedy_episodes` greedy ones, one [`Report::Episode`] each, between `Started` and
/// `Finished`. With a checkpoint it goes on from there; when the lease is used up first it
/// reports `Yielded` instead of `Finished`. Exits with an error on a rig fault, a lost
/// orchestrator, or shutdown ("interrupted").
pub(crate) fn run(args: &ActorArgs, config: CoinLearnerConfig) -> anyhow::Result<()> {
    config.validate()?;
    let total = config.episodes + config.greedy_episodes;
    let (mut learner, mut sent) = match restore::<CoinState>(&config.lease, &config.run_id)? {
        Some((records, _)) if records > total => bail!(
            "the checkpoint of run `{}` holds {records} episodes, more than its {total}",
            config.run_id
        ),
        Some((records, state)) => (CoinLearner::restore(config.params(), state)?, records),
        None => (CoinLearner::new(config.params())?, 0),
    };
    let actor = Actor::start(ActorKind::Learner, args)?;
    let timing = config.timing();
    // The rig first: a learner of another protocol version must fail here, naming both
    // versions, before it touches the orchestrator's services.
    let mut rig = ProcessRig::connect(&actor, timing).map_err(interrupted_or)?;
    let reports =
        Reports::open(&actor, timing.connect, args.config.as_deref()).map_err(interrupted_or)?;
    tracing::info!(run = %config.run_id, rig = actor.rig(), from = sent, "coin learner connected");

    report(
        &reports,
        &Report::Started {
            run_id: config.run_id.clone(),
            pid: std::process::id(),
        },
    )
    .context("sending Started")?;

    let mut lease = config.lease.start();
    while sent < total {
        if actor.shutdown_requested() {
            bail!("interrupted");
        }
        if lease.used_up() {
            return yield_lease(&actor, &reports, &config.run_id, sent);
        }
        let (phase, index) = match sent.checked_sub(config.episodes) {
            None => (Phase::Train, sent),
            Some(greedy) => (Phase::Greedy, greedy),
        };
        let seed = learner.params().episode_seed(phase, index);
        let _span = tracing::info_span!("episode", trace = seed, ?phase, index).entered();
        let record = match learner.episode(&mut rig, phase, index) {
            Ok(r) => r,
            Err(RigError::Interrupted) => bail!("interrupted"),
            Err(cause) => {
                let failed = EpisodeFailed {
                    run_id: config.run_id.clone(),
                    phase,
                    episode: index,
                    seed,
                    cause,
                };
                report_aborted(&reports, &config.run_id, &failed);
                return Err(failed.into());
            }
        };
        tracing::debug!(
            ending = ?record.ending,
            actions = record.actions,
            episode_return = record.episode_return,
            "episode done"
        );
        sent += 1;
        lease.served_one();
        checkpoint_and_report(
            &reports,
            &config.lease,
            &config.run_id,
            sent,
            Report::Episode(record),
            &learner.state(),
        )?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rig_error::{Declined, Device};

    #[test]
    fn a_failed_episode_says_which_and_carries_the_peer_reason() {
        let e = EpisodeFailed {
            run_id: "r9".into(),
            phase: Phase::Greedy,
            episode: 3,
            seed: 77,
            cause: RigError::Peer {
                device: Device::Arm,
                declined: Declined::Refused,
                reason: "target outside the envelope".into(),
            },
        };
        assert_eq!(
            e.to_string(),
            "greedy episode 3 (seed 77) of run `r9` failed: arm refused the goal: target outside the envelope"
        );
    }
}
