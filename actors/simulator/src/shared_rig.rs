//! One rig's simulated state, shared by the simulator's threads: the iceoryx2 serve loop, the
//! smart camera (the world only) and the emulated servo buses.
//!
//! Why locks rather than one loop: the iceoryx2 loop blocks on its listeners and each emulated
//! bus blocks on its pseudo-terminal; folding the two waits into one loop would mean polling one
//! of them, adding latency to both. Each request (an iceoryx2 message, or one instruction
//! packet) holds the locks for its whole effect, so a SYNC_WRITE moves the fingers exactly as
//! one gripper-bus message does, and the paths interleave only between requests.
//!
//! Lock order: the [`World`] first, then the S0 [`RigState`]. [`SharedRig::lock`] is the only
//! place that takes both, and the smart camera takes the world alone, so no two threads can
//! wait on each other.

use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

use temper_sim_world::coin::World;
use temper_sim_world::graspability::RigState;

/// The world and the S0 trial state behind their locks.
#[derive(Clone)]
pub struct SharedRig {
    world: Arc<Mutex<World>>,
    s0: Arc<Mutex<RigState>>,
}

/// Both locks held, taken in order.
pub struct RigGuard<'a> {
    /// The S1 world and the rig's clock.
    pub world: MutexGuard<'a, World>,
    /// The S0 trial.
    pub s0: MutexGuard<'a, RigState>,
}

/// A thread panicked while it held the rig's state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("a simulator thread panicked while it held the rig's state")]
pub struct Poisoned;

impl SharedRig {
    /// Shares `world` and `s0`.
    pub fn new(world: World, s0: RigState) -> Self {
        Self {
            world: Arc::new(Mutex::new(world)),
            s0: Arc::new(Mutex::new(s0)),
        }
    }

    /// The world's lock alone (the smart camera's).
    pub fn world(&self) -> &Arc<Mutex<World>> {
        &self.world
    }

    /// Both locks, world first.
    pub fn lock(&self) -> Result<RigGuard<'_>, Poisoned> {
        let world = self.world.lock().map_err(|_| Poisoned)?;
        let s0 = self.s0.lock().map_err(|_| Poisoned)?;
        Ok(RigGuard { world, s0 })
    }

    /// Both locks, world first, even if a thread panicked holding them: the world's and the
    /// trial's methods do not panic midway, so the state is consistent (the smart camera
    /// reasons the same way).
    pub fn lock_anyway(&self) -> RigGuard<'_> {
        let world = self.world.lock().unwrap_or_else(PoisonError::into_inner);
        let s0 = self.s0.lock().unwrap_or_else(PoisonError::into_inner);
        RigGuard { world, s0 }
    }
}
