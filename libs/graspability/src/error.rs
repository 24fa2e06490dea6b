//! Why the S0 learner refused something.

use crate::config::S0ConfigError;
use crate::record::Verdict;
use crate::rig::TrialError;

/// An error of the graspability learner.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum S0Error {
    /// The configuration is out of range.
    #[error(transparent)]
    Config(#[from] S0ConfigError),
    /// An object with no feasible grasp pair cannot be learned (science §2.5 keeps feasible ones).
    #[error("the object has no grasp pairs to learn over")]
    NoPairs,
    /// `record` was called with no trial requested.
    #[error("no trial is pending: call next_trial first")]
    NoTrialPending,
    /// The run has already ended.
    #[error("the run has already ended ({0:?})")]
    Finished(Verdict),
    /// The rig reported a displacement that is not a finite, non-negative number of cm.
    #[error("trial outcome has ‖O_v‖ = {0} cm; it must be finite and ≥ 0")]
    BadOutcome(f64),
    /// A restored learner state is inconsistent; the message names what.
    #[error("inconsistent learner checkpoint: {0}")]
    Checkpoint(String),
    /// The rig could not run the trial; it stays pending and can be rerun with the same seed.
    #[error(transparent)]
    Rig(#[from] TrialError),
}
