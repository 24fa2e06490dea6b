//! Deploying an experiment: starting each rig's actor processes (`temper actor …` of this
//! binary) with the configurations the experiment file gives them, the control plane that hears
//! their reports, real rigs' devices and scene presenters, sim rigs' emulated servo buses, and
//! the run itself from start to end ([`run`]), which supervision ([`crate::supervision`]) steers
//! stage by stage.
//!
//! - [`run`]: one experiment run; on any failure after its start every process is stopped, the
//!   run's iceoryx2 domain cleaned and the outputs written from what the journal holds.
//! - `stage`: what one kind's stage of the run is (its runs, the records seen).
//! - [`processes`], [`control_plane`]: the process table and the orchestrator's endpoint.
//! - [`rig_setup`], [`real_rig`], [`servo_bus`], [`presenter`]: what each actor is told.

pub mod actor;
pub mod control_plane;
pub mod presenter;
pub mod processes;
pub mod real_rig;
pub mod rig_setup;
pub mod run;
pub mod servo_bus;
pub(crate) mod stage;

use std::path::PathBuf;

use temper_runtime::Domain;

use crate::experiment::Experiment;

pub use run::{Ended, run};
pub(crate) use stage::{
    Io, RunState, Seen, Stage, journal_record, learner_config, rig_actors, self_test_reply_s,
};

/// How an experiment run ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Outcome {
    /// Every run finished.
    Complete,
    /// A process failed; the message says which and how.
    Failed(String),
    /// SIGINT or SIGTERM.
    Interrupted,
}

/// Removes the iceoryx2 leftovers of temper runs whose orchestrator is gone (a crash or a
/// kill -9). Returns the number of files removed.
pub fn clean_stale_domains() -> usize {
    let mut removed = 0;
    for d in Domain::all_on_host() {
        let Some(pid) = d.owner_pid() else { continue };
        if pid == std::process::id() || temper_runtime::domain::process_alive(pid) {
            continue;
        }
        match d.remove_leftovers() {
            Ok(n) => {
                if n > 0 {
                    tracing::info!(
                        "removed {n} leftover file(s) of crashed run domain {}",
                        d.prefix()
                    );
                }
                removed += n;
            }
            Err(e) => tracing::warn!("cannot clean leftovers of domain {}: {e}", d.prefix()),
        }
    }
    removed
}

/// The default output folder: `results/<name>-<UTC yyyymmdd-hhmmss>`.
pub fn default_output(exp: &Experiment) -> PathBuf {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    PathBuf::from("results").join(format!("{}-{}", exp.name, utc_stamp(secs)))
}

/// `yyyymmdd-hhmmss` of a Unix time (UTC).
fn utc_stamp(secs: u64) -> String {
    let (y, m, d, hh, mm, ss) = temper_runtime::clock::utc_civil(secs);
    format!("{y:04}{m:02}{d:02}-{hh:02}{mm:02}{ss:02}")
}

#[cfg(test)]
mod tests {
    #[test]
    fn utc_stamps() {
        assert_eq!(super::utc_stamp(0), "19700101-000000");
        assert_eq!(super::utc_stamp(1_797_190_459), "20261213-193419");
    }
}
