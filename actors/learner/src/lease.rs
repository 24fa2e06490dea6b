//! The learner's side of a rig lease: how much of the run one lease covers, and the run's
//! checkpoint, written after every trial or episode (before the next starts) and restored when
//! the next lease starts another learner process for the run.
//!
//! A learner between two leases is its checkpoint, not a process: the orchestrator starts a
//! learner for each lease, on whichever rig it granted, and the learner goes on from the
//! checkpoint exactly where the last one left off (its policy's stream position included).

use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use temper_protocol::codec;
use temper_protocol::control::Report;

/// The checkpoint file layout's version; a file of another version is refused, not guessed at.
pub const CHECKPOINT_FORMAT: u32 = 1;

/// What one lease lets the learner do, and where the run's checkpoint lives.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields, default)]
pub struct LeaseTerms {
    /// Trials (S0) or episodes (S1) the lease covers; 0: the rest of the run.
    pub trials: u32,
    /// Seconds the lease covers, checked between trials; 0: no limit.
    pub seconds: f64,
    /// The run's checkpoint file: restored at start when it exists, rewritten after every
    /// record. None: no checkpoint (a run started by hand).
    pub checkpoint: Option<PathBuf>,
    /// fsync every checkpoint before the next trial (real rigs: a power cut loses at most the
    /// trial in flight).
    pub durable: bool,
}

impl LeaseTerms {
    /// Checks the terms; the message names the bad field.
    pub fn validate(&self) -> Result<(), String> {
        if !self.seconds.is_finite() || self.seconds < 0.0 {
            return Err(format!(
                "lease.seconds = {} must be a finite number ≥ 0 (0: no limit)",
                self.seconds
            ));
        }
        Ok(())
    }

    /// Starts counting this lease's use.
    pub fn start(&self) -> LeaseClock {
        LeaseClock {
            trials: self.trials,
            seconds: Duration::try_from_secs_f64(self.seconds).unwrap_or_default(),
            started: Instant::now(),
            served: 0,
        }
    }
}

/// How much of a lease is used.
#[derive(Debug, Clone)]
pub struct LeaseClock {
    trials: u32,
    seconds: Duration,
    started: Instant,
    served: u32,
}

impl LeaseClock {
    /// Counts one finished trial or episode.
    pub fn served_one(&mut self) {
        self.served += 1;
    }

    /// Whether the lease's quantum is used up (its trials, or its seconds).
    pub fn used_up(&self) -> bool {
        (self.trials > 0 && self.served >= self.trials)
            || (!self.seconds.is_zero() && self.started.elapsed() >= self.seconds)
    }
}

/// One run's checkpoint: the learner's state after `records` records, and the report of the
/// last one, so a record the orchestrator never got (it crashed, or the learner died between
/// writing and sending) is journaled from here instead of being lost.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// [`CHECKPOINT_FORMAT`].
    pub format: u32,
    /// The run.
    pub run_id: String,
    /// Records of the run in this state.
    pub records: u32,
    /// The report of record number `records`.
    pub last: Report,
    /// The learner's state as JSON (its serde form; the S0 state's tagged enums need a
    /// self-describing format).
    pub state: Vec<u8>,
}

/// A checkpoint file that cannot be used; the message names the file and the problem.
#[derive(Debug, thiserror::Error)]
#[error("checkpoint {}: {why}", path.display())]
pub struct CheckpointError {
    /// The file.
    pub path: PathBuf,
    /// What is wrong with it.
    pub why: String,
}

impl Checkpoint {
    /// A checkpoint of `state` after `records` records, the last of which is `last`.
    pub fn new<S: Serialize>(
        run_id: &str,
        records: u32,
        last: Report,
        state: &S,
    ) -> Result<Self, String> {
        Ok(Self {
            format: CHECKPOINT_FORMAT,
            run_id: run_id.to_string(),
            records,
            last,
            state: serde_json::to_vec(state).map_err(|e| e.to_string())?,
        })
    }

    /// The learner state it holds.
    pub fn state<S: DeserializeOwned>(&self) -> Result<S, String> {
        serde_json::from_slice(&self.state).map_err(|e| format!("its learner state: {e}"))
    }

    /// Writes it to `path` atomically (a temporary file renamed over the old one), so a crash
    /// leaves the old checkpoint or the new one, never half of one; `durable` fsyncs the file
    /// and its folder first.
    pub fn write(&self, path: &Path, durable: bool) -> Result<(), CheckpointError> {
        let fail = |why: String| CheckpointError {
            path: path.to_path_buf(),
            why,
        };
        let bytes = codec::encode(self).map_err(|e| fail(e.to_string()))?;
        let tmp = path.with_extension("tmp");
        let mut f = File::create(&tmp).map_err(|e| fail(format!("cannot create: {e}")))?;
        f.write_all(&bytes)
            .map_err(|e| fail(format!("cannot write: {e}")))?;
        if durable {
            f.sync_all()
                .map_err(|e| fail(format!("cannot fsync: {e}")))?;
        }
        fs::rename(&tmp, path).map_err(|e| fail(format!("cannot rename into place: {e}")))?;
        if durable && let Some(dir) = path.parent() {
            File::open(dir)
                .and_then(|d| d.sync_all())
                .map_err(|e| fail(format!("cannot fsync its folder: {e}")))?;
        }
        Ok(())
    }

    /// Reads the checkpoint at `path` for run `run_id`: None when there is none yet.
    pub fn read(path: &Path, run_id: &str) -> Result<Option<Self>, CheckpointError> {
        let fail = |why: String| CheckpointError {
            path: path.to_path_buf(),
            why,
        };
        let bytes = match fs::read(path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(fail(format!("cannot read: {e}"))),
        };
        let c: Self = codec::decode(&bytes).map_err(|e| fail(format!("not a checkpoint: {e}")))?;
        if c.format != CHECKPOINT_FORMAT {
            return Err(fail(format!(
                "format {} is not this build's {CHECKPOINT_FORMAT}",
                c.format
            )));
        }
        if c.run_id != run_id {
            return Err(fail(format!(
                "holds run `{}`, not run `{run_id}`",
                c.run_id
            )));
        }
        Ok(Some(c))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn last() -> Report {
        Report::Finished {
            run_id: "r1".into(),
            episodes: 3,
        }
    }

    #[test]
    fn a_checkpoint_reads_back_as_written_and_replaces_the_old_one() {
        let dir = std::env::temp_dir().join(format!("temper-ckpt-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let path = dir.join("r1.ckpt");
        assert!(Checkpoint::read(&path, "r1").unwrap().is_none());
        for (n, durable) in [(1u32, false), (2, true)] {
            let c = Checkpoint::new("r1", n, last(), &(n, 0.25f64)).unwrap();
            c.write(&path, durable).unwrap();
            let back = Checkpoint::read(&path, "r1").unwrap().unwrap();
            assert_eq!(back, c);
            assert_eq!(back.state::<(u32, f64)>().unwrap(), (n, 0.25));
        }
        assert!(!path.with_extension("tmp").exists());
        let other = Checkpoint::read(&path, "r2").unwrap_err().to_string();
        assert!(other.contains("holds run `r1`, not run `r2`"), "{other}");
        fs::write(&path, b"garbage").unwrap();
        let bad = Checkpoint::read(&path, "r1").unwrap_err().to_string();
        assert!(bad.contains("not a checkpoint"), "{bad}");
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn both_learners_states_survive_a_checkpoint() {
        use crate::s0::{GraspabilityLearner, S0LearnerConfig};
        let s0 = GraspabilityLearner::new(S0LearnerConfig::default(), 12).unwrap();
        let c = Checkpoint::new("r1", 0, last(), &s0).unwrap();
        assert_eq!(c.state::<GraspabilityLearner>().unwrap(), s0);
        let coin = crate::CoinLearner::new(crate::CoinLearnerConfig::default()).unwrap();
        let c = Checkpoint::new("r1", 0, last(), &coin.state()).unwrap();
        assert_eq!(
            c.state::<crate::episode::CoinState>().unwrap(),
            coin.state()
        );
    }

    #[test]
    fn a_lease_is_used_up_after_its_trials_and_never_without_a_quantum() {
        let terms = LeaseTerms {
            trials: 2,
            ..LeaseTerms::default()
        };
        let mut clock = terms.start();
        assert!(!clock.used_up());
        clock.served_one();
        assert!(!clock.used_up());
        clock.served_one();
        assert!(clock.used_up());
        let mut unlimited = LeaseTerms::default().start();
        (0..1000).for_each(|_| unlimited.served_one());
        assert!(!unlimited.used_up());
        let bad = LeaseTerms {
            seconds: f64::NAN,
            ..LeaseTerms::default()
        };
        assert!(bad.validate().unwrap_err().contains("lease.seconds"));
    }
}
