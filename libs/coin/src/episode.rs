//! The S1 episode loop, science §4.3 (the paper's pseudo-code with its OR→AND bug fixed), over any
//! [`CoinRig`].

use serde::{Deserialize, Serialize};
use temper_protocol::arm::ArmMotion;
use temper_protocol::control::{CoinEnding, EpisodeRecord, Phase};

use temper_policy_rng::PolicyRng;

use crate::params::{CoinParams, ParamsError};
use crate::policy::{effective_actions, eps_greedy, greedy_among};
use crate::qtable::{CoinQTable, Next};
use crate::reward::{step_reward, terminal};
use crate::rig::CoinRig;

/// \[I\] Greedy evaluation episodes after training (ε = 0, no learning; science §4.7): 10.
pub const GREEDY_EPISODES: u32 = 10;

/// One coin learning run's learner: the Q table, the policy's random stream and the parameters.
#[derive(Debug, Clone)]
pub struct CoinLearner {
    params: CoinParams,
    q: CoinQTable,
    rng: PolicyRng,
}

/// A checkpointed state that this run cannot go on from.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RestoreError {
    /// The run's parameters are out of range.
    #[error(transparent)]
    Params(#[from] ParamsError),
    /// The state's policy stream is another run's.
    #[error("the checkpoint's policy stream (seed {seed}) is not run `{run_id}`'s")]
    ForeignStream {
        /// The seed of the checkpoint's stream.
        seed: u64,
        /// The run being restored.
        run_id: String,
    },
}

/// What a coin learner keeps between episodes: the whole of a checkpoint's state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoinState {
    /// The Q table.
    pub q: CoinQTable,
    /// The policy's random stream, at its position.
    pub rng: PolicyRng,
}

impl CoinLearner {
    /// A fresh learner (Q₀ = 0) for a run's parameters, which are validated here.
    pub fn new(params: CoinParams) -> Result<Self, ParamsError> {
        params.validate()?;
        let rng = PolicyRng::new(params.policy_seed());
        Ok(Self {
            params,
            q: CoinQTable::new(),
            rng,
        })
    }

    /// A learner that goes on from a checkpointed `state` of a run with these parameters;
    /// a stream that is not the run's own is refused.
    pub fn restore(params: CoinParams, state: CoinState) -> Result<Self, RestoreError> {
        params.validate()?;
        if state.rng.seed() != params.policy_seed() {
            return Err(RestoreError::ForeignStream {
                seed: state.rng.seed(),
                run_id: params.run_id,
            });
        }
        Ok(Self {
            params,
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

    /// The run's parameters.
    pub fn params(&self) -> &CoinParams {
        &self.params
    }

    /// The Q table learned so far.
    pub fn q(&self) -> &CoinQTable {
        &self.q
    }

    /// The Q table, mutable (to restore a checkpoint).
    pub fn q_mut(&mut self) -> &mut CoinQTable {
        &mut self.q
    }

    /// Runs episode `index` of `phase` on `rig` and returns its record.
    ///
    /// [`Phase::Train`] selects with the configured ε and learns (Eq. 1); [`Phase::Greedy`] selects
    /// with ε = 0 and learns nothing (science §4.7, Fig 9 of §4.6). A camera that sees no coin at
    /// the start makes the episode [`CoinEnding::Skipped`]: no action, no learning.
    pub fn episode<R: CoinRig>(
        &mut self,
        rig: &mut R,
        phase: Phase,
        index: u32,
    ) -> Result<EpisodeRecord, R::Error> {
        let seed = self.params.episode_seed(phase, index);
        let (epsilon, learns) = match phase {
            Phase::Train => (self.params.epsilon, true),
            Phase::Greedy => (0.0, false),
        };
        let learning = self.params.learning();
        let epochs = self.params.epochs;
        let mut record = EpisodeRecord {
            run_id: self.params.run_id.clone(),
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

        // science §4.3 episode loop: reset the coin, wait for the camera, skip without a coin.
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
            // science §4.2 Table III: −1 per action, −10 per finger pushed past its limit.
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
mod tests;
