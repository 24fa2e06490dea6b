//! science §3.8: every trial fails with ‖O_v‖ = 1.5 cm (≥ 1 cm), n = 92.

use crate::config::{Method, S0LearnerConfig};
use crate::limit::frustration_limit;
use crate::record::{Decision, TrialRecord, Verdict};
use crate::test_rig::FailingRig;
use crate::trial_loop::GraspabilityLearner;

const N: usize = 92;

fn run(method: Method) -> (Verdict, Vec<TrialRecord>, GraspabilityLearner, FailingRig) {
    let config = S0LearnerConfig {
        run_seed: 2014,
        method,
        ..Default::default()
    };
    let mut learner = GraspabilityLearner::new(config, N).unwrap();
    let mut rig = FailingRig::default();
    let mut records = Vec::new();
    let verdict = learner
        .run_to_decision(&mut rig, |r| records.push(*r))
        .unwrap();
    (verdict, records, learner, rig)
}

fn assert_f(records: &[TrialRecord], want: &[f64]) {
    assert_eq!(records.len(), want.len());
    for (r, w) in records.iter().zip(want) {
        assert!(
            (r.f - w).abs() < 1e-4,
            "trial {}: f = {} vs {w}",
            r.trial,
            r.f
        );
    }
}

#[test]
fn m3_drops_every_pair_after_one_failure_and_is_exhausted_after_92_trials() {
    let (verdict, records, mut learner, rig) = run(Method::M3);
    assert_eq!(verdict, Verdict::Exhausted);
    assert_eq!(records.len(), 92);
    assert_eq!(learner.trials(), 92);
    // f after k failures = 1 − e^{−k}: 0.6321, 0.8647, 0.9502, …
    assert_f(&records[..3], &[0.6321, 0.8647, 0.9502]);
    let limit = frustration_limit(N);
    for (k, r) in (1..).zip(&records) {
        assert!((r.f - (1.0 - (-f64::from(k)).exp())).abs() < 1e-12, "{r:?}");
        assert!(
            r.f <= 1.0 && r.f < limit,
            "M3 can never reach the limit: {r:?}"
        );
        assert_eq!(r.leak, 1.0);
        let last = k == 92;
        let want = if last {
            Decision::Exhausted
        } else {
            Decision::DropPair
        };
        assert_eq!(r.decision, want, "{r:?}");
    }
    // One trial per pair, each pair once, in the queue's order.
    let mut pairs: Vec<usize> = rig.calls.iter().map(|c| c.0).collect();
    pairs.sort_unstable();
    assert_eq!(pairs, (0..N).collect::<Vec<_>>());
    assert_eq!(learner.queue().len(), 0);
    assert_eq!(learner.next_trial(), None);
}

fn assert_six_failures_per_pair(method: Method) {
    let (verdict, records, _, rig) = run(method);
    assert_eq!(verdict, Verdict::Exhausted);
    assert_eq!(records.len(), 552, "92 × 6");
    for (chunk, pair_calls) in records.chunks(6).zip(rig.calls.chunks(6)) {
        let pair = chunk[0].pair;
        assert!(chunk.iter().all(|r| r.pair == pair), "{chunk:?}");
        assert!(pair_calls.iter().all(|c| c.0 == pair));
        assert!(chunk[..5].iter().all(|r| r.decision == Decision::None));
    }
    assert_eq!(records[5].decision, Decision::DropPair);
    assert_eq!(records[551].decision, Decision::Exhausted);
    // f is still logged with L = 1.
    assert_f(&records[..2], &[0.6321, 0.8647]);
}

#[test]
fn m1_takes_exactly_552_trials() {
    assert_six_failures_per_pair(Method::M1 { epsilon: 0.1 });
}

#[test]
fn m2_takes_exactly_552_trials() {
    assert_six_failures_per_pair(Method::M2 { tau: 1.0 });
}

#[test]
fn m4_patient_gives_up_at_trial_11() {
    let (verdict, records, learner, _) = run(Method::M4 { gamma: 0.01 });
    assert_eq!(verdict, Verdict::NotGraspable);
    assert_f(
        &records,
        &[
            0.1987, 0.2964, 0.3916, 0.4854, 0.5785, 0.6711, 0.7634, 0.8554, 0.9473, 1.0390, 1.1307,
        ],
    );
    assert_eq!(records[10].decision, Decision::NotGraspable);
    assert!(records[10].f >= learner.frustration_limit());
    assert!(records[9].f < learner.frustration_limit());
    // Trial 1: E = 1/2, d = 0 → L = 5.
    assert_eq!((records[0].expectancy, records[0].leak), (0.5, 5.0));
}

#[test]
fn m4_impulsive_gives_up_at_trial_4() {
    let (verdict, records, _, _) = run(Method::M4 { gamma: 100.0 });
    assert_eq!(verdict, Verdict::NotGraspable);
    assert_f(&records, &[0.1987, 0.5242, 0.9063, 1.3366]);
    assert_eq!(records[3].decision, Decision::NotGraspable);
    // Trial 2: E = 1/3, d = 1 → L = (10/3)/(1 + 100·0.01) = 5/3.
    assert!((records[1].leak - 5.0 / 3.0).abs() < 1e-15);
}

#[test]
fn frustration_limits_of_the_papers_objects() {
    for (n, want) in [(84, 1.115_284), (116, 1.097_295), (92, 1.109_886)] {
        let l = GraspabilityLearner::new(S0LearnerConfig::default(), n).unwrap();
        assert!((l.frustration_limit() - want).abs() < 1e-6, "n = {n}");
    }
}
