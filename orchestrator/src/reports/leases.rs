//! The report's "Leases and fairness" section, from the journal: leases granted, ended and
//! revoked, object swaps, self-tests, and Jain's fairness index of the trials served per
//! learner at the moment the first learner of each kind finished (while every learner still
//! wanted trials, which is when fairness matters).

use std::collections::{BTreeMap, HashMap};
use std::fmt::Write as _;

use crate::experiment::{Experiment, ExperimentKind};
use crate::record::journal::Event;
use crate::record::runs;
use crate::supervision::scheduler::jain;

/// Jain's index of trials (S0) or episodes (S1) served per run of `kind` when the first run
/// of that kind finished, over every planned run of the kind; None if none finished.
pub fn fairness_at_first_finish(
    exp: &Experiment,
    events: &[Event],
    kind: ExperimentKind,
) -> Option<(f64, usize)> {
    let plan: Vec<String> = runs::plan_all(exp)
        .iter()
        .filter(|p| p.kind() == kind)
        .map(|p| p.run_id().to_string())
        .collect();
    let mut served: HashMap<&str, f64> = plan.iter().map(|r| (r.as_str(), 0.0)).collect();
    for e in events {
        let run = match e {
            Event::Trial { run_id, .. } => run_id.as_str(),
            Event::Episode { record, .. } => record.run_id.as_str(),
            Event::RunFinished { run_id, .. } if served.contains_key(run_id.as_str()) => {
                let xs: Vec<f64> = served.values().copied().collect();
                return Some((jain(&xs), xs.len()));
            }
            _ => continue,
        };
        if let Some(s) = served.get_mut(run) {
            *s += 1.0;
        }
    }
    None
}

/// The section's markdown.
pub fn section(exp: &Experiment, events: &[Event]) -> String {
    let mut md = String::from("## Leases and fairness\n\n");
    let (mut granted, mut ended, mut swaps, mut passed) = (0usize, 0usize, 0usize, 0usize);
    let mut per_rig: BTreeMap<&str, usize> = BTreeMap::new();
    let mut lines = Vec::new();
    for e in events {
        match e {
            Event::LeaseGranted {
                rig, swapped_from, ..
            } => {
                granted += 1;
                swaps += usize::from(swapped_from.is_some());
                *per_rig.entry(rig).or_default() += 1;
            }
            Event::LeaseEnded { .. } => ended += 1,
            Event::LeaseRevoked {
                lease,
                run_id,
                rig,
                served,
                reason,
            } => lines.push(format!(
                "- lease {lease} of run `{run_id}` on {rig} revoked after {served} trial(s): {reason}"
            )),
            Event::SelfTest {
                rig,
                passed: ok,
                detail,
            } => {
                if *ok {
                    passed += 1;
                } else {
                    lines.push(format!("- {rig} **failed its self-test**: {detail}"));
                }
            }
            _ => {}
        }
    }
    let l = &exp.leases;
    let quantum_s = l.quantum_s.get();
    let quantum = match (l.quantum_trials, quantum_s > 0.0) {
        (0, false) => "the rest of the run".to_string(),
        (0, true) => format!("{quantum_s} s"),
        (n, false) => format!("{n} trials"),
        (n, true) => format!("{n} trials or {quantum_s} s"),
    };
    let rigs: Vec<String> = per_rig.iter().map(|(r, n)| format!("{r} {n}")).collect();
    let _ = writeln!(
        md,
        "{granted} lease(s) granted (each for {quantum}; per rig: {}), {ended} ended, {} \
         revoked; {swaps} object swap(s); {passed} self-test(s) passed.\n",
        rigs.join(", "),
        lines.iter().filter(|l| l.contains("revoked")).count()
    );
    for kind in exp.kinds() {
        let name = match kind {
            ExperimentKind::Graspability => "S0 trials",
            ExperimentKind::Coin => "S1 episodes",
        };
        let how = if l.quantum_trials == 0 && quantum_s == 0.0 {
            "leases last whole runs, first come first served; set `[leases] quantum_trials` \
             for turns"
        } else {
            "with a lease quantum, equal learners take turns"
        };
        if let Some((j, n)) = fairness_at_first_finish(exp, events, kind) {
            let _ = writeln!(
                md,
                "Jain's fairness index of {name} served per learner when the first of its {n} \
                 learners finished: **{j:.3}** (1 is an equal share; {how}).\n"
            );
        }
    }
    if !lines.is_empty() {
        md.push_str(&lines.join("\n"));
        md.push_str("\n\n");
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;
    use temper_protocol::control::{CoinEnding, EpisodeRecord, Phase};

    fn episode(run_id: &str) -> Event {
        Event::Episode {
            rig: "rig0".into(),
            record: EpisodeRecord {
                run_id: run_id.into(),
                episode: 0,
                phase: Phase::Train,
                seed: 0,
                actions: 1,
                clamped: 0,
                episode_return: 0.0,
                ending: CoinEnding::Skipped,
                grasp_time_s: 0.0,
                malformed_datagrams: 0,
            },
        }
    }

    #[test]
    fn fairness_is_taken_when_the_first_learner_finishes() {
        let exp = Experiment::parse(
            "name = \"t\"\nkind = \"coin\"\nseed = 1\n[coin]\nepsilon = [0.3]\nseeds = 2\n[[rigs]]\nid = \"rig0\"\nkind = \"sim\"\n",
            "t",
        )
        .unwrap();
        let plan = runs::plan_all(&exp);
        let (a, b) = (plan[0].run_id(), plan[1].run_id());
        let finished = Event::RunFinished {
            run_id: a.into(),
            episodes: 3,
        };
        // a got 3, b got 1 by then; b's later episodes do not count.
        let events = [
            episode(a),
            episode(b),
            episode(a),
            episode(a),
            finished,
            episode(b),
        ];
        let (j, n) = fairness_at_first_finish(&exp, &events, ExperimentKind::Coin).unwrap();
        assert_eq!(n, 2);
        assert!((j - 16.0 / 20.0).abs() < 1e-12, "{j}");
        let md = section(&exp, &events);
        assert!(md.contains("**0.800**"), "{md}");
    }
}
