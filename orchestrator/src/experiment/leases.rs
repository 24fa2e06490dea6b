//! `[leases]`: how rigs are leased to learners (DESIGN "Rigs, leases and scheduling").

use serde::{Deserialize, Serialize};
use temper_protocol::SecondsOrZero;

/// How rigs are leased to learners.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields, default)]
pub struct LeaseSettings {
    /// Trials (S0) or episodes (S1) per lease; then the learner leaves the rig, its state in
    /// its checkpoint, and waits for its next turn. 0: a lease lasts the rest of the run.
    pub quantum_trials: u32,
    /// Seconds per lease (checked between trials); 0: no limit.
    pub quantum_s: SecondsOrZero,
    /// A lease still held this long after its grant is revoked and its trial in flight
    /// aborted; 0: no deadline.
    pub deadline_s: SecondsOrZero,
}
