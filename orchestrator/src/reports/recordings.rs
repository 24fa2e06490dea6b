//! The recordings section of `report.md`: a link to each run's recording on each rig it ran
//! on, and any recording that stopped early. An experiment recorded nothing: no section.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use crate::experiment::record::RECORDINGS_DIR;
use crate::record::journal::Event;

/// The section, from the journal's runs and the files in `dir/recordings`.
pub fn section(dir: &Path, events: &[Event]) -> String {
    let root = dir.join(RECORDINGS_DIR);
    if !root.is_dir() {
        return String::new();
    }
    // Each run's setting and seed, and the rigs it ran on, in journal order.
    let mut runs: BTreeMap<&str, (String, Vec<&str>)> = BTreeMap::new();
    let mut order: Vec<&str> = Vec::new();
    let mut stopped = Vec::new();
    for e in events {
        match e {
            Event::RunStarted {
                run_id,
                setting,
                seed_index,
                rig,
            } => {
                let entry = runs.entry(run_id).or_insert_with(|| {
                    order.push(run_id);
                    (format!("{setting}, seed {seed_index}"), Vec::new())
                });
                if !entry.1.contains(&rig.as_str()) {
                    entry.1.push(rig);
                }
            }
            Event::RecordingStopped { rig, reason } => stopped.push(format!("{rig}: {reason}")),
            _ => {}
        }
    }
    let mut md = String::from("## Recordings\n\n");
    md.push_str(
        "Every message between each rig's actors, per run (open in Foxglove; `temper record info`, \
         `temper replay FILE --actor …`).\n\n| run | setting | recording |\n|---|---|---|\n",
    );
    for run in order {
        let (setting, rigs) = &runs[run];
        let links: Vec<String> = rigs
            .iter()
            .map(|rig| format!("{RECORDINGS_DIR}/{rig}/{run}.mcap"))
            .filter(|f| dir.join(f).is_file())
            .map(|f| format!("[{f}]({f})"))
            .collect();
        let links = if links.is_empty() {
            "(not recorded: a filter left it out)".to_string()
        } else {
            links.join(", ")
        };
        let _ = writeln!(md, "| {run} | {setting} | {links} |");
    }
    for s in &stopped {
        let _ = writeln!(md, "\nRecording stopped early on {s}.");
    }
    md.push('\n');
    md
}
