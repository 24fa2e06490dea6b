//! Learner ↔ arm-driver messages, and the arm's sim bus.

#[cfg(feature = "ipc")]
use iceoryx2::prelude::ZeroCopySend;

use crate::{Header, Reason, Scope, Topic, impl_message};

/// The S1 arm motions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum ArmMotion {
    /// The home pose.
    Home = 0,
    /// Over the target (the coin), at grasp height.
    OverTarget = 1,
    /// Away from the target, out of the camera's view of the table.
    Away = 2,
}

impl ArmMotion {
    /// Decodes the wire value.
    pub fn from_wire(v: u32) -> Option<Self> {
        match v {
            0 => Some(Self::Home),
            1 => Some(Self::OverTarget),
            2 => Some(Self::Away),
            _ => None,
        }
    }
}

/// Learner → arm-driver.
#[derive(Debug, Clone, Copy)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend), type_name("temper::ArmGoal"))]
#[repr(C)]
pub struct ArmGoal {
    /// Request header; the status echoes `seq`.
    pub header: Header,
    /// An [`ArmMotion`] wire value.
    pub motion: u32,
    /// For [`ArmMotion::OverTarget`]: the target on the table in the camera frame, mm.
    pub target_mm: [f32; 2],
}

/// Outcome of an arm goal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum ArmOutcome {
    /// The arm reached the goal.
    Reached = 0,
    /// The goal was refused before moving (outside the envelope, malformed).
    Refused = 1,
    /// The backend failed while moving.
    Fault = 2,
}

impl ArmOutcome {
    /// Decodes the wire value.
    pub fn from_wire(v: u32) -> Option<Self> {
        match v {
            0 => Some(Self::Reached),
            1 => Some(Self::Refused),
            2 => Some(Self::Fault),
            _ => None,
        }
    }
}

/// Arm-driver → learner.
#[derive(Debug, Clone, Copy)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend), type_name("temper::ArmStatus"))]
#[repr(C)]
pub struct ArmStatus {
    /// Reply header: echoes the goal's `seq`.
    pub header: Header,
    /// An [`ArmOutcome`] wire value.
    pub outcome: u32,
    /// Tool position in the arm's base frame after the motion, m.
    pub position_m: [f32; 3],
    /// Why a goal was refused or faulted.
    pub reason: Reason,
}

/// Arm sim backend → simulator: move the tool to a position in the base frame.
#[derive(Debug, Clone, Copy)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("temper::SimArmCommand")
)]
#[repr(C)]
pub struct SimArmCommand {
    /// Request header; the state echoes `seq`.
    pub header: Header,
    /// Tool goal in the base frame, m.
    pub target_m: [f32; 3],
}

/// Simulator → arm sim backend: where the tool is.
#[derive(Debug, Clone, Copy)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("temper::SimArmState")
)]
#[repr(C)]
pub struct SimArmState {
    /// Reply header.
    pub header: Header,
    /// Tool position in the base frame, m.
    pub position_m: [f32; 3],
    /// Simulated time after the motion, ns.
    pub sim_time_ns: u64,
}

impl_message!(ArmGoal, ArmStatus, SimArmCommand, SimArmState);

/// `rig/arm/goal`.
pub struct ArmGoalTopic;
impl Topic for ArmGoalTopic {
    type Payload = ArmGoal;
    const PATH: &'static str = "arm/goal";
    const SCOPE: Scope = Scope::Rig;
}

/// `rig/arm/status`.
pub struct ArmStatusTopic;
impl Topic for ArmStatusTopic {
    type Payload = ArmStatus;
    const PATH: &'static str = "arm/status";
    const SCOPE: Scope = Scope::Rig;
}

/// `rig/sim/arm/command`.
pub struct SimArmCommandTopic;
impl Topic for SimArmCommandTopic {
    type Payload = SimArmCommand;
    const PATH: &'static str = "sim/arm/command";
    const SCOPE: Scope = Scope::Rig;
}

/// `rig/sim/arm/state`.
pub struct SimArmStateTopic;
impl Topic for SimArmStateTopic {
    type Payload = SimArmState;
    const PATH: &'static str = "sim/arm/state";
    const SCOPE: Scope = Scope::Rig;
}

crate::wire_struct!(ArmGoal {
    header: Header,
    motion: u32,
    target_mm: [f32; 2]
});

crate::wire_struct!(ArmStatus {
    header: Header,
    outcome: u32,
    position_m: [f32; 3],
    reason: Reason
});

crate::wire_struct!(SimArmCommand {
    header: Header,
    target_m: [f32; 3]
});

crate::wire_struct!(SimArmState {
    header: Header,
    position_m: [f32; 3],
    sim_time_ns: u64
});
