//! The graspability learner process: connect to the S0 rig, get the object's grasp pairs, run
//! trials until a verdict, report each to the orchestrator.

use anyhow::{Context, bail};
use temper_protocol::control::{ActorKind, Report};
use temper_runtime::{Actor, ActorArgs};

use crate::reporting::{
    Reports, checkpoint_and_report, interrupted_or, report, report_aborted, restore,
    wait_for_release, yield_lease,
};
use temper_graspability::{GraspabilityLearner, TrialError, TrialRig, Verdict};

use super::config::GraspabilityConfig;
use super::process_rig::{PairsError, ProcessTrialRig};

/// A trial the rig could not run; the message says which and why. The trial stays pending:
/// the orchestrator can rerun it with the same seed.
#[derive(Debug, thiserror::Error)]
#[error("trial {trial} (seed {seed}, pair {pair}) of run `{run_id}` aborted: {cause}")]
pub struct TrialAborted {
    /// The run.
    pub run_id: String,
    /// 1-based trial number.
    pub trial: u32,
    /// The trial seed (also its trace id).
    pub seed: u64,
    /// The grasp pair tried.
    pub pair: usize,
    /// What the rig did.
    pub cause: String,
}

/// Runs one S0 graspability run against rig `args.rig`: the object's pairs from grasp
/// planning, then trials until a verdict, one [`Report::Trial`] each, between `Started` and
/// `Finished`; with a checkpoint it goes on from there, and a lease used up first ends with
/// `Yielded`. Exits with an error when grasp planning gives no pairs, on an aborted trial,
/// at `max_trials`, on a lost orchestrator, or on shutdown ("interrupted").
pub(crate) fn run(args: &ActorArgs, config: GraspabilityConfig) -> anyhow::Result<()> {
    config.validate()?;
    let actor = Actor::start(ActorKind::Learner, args)?;
    let timing = config.timing();
    // The rig first: a learner of another protocol version must fail here, naming both
    // versions, before it touches the orchestrator's services.
    let mut rig = ProcessTrialRig::connect(&actor, timing, config.object, config.on_table_max_m)
        .map_err(interrupted_or)?;
    let reports =
        Reports::open(&actor, timing.connect, args.config.as_deref()).map_err(interrupted_or)?;
    let n = match rig.load_pairs(config.pair_source, config.planning_seed()) {
        Ok(n) => n,
        Err(PairsError::Interrupted) => bail!("interrupted"),
        Err(PairsError::Aborted(why)) => {
            bail!(
                "run `{}` has no grasp pairs to learn over: {why}",
                config.run_id
            )
        }
        Err(PairsError::Reply(why)) => {
            bail!(
                "run `{}` has no grasp pairs to learn over: {why}",
                config.run_id
            )
        }
    };
    let mut learner = match restore::<GraspabilityLearner>(&config.lease, &config.run_id)? {
        Some((_, l)) if l.pairs() != n || l.config() != &config.learner => bail!(
            "the checkpoint of run `{}` is of another run ({} pairs, {}) than this one \
             ({n} pairs, {})",
            config.run_id,
            l.pairs(),
            l.config().method.label(),
            config.learner.method.label()
        ),
        Some((_, l)) => l,
        None => GraspabilityLearner::new(config.learner.clone(), n)?,
    };
    tracing::info!(
        run = %config.run_id,
        rig = actor.rig(),
        object = config.object.name(),
        pairs = n,
        method = config.learner.method.label(),
        "graspability learner connected"
    );
    report(
        &reports,
        &Report::Started {
            run_id: config.run_id.clone(),
            pid: std::process::id(),
        },
    )
    .context("sending Started")?;

    let Some(verdict) = run_trials(&actor, &config, &mut learner, &mut rig, &reports)? else {
        return yield_lease(&actor, &reports, &config.run_id, learner.trials());
    };
    tracing::info!(
        ?verdict,
        trials = learner.trials(),
        "graspability run ended"
    );
    report(
        &reports,
        &Report::Finished {
            run_id: config.run_id.clone(),
            episodes: learner.trials(),
        },
    )
    .context("sending Finished")?;
    wait_for_release(&actor);
    Ok(())
}

/// The reference trial loop over the rig, each record checkpointed and reported before the
/// next trial starts; None when the lease is used up before a verdict.
fn run_trials(
    actor: &Actor,
    config: &GraspabilityConfig,
    learner: &mut GraspabilityLearner,
    rig: &mut ProcessTrialRig<'_>,
    reports: &Reports,
) -> anyhow::Result<Option<Verdict>> {
    let mut lease = config.lease.start();
    loop {
        if actor.shutdown_requested() {
            bail!("interrupted");
        }
        if learner.verdict().is_none() && lease.used_up() {
            return Ok(None);
        }
        if learner.verdict().is_none() && learner.trials() >= config.max_trials {
            bail!(
                "run `{}` reached max_trials = {} without a verdict (f = {:.4}, {} pairs left)",
                config.run_id,
                config.max_trials,
                learner.frustration(),
                learner.queue().len()
            );
        }
        let Some(req) = learner.next_trial() else {
            break;
        };
        let _span = tracing::info_span!("trial", trace = req.seed, trial = req.trial).entered();
        // The rig numbers the trial's seqs from its 0-based index.
        rig.set_trial_index(u64::from(req.trial) - 1);
        let outcome = match rig.execute(req.pair, req.action, req.seed) {
            Ok(o) => o,
            Err(TrialError::Interrupted) => bail!("interrupted"),
            Err(TrialError::Aborted(cause)) => {
                let aborted = TrialAborted {
                    run_id: config.run_id.clone(),
                    trial: req.trial,
                    seed: req.seed,
                    pair: req.pair,
                    cause,
                };
                report_aborted(reports, &config.run_id, &aborted);
                return Err(aborted.into());
            }
        };
        let record = learner.record(outcome)?;
        tracing::debug!(
            success = record.success,
            ov_cm = record.ov_cm,
            f = record.f,
            decision = ?record.decision,
            "trial done"
        );
        lease.served_one();
        checkpoint_and_report(
            reports,
            &config.lease,
            &config.run_id,
            learner.trials(),
            Report::Trial {
                run_id: config.run_id.clone(),
                record,
            },
            learner,
        )?;
    }
    learner
        .verdict()
        .context("the trial loop ended without a verdict")
        .map(Some)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_aborted_trial_says_which_and_carries_the_cause() {
        let e = TrialAborted {
            run_id: "g7".into(),
            trial: 12,
            seed: 99,
            pair: 40,
            cause: "arm: no reply on `temper/p3/rig0/arm/s0_status` to request 178 within 10s"
                .into(),
        };
        assert_eq!(
            e.to_string(),
            "trial 12 (seed 99, pair 40) of run `g7` aborted: arm: no reply on \
             `temper/p3/rig0/arm/s0_status` to request 178 within 10s"
        );
    }
}
