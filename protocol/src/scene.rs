//! Learner ↔ simulator: resetting the scene for an episode.
//!
//! On a simulated rig the simulator resets the world from the episode seed, so the episode's
//! physics depends on (experiment seed, run, episode) and never on the rig that runs it.

#[cfg(feature = "ipc")]
use iceoryx2::prelude::ZeroCopySend;

use crate::{Header, Scope, Topic, impl_message};

/// Learner → simulator: put a fresh scene on the table, seeded by `episode_seed`.
#[derive(Debug, Clone, Copy)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend), type_name("temper::SceneReset"))]
#[repr(C)]
pub struct SceneReset {
    /// Request header; the reply echoes `seq`.
    pub header: Header,
    /// Seed of every random draw of this episode's physics.
    pub episode_seed: u64,
}

/// Simulator → learner: the scene is reset.
#[derive(Debug, Clone, Copy)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend), type_name("temper::SceneReady"))]
#[repr(C)]
pub struct SceneReady {
    /// Reply header.
    pub header: Header,
    /// Simulated time at the reset, ns.
    pub sim_time_ns: u64,
}

impl_message!(SceneReset, SceneReady);

/// `rig/scene/reset`.
pub struct SceneResetTopic;
impl Topic for SceneResetTopic {
    type Payload = SceneReset;
    const PATH: &'static str = "scene/reset";
    const SCOPE: Scope = Scope::Rig;
}

/// `rig/scene/ready`.
pub struct SceneReadyTopic;
impl Topic for SceneReadyTopic {
    type Payload = SceneReady;
    const PATH: &'static str = "scene/ready";
    const SCOPE: Scope = Scope::Rig;
}

crate::wire_struct!(SceneReset {
    header: Header,
    episode_seed: u64
});

crate::wire_struct!(SceneReady {
    header: Header,
    sim_time_ns: u64
});
