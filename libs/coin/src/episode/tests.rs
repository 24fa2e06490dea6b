//! The episode loop over the fake coin world: Table III's rewards, Eq. 1's updates, the
//! request order, the greedy phase, faults and checkpoints.

use temper_protocol::gripper::FingerAction;

use super::*;
use crate::fake_rig::{COIN_MM, Call, FakeError, FakeRig, Pick, STEP_NS};
use crate::state::{MAX_STEP, State, StateError};

fn learner(epochs: u32, epsilon: f64) -> CoinLearner {
    CoinLearner::new(CoinParams {
        run_id: "test-run".into(),
        run_seed: 11,
        epochs,
        epsilon,
        ..Default::default()
    })
    .unwrap()
}

/// Makes `a` the unique best action in every state, so an ε = 0 policy takes it.
fn prefer(l: &mut CoinLearner, a: FingerAction) {
    for i1 in 0..=MAX_STEP {
        for i2 in 0..=MAX_STEP {
            l.q_mut().set(State::from_steps(i1, i2).unwrap(), a, 1.0);
        }
    }
}

fn st(i1: u8, i2: u8) -> State {
    State::from_steps(i1, i2).unwrap()
}

#[test]
fn closing_both_fingers_ends_the_episode_and_learns_without_bootstrap() {
    let mut l = learner(50, 0.0);
    prefer(&mut l, FingerAction::CloseBoth);
    let mut rig = FakeRig::new(Pick::OnClosure);
    let rec = l.episode(&mut rig, Phase::Train, 0).unwrap();
    assert_eq!(rec.ending, CoinEnding::ClosedCoinGone);
    assert_eq!(rec.actions, 24);
    assert_eq!(rec.clamped, 0);
    // 23 plain actions, then −1 + 20 on the closing one.
    assert!((rec.episode_return - (-4.0)).abs() < 1e-12, "{rec:?}");
    assert!((rec.grasp_time_s - 24.0 * STEP_NS as f64 * 1e-9).abs() < 1e-9);
    let both = FingerAction::CloseBoth;
    // Eq. 1 on (k, k): 0.7·1 + 0.3·(−1 + 0.7·1) = 0.61.
    assert!((l.q().get(st(0, 0), both) - 0.61).abs() < 1e-12);
    assert!((l.q().get(st(22, 22), both) - 0.61).abs() < 1e-12);
    // Terminal: 0.7·1 + 0.3·19, no bootstrap.
    assert!((l.q().get(st(23, 23), both) - 6.4).abs() < 1e-12);
    assert_eq!(l.q().get(st(24, 24), both), 1.0);
}

#[test]
fn requests_follow_the_spec_loop_order() {
    let mut l = learner(2, 0.0);
    prefer(&mut l, FingerAction::CloseBoth);
    let mut rig = FakeRig::new(Pick::Never);
    let rec = l.episode(&mut rig, Phase::Train, 4).unwrap();
    let seed = l.params().episode_seed(Phase::Train, 4);
    assert_eq!(rec.seed, seed);
    assert_eq!(
        rig.calls,
        vec![
            Call::Reset(seed),
            Call::Camera,
            Call::Arm(ArmMotion::OverTarget, COIN_MM),
            Call::Open,
            Call::Step(FingerAction::CloseBoth),
            Call::Step(FingerAction::CloseBoth),
            Call::Arm(ArmMotion::Away, COIN_MM),
            Call::Camera,
            Call::Open,
        ]
    );
}

#[test]
fn the_epoch_limit_with_the_coin_there_ends_at_minus_thirty() {
    let mut l = learner(5, 0.0);
    prefer(&mut l, FingerAction::CloseBoth);
    let mut rig = FakeRig::new(Pick::Never);
    let rec = l.episode(&mut rig, Phase::Train, 0).unwrap();
    assert_eq!(rec.ending, CoinEnding::LimitCoinThere);
    assert_eq!(rec.actions, 5);
    assert!((rec.episode_return - (-35.0)).abs() < 1e-12, "{rec:?}");
    // The fifth action is terminal: 0.7·1 + 0.3·(−1 − 30).
    let q = l.q().get(st(4, 4), FingerAction::CloseBoth);
    assert!((q - (-8.6)).abs() < 1e-12, "{q}");
}

#[test]
fn the_coin_gone_without_closure_earns_twenty_five() {
    let mut l = learner(5, 0.0);
    prefer(&mut l, FingerAction::CloseBoth);
    let rec = l
        .episode(&mut FakeRig::new(Pick::Always), Phase::Train, 0)
        .unwrap();
    assert_eq!(rec.ending, CoinEnding::OpenCoinGone);
    assert!((rec.episode_return - 20.0).abs() < 1e-12, "{rec:?}");
}

#[test]
fn closed_with_the_coin_still_there_is_a_failure() {
    let mut l = learner(50, 0.0);
    prefer(&mut l, FingerAction::CloseBoth);
    let mut rig = FakeRig::new(Pick::Never);
    rig.close_at = 3;
    let rec = l.episode(&mut rig, Phase::Train, 0).unwrap();
    assert_eq!(rec.ending, CoinEnding::ClosedCoinThere);
    assert_eq!(rec.actions, 3);
    assert!((rec.episode_return - (-33.0)).abs() < 1e-12, "{rec:?}");
}

#[test]
fn no_coin_at_the_start_skips_the_episode() {
    let mut l = learner(50, 0.3);
    let before = l.q().clone();
    let mut rig = FakeRig::new(Pick::OnClosure);
    rig.coin_at_start = false;
    rig.malformed = 3;
    let rec = l.episode(&mut rig, Phase::Train, 7).unwrap();
    assert_eq!(rec.ending, CoinEnding::Skipped);
    assert_eq!((rec.actions, rec.clamped, rec.episode_return), (0, 0, 0.0));
    assert_eq!(rec.malformed_datagrams, 3);
    assert_eq!(rig.calls, vec![Call::Reset(rec.seed), Call::Camera]);
    assert_eq!(*l.q(), before);
}

#[test]
fn greedy_phase_uses_epsilon_zero_learns_nothing_and_skips_futile_actions() {
    // ε = 1 in training would be uniform; the greedy phase must still follow Q.
    let mut l = learner(50, 1.0);
    prefer(&mut l, FingerAction::CloseFinger1);
    let before = l.q().clone();
    let mut rig = FakeRig::new(Pick::OnClosure);
    let rec = l.episode(&mut rig, Phase::Greedy, 2).unwrap();
    assert_eq!(*l.q(), before, "the greedy phase must not update Q");
    assert_eq!(rec.phase, Phase::Greedy);
    assert_eq!(rec.seed, l.params().episode_seed(Phase::Greedy, 2));
    let steps: Vec<&Call> = rig
        .calls
        .iter()
        .filter(|c| matches!(c, Call::Step(_)))
        .collect();
    // Finger 1 first (Q prefers it) for 24 actions; once it is closed, action 0 would only
    // push it past its limit, so the policy closes finger 2 with actions 1 or 2.
    assert!(
        steps[..24]
            .iter()
            .all(|c| **c == Call::Step(FingerAction::CloseFinger1))
    );
    assert!(
        steps[24..]
            .iter()
            .all(|c| **c != Call::Step(FingerAction::CloseFinger1))
    );
    assert_eq!(rec.actions, 48);
    assert_eq!(rec.ending, CoinEnding::ClosedCoinGone);
    let both = steps[24..]
        .iter()
        .filter(|c| ***c == Call::Step(FingerAction::CloseBoth))
        .count() as u32;
    assert_eq!(rec.clamped, both);
    let expected = -48.0 - 10.0 * f64::from(both) + 20.0;
    assert!((rec.episode_return - expected).abs() < 1e-12, "{rec:?}");
}

#[test]
fn a_rig_fault_ends_the_episode_with_the_peer_reason() {
    let mut l = learner(50, 0.3);
    let mut rig = FakeRig::new(Pick::OnClosure);
    rig.fault_on_step = Some(3);
    let err = l.episode(&mut rig, Phase::Train, 0).unwrap_err();
    assert_eq!(err, FakeError::Fault("servo 2 overheated".into()));
    assert!(err.to_string().contains("servo 2 overheated"), "{err}");
}

#[test]
fn a_step_index_out_of_range_is_the_rigs_state_error() {
    let mut l = learner(50, 0.3);
    let mut rig = FakeRig::new(Pick::OnClosure);
    rig.bad_steps = true;
    let err = l.episode(&mut rig, Phase::Train, 0).unwrap_err();
    assert_eq!(err, FakeError::State(StateError(25, 0)));
}

#[test]
fn runs_are_reproducible_and_exploring_episodes_stay_consistent() {
    let play = || {
        let mut l = learner(50, 0.3);
        let mut rig = FakeRig::new(Pick::OnClosure);
        let recs: Vec<_> = (0..20)
            .map(|e| l.episode(&mut rig, Phase::Train, e).unwrap())
            .collect();
        (recs, l.q().clone())
    };
    let (a, qa) = play();
    let (b, qb) = play();
    assert_eq!(a, b);
    assert_eq!(qa, qb);
    assert_ne!(
        qa,
        CoinQTable::new(),
        "training must have learned something"
    );
    for r in &a {
        assert!(r.actions >= 24 && r.actions <= 50, "{r:?}");
        match r.ending {
            CoinEnding::ClosedCoinGone => {}
            CoinEnding::LimitCoinThere => assert_eq!(r.actions, 50),
            other => panic!("impossible ending {other:?} in this world"),
        }
    }
}

#[test]
fn a_learner_restored_from_its_checkpoint_goes_on_as_if_never_stopped() {
    let run = |l: &mut CoinLearner, rig: &mut FakeRig, range: std::ops::Range<u32>| {
        range
            .map(|i| l.episode(rig, Phase::Train, i).unwrap())
            .collect::<Vec<_>>()
    };
    let mut straight = learner(50, 0.3);
    let all = run(&mut straight, &mut FakeRig::new(Pick::OnClosure), 0..12);
    let mut first = learner(50, 0.3);
    let mut head = run(&mut first, &mut FakeRig::new(Pick::OnClosure), 0..5);
    let bytes = temper_protocol::codec::encode(&first.state()).unwrap();
    let state: CoinState = temper_protocol::codec::decode(&bytes).unwrap();
    let mut second = CoinLearner::restore(first.params().clone(), state).unwrap();
    // Another rig, as the next lease may give.
    head.extend(run(&mut second, &mut FakeRig::new(Pick::OnClosure), 5..12));
    assert_eq!(head, all);
    assert_eq!(second.q(), straight.q());
    let other = CoinParams {
        run_seed: 12,
        ..first.params().clone()
    };
    let err = CoinLearner::restore(other, first.state()).unwrap_err();
    assert!(matches!(err, RestoreError::ForeignStream { .. }), "{err}");
    assert!(err.to_string().contains("policy stream"), "{err}");
}
