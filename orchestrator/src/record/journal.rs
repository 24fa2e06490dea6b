//! The append-only journal: one JSON event per line, the orchestrator its single writer.
//!
//! Lines are flushed and fsynced in batches ([`SYNC_EVERY`] events) and at every run boundary,
//! so a crash loses at most the last unsynced batch, never a line in the middle.

use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use temper_protocol::control::{EpisodeRecord, Report};
use temper_protocol::s0_record::TrialRecord;

/// The journal's file name in the output folder.
pub const JOURNAL_FILE: &str = "journal.jsonl";

/// The journal's event for a recorder's [`Report::Recorded`] from `host` (none: this one);
/// none for any other report.
pub fn recorded(report: &Report, host: Option<&str>) -> Option<Event> {
    let Report::Recorded {
        rig,
        run_id,
        file,
        bytes,
        messages,
        lost,
    } = report
    else {
        return None;
    };
    Some(Event::Recorded {
        rig: rig.clone(),
        run_id: run_id.clone(),
        host: host.map(str::to_string),
        file: file.clone(),
        bytes: *bytes,
        messages: *messages,
        lost: *lost,
    })
}

/// Events between two fsyncs.
pub const SYNC_EVERY: usize = 256;

/// One journal line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "event", rename_all = "kebab-case")]
pub enum Event {
    /// The experiment started.
    ExperimentStarted {
        /// Experiment name.
        name: String,
        /// Experiment seed.
        seed: u64,
        /// Planned runs.
        runs: usize,
        /// Protocol version of this build.
        protocol_version: u32,
        /// temper's version.
        temper_version: String,
    },
    /// A learner process was started on a rig.
    RunStarted {
        /// Run id.
        run_id: String,
        /// Its setting: `cube M4 Γ=100`, `coin ε=0.3`.
        setting: String,
        /// Seed index.
        seed_index: u32,
        /// The rig it drives.
        rig: String,
    },
    /// One finished episode.
    Episode {
        /// The rig that ran it.
        rig: String,
        /// The learner's record.
        #[serde(flatten)]
        record: EpisodeRecord,
    },
    /// One finished S0 trial.
    Trial {
        /// The rig that ran it.
        rig: String,
        /// Run id.
        run_id: String,
        /// The learner's record.
        #[serde(flatten)]
        record: TrialRecord,
    },
    /// A run finished all its episodes.
    RunFinished {
        /// Run id.
        run_id: String,
        /// Episode records the learner sent.
        episodes: u32,
    },
    /// A process ended unexpectedly.
    ActorFailed {
        /// Actor kind.
        kind: String,
        /// Rig (or run id).
        rig: String,
        /// Its pid (on its host), if it had started.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pid: Option<u32>,
        /// The host it ran on, if not the orchestrator's.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        host: Option<String>,
        /// Exit status as text.
        status: String,
    },
    /// A run's attempt was aborted by a fault; it goes on from its checkpoint (or its seed).
    RunAborted {
        /// Run id.
        run_id: String,
        /// The rig it ran on.
        rig: String,
        /// What happened.
        reason: String,
        /// Attempts so far, this one included.
        attempt: u32,
    },
    /// A rig's actors were restarted after one of them died.
    RigRestarted {
        /// The rig.
        rig: String,
        /// Restarts of this rig so far.
        restarts: u32,
        /// Which actor died, and how.
        reason: String,
    },
    /// A rig was leased to a run's learner.
    LeaseGranted {
        /// The lease's number.
        lease: u64,
        /// Run id.
        run_id: String,
        /// The rig.
        rig: String,
        /// The object the rig presents for it.
        object: String,
        /// The object a sim rig had before this lease swapped it.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        swapped_from: Option<String>,
        /// The host the rig and the lease's learner run on (absent: the orchestrator's).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        host: Option<String>,
    },
    /// A lease ended: its quantum was used (`quantum`) or its run finished (`finished`).
    LeaseEnded {
        /// The lease's number.
        lease: u64,
        /// Run id.
        run_id: String,
        /// The rig.
        rig: String,
        /// Trials or episodes served under it.
        served: u32,
        /// `quantum` or `finished`.
        how: String,
    },
    /// A lease was taken back: its learner died, went silent or overran the deadline, or its
    /// rig failed.
    LeaseRevoked {
        /// The lease's number.
        lease: u64,
        /// Run id.
        run_id: String,
        /// The rig.
        rig: String,
        /// Trials or episodes served under it.
        served: u32,
        /// Why.
        reason: String,
    },
    /// A rig's self-test ended.
    SelfTest {
        /// The rig.
        rig: String,
        /// Whether it passed.
        passed: bool,
        /// What was checked, or what failed.
        detail: String,
    },
    /// A rig's recording stopped (a write failed, a full disk); the experiment went on.
    RecordingStopped {
        /// The rig.
        rig: String,
        /// Why.
        reason: String,
    },
    /// A run left a rig, and the rig's recorder flushed the run's recording: where it is and
    /// what it holds (a later one of the same run and rig supersedes it).
    Recorded {
        /// The rig.
        rig: String,
        /// Run id.
        run_id: String,
        /// The agent host the file is on; none: the orchestrator's.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        host: Option<String>,
        /// The file, a path on that host.
        file: String,
        /// Its size on disk, bytes.
        bytes: u64,
        /// Messages recorded.
        messages: u64,
        /// Samples the recorder missed.
        lost: u64,
    },
    /// A rig failed too often and takes no more runs.
    RigQuarantined {
        /// The rig.
        rig: String,
        /// Why.
        reason: String,
    },
    /// `temper run --resume` took the experiment up again.
    ExperimentResumed {
        /// Planned runs (the grid may have grown).
        runs: usize,
        /// Of them, finished before this start (skipped).
        finished: usize,
        /// Bytes of a torn last line that were cut before appending.
        torn_bytes: u64,
    },
    /// A host's agent registered (again, after it was lost, when `rejoined`).
    HostJoined {
        /// Its name.
        host: String,
        /// Its labels.
        labels: Vec<String>,
        /// Its CPUs.
        cpus: u32,
        /// Its temper build.
        temper_version: String,
        /// It had been lost before.
        rejoined: bool,
    },
    /// A peer that tried to register was refused.
    HostRefused {
        /// Who it said it was.
        peer: String,
        /// Why.
        reason: String,
    },
    /// A host was lost: it died or its link outlived the cluster's lease.
    HostLost {
        /// Its name.
        host: String,
        /// Processes that ran there.
        processes: usize,
    },
    /// A record that arrived from a learner that no longer holds its run's lease (it was
    /// revoked, its host lost): refused, never journaled as the run's.
    RecordRefused {
        /// Run id.
        run_id: String,
        /// The host it came from.
        host: String,
        /// Why.
        reason: String,
    },
    /// The experiment ended.
    ExperimentEnded {
        /// `complete`, `failed: …` or `interrupted`.
        status: String,
        /// Runs finished.
        runs_finished: usize,
    },
}

/// The journal writer.
pub struct Journal {
    path: PathBuf,
    out: BufWriter<File>,
    unsynced: usize,
}

impl Journal {
    /// Opens (creating) the journal in `dir` for appending.
    pub fn open(dir: &Path) -> std::io::Result<Self> {
        let path = dir.join(JOURNAL_FILE);
        let file = OpenOptions::new().create(true).append(true).open(&path)?;
        Ok(Self {
            path,
            out: BufWriter::new(file),
            unsynced: 0,
        })
    }

    /// Appends one event; syncs when a batch is full.
    pub fn append(&mut self, event: &Event) -> std::io::Result<()> {
        serde_json::to_writer(&mut self.out, event)?;
        self.out.write_all(b"\n")?;
        self.unsynced += 1;
        if self.unsynced >= SYNC_EVERY {
            self.sync()?;
        }
        Ok(())
    }

    /// Flushes and fsyncs everything appended so far.
    pub fn sync(&mut self) -> std::io::Result<()> {
        self.out.flush()?;
        self.out.get_ref().sync_data()?;
        self.unsynced = 0;
        Ok(())
    }

    /// The journal's path.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// Cuts a torn last line (a crash mid-write) off the journal at `path` so appending continues on
/// a line boundary; returns the bytes removed.
pub fn cut_torn_tail(path: &Path) -> std::io::Result<u64> {
    let bytes = std::fs::read(path)?;
    let keep = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let torn = (bytes.len() - keep) as u64;
    if torn > 0 {
        let f = OpenOptions::new().write(true).open(path)?;
        f.set_len(keep as u64)?;
        f.sync_all()?;
    }
    Ok(torn)
}

/// Reads a journal. A torn last line (a crash mid-write) is reported and skipped; a bad line
/// elsewhere is an error naming its line number.
pub fn read(path: &Path) -> anyhow::Result<Vec<Event>> {
    let file = File::open(path)
        .map_err(|e| anyhow::anyhow!("cannot open journal {}: {e}", path.display()))?;
    let lines: Vec<String> = BufReader::new(file).lines().collect::<Result<_, _>>()?;
    let mut events = Vec::with_capacity(lines.len());
    for (i, line) in lines.iter().enumerate() {
        match serde_json::from_str(line) {
            Ok(ev) => events.push(ev),
            Err(e) if i + 1 == lines.len() => {
                tracing::warn!(
                    "journal {}: ignoring torn last line {}: {e}",
                    path.display(),
                    i + 1
                )
            }
            Err(e) => anyhow::bail!("journal {} line {}: {e}", path.display(), i + 1),
        }
    }
    Ok(events)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_torn_tail_is_cut_back_to_the_last_whole_line() {
        let dir = std::env::temp_dir().join(format!("temper-journal-torn-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(JOURNAL_FILE);
        std::fs::write(&path, "{\"a\":1}\n{\"b\":").unwrap();
        assert_eq!(cut_torn_tail(&path).unwrap(), 5);
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "{\"a\":1}\n");
        assert_eq!(cut_torn_tail(&path).unwrap(), 0);
        std::fs::remove_dir_all(&dir).unwrap();
    }
    use temper_protocol::control::{CoinEnding, Phase};

    fn episode(n: u32) -> Event {
        Event::Episode {
            rig: "rig0".into(),
            record: EpisodeRecord {
                run_id: "r".into(),
                episode: n,
                phase: Phase::Train,
                seed: 7,
                actions: 24,
                clamped: 0,
                episode_return: -4.0,
                ending: CoinEnding::ClosedCoinGone,
                grasp_time_s: 5.04,
                malformed_datagrams: 0,
            },
        }
    }

    #[test]
    fn appends_and_reads_back_skipping_only_a_torn_last_line() {
        let dir = std::env::temp_dir().join(format!("temper-journal-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let _ = std::fs::remove_file(dir.join(JOURNAL_FILE));
        let mut j = Journal::open(&dir).unwrap();
        for n in 0..3 {
            j.append(&episode(n)).unwrap();
        }
        j.sync().unwrap();
        assert_eq!(
            read(j.path()).unwrap(),
            vec![episode(0), episode(1), episode(2)]
        );
        let mut raw = std::fs::read(j.path()).unwrap();
        raw.extend_from_slice(b"{\"event\":\"epis");
        std::fs::write(j.path(), &raw).unwrap();
        assert_eq!(read(j.path()).unwrap().len(), 3);
        raw.extend_from_slice(b"\n{}\n");
        std::fs::write(j.path(), &raw).unwrap();
        assert!(read(j.path()).unwrap_err().to_string().contains("line 4"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
