//! The whole state of one graspability run as plain data: what a checkpoint holds, and the
//! consistency checks a restored checkpoint must pass before the loop trusts it.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

use crate::config::S0LearnerConfig;
use crate::error::S0Error;
use crate::qtable::PairQTable;
use crate::record::{TrialRequest, Verdict};
use temper_policy_rng::PolicyRng;

/// Everything the reference trial loop keeps between trials (science §3.7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct LearnerState {
    /// The settings.
    pub config: S0LearnerConfig,
    /// n, the object's number of pairs.
    pub pairs: usize,
    /// Q, one row per pair.
    pub q: PairQTable,
    /// The object's frustration f.
    pub f: f64,
    /// Trials run on the object.
    pub trials: u32,
    /// Successes on the object.
    pub successes: u32,
    /// d: trials since the last success (or since the start).
    pub since_success: u32,
    /// Pairs still to try; the head is the current pair.
    pub queue: VecDeque<usize>,
    /// Consecutive successes on the current pair.
    pub consecutive_successes: u32,
    /// Consecutive failures on the current pair.
    pub consecutive_failures: u32,
    /// The trial requested and not yet recorded.
    pub pending: Option<TrialRequest>,
    /// How the run ended, once it has.
    pub verdict: Option<Verdict>,
    /// The policy's random stream.
    pub rng: PolicyRng,
}

fn bad(what: String) -> S0Error {
    S0Error::Checkpoint(what)
}

impl LearnerState {
    /// Checks that a deserialized state could have been produced by the loop, so nothing
    /// downstream can index out of range or compute with NaN.
    pub fn validate(&self) -> Result<(), S0Error> {
        self.config.validate()?;
        if self.pairs == 0 {
            return Err(S0Error::NoPairs);
        }
        if self.q.pairs() != self.pairs {
            return Err(bad(format!(
                "Q has {} rows for {} pairs",
                self.q.pairs(),
                self.pairs
            )));
        }
        if !self.q.rows().iter().flatten().all(|v| v.is_finite()) {
            return Err(bad("Q holds a non-finite value".into()));
        }
        if !self.f.is_finite() {
            return Err(bad(format!("frustration f = {} is not finite", self.f)));
        }
        let mut seen = vec![false; self.pairs];
        for &p in &self.queue {
            match seen.get_mut(p) {
                Some(s) if !*s => *s = true,
                Some(_) => return Err(bad(format!("pair {p} is queued twice"))),
                None => return Err(bad(format!("queued pair {p} ≥ {} pairs", self.pairs))),
            }
        }
        if self.queue.is_empty() && self.verdict != Some(Verdict::Exhausted) {
            return Err(bad("the queue is empty but the run is not exhausted".into()));
        }
        let counters = [
            ("successes", self.successes),
            ("since_success", self.since_success),
            ("consecutive_successes", self.consecutive_successes),
            ("consecutive_failures", self.consecutive_failures),
        ];
        for (name, v) in counters {
            if v > self.trials {
                return Err(bad(format!(
                    "{name} = {v} exceeds trials = {}",
                    self.trials
                )));
            }
        }
        if self.rng.seed() != self.config.policy_seed() {
            return Err(bad("the policy stream is not the run seed's".into()));
        }
        if let Some(p) = &self.pending {
            let expected_seed = self.config.trial_seed(u64::from(self.trials));
            if self.verdict.is_some() {
                return Err(bad("a trial is pending after the run ended".into()));
            }
            if Some(&p.pair) != self.queue.front() || p.trial != self.trials.saturating_add(1) {
                return Err(bad(format!(
                    "pending trial {} on pair {} is not the next trial on the head pair",
                    p.trial, p.pair
                )));
            }
            let tau_ok = p.tau.is_none_or(|t| t.is_finite() && t > 0.0);
            let leak_ok = p.leak.is_finite() && p.leak >= 0.0;
            if p.seed != expected_seed || !leak_ok || !tau_ok || !p.expectancy.is_finite() {
                return Err(bad(format!(
                    "pending trial {} has a wrong seed or value",
                    p.trial
                )));
            }
        }
        Ok(())
    }
}
