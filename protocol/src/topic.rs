//! Service names and their quality of service, defined once for creator and opener alike.
//!
//! A service name is `temper/p<version>/<scope>/<path>`: the protocol version is part of the
//! name, so a peer built from another protocol version can never open our services by
//! accident. [`parse_service_name`] lets the runtime recognise such a peer and name both versions
//! in its error.

use serde::{Serialize, de::DeserializeOwned};

use crate::ZeroCopy;
use crate::header::Message;

/// Where a service lives: on one rig, or once for the whole deployment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scope {
    /// One service per rig (`temper/p1/rig0/gripper/command`).
    Rig,
    /// One service per deployment (`temper/p1/control/heartbeat`).
    Deployment,
}

/// Quality of service of a publish-subscribe service (and its companion event service).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Qos {
    /// Queue depth per subscriber.
    pub buffer: usize,
    /// Samples a late subscriber may still get.
    pub history: usize,
    /// Publishers at once (a learner handing its rig to the next needs two).
    pub max_publishers: usize,
    /// Subscribers at once.
    pub max_subscribers: usize,
    /// `true`: a full queue overwrites its oldest sample; `false`: the sender waits, nothing is
    /// dropped.
    pub safe_overflow: bool,
}

impl Qos {
    /// The queue of a rig's recorder on a service of this QoS: deep enough for any burst of
    /// the control loop between two of its polls, so it never makes a publisher overwrite a
    /// sample it has not read. Every service allows it (its largest subscriber queue); the
    /// actors' own queues stay at [`Qos::buffer`]. 256: some 14 ms of a service at the S1
    /// step's full simulated speed (18,000 a second), against the few ms a busy machine may
    /// keep the recorder's tapping thread from its core.
    pub const RECORDER_BUFFER: usize = 256;

    /// The largest subscriber queue a service of this QoS allows (see [`Qos::RECORDER_BUFFER`]).
    pub const fn max_buffer(&self) -> usize {
        if self.buffer > Self::RECORDER_BUFFER {
            self.buffer
        } else {
            Self::RECORDER_BUFFER
        }
    }

    /// Request/reply traffic of the control loop: small queues, newest wins.
    pub const CONTROL_LOOP: Qos = Qos {
        buffer: 8,
        history: 0,
        max_publishers: 4,
        max_subscribers: 4,
        safe_overflow: true,
    };
}

/// A data-plane topic: a `#[repr(C)]` payload on a named service.
pub trait Topic {
    /// The zero-copy payload.
    type Payload: Message + ZeroCopy;
    /// Path below the scope, e.g. `gripper/command`.
    const PATH: &'static str;
    /// Rig or deployment scope.
    const SCOPE: Scope;
    /// Quality of service.
    const QOS: Qos = Qos::CONTROL_LOOP;
}

/// A control-plane topic: serde messages encoded with [`crate::codec`] in a byte slice.
pub trait ControlTopic {
    /// The message type.
    type Message: Serialize + DeserializeOwned + core::fmt::Debug;
    /// Path below the scope, e.g. `control/reports`.
    const PATH: &'static str;
    /// Deployment scope, unless a topic says otherwise.
    const SCOPE: Scope = Scope::Deployment;
    /// Quality of service.
    const QOS: Qos;
    /// Largest encoded message in bytes.
    const MAX_LEN: usize;
}

/// The full service name of `path` in `scope_id` (a rig id, or `deployment`) at `version`.
pub fn service_name(version: u32, scope_id: &str, path: &str) -> String {
    format!("temper/p{version}/{scope_id}/{path}")
}

/// Splits a temper service name into its protocol version and the rest (`rig0/gripper/command`).
/// Returns `None` for names that are not temper services.
pub fn parse_service_name(name: &str) -> Option<(u32, &str)> {
    let rest = name.strip_prefix("temper/p")?;
    let (version, rest) = rest.split_once('/')?;
    Some((version.parse().ok()?, rest))
}

/// The scope id of deployment-wide services.
pub const DEPLOYMENT_SCOPE: &str = "deployment";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_carry_the_version_and_parse_back() {
        let name = service_name(7, "rig0", "gripper/command");
        assert_eq!(name, "temper/p7/rig0/gripper/command");
        assert_eq!(parse_service_name(&name), Some((7, "rig0/gripper/command")));
        assert_eq!(parse_service_name("robot/arm/cmd"), None);
        assert_eq!(parse_service_name("temper/px/rig0/a"), None);
    }
}
