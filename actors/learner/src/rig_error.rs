//! Why a rig request failed, shared by both papers' rigs: which part of the rig
//! ([`Device`]), how a peer declined a request ([`Declined`]), and the [`RigError`] that
//! carries them.

use temper_coin::StateError;
use temper_protocol::Reason;
use temper_runtime::RuntimeError;

/// The rig's parts, as named in errors.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Device {
    /// Scene reset (the simulator on a sim rig).
    Scene,
    /// The gripper driver.
    Gripper,
    /// The arm driver.
    Arm,
    /// The smart camera.
    Camera,
    /// S0's depth frames: a frame request to the camera, answered by perception's percept.
    Frames,
    /// S0 grasp planning.
    GraspPlanning,
}

impl core::fmt::Display for Device {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::Scene => "scene",
            Self::Gripper => "gripper",
            Self::Arm => "arm",
            Self::Camera => "camera",
            Self::Frames => "camera/perception",
            Self::GraspPlanning => "grasp planning",
        })
    }
}

/// How a peer declined a request (not the S0 run's verdict, which is
/// [`temper_protocol::s0_record::Verdict`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Declined {
    /// The request was malformed and not executed.
    Rejected,
    /// The goal was refused before moving.
    Refused,
    /// The backend failed.
    Fault,
    /// No valid reading arrived in time.
    NoAnswer,
}

impl core::fmt::Display for Declined {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::Rejected => "rejected the request",
            Self::Refused => "refused the goal",
            Self::Fault => "faulted",
            Self::NoAnswer => "gave no answer",
        })
    }
}

/// Why a rig request failed. Any of these ends the run: the orchestrator reports it (and, for
/// a rig fault, reruns the episode elsewhere with the same seed).
#[derive(Debug, thiserror::Error)]
pub enum RigError {
    /// The peer answered with Rejected, Refused, Fault or NoAnswer and its reason.
    #[error("{device} {declined}: {reason}")]
    Peer {
        /// Which part of the rig.
        device: Device,
        /// How it declined.
        declined: Declined,
        /// The peer's reason text.
        reason: String,
    },
    /// The peer's reply does not make sense (unknown outcome, step out of range, NaN position).
    #[error("{device} sent a malformed reply: {what}")]
    Malformed {
        /// Which part of the rig.
        device: Device,
        /// What was wrong.
        what: String,
    },
    /// The reply echoes the request's seq but carries another trace id: a stray reply, which
    /// would be read as this episode's.
    #[error("{device} answered request {seq} of trace {request_trace} with trace {reply_trace}")]
    StrayReply {
        /// Which part of the rig.
        device: Device,
        /// The request's (and the reply's) seq.
        seq: u64,
        /// The request's trace id.
        request_trace: u64,
        /// The reply's trace id.
        reply_trace: u64,
    },
    /// The request or its reply did not get through (peer gone, timeout, iceoryx2).
    // The runtime error is shown in the message, not chained, so one line says it all.
    #[error("{device}: {error}")]
    Transport {
        /// Which part of the rig.
        device: Device,
        /// The runtime's error.
        error: RuntimeError,
    },
    /// SIGINT/SIGTERM arrived (or the parent died) while waiting for the rig.
    #[error("interrupted")]
    Interrupted,
}

/// Finger step indices outside S1's state space are a malformed gripper reply.
impl From<StateError> for RigError {
    fn from(e: StateError) -> Self {
        RigError::Malformed {
            device: Device::Gripper,
            what: e.to_string(),
        }
    }
}

/// A peer's reason as text; an empty one says so.
pub(crate) fn reason_text(reason: &Reason) -> String {
    if reason.is_empty() {
        "(no reason given)".to_string()
    } else {
        reason.as_str().to_string()
    }
}
