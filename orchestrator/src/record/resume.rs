//! `temper run --resume`: what an earlier start of an experiment left in its journal.

use std::collections::HashSet;
use std::path::Path;

use temper_protocol::control::Phase;

use crate::deployment::Seen;
use crate::experiment::Experiment;
use crate::record::journal::{Event, JOURNAL_FILE};

/// What an earlier start of the experiment left in its journal.
pub struct Earlier {
    /// Runs whose end was journaled.
    pub finished: HashSet<String>,
    /// Records already journaled.
    pub seen: Seen,
    /// Bytes of a torn last line cut off.
    pub torn_bytes: u64,
}

/// Reads the journal of the experiment being resumed; cuts a torn last line first.
pub fn earlier(exp: &Experiment, out: &Path) -> anyhow::Result<Earlier> {
    let path = out.join(JOURNAL_FILE);
    if !path.exists() {
        anyhow::bail!(
            "--resume {}: no {JOURNAL_FILE} there to resume",
            out.display()
        );
    }
    let torn_bytes = crate::record::journal::cut_torn_tail(&path)?;
    let mut e = Earlier {
        finished: HashSet::new(),
        seen: Seen::new(),
        torn_bytes,
    };
    for ev in crate::record::journal::read(&path)? {
        match ev {
            Event::ExperimentStarted { seed, .. } if seed != exp.seed => anyhow::bail!(
                "--resume {}: the journal's experiment seed is {seed}, the file's {}: resuming \
                 would mix two experiments",
                out.display(),
                exp.seed
            ),
            Event::RunFinished { run_id, .. } => {
                e.finished.insert(run_id);
            }
            Event::Trial { run_id, record, .. } => {
                e.seen.entry(run_id).or_default().insert((2, record.trial));
            }
            Event::Episode { record, .. } => {
                let key = (u8::from(record.phase == Phase::Greedy), record.episode);
                e.seen.entry(record.run_id).or_default().insert(key);
            }
            _ => {}
        }
    }
    // Finished runs take no more records: only the unfinished ones' are kept.
    e.seen.retain(|run, _| !e.finished.contains(run));
    Ok(e)
}
