//! The recordings section of `report.md`: a link to each run's recording on each rig it ran
//! on (a rig on an agent's host: the file's place there, as its recorder told), and any
//! recording that stopped early. An experiment recorded nothing: no section.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use crate::experiment::record::RECORDINGS_DIR;
use crate::record::journal::Event;

/// The section, from the journal's runs and the files in `dir/recordings`.
pub fn section(dir: &Path, events: &[Event]) -> String {
    // The recordings on agents' hosts: (rig, run) → `host:file`.
    let remote: BTreeMap<(&str, &str), String> = events
        .iter()
        .filter_map(|e| match e {
            Event::Recorded {
                rig,
                run_id,
                host: Some(host),
                file,
                ..
            } => Some(((rig.as_str(), run_id.as_str()), format!("`{host}:{file}`"))),
            _ => None,
        })
        .collect();
    if !dir.join(RECORDINGS_DIR).is_dir() && remote.is_empty() {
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
            .filter_map(|rig| {
                let f = format!("{RECORDINGS_DIR}/{rig}/{run}.mcap");
                if dir.join(&f).is_file() {
                    Some(format!("[{f}]({f})"))
                } else {
                    remote.get(&(*rig, run)).cloned()
                }
            })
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
