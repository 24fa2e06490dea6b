//! S0 scene messages: presenting an object for a trial, and the world state the camera's sim
//! source renders.

#[cfg(feature = "ipc")]
use iceoryx2::prelude::ZeroCopySend;

use crate::s0_world::ObjectKind;
use crate::{Header, Scope, Topic, impl_message};

impl ObjectKind {
    /// The wire value (0 means "no object").
    pub fn to_wire(self) -> u32 {
        match self {
            Self::Cube => 1,
            Self::Pin => 2,
            Self::Ball => 3,
        }
    }

    /// Decodes a wire value; 0 and unknown values are `None`.
    pub fn from_wire(v: u32) -> Option<Self> {
        match v {
            1 => Some(Self::Cube),
            2 => Some(Self::Pin),
            3 => Some(Self::Ball),
            _ => None,
        }
    }
}

/// Learner → simulator: present `object` for a trial, seeded by `trial_seed` (the small
/// placement jitter is its only random draw). Answered with a [`crate::scene::SceneReady`].
#[derive(Debug, Clone, Copy)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("temper::ObjectReset")
)]
#[repr(C)]
pub struct ObjectReset {
    /// Request header; the reply echoes `seq`.
    pub header: Header,
    /// The trial seed.
    pub trial_seed: u64,
    /// An [`ObjectKind`] wire value.
    pub object: u32,
}

/// Camera (sim source) → simulator: what does the world look like now?
#[derive(Debug, Clone, Copy)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("temper::WorldRequest")
)]
#[repr(C)]
pub struct WorldRequest {
    /// Request header; the state echoes `seq`.
    pub header: Header,
}

/// Simulator → camera: the object on the table, world frame.
#[derive(Debug, Clone, Copy)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend), type_name("temper::WorldState"))]
#[repr(C)]
pub struct WorldState {
    /// Reply header.
    pub header: Header,
    /// The object's [`ObjectKind`] wire value; 0 = the table is empty.
    pub object: u32,
    /// Object frame → world: translation (m) and unit quaternion (i, j, k, w).
    pub pose: [f64; 7],
    /// Simulated time, ns.
    pub sim_time_ns: u64,
}

impl_message!(ObjectReset, WorldRequest, WorldState);

/// A pose on the wire: translation (m) then unit quaternion (i, j, k, w).
pub fn pose_to_wire(pose: &nalgebra::Isometry3<f64>) -> [f64; 7] {
    let t = pose.translation.vector;
    let q = pose.rotation.coords; // (i, j, k, w)
    [t.x, t.y, t.z, q.x, q.y, q.z, q.w]
}

/// A pose from the wire; `None` unless every value is finite and the quaternion has unit norm
/// (within 1e-6), so a corrupt peer cannot smuggle in a scaled rotation.
pub fn pose_from_wire(w: [f64; 7]) -> Option<nalgebra::Isometry3<f64>> {
    if !w.iter().all(|v| v.is_finite()) {
        return None;
    }
    let q = nalgebra::Quaternion::new(w[6], w[3], w[4], w[5]);
    if (q.norm() - 1.0).abs() > 1e-6 {
        return None;
    }
    Some(nalgebra::Isometry3::from_parts(
        nalgebra::Translation3::new(w[0], w[1], w[2]),
        nalgebra::UnitQuaternion::new_unchecked(q),
    ))
}

/// `rig/scene/object_reset`.
pub struct ObjectResetTopic;
impl Topic for ObjectResetTopic {
    type Payload = ObjectReset;
    const PATH: &'static str = "scene/object_reset";
    const SCOPE: Scope = Scope::Rig;
}

/// `rig/sim/world_request`.
pub struct WorldRequestTopic;
impl Topic for WorldRequestTopic {
    type Payload = WorldRequest;
    const PATH: &'static str = "sim/world_request";
    const SCOPE: Scope = Scope::Rig;
}

/// `rig/sim/world`.
pub struct WorldStateTopic;
impl Topic for WorldStateTopic {
    type Payload = WorldState;
    const PATH: &'static str = "sim/world";
    const SCOPE: Scope = Scope::Rig;
}

crate::wire_struct!(ObjectReset {
    header: Header,
    trial_seed: u64,
    object: u32
});

crate::wire_struct!(WorldRequest { header: Header });

crate::wire_struct!(WorldState {
    header: Header,
    object: u32,
    pose: [f64; 7],
    sim_time_ns: u64
});

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn object_wire_values_round_trip_and_zero_is_none() {
        for k in ObjectKind::ALL {
            assert_eq!(ObjectKind::from_wire(k.to_wire()), Some(k));
        }
        assert_eq!(ObjectKind::from_wire(0), None);
        assert_eq!(ObjectKind::from_wire(9), None);
    }

    #[test]
    fn poses_round_trip_and_corrupt_ones_are_refused() {
        let pose = nalgebra::Isometry3::new(
            nalgebra::Vector3::new(0.3, -0.1, 0.02),
            nalgebra::Vector3::new(0.1, 0.2, 0.3),
        );
        let back = pose_from_wire(pose_to_wire(&pose)).unwrap();
        assert!((back.translation.vector - pose.translation.vector).norm() < 1e-15);
        assert!(back.rotation.angle_to(&pose.rotation) < 1e-12);
        let mut w = pose_to_wire(&pose);
        w[6] *= 2.0;
        assert!(pose_from_wire(w).is_none());
        w[6] = f64::NAN;
        assert!(pose_from_wire(w).is_none());
    }
}
