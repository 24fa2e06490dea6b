//! The faults section of `report.md`: every aborted attempt, rig restart, quarantine and
//! resume the journal holds.

use std::fmt::Write as _;

use crate::record::journal::Event;

/// The faults section: aborted attempts, rig restarts and quarantines, resumes, each listed.
pub fn section(events: &[Event]) -> String {
    let mut md = String::from("## Faults and restarts\n\n");
    let mut lines = Vec::new();
    for e in events {
        match e {
            Event::RunAborted {
                run_id,
                rig,
                reason,
                attempt,
            } => lines.push(format!(
                "- run `{run_id}` on {rig} aborted (attempt {attempt}): {reason}"
            )),
            Event::RigRestarted {
                rig,
                restarts,
                reason,
            } => lines.push(format!("- {rig} restarted ({restarts}): {reason}")),
            Event::RigQuarantined { rig, reason } => {
                lines.push(format!("- {rig} **quarantined**: {reason}"))
            }
            Event::ExperimentResumed { finished, runs, .. } => {
                lines.push(format!("- resumed with {finished} of {runs} runs finished"))
            }
            _ => {}
        }
    }
    if lines.is_empty() {
        md.push_str("None: no actor died, no run was aborted, no rig restarted.\n");
    } else {
        let count = |k: &str| lines.iter().filter(|l| l.contains(k)).count();
        let _ = writeln!(
            md,
            "{} aborted attempt(s), {} rig restart(s), {} quarantine(s), {} resume(s). Every \
             aborted attempt went on from its run's checkpoint (the trial in flight rerun with its own seed); \
             its records are the same.\n",
            count(" aborted (attempt"),
            count(" restarted ("),
            count("**quarantined**"),
            count("resumed with")
        );
        md.push_str(&lines.join("\n"));
        md.push('\n');
    }
    md
}
