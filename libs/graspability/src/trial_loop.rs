//! The S0 reference trial loop, science §3.7 \[I\], as a state machine
//! that runs one trial at a time: [`GraspabilityLearner::next_trial`] says what to run,
//! [`GraspabilityLearner::record`] learns from its outcome. Its state serialises whole
//! (policy stream position included), so a run resumes from any checkpoint between trials.

use serde::{Deserialize, Serialize, Serializer};

use crate::config::{Method, S0LearnerConfig};
use crate::error::S0Error;
use crate::frustration::{drive, integrate};
use crate::impulsiveness::{ExpectancyReading, success_rate};
use crate::learner_state::LearnerState;
use crate::limit::frustration_limit;
use crate::pair_order::permutation;
use crate::qtable::{Next, PairQTable};
use crate::record::{Decision, TrialRecord, TrialRequest, Verdict};
use crate::rig::{TrialOutcome, TrialRig};
use crate::selection::Policy;
use crate::tolerance::tolerance;
use temper_policy_rng::PolicyRng;

/// One object's graspability learner (science §3): Q over its pairs, its frustration, the pair
/// queue and the policy's random stream.
///
/// Serialises to a checkpoint; deserialising checks the checkpoint's consistency.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(try_from = "LearnerState")]
pub struct GraspabilityLearner {
    s: LearnerState,
}

impl Serialize for GraspabilityLearner {
    fn serialize<S: Serializer>(&self, ser: S) -> Result<S::Ok, S::Error> {
        self.s.serialize(ser)
    }
}

impl TryFrom<LearnerState> for GraspabilityLearner {
    type Error = S0Error;
    fn try_from(s: LearnerState) -> Result<Self, S0Error> {
        s.validate()?;
        Ok(Self { s })
    }
}

impl GraspabilityLearner {
    /// A fresh run over an object with `pairs` grasp pairs: f = 0, Q = Q₀, the pairs queued in
    /// the run seed's permutation. The configuration is validated here.
    pub fn new(config: S0LearnerConfig, pairs: usize) -> Result<Self, S0Error> {
        config.validate()?;
        if pairs == 0 {
            return Err(S0Error::NoPairs);
        }
        let s = LearnerState {
            q: PairQTable::new(pairs, config.q0),
            queue: permutation(pairs, config.order_seed()).into(),
            rng: PolicyRng::new(config.policy_seed()),
            config,
            pairs,
            f: 0.0,
            trials: 0,
            successes: 0,
            since_success: 0,
            consecutive_successes: 0,
            consecutive_failures: 0,
            pending: None,
            verdict: None,
        };
        Ok(Self { s })
    }

    /// The trial to run next, or `None` once the run has ended.
    ///
    /// Computes E, τ and L from the state before the trial and draws the action. Until the
    /// outcome is recorded, every call returns the same request without drawing again, so an
    /// aborted trial is rerun unchanged (same pair, action and seed).
    pub fn next_trial(&mut self) -> Option<TrialRequest> {
        if self.s.verdict.is_some() {
            return None;
        }
        if let Some(p) = self.s.pending {
            return Some(p);
        }
        let s = &mut self.s;
        let pair = *s.queue.front()?;
        let row = *s.q.row(pair)?;
        let c = &s.config;
        let (policy, tau) = match c.method {
            Method::M1 { epsilon } => (Policy::EpsilonGreedy { epsilon }, None),
            Method::M2 { tau } => (Policy::Softmax { tau }, Some(tau)),
            // science §3.4: the τ of a trial is τ(f) from before it.
            Method::M3 | Method::M4 { .. } => {
                let tau = c.temperature.tau(s.f);
                (Policy::Softmax { tau }, Some(tau))
            }
        };
        let expectancy = match c.impulsiveness.expectancy {
            ExpectancyReading::SuccessRate => success_rate(s.successes, s.trials),
            ExpectancyReading::GreedyProbability => policy.greedy_probability(&row),
        };
        let leak = match c.method {
            // science §3.5 Eq. 6 with value = R_max.
            Method::M4 { gamma } => {
                c.impulsiveness
                    .leak(expectancy, c.reward_success, gamma, s.since_success)
            }
            _ => c.leak,
        };
        let request = TrialRequest {
            trial: s.trials.saturating_add(1),
            seed: c.trial_seed(u64::from(s.trials)),
            pair,
            action: policy.select(&row, s.rng.rng()),
            expectancy,
            tau,
            leak,
        };
        s.pending = Some(request);
        Some(request)
    }

    /// Learns from the outcome of the pending trial and returns its record.
    ///
    /// An outcome with a non-finite or negative ‖O_v‖ is refused and the trial stays pending.
    pub fn record(&mut self, outcome: TrialOutcome) -> Result<TrialRecord, S0Error> {
        let s = &mut self.s;
        if let Some(v) = s.verdict {
            return Err(S0Error::Finished(v));
        }
        let req = s.pending.ok_or(S0Error::NoTrialPending)?;
        if !(outcome.ov_cm.is_finite() && outcome.ov_cm >= 0.0) {
            return Err(S0Error::BadOutcome(outcome.ov_cm));
        }
        let c = &s.config;
        let success = outcome.success;
        s.pending = None;
        s.trials = s.trials.saturating_add(1);
        let phi = s.trials;
        // science §3.3 Eq. 5, exact step.
        s.f = integrate(s.f, req.leak, drive(success, c.failure_drive));
        if success {
            s.successes += 1;
            s.since_success = 0;
            s.consecutive_successes += 1;
            s.consecutive_failures = 0;
        } else {
            s.since_success += 1;
            s.consecutive_failures += 1;
            s.consecutive_successes = 0;
        }
        let tol = tolerance(outcome.ov_cm, phi);
        let frustration_rule = c.method.uses_frustration();
        let mut decision = if s.consecutive_successes >= c.successes_to_graspable {
            Decision::Graspable
        } else if frustration_rule && s.f >= frustration_limit(s.pairs) {
            // science §3.6 Eq. 8.
            Decision::NotGraspable
        } else if !success
            && (s.consecutive_failures >= c.failure_cap || (frustration_rule && s.f >= tol))
        {
            // science §3.6 Eq. 7 (M3/M4), and the |A| rule (M1/M2) or cap (M3/M4).
            Decision::DropPair
        } else {
            Decision::None
        };
        if decision == Decision::DropPair {
            s.queue.pop_front();
            s.consecutive_successes = 0;
            s.consecutive_failures = 0;
            if s.queue.is_empty() {
                decision = Decision::Exhausted;
            }
        }
        s.verdict = decision.verdict();
        // s' = the pair used next; no bootstrap once the run has ended (science §3.1).
        let next = match (s.verdict, s.queue.front()) {
            (None, Some(&p)) => Next::Pair(p),
            _ => Next::Terminal,
        };
        let reward = if success {
            c.reward_success
        } else {
            c.reward_failure
        };
        // science §3.1 Eq. 3; both pairs come from the validated queue, so this cannot miss.
        let _ = s.q.update(req.pair, req.action, reward, next, c.learning());
        let record = TrialRecord {
            trial: phi,
            seed: req.seed,
            pair: req.pair,
            slide_cm: req.action.slide_cm(),
            approach: req.action.approach(),
            success,
            ov_cm: outcome.ov_cm,
            f: s.f,
            leak: req.leak,
            tau: req.tau,
            expectancy: req.expectancy,
            tolerance: tol,
            decision,
        };
        tracing::debug!(
            trial = phi,
            pair = req.pair,
            success,
            f = s.f,
            ?decision,
            "S0 trial"
        );
        Ok(record)
    }

    /// Runs trials on `rig` until the run ends, handing each record to `on_record` before the
    /// next trial starts. A rig error stops the loop with the trial still pending.
    pub fn run_to_decision<R: TrialRig>(
        &mut self,
        rig: &mut R,
        mut on_record: impl FnMut(&TrialRecord),
    ) -> Result<Verdict, S0Error> {
        while let Some(req) = self.next_trial() {
            let outcome = rig.execute(req.pair, req.action, req.seed)?;
            on_record(&self.record(outcome)?);
        }
        // next_trial ends only with a verdict: the queue empties only by Exhausted.
        self.s
            .verdict
            .ok_or_else(|| S0Error::Checkpoint("the queue is empty without a verdict".into()))
    }

    /// The configuration.
    pub fn config(&self) -> &S0LearnerConfig {
        &self.s.config
    }

    /// n, the object's number of grasp pairs.
    pub fn pairs(&self) -> usize {
        self.s.pairs
    }

    /// The object's frustration f now.
    pub fn frustration(&self) -> f64 {
        self.s.f
    }

    /// science §3.6 Eq. 8's limit for this object, exp(1/√n).
    pub fn frustration_limit(&self) -> f64 {
        frustration_limit(self.s.pairs)
    }

    /// Trials recorded so far.
    pub fn trials(&self) -> u32 {
        self.s.trials
    }

    /// Successes recorded so far.
    pub fn successes(&self) -> u32 {
        self.s.successes
    }

    /// The pairs still queued, the current one first.
    pub fn queue(&self) -> impl ExactSizeIterator<Item = usize> + '_ {
        self.s.queue.iter().copied()
    }

    /// The Q table.
    pub fn q(&self) -> &PairQTable {
        &self.s.q
    }

    /// The requested trial not yet recorded, if any.
    pub fn pending(&self) -> Option<&TrialRequest> {
        self.s.pending.as_ref()
    }

    /// How the run ended, once it has.
    pub fn verdict(&self) -> Option<Verdict> {
        self.s.verdict
    }
}
