//! Behaviour of the S0 loop beyond the golden values: successes, determinism, resumption,
//! refused input.

use temper_protocol::seed::{self, Stream};

use crate::config::{Method, S0LearnerConfig};
use crate::error::S0Error;
use crate::impulsiveness::ExpectancyReading;
use crate::record::{Decision, TrialRecord, Verdict};
use crate::rig::{TrialError, TrialOutcome};
use crate::temperature::TemperatureCurve;
use crate::test_rig::{FailingRig, FnRig};
use crate::trial_loop::GraspabilityLearner;
use temper_protocol::grasp::GraspAction;

fn learner(method: Method, pairs: usize) -> GraspabilityLearner {
    let config = S0LearnerConfig {
        run_seed: 31,
        method,
        ..Default::default()
    };
    GraspabilityLearner::new(config, pairs).unwrap()
}

const OK: TrialOutcome = TrialOutcome {
    success: true,
    ov_cm: 0.0,
};
const FAIL: TrialOutcome = TrialOutcome {
    success: false,
    ov_cm: 0.5,
};

fn step(l: &mut GraspabilityLearner, o: TrialOutcome) -> TrialRecord {
    l.next_trial().unwrap();
    l.record(o).unwrap()
}

#[test]
fn k_consecutive_successes_make_the_object_graspable() {
    for k in [1, 3, 5] {
        let mut l = GraspabilityLearner::new(
            S0LearnerConfig {
                successes_to_graspable: k,
                ..Default::default()
            },
            10,
        )
        .unwrap();
        let mut rig = FnRig(|_, _, _| Ok(OK));
        let mut records = Vec::new();
        assert_eq!(
            l.run_to_decision(&mut rig, |r| records.push(*r)),
            Ok(Verdict::Graspable)
        );
        assert_eq!(records.len(), k as usize);
        assert!(records.iter().all(|r| r.pair == records[0].pair));
        assert_eq!(records.last().unwrap().decision, Decision::Graspable);
    }
}

#[test]
fn a_failure_resets_the_success_run() {
    // M1 (no frustration rule): S S F S S S → graspable at trial 6 on the same pair.
    let mut l = learner(Method::M1 { epsilon: 0.1 }, 4);
    let script = [OK, OK, FAIL, OK, OK, OK];
    let decisions: Vec<Decision> = script.iter().map(|&o| step(&mut l, o).decision).collect();
    assert_eq!(decisions[..5], [Decision::None; 5]);
    assert_eq!(decisions[5], Decision::Graspable);
    assert_eq!(l.verdict(), Some(Verdict::Graspable));
    assert_eq!(l.next_trial(), None);
    assert_eq!(l.record(OK), Err(S0Error::Finished(Verdict::Graspable)));
}

#[test]
fn temperature_and_leak_come_from_the_state_before_the_trial() {
    let mut l = learner(Method::M3, 5);
    let r1 = step(
        &mut l,
        TrialOutcome {
            success: false,
            ov_cm: 0.0,
        },
    );
    let r2 = step(
        &mut l,
        TrialOutcome {
            success: false,
            ov_cm: 0.0,
        },
    );
    let curve = TemperatureCurve::default();
    assert_eq!(r1.tau, Some(curve.tau(0.0)));
    assert_eq!(r2.tau, Some(curve.tau(r1.f)));
    assert_eq!((r1.expectancy, r2.expectancy), (0.5, 1.0 / 3.0));
    // Ov = 0 → tolerance 1 > f: the pair stays until the |A| cap.
    assert_eq!((r1.decision, r2.decision), (Decision::None, Decision::None));
    assert_eq!(r1.pair, r2.pair);
    let m2 = step(&mut learner(Method::M2 { tau: 0.7 }, 5), OK);
    assert_eq!(m2.tau, Some(0.7));
    assert_eq!(
        step(&mut learner(Method::M1 { epsilon: 0.1 }, 5), OK).tau,
        None
    );
}

#[test]
fn the_literal_expectancy_reading_is_the_greedy_probability() {
    let config = S0LearnerConfig {
        method: Method::M4 { gamma: 0.01 },
        impulsiveness: crate::impulsiveness::ImpulsivenessModel {
            expectancy: ExpectancyReading::GreedyProbability,
            ..Default::default()
        },
        ..Default::default()
    };
    let mut l = GraspabilityLearner::new(config, 3).unwrap();
    // Q₀ = 0: every action ties, P(greedy) = 1/6 → L = 10/6.
    let req = l.next_trial().unwrap();
    assert!((req.expectancy - 1.0 / 6.0).abs() < 1e-15);
    assert!((req.leak - 10.0 / 6.0).abs() < 1e-14);
}

#[test]
fn eq3_inside_the_loop() {
    // M3, one failure with Ov 1.5: the pair is dropped, s' = the next pair (all Q = 0):
    // Q = 0 + 0.1·(0.1 + 0.9·0 − 0) = 0.01. Then three successes on the next pair.
    let mut l = learner(Method::M3, 3);
    let r = step(
        &mut l,
        TrialOutcome {
            success: false,
            ov_cm: 1.5,
        },
    );
    assert_eq!(r.decision, Decision::DropPair);
    let a = r.action().unwrap();
    assert!((l.q().get(r.pair, a).unwrap() - 0.01).abs() < 1e-15);
    let r = step(&mut l, OK);
    let b = r.action().unwrap();
    // 0.1·(10 + 0.9·0) = 1 (the row's max was 0 before the update).
    assert!((l.q().get(r.pair, b).unwrap() - 1.0).abs() < 1e-15);
}

#[test]
fn same_seeds_give_identical_records_and_seeds_follow_the_derivation() {
    let outcome = |pair: usize, a: GraspAction, seed: u64| {
        Ok(TrialOutcome {
            success: (seed ^ pair as u64 ^ a.index() as u64).is_multiple_of(3),
            ov_cm: (seed % 7) as f64 * 0.3,
        })
    };
    let go = |run_seed: u64, method: Method| {
        let config = S0LearnerConfig {
            run_seed,
            method,
            ..Default::default()
        };
        let mut l = GraspabilityLearner::new(config, 20).unwrap();
        let mut records = Vec::new();
        l.run_to_decision(&mut FnRig(outcome), |r| records.push(*r))
            .unwrap();
        records
    };
    for m in [
        Method::M1 { epsilon: 0.1 },
        Method::M2 { tau: 1.0 },
        Method::M3,
        Method::M4 { gamma: 100.0 },
    ] {
        let a = go(5, m);
        assert_eq!(a, go(5, m));
        assert_ne!(a, go(6, m));
        for r in &a {
            let want = seed::derive(5, Stream::Episode, u64::from(r.trial - 1));
            assert_eq!(r.seed, want);
        }
    }
}

#[test]
fn a_checkpoint_resumes_to_the_same_records() {
    let rig = || {
        FnRig(|pair: usize, _, seed: u64| {
            Ok(TrialOutcome {
                success: (seed + pair as u64).is_multiple_of(4),
                ov_cm: 0.2,
            })
        })
    };
    let config = S0LearnerConfig {
        run_seed: 8,
        method: Method::M2 { tau: 1.0 },
        ..Default::default()
    };
    let mut whole = GraspabilityLearner::new(config.clone(), 12).unwrap();
    let mut want = Vec::new();
    whole
        .run_to_decision(&mut rig(), |r| want.push(*r))
        .unwrap();
    assert!(want.len() > 4, "{}", want.len());

    // Stop after 3 trials with the 4th requested (in flight), checkpoint, restore, go on.
    let mut first = GraspabilityLearner::new(config, 12).unwrap();
    let mut got = Vec::new();
    let mut r = rig();
    for _ in 0..3 {
        let req = first.next_trial().unwrap();
        let o = crate::rig::TrialRig::execute(&mut r, req.pair, req.action, req.seed).unwrap();
        got.push(first.record(o).unwrap());
    }
    let in_flight = first.next_trial().unwrap();
    let json = serde_json::to_string(&first).unwrap();
    let mut resumed: GraspabilityLearner = serde_json::from_str(&json).unwrap();
    assert_eq!(resumed, first);
    assert_eq!(resumed.next_trial(), Some(in_flight));
    resumed
        .run_to_decision(&mut rig(), |r| got.push(*r))
        .unwrap();
    assert_eq!(got, want);
    assert_eq!(resumed, whole);
}

#[test]
fn inconsistent_checkpoints_are_refused() {
    let mut l = learner(Method::M3, 4);
    l.next_trial();
    let good: serde_json::Value = serde_json::to_value(&l).unwrap();
    let tamper = |edit: &dyn Fn(&mut serde_json::Value)| {
        let mut v = good.clone();
        edit(&mut v);
        serde_json::from_value::<GraspabilityLearner>(v)
            .unwrap_err()
            .to_string()
    };
    let e = tamper(&|v| v["queue"][0] = 9.into());
    assert!(e.contains("queued pair 9"), "{e}");
    let e = tamper(&|v| v["queue"][1] = v["queue"][0].clone());
    assert!(e.contains("queued twice"), "{e}");
    let e = tamper(&|v| v["pairs"] = 5.into());
    assert!(e.contains("Q has 4 rows for 5 pairs"), "{e}");
    let e = tamper(&|v| v["pending"]["seed"] = 1.into());
    assert!(e.contains("wrong seed"), "{e}");
    let e = tamper(&|v| v["config"]["alpha"] = 2.0.into());
    assert!(e.contains("alpha"), "{e}");
    let e = tamper(&|v| v["queue"] = serde_json::json!([]));
    assert!(e.contains("queue is empty"), "{e}");
    assert!(serde_json::from_value::<GraspabilityLearner>(good).is_ok());
}

#[test]
fn a_pending_trial_is_repeated_until_recorded() {
    let mut l = learner(Method::M3, 6);
    assert_eq!(l.record(OK), Err(S0Error::NoTrialPending));
    let req = l.next_trial().unwrap();
    assert_eq!(l.next_trial(), Some(req));
    for bad in [f64::NAN, -0.1, f64::INFINITY] {
        let e = l.record(TrialOutcome {
            success: false,
            ov_cm: bad,
        });
        assert!(matches!(e, Err(S0Error::BadOutcome(_))), "{e:?}");
    }
    assert_eq!(l.pending(), Some(&req));
    assert_eq!(l.trials(), 0);

    // A rig fault leaves the trial pending; the rerun gets the same pair, action and seed.
    let mut broken = FnRig(|_, _, _| Err(TrialError::Aborted("arm driver timed out".into())));
    let e = l.run_to_decision(&mut broken, |_| {}).unwrap_err();
    assert!(e.to_string().contains("arm driver timed out"), "{e}");
    let mut rig = FailingRig::default();
    l.run_to_decision(&mut rig, |_| {}).unwrap();
    assert_eq!(rig.calls[0], (req.pair, req.action, req.seed));
}

#[test]
fn construction_refuses_no_pairs_and_bad_config() {
    assert_eq!(
        GraspabilityLearner::new(S0LearnerConfig::default(), 0),
        Err(S0Error::NoPairs)
    );
    let bad = S0LearnerConfig {
        alpha: -1.0,
        ..Default::default()
    };
    let e = GraspabilityLearner::new(bad, 3).unwrap_err();
    assert!(e.to_string().contains("alpha"), "{e}");
}

#[test]
fn m3_drops_a_pair_exactly_when_f_reaches_its_tolerance() {
    // After one failure f = 1 − e^{−1} = 0.6321; Eq. 7 at φ = 1: e^{−Ov}. The boundary is
    // Ov = −ln(0.6321) = 0.4587 cm.
    let first = |ov_cm| {
        step(
            &mut learner(Method::M3, 5),
            TrialOutcome {
                success: false,
                ov_cm,
            },
        )
    };
    let kept = first(0.45);
    assert!(kept.tolerance > kept.f, "{kept:?}");
    assert_eq!(kept.decision, Decision::None);
    let dropped = first(0.47);
    assert!(dropped.tolerance < dropped.f, "{dropped:?}");
    assert_eq!(dropped.decision, Decision::DropPair);
    // M2 ignores the tolerance whatever Ov is.
    let m2 = step(
        &mut learner(Method::M2 { tau: 1.0 }, 5),
        TrialOutcome {
            success: false,
            ov_cm: 50.0,
        },
    );
    assert_eq!(m2.decision, Decision::None);
}

#[test]
fn the_failure_cap_drops_a_pair_that_never_moves_under_m3_and_m4() {
    // Ov = 0 → tolerance 1 > f: only the |A| = 6 safety cap drops the pair.
    for m in [Method::M3, Method::M4 { gamma: 0.01 }] {
        let mut l = learner(m, 3);
        let still = TrialOutcome {
            success: false,
            ov_cm: 0.0,
        };
        let decisions: Vec<Decision> = (0..6).map(|_| step(&mut l, still).decision).collect();
        // M4 Γ = 0.01: f = 0.1987 … 0.6711 after six, still under 1 and under the limit.
        assert_eq!(decisions[..5], [Decision::None; 5], "{m:?}");
        assert_eq!(decisions[5], Decision::DropPair, "{m:?}");
        assert_eq!(l.queue().len(), 2);
    }
}
