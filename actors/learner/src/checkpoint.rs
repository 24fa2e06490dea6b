//! A run's checkpoint, shared by both papers: written after every trial or episode (before the
//! next starts) and restored when the next lease starts another learner process for the run.
//!
//! A learner between two leases is its checkpoint, not a process: the orchestrator starts a
//! learner for each lease, on whichever rig it granted, and the learner goes on from the
//! checkpoint exactly where the last one left off (its policy's stream position included).
//! Where the file lives is part of the lease's terms ([`crate::lease_terms::LeaseTerms`]).

use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use temper_protocol::codec::{self, CodecError};
use temper_protocol::control::Report;

/// The checkpoint file layout's version; a file of another version is refused, not guessed at.
pub const CHECKPOINT_FORMAT: u32 = 1;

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
    pub why: CheckpointProblem,
}

/// What is wrong with a checkpoint file.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointProblem {
    /// The checkpoint could not be encoded.
    #[error("{0}")]
    Encode(CodecError),
    /// The temporary file could not be created.
    #[error("cannot create: {0}")]
    Create(std::io::Error),
    /// The temporary file could not be written.
    #[error("cannot write: {0}")]
    Write(std::io::Error),
    /// The temporary file could not be synced.
    #[error("cannot fsync: {0}")]
    Fsync(std::io::Error),
    /// The temporary file could not replace the old checkpoint.
    #[error("cannot rename into place: {0}")]
    Rename(std::io::Error),
    /// The folder could not be synced after the rename.
    #[error("cannot fsync its folder: {0}")]
    FsyncFolder(std::io::Error),
    /// The file could not be read.
    #[error("cannot read: {0}")]
    Read(std::io::Error),
    /// The bytes are no checkpoint.
    #[error("not a checkpoint: {0}")]
    NotACheckpoint(CodecError),
    /// A checkpoint of another layout version.
    #[error("format {0} is not this build's {CHECKPOINT_FORMAT}")]
    Format(u32),
    /// A checkpoint of another run.
    #[error("holds run `{held}`, not run `{wanted}`")]
    OtherRun {
        /// The run it holds.
        held: String,
        /// The run asked for.
        wanted: String,
    },
}

impl Checkpoint {
    /// A checkpoint of `state` after `records` records, the last of which is `last`.
    pub fn new<S: Serialize>(
        run_id: &str,
        records: u32,
        last: Report,
        state: &S,
    ) -> Result<Self, serde_json::Error> {
        Ok(Self {
            format: CHECKPOINT_FORMAT,
            run_id: run_id.to_string(),
            records,
            last,
            state: serde_json::to_vec(state)?,
        })
    }

    /// The learner state it holds.
    pub fn state<S: DeserializeOwned>(&self) -> Result<S, serde_json::Error> {
        serde_json::from_slice(&self.state)
    }

    /// Writes it to `path` atomically (a temporary file renamed over the old one), so a crash
    /// leaves the old checkpoint or the new one, never half of one; `durable` fsyncs the file
    /// and its folder first.
    pub fn write(&self, path: &Path, durable: bool) -> Result<(), CheckpointError> {
        let fail = |why: CheckpointProblem| CheckpointError {
            path: path.to_path_buf(),
            why,
        };
        let bytes = codec::encode(self).map_err(|e| fail(CheckpointProblem::Encode(e)))?;
        let tmp = path.with_extension("tmp");
        let mut f = File::create(&tmp).map_err(|e| fail(CheckpointProblem::Create(e)))?;
        f.write_all(&bytes)
            .map_err(|e| fail(CheckpointProblem::Write(e)))?;
        if durable {
            f.sync_all()
                .map_err(|e| fail(CheckpointProblem::Fsync(e)))?;
        }
        fs::rename(&tmp, path).map_err(|e| fail(CheckpointProblem::Rename(e)))?;
        if durable && let Some(dir) = path.parent() {
            File::open(dir)
                .and_then(|d| d.sync_all())
                .map_err(|e| fail(CheckpointProblem::FsyncFolder(e)))?;
        }
        Ok(())
    }

    /// Reads the checkpoint at `path` for run `run_id`: None when there is none yet.
    pub fn read(path: &Path, run_id: &str) -> Result<Option<Self>, CheckpointError> {
        let fail = |why: CheckpointProblem| CheckpointError {
            path: path.to_path_buf(),
            why,
        };
        let bytes = match fs::read(path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(fail(CheckpointProblem::Read(e))),
        };
        let c: Self =
            codec::decode(&bytes).map_err(|e| fail(CheckpointProblem::NotACheckpoint(e)))?;
        if c.format != CHECKPOINT_FORMAT {
            return Err(fail(CheckpointProblem::Format(c.format)));
        }
        if c.run_id != run_id {
            return Err(fail(CheckpointProblem::OtherRun {
                held: c.run_id,
                wanted: run_id.to_string(),
            }));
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
        use temper_coin::{CoinLearner, CoinParams, CoinState};
        use temper_graspability::{GraspabilityLearner, S0LearnerConfig};
        let s0 = GraspabilityLearner::new(S0LearnerConfig::default(), 12).unwrap();
        let c = Checkpoint::new("r1", 0, last(), &s0).unwrap();
        assert_eq!(c.state::<GraspabilityLearner>().unwrap(), s0);
        let coin = CoinLearner::new(CoinParams::default()).unwrap();
        let c = Checkpoint::new("r1", 0, last(), &coin.state()).unwrap();
        assert_eq!(c.state::<CoinState>().unwrap(), coin.state());
    }
}
