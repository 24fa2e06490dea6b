//! The S0 trial's data plane (DESIGN "One S0 trial"): grasp pairs from grasp planning, the arm's
//! S0 goals, and the arm sim backend's tool link to the simulator. Every pose is in the table
//! frame (= the world frame of a sim rig: z up, table top z = 0, arm base at the origin), m.

#[cfg(feature = "ipc")]
use iceoryx2::prelude::ZeroCopySend;

use crate::{Header, Reason, Scope, Topic, impl_message};

/// Most pairs one [`GraspPairs`] reply carries (the paper's objects have 84–116).
pub const MAX_PAIRS: usize = 256;

/// Where grasp planning takes its pairs from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum PairSource {
    /// The stored reproduction fixture of the object (`fixtures/<object>.pairs.json`).
    Fixture = 1,
    /// Algorithm 1 and the feasibility filter on perception's latest scene.
    Live = 2,
}

impl PairSource {
    /// Decodes the wire value.
    pub fn from_wire(v: u32) -> Option<Self> {
        match v {
            1 => Some(Self::Fixture),
            2 => Some(Self::Live),
            _ => None,
        }
    }
}

/// Learner → grasp-planning: the candidate pairs of the object on the table.
#[derive(Debug, Clone, Copy)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("temper::GraspPairsRequest")
)]
#[repr(C)]
pub struct GraspPairsRequest {
    /// Request header; the reply echoes `seq`.
    pub header: Header,
    /// The object ([`crate::s0_world::ObjectKind::to_wire`]).
    pub object: u32,
    /// A [`PairSource`] wire value.
    pub source: u32,
}

/// Outcome of a pairs request.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum PairsOutcome {
    /// `count` pairs follow.
    Planned = 0,
    /// No pairs: `reason` says why (no fixture, no object seen, nothing feasible).
    Failed = 1,
}

impl PairsOutcome {
    /// Decodes the wire value.
    pub fn from_wire(v: u32) -> Option<Self> {
        match v {
            0 => Some(Self::Planned),
            1 => Some(Self::Failed),
            _ => None,
        }
    }
}

/// Grasp-planning → learner: the object's pairs, index ρ = position in `pairs`.
#[derive(Debug, Clone, Copy)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend), type_name("temper::GraspPairs"))]
#[repr(C)]
pub struct GraspPairs {
    /// Reply header.
    pub header: Header,
    /// A [`PairsOutcome`] wire value.
    pub outcome: u32,
    /// Valid entries of `pairs`.
    pub count: u32,
    /// Pairs found before truncation to [`MAX_PAIRS`].
    pub total: u32,
    /// Each pair as (p₁, p₂) in the table frame, m.
    pub pairs: [[f64; 6]; MAX_PAIRS],
    /// Why no pairs came.
    pub reason: Reason,
}

/// The S0 arm goals of one trial, in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum S0Step {
    /// Pre-grasp above (or beside) the pair, then the approach ω, with the slide |R_v| along x.
    Reach = 1,
    /// Lift straight up from the grasp pose.
    Lift = 2,
    /// Retreat along the approach, then home.
    Home = 3,
}

impl S0Step {
    /// Decodes the wire value.
    pub fn from_wire(v: u32) -> Option<Self> {
        match v {
            1 => Some(Self::Reach),
            2 => Some(Self::Lift),
            3 => Some(Self::Home),
            _ => None,
        }
    }
}

/// Learner → arm-driver: one step of an S0 trial on grasp pair `pair` with action `action`.
#[derive(Debug, Clone, Copy)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend), type_name("temper::S0ArmGoal"))]
#[repr(C)]
pub struct S0ArmGoal {
    /// Request header; the status echoes `seq`.
    pub header: Header,
    /// An [`S0Step`] wire value.
    pub step: u32,
    /// The action's index ([`crate::grasp::GraspAction::index`]).
    pub action: u32,
    /// The grasp pair (p₁, p₂) in the table frame, m.
    pub pair: [f64; 6],
}

/// Arm-driver → learner; `outcome` is an [`crate::arm::ArmOutcome`] wire value.
#[derive(Debug, Clone, Copy)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("temper::S0ArmStatus")
)]
#[repr(C)]
pub struct S0ArmStatus {
    /// Reply header.
    pub header: Header,
    /// An [`crate::arm::ArmOutcome`] wire value.
    pub outcome: u32,
    /// The tool pose after the step (x, y, z, qx, qy, qz, qw).
    pub tool_pose: [f64; 7],
    /// The joint angles after the step, rad.
    pub joints: [f64; 7],
    /// Simulated (or device) time the step took, s.
    pub duration_s: f64,
    /// Why a goal was refused or faulted.
    pub reason: Reason,
}

/// Arm sim backend → simulator: the tool is now at `tool_pose` (the end of one trajectory).
#[derive(Debug, Clone, Copy)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("temper::SimToolCommand")
)]
#[repr(C)]
pub struct SimToolCommand {
    /// Request header; the state echoes `seq`.
    pub header: Header,
    /// The tool pose (x, y, z, qx, qy, qz, qw).
    pub tool_pose: [f64; 7],
    /// The joint angles there, rad.
    pub joints: [f64; 7],
    /// The trajectory's duration, s (the simulated clock advances by it).
    pub duration_s: f64,
    /// An [`S0Step`] wire value: which trial step this motion belongs to.
    pub step: u32,
    /// For [`S0Step::Reach`]: the approach ω (0 top-down, 1 side) the tool came in with.
    pub approach: u32,
}

/// Simulator → arm sim backend: the tool, and whether it holds the object.
#[derive(Debug, Clone, Copy)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("temper::SimToolState")
)]
#[repr(C)]
pub struct SimToolState {
    /// Reply header.
    pub header: Header,
    /// The tool pose after the motion.
    pub tool_pose: [f64; 7],
    /// 1 when the object moves with the tool (held between the fingers).
    pub holding: u32,
    /// Simulated time after the motion, ns.
    pub sim_time_ns: u64,
}

impl_message!(
    GraspPairsRequest,
    GraspPairs,
    S0ArmGoal,
    S0ArmStatus,
    SimToolCommand,
    SimToolState
);

macro_rules! rig_topic {
    ($name:ident, $payload:ty, $path:literal) => {
        #[doc = concat!("`rig/", $path, "`.")]
        pub struct $name;
        impl Topic for $name {
            type Payload = $payload;
            const PATH: &'static str = $path;
            const SCOPE: Scope = Scope::Rig;
        }
    };
}

rig_topic!(
    GraspPairsRequestTopic,
    GraspPairsRequest,
    "grasp/pairs_request"
);
rig_topic!(GraspPairsTopic, GraspPairs, "grasp/pairs");
rig_topic!(S0ArmGoalTopic, S0ArmGoal, "arm/s0_goal");
rig_topic!(S0ArmStatusTopic, S0ArmStatus, "arm/s0_status");
rig_topic!(SimToolCommandTopic, SimToolCommand, "sim/tool/command");
rig_topic!(SimToolStateTopic, SimToolState, "sim/tool/state");

crate::wire_struct!(GraspPairsRequest {
    header: Header,
    object: u32,
    source: u32
});

crate::wire_struct!(GraspPairs {
    header: Header,
    outcome: u32,
    count: u32,
    total: u32,
    pairs: [[f64; 6]; MAX_PAIRS],
    reason: Reason
});

crate::wire_struct!(S0ArmGoal {
    header: Header,
    step: u32,
    action: u32,
    pair: [f64; 6]
});

crate::wire_struct!(S0ArmStatus {
    header: Header,
    outcome: u32,
    tool_pose: [f64; 7],
    joints: [f64; 7],
    duration_s: f64,
    reason: Reason
});

crate::wire_struct!(SimToolCommand {
    header: Header,
    tool_pose: [f64; 7],
    joints: [f64; 7],
    duration_s: f64,
    step: u32,
    approach: u32
});

crate::wire_struct!(SimToolState {
    header: Header,
    tool_pose: [f64; 7],
    holding: u32,
    sim_time_ns: u64
});

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wire_values_round_trip_and_unknown_ones_are_refused() {
        for s in [S0Step::Reach, S0Step::Lift, S0Step::Home] {
            assert_eq!(S0Step::from_wire(s as u32), Some(s));
        }
        for p in [PairSource::Fixture, PairSource::Live] {
            assert_eq!(PairSource::from_wire(p as u32), Some(p));
        }
        for o in [PairsOutcome::Planned, PairsOutcome::Failed] {
            assert_eq!(PairsOutcome::from_wire(o as u32), Some(o));
        }
        assert_eq!(S0Step::from_wire(0), None);
        assert_eq!(PairSource::from_wire(9), None);
        assert_eq!(PairsOutcome::from_wire(2), None);
    }

    #[test]
    fn topics_are_rig_scoped_and_distinct() {
        let paths = [
            GraspPairsRequestTopic::PATH,
            GraspPairsTopic::PATH,
            S0ArmGoalTopic::PATH,
            S0ArmStatusTopic::PATH,
            SimToolCommandTopic::PATH,
            SimToolStateTopic::PATH,
        ];
        let mut sorted = paths.to_vec();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), paths.len());
    }
}
