//! Perception → learner and grasp planning: what one depth frame shows (science §1).

#[cfg(feature = "ipc")]
use iceoryx2::prelude::ZeroCopySend;

use crate::{Header, Reason, Scope, Topic, impl_message};

/// Objects one percept carries, largest first.
pub const MAX_OBJECTS: usize = 4;

/// One object found in a frame: science §1.4's μ and extent, in the table frame unless named.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("temper::ObjectSummary")
)]
#[repr(C)]
pub struct ObjectSummary {
    /// Centroid μ, table frame, m.
    pub centroid: [f64; 3],
    /// Centroid in the camera's optical frame, m (displacements are taken here: the camera
    /// does not move between two frames of a trial).
    pub centroid_camera: [f64; 3],
    /// Smallest corner of the extent, table frame, m.
    pub min: [f64; 3],
    /// Largest corner of the extent, table frame, m.
    pub max: [f64; 3],
    /// Points in the cluster.
    pub points: u32,
    /// Edge points in H.
    pub edges: u32,
}

/// Whether a frame could be perceived.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum PerceptOutcome {
    /// The table was found; `objects` holds what stands on it (possibly nothing).
    Seen = 0,
    /// The frame could not be perceived ([`ScenePercept::reason`] says why).
    Failed = 1,
}

impl PerceptOutcome {
    /// Decodes the wire value.
    pub fn from_wire(v: u32) -> Option<Self> {
        match v {
            0 => Some(Self::Seen),
            1 => Some(Self::Failed),
            _ => None,
        }
    }
}

/// Perception's reading of one frame.
#[derive(Debug, Clone, Copy)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("temper::ScenePercept")
)]
#[repr(C)]
pub struct ScenePercept {
    /// Header: echoes the frame's (hence the frame request's) `seq` and trace id.
    pub header: Header,
    /// A [`PerceptOutcome`] wire value.
    pub outcome: u32,
    /// Table plane in the camera frame: unit normal (towards the camera) and distance, m.
    pub table: [f64; 4],
    /// Camera frame → table frame: translation (m) and unit quaternion (i, j, k, w).
    pub camera_to_table: [f64; 7],
    /// Objects found (≤ [`MAX_OBJECTS`]; more are counted in `objects_total`).
    pub count: u32,
    /// Objects found in all.
    pub objects_total: u32,
    /// The objects, largest first; entries past `count` are zero.
    pub objects: [ObjectSummary; MAX_OBJECTS],
    /// Why a frame failed.
    pub reason: Reason,
}

impl_message!(ScenePercept);

/// `rig/perception/scene`.
pub struct ScenePerceptTopic;
impl Topic for ScenePerceptTopic {
    type Payload = ScenePercept;
    const PATH: &'static str = "perception/scene";
    const SCOPE: Scope = Scope::Rig;
}

crate::wire_struct!(ObjectSummary {
    centroid: [f64; 3],
    centroid_camera: [f64; 3],
    min: [f64; 3],
    max: [f64; 3],
    points: u32,
    edges: u32
});

crate::wire_struct!(ScenePercept {
    header: Header,
    outcome: u32,
    table: [f64; 4],
    camera_to_table: [f64; 7],
    count: u32,
    objects_total: u32,
    objects: [ObjectSummary; MAX_OBJECTS],
    reason: Reason
});
