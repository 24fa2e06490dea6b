//! Learner ↔ gripper-driver messages, in Dynamixel counts (S1 Table I and II).

#[cfg(feature = "ipc")]
use iceoryx2::prelude::ZeroCopySend;

use crate::{Header, Reason, Scope, Topic, impl_message};

/// What a [`GripperCommand`] asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum GripperOp {
    /// Open both fingers fully (i₁ = i₂ = 0).
    Open = 1,
    /// Apply one S1 Table I action ([`GripperCommand::action`]).
    Step = 2,
    /// Report the current state without moving.
    Query = 3,
    /// S0: close until the fingers meet the object or their closed limit.
    Close = 4,
}

impl GripperOp {
    /// Decodes the wire value; unknown values are an error, never undefined behaviour.
    pub fn from_wire(v: u32) -> Option<Self> {
        match v {
            1 => Some(Self::Open),
            2 => Some(Self::Step),
            3 => Some(Self::Query),
            4 => Some(Self::Close),
            _ => None,
        }
    }
}

/// The S1 Table I actions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum FingerAction {
    /// Action 0: finger 1 closes one step (50 counts).
    CloseFinger1 = 0,
    /// Action 1: finger 2 closes one step.
    CloseFinger2 = 1,
    /// Action 2: both fingers close one step.
    CloseBoth = 2,
}

impl FingerAction {
    /// All actions in Table I order.
    pub const ALL: [FingerAction; 3] = [Self::CloseFinger1, Self::CloseFinger2, Self::CloseBoth];

    /// The action with Table I index `i`.
    pub fn from_index(i: u32) -> Option<Self> {
        Self::ALL.get(i as usize).copied()
    }

    /// Which fingers this action moves.
    pub fn moves(self) -> [bool; 2] {
        match self {
            Self::CloseFinger1 => [true, false],
            Self::CloseFinger2 => [false, true],
            Self::CloseBoth => [true, true],
        }
    }
}

/// Learner → gripper-driver.
#[derive(Debug, Clone, Copy)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("temper::GripperCommand")
)]
#[repr(C)]
pub struct GripperCommand {
    /// Request header; the status echoes `seq`.
    pub header: Header,
    /// A [`GripperOp`] wire value.
    pub op: u32,
    /// A [`FingerAction`] index for [`GripperOp::Step`].
    pub action: u32,
}

/// Outcome of a gripper command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum GripperOutcome {
    /// Done; the state below is current.
    Done = 0,
    /// The command was malformed and not executed ([`GripperStatus::reason`] says why).
    Rejected = 1,
    /// The backend failed ([`GripperStatus::reason`] says why).
    Fault = 2,
}

impl GripperOutcome {
    /// Decodes the wire value.
    pub fn from_wire(v: u32) -> Option<Self> {
        match v {
            0 => Some(Self::Done),
            1 => Some(Self::Rejected),
            2 => Some(Self::Fault),
            _ => None,
        }
    }
}

/// Gripper-driver → learner: finger state after a command.
#[derive(Debug, Clone, Copy)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("temper::GripperStatus")
)]
#[repr(C)]
pub struct GripperStatus {
    /// Reply header: echoes the command's `seq` and trace id.
    pub header: Header,
    /// A [`GripperOutcome`] wire value.
    pub outcome: u32,
    /// Present position per finger, Dynamixel counts.
    pub position: [u16; 2],
    /// Present load per finger, Dynamixel counts (0–1023 CCW, 1024–2047 CW).
    pub load: [u16; 2],
    /// Step index i_k = (open_k − pos_k)/50 per finger, 0..=24 (S1 state encoding).
    pub step: [u8; 2],
    /// 1 when finger k is closed: i_k = 24 or its load ≥ its close load.
    pub closed: [u8; 2],
    /// 1 when this command pushed finger k past its closed limit (clamped; S1: −10 each).
    pub clamped: [u8; 2],
    /// The device's clock in ns: simulated time on a sim rig, monotonic time on a real one.
    pub device_time_ns: u64,
    /// Why a command was rejected or faulted.
    pub reason: Reason,
}

impl_message!(GripperCommand, GripperStatus);

/// `rig/gripper/command`.
pub struct GripperCommandTopic;
impl Topic for GripperCommandTopic {
    type Payload = GripperCommand;
    const PATH: &'static str = "gripper/command";
    const SCOPE: Scope = Scope::Rig;
}

/// `rig/gripper/status`.
pub struct GripperStatusTopic;
impl Topic for GripperStatusTopic {
    type Payload = GripperStatus;
    const PATH: &'static str = "gripper/status";
    const SCOPE: Scope = Scope::Rig;
}

crate::wire_struct!(GripperCommand {
    header: Header,
    op: u32,
    action: u32
});

crate::wire_struct!(GripperStatus {
    header: Header,
    outcome: u32,
    position: [u16; 2],
    load: [u16; 2],
    step: [u8; 2],
    closed: [u8; 2],
    clamped: [u8; 2],
    device_time_ns: u64,
    reason: Reason
});
