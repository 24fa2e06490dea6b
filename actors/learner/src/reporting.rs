//! The learner's side of the control plane, shared by the coin and the graspability run:
//! reports to the orchestrator, and the wait for its release after `Finished`.

use std::cell::Cell;
use std::time::{Duration, Instant};

use anyhow::{anyhow, bail};
use serde::Serialize;
use serde::de::DeserializeOwned;
use temper_protocol::ControlTopic as _;
use temper_protocol::control::{Report, ReportTopic, RigReport, RigReportTopic};
use temper_runtime::channel::Role;
use temper_runtime::{Actor, ControlSender, RuntimeError};

use crate::checkpoint::Checkpoint;
use crate::lease_terms::LeaseTerms;

/// A runtime error as the run's error: shutdown becomes "interrupted", anything else passes
/// unchanged.
pub(crate) fn interrupted_or(e: RuntimeError) -> anyhow::Error {
    match e {
        RuntimeError::Shutdown => anyhow!("interrupted"),
        // Propagated as is (no added context): a protocol mismatch names both versions itself.
        e => e.into(),
    }
}

/// Where a learner's reports go: to the orchestrator, and again on its rig for the rig's
/// recorder (numbered, on a topic that never holds the learner up).
pub(crate) struct Reports {
    orchestrator: ControlSender<ReportTopic>,
    rig: ControlSender<RigReportTopic>,
    sent: Cell<u64>,
    config: Option<String>,
}

impl Reports {
    /// Connects to the orchestrator's reports (waiting up to `connect`) and opens the rig's;
    /// `config` (the learner's `--config`) goes with the first rig report.
    pub(crate) fn open(
        actor: &Actor,
        connect: Duration,
        config: Option<&str>,
    ) -> Result<Self, RuntimeError> {
        Ok(Self {
            orchestrator: ControlSender::open(actor, Role::Connect(connect))?,
            rig: ControlSender::open(actor, Role::Serve)?,
            sent: Cell::new(0),
            config: config.and_then(|c| {
                // Room for the report beside it: a longer one is not recorded, never fatal.
                let fits = c.len() + 1024 <= RigReportTopic::MAX_LEN;
                if !fits {
                    tracing::warn!("the learner's config is too long to go into a recording");
                }
                fits.then(|| c.to_string())
            }),
        })
    }
}

/// The longest text (a self-test's detail, an abort's reason) a report carries, bytes: the
/// report topic's messages are small.
pub(crate) const MAX_REPORT_TEXT: usize = 600;

/// `text` cut to at most [`MAX_REPORT_TEXT`] bytes, at a character boundary.
pub(crate) fn cut_to_report(mut text: String) -> String {
    if text.len() > MAX_REPORT_TEXT {
        let mut cut = MAX_REPORT_TEXT;
        while !text.is_char_boundary(cut) {
            cut -= 1;
        }
        text.truncate(cut);
    }
    text
}

/// Tells the orchestrator why this attempt fails, before the learner exits with the error
/// (which is what counts: a report that does not arrive is only logged).
pub(crate) fn report_aborted(tx: &Reports, run_id: &str, why: &dyn std::fmt::Display) {
    let msg = Report::Aborted {
        run_id: run_id.to_string(),
        reason: cut_to_report(why.to_string()),
    };
    if let Err(e) = report(tx, &msg) {
        tracing::warn!("the abort of run {run_id} was not reported: {e:#}");
    }
}

/// Sends `msg` to the orchestrator, then to the rig; a report the orchestrator did not
/// receive is an error, never a silent drop (the rig's copy may have no reader).
pub(crate) fn report(tx: &Reports, msg: &Report) -> anyhow::Result<()> {
    let delivered = tx.orchestrator.send(msg).map_err(interrupted_or)?;
    if delivered == 0 {
        bail!("no orchestrator receives `control/reports` any more: the report was not delivered");
    }
    let sent = tx.sent.get() + 1;
    tx.sent.set(sent);
    tx.rig
        .send(&RigReport {
            sent,
            stamp_ns: temper_runtime::now_ns(),
            report: msg.clone(),
            config: if sent == 1 { tx.config.clone() } else { None },
        })
        .map_err(interrupted_or)?;
    Ok(())
}

/// Writes the run's checkpoint after record number `records` (when the lease names a file),
/// then reports the record: a record is never reported before the state that follows it is
/// saved, so the next lease can always go on from the last record the orchestrator has.
pub(crate) fn checkpoint_and_report<S: Serialize>(
    tx: &Reports,
    terms: &LeaseTerms,
    run_id: &str,
    records: u32,
    msg: Report,
    state: &S,
) -> anyhow::Result<()> {
    if let Some(path) = &terms.checkpoint {
        Checkpoint::new(run_id, records, msg.clone(), state)
            .map_err(|e| anyhow!("cannot encode the checkpoint of run `{run_id}`: {e}"))?
            .write(path, terms.durable)?;
    }
    report(tx, &msg)
}

/// The state and record count of the run's checkpoint, when the lease names one that exists.
pub(crate) fn restore<S: DeserializeOwned>(
    terms: &LeaseTerms,
    run_id: &str,
) -> anyhow::Result<Option<(u32, S)>> {
    let Some(path) = &terms.checkpoint else {
        return Ok(None);
    };
    let Some(c) = Checkpoint::read(path, run_id)? else {
        return Ok(None);
    };
    let state = c
        .state()
        .map_err(|e| anyhow!("checkpoint {}: its learner state: {e}", path.display()))?;
    tracing::info!(
        run = run_id,
        records = c.records,
        "restored from checkpoint"
    );
    Ok(Some((c.records, state)))
}

/// Ends this lease before the run's end: says so (the state is in the checkpoint) and waits
/// for the release, like a finished run.
pub(crate) fn yield_lease(
    actor: &Actor,
    tx: &Reports,
    run_id: &str,
    records: u32,
) -> anyhow::Result<()> {
    tracing::info!(run = run_id, records, "lease used up: yielding the rig");
    report(
        tx,
        &Report::Yielded {
            run_id: run_id.to_string(),
            records,
        },
    )?;
    wait_for_release(actor);
    Ok(())
}

/// How long a finished learner waits for the orchestrator to release it.
///
/// iceoryx2 0.10 loses the samples of a publisher that is gone before the subscriber has
/// connected to it, so the learner keeps its report publisher until the orchestrator, having
/// journaled `Finished`, sends SIGTERM. Nothing learned is lost to a quick exit. Started by
/// hand with no orchestrator releasing it, the learner leaves after this time.
pub const RELEASE_TIMEOUT: Duration = Duration::from_secs(60);

/// Heartbeats until the orchestrator's SIGTERM (or [`RELEASE_TIMEOUT`]).
pub(crate) fn wait_for_release(actor: &Actor) {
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
