//! The S1 episode loop, SPEC §4 (the paper's pseudo-code with its OR→AND bug fixed), over any
//! [`CoinRig`].

use serde::{Deserialize, Serialize};
use temper_protocol::arm::ArmMotion;
use temper_protocol::control::{CoinEnding, EpisodeRecord, Phase};

use crate::config::{CoinLearnerConfig, ConfigError};
use crate::policy::{effective_actions, eps_greedy, greedy_among};
use crate::qtable::{Next, QTable};
use crate::reward::{step_reward, terminal};
use crate::rig::{CoinRig, RigError};
use crate::s0::policy_rng::PolicyRng;

/// One coin learning run's learner: the Q table, the policy's random stream and the settings.
#[derive(Debug, Clone)]
pub struct CoinLearner {
    config: CoinLearnerConfig,
    q: QTable,
    rng: PolicyRng,
}

/// What a coin learner keeps between episodes: the whole of a checkpoint's state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoinState {
    /// The Q table.
    pub q: QTable,
    /// The policy's random stream, at its position.
    pub rng: PolicyRng,
}

impl CoinLearner {
    /// A fresh learner (Q₀ = 0) for a configuration, which is validated here.
    pub fn new(config: CoinLearnerConfig) -> Result<Self, ConfigError> {
        config.validate()?;
        let rng = PolicyRng::new(config.policy_seed());
        Ok(Self {
            config,
            q: QTable::new(),
            rng,
        })
    }

    /// A learner that goes on from a checkpointed `state` of a run with this configuration;
    /// a stream that is not the run's own is refused.
    pub fn restore(config: CoinLearnerConfig, state: CoinState) -> Result<Self, ConfigError> {
        config.validate()?;
        if state.rng.seed() != config.policy_seed() {
            return Err(ConfigError(format!(
                "the checkpoint's policy stream (seed {}) is not run `{}`'s",
                state.rng.seed(),
                config.run_id
            )));
        }
        Ok(Self {
            config,
            q: state.q,
            rng: state.rng,
        })
    }

    /// Its state, as a checkpoint holds it.
    pub fn state(&self) -> CoinState {
        CoinState {
            q: self.q.clone(),
            rng: self.rng.clone(),
        }
    }

    /// The configuration.
    pub fn config(&self) -> &CoinLearnerConfig {
        &self.config
    }

    /// The Q table learned so far.
    pub fn q(&self) -> &QTable {
        &self.q
    }

    /// The Q table, mutable (to restore a checkpoint).
    pub fn q_mut(&mut self) -> &mut QTable {
        &mut self.q
    }

    /// Runs episode `index` of `phase` on `rig` and returns its record.
    ///
    /// [`Phase::Train`] selects with the configured ε and learns (Eq. 1); [`Phase::Greedy`]
    /// selects with ε = 0 and learns nothing (SPEC Fig 9). A camera that sees no coin at the
    /// start makes the episode [`CoinEnding::Skipped`]: no action, no learning.
    pub fn episode<R: CoinRig>(
        &mut self,
        rig: &mut R,
        phase: Phase,
        index: u32,
    ) -> Result<EpisodeRecord, RigError> {
        let seed = self.config.episode_seed(phase, index);
        let (epsilon, learns) = match phase {
            Phase::Train => (self.config.epsilon, true),
            Phase::Greedy => (0.0, false),
        };
        let learning = self.config.learning();
        let epochs = self.config.epochs;
        let mut record = EpisodeRecord {
            run_id: self.config.run_id.clone(),
            episode: index,
            phase,
            seed,
            actions: 0,
            clamped: 0,
            episode_return: 0.0,
            ending: CoinEnding::Skipped,
            grasp_time_s: 0.0,
            malformed_datagrams: 0,
        };

        // SPEC §4 episode loop: reset the coin, wait for the camera, skip without a coin.
        rig.reset_scene(seed)?;
        let start = rig.read_camera()?;
        record.malformed_datagrams = start.malformed_datagrams;
        let Some(coin) = start.coin else {
            tracing::debug!("no coin at the start: episode skipped");
            return Ok(record);
        };
        rig.arm(ArmMotion::OverTarget, coin.position_mm)?;
        let open = rig.open_gripper()?;
        let mut s = open.state()?;
        // Grasp time runs from the gripper's clock when the first action starts (just after
        // the open) to the end of the last action.
        let mut last_ns = open.device_time_ns;
        let mut closed_now = open.closed;

        for epoch in 0..epochs {
            let a = if learns {
                eps_greedy(self.q.row(s), epsilon, self.rng.rng())
            } else {
                // [I] The frozen greedy policy skips actions that would only push closed
                // fingers (unvisited actions keep the optimistic Q₀ = 0 and would trap it).
                greedy_among(self.q.row(s), effective_actions(closed_now), self.rng.rng())
            };
            let after = rig.step(a)?;
            closed_now = after.closed;
            let s2 = after.state()?;
            last_ns = after.device_time_ns;
            record.actions += 1;
            record.clamped += u32::from(after.clamped_count() > 0);
            // SPEC §4 Table III: −1 per action, −10 per finger pushed past its limit.
            let mut r = step_reward(after.clamped);
            let closed = after.both_closed();
            if closed || epoch + 1 == epochs {
                // The camera can see the table only once the arm is out of the way.
                rig.arm(ArmMotion::Away, coin.position_mm)?;
                let end = rig.read_camera()?;
                record.malformed_datagrams = end.malformed_datagrams;
                let (ending, bonus) = terminal(closed, end.coin.is_some());
                r += bonus;
                if learns {
                    self.q.update(s, a, r, Next::Terminal, learning);
                }
                record.episode_return += r;
                record.ending = ending;
                tracing::trace!(epoch, action = ?a, r, ?ending, "terminal step");
                break;
            }
            if learns {
                self.q.update(s, a, r, Next::State(s2), learning);
            }
            record.episode_return += r;
            tracing::trace!(epoch, action = ?a, r, "step");
            s = s2;
        }

        rig.open_gripper()?;
        record.grasp_time_s = last_ns.saturating_sub(open.device_time_ns) as f64 * 1e-9;
        Ok(record)
    }
}

#[cfg(test)]
mod tests {
    use temper_protocol::gripper::FingerAction;

    use super::*;
    use crate::fake_rig::{COIN_MM, Call, FakeRig, Pick, STEP_NS};
    use crate::rig::{Device, Verdict};
    use crate::state::{MAX_STEP, State};

    fn learner(epochs: u32, epsilon: f64) -> CoinLearner {
        CoinLearner::new(CoinLearnerConfig {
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
        let seed = l.config().episode_seed(Phase::Train, 4);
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
        assert_eq!(rec.seed, l.config().episode_seed(Phase::Greedy, 2));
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
        assert!(matches!(
            err,
            RigError::Peer {
                device: Device::Gripper,
                verdict: Verdict::Fault,
                ..
            }
        ));
        assert!(err.to_string().contains("servo 2 overheated"), "{err}");
    }

    #[test]
    fn a_step_index_out_of_range_is_a_malformed_reply() {
        let mut l = learner(50, 0.3);
        let mut rig = FakeRig::new(Pick::OnClosure);
        rig.bad_steps = true;
        let err = l.episode(&mut rig, Phase::Train, 0).unwrap_err();
        assert!(matches!(
            err,
            RigError::Malformed {
                device: Device::Gripper,
                ..
            }
        ));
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
        assert_ne!(qa, QTable::new(), "training must have learned something");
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
        let mut second = CoinLearner::restore(first.config().clone(), state).unwrap();
        // Another rig, as the next lease may give.
        head.extend(run(&mut second, &mut FakeRig::new(Pick::OnClosure), 5..12));
        assert_eq!(head, all);
        assert_eq!(second.q(), straight.q());
        let other = CoinLearnerConfig {
            run_seed: 12,
            ..first.config().clone()
        };
        let err = CoinLearner::restore(other, first.state()).unwrap_err();
        assert!(err.0.contains("policy stream"), "{err}");
    }
}
