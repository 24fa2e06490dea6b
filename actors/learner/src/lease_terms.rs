//! What one lease lets the learner do (its quantum of trials or episodes, or of seconds), and
//! where the run's [`crate::checkpoint::Checkpoint`] lives; shared by both papers.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};
use temper_protocol::SecondsOrZero;

/// What one lease lets the learner do, and where the run's checkpoint lives.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields, default)]
pub struct LeaseTerms {
    /// Trials (S0) or episodes (S1) the lease covers; 0: the rest of the run.
    pub trials: u32,
    /// Seconds the lease covers, checked between trials; 0: no limit.
    pub seconds: SecondsOrZero,
    /// The run's checkpoint file: restored at start when it exists, rewritten after every
    /// record. None: no checkpoint (a run started by hand).
    pub checkpoint: Option<PathBuf>,
    /// fsync every checkpoint before the next trial (real rigs: a power cut loses at most the
    /// trial in flight).
    pub durable: bool,
}

impl LeaseTerms {
    /// Starts counting this lease's use.
    pub fn start(&self) -> LeaseClock {
        LeaseClock {
            trials: self.trials,
            seconds: self.seconds.duration(),
            started: Instant::now(),
            served: 0,
        }
    }
}

/// How much of a lease is used.
#[derive(Debug, Clone)]
pub struct LeaseClock {
    trials: u32,
    seconds: Duration,
    started: Instant,
    served: u32,
}

impl LeaseClock {
    /// Counts one finished trial or episode.
    pub fn served_one(&mut self) {
        self.served += 1;
    }

    /// Whether the lease's quantum is used up (its trials, or its seconds).
    pub fn used_up(&self) -> bool {
        (self.trials > 0 && self.served >= self.trials)
            || (!self.seconds.is_zero() && self.started.elapsed() >= self.seconds)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lease_is_used_up_after_its_trials_and_never_without_a_quantum() {
        let terms = LeaseTerms {
            trials: 2,
            ..LeaseTerms::default()
        };
        let mut clock = terms.start();
        assert!(!clock.used_up());
        clock.served_one();
        assert!(!clock.used_up());
        clock.served_one();
        assert!(clock.used_up());
        let mut unlimited = LeaseTerms::default().start();
        (0..1000).for_each(|_| unlimited.served_one());
        assert!(!unlimited.used_up());
    }

    #[test]
    fn a_bad_number_of_seconds_is_refused_at_parse_naming_the_bound() {
        let terms: LeaseTerms = serde_json::from_str(r#"{"seconds":2.5}"#).unwrap();
        assert_eq!(terms.seconds.duration(), Duration::from_millis(2500));
        for (json, bound) in [
            (r#"{"seconds":1e20}"#, "beyond the bound of 1000000 s"),
            (r#"{"seconds":-1}"#, "must be at least 0 s"),
        ] {
            let e = serde_json::from_str::<LeaseTerms>(json)
                .unwrap_err()
                .to_string();
            assert!(e.contains(bound), "{json}: {e}");
        }
    }
}
