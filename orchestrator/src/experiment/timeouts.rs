//! `[timeouts]`: how long the deployment waits for its processes. Each is a [`Seconds`], so a
//! value out of bounds is refused when the file is read, naming the field and the bound.

use serde::{Deserialize, Serialize};
use temper_protocol::Seconds;

/// Timeouts of the deployment, s.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Timeouts {
    /// How long a process may take to connect to its peers.
    pub connect_s: Seconds,
    /// How long a request may wait for its reply.
    pub reply_s: Seconds,
    /// How long a stopping process may take before it is killed.
    pub stop_s: Seconds,
    /// How long a process may go without a heartbeat before it counts as hung.
    pub activity_s: Seconds,
    /// How long a learner waits for the operator to present a real rig's scene
    /// (`present = "operator"`); its reply timeout is at least this on such a pool.
    pub operator_s: Seconds,
}

impl Default for Timeouts {
    fn default() -> Self {
        Self {
            connect_s: Seconds::lit(20.0),
            reply_s: Seconds::lit(10.0),
            stop_s: Seconds::lit(5.0),
            activity_s: Seconds::lit(30.0),
            operator_s: Seconds::lit(600.0),
        }
    }
}
