//! The servo bus of a simulated rig: what a driver's `sim` backend exchanges with the simulator.
//!
//! It mirrors a Dynamixel bus (sync-write of goal positions, read of present position and load),
//! so the `sim` and Dynamixel backends sit behind one backend interface.

#[cfg(feature = "ipc")]
use iceoryx2::prelude::ZeroCopySend;

use crate::{Header, Scope, Topic, impl_message};

/// Servos one bus message can address.
pub const MAX_SERVOS: usize = 8;

/// Driver → simulator: goal positions (a sync-write), or a read when `write` is 0.
#[derive(Debug, Clone, Copy)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("temper::ServoBusWrite")
)]
#[repr(C)]
pub struct ServoBusWrite {
    /// Request header; the state echoes `seq`.
    pub header: Header,
    /// Number of servos addressed (≤ [`MAX_SERVOS`]).
    pub count: u8,
    /// 1: write `goal_position`; 0: read only.
    pub write: u8,
    /// Servo ids, `count` of them.
    pub ids: [u8; MAX_SERVOS],
    /// Goal position per servo, Dynamixel counts.
    pub goal_position: [u16; MAX_SERVOS],
    /// A conditional write: take the goals only if the servos are still in the state a reply
    /// named ([`ServoBusState::state_id`]); else move nothing and reply `stale`. 0: always.
    pub if_state: u64,
}

impl ServoBusWrite {
    /// A sync-write of `goals` to `ids` (one goal per id, in order), or a read of `ids` when
    /// `goals` is None. Ids beyond [`MAX_SERVOS`] and goals beyond the ids are left out.
    pub fn new(header: Header, ids: &[u8], goals: Option<&[u16]>) -> Self {
        let count = ids.len().min(MAX_SERVOS);
        let mut m = Self {
            header,
            count: count as u8,
            write: u8::from(goals.is_some()),
            ids: [0; MAX_SERVOS],
            goal_position: [0; MAX_SERVOS],
            if_state: 0,
        };
        m.ids[..count].copy_from_slice(&ids[..count]);
        if let Some(g) = goals {
            let n = g.len().min(count);
            m.goal_position[..n].copy_from_slice(&g[..n]);
        }
        m
    }

    /// This write, taken only if the servos are still in state `state_id` (a reply's
    /// [`ServoBusState::state_id`]): a step planned on a known state needs no read first.
    pub fn if_unchanged(mut self, state_id: u64) -> Self {
        self.if_state = state_id;
        self
    }
}

/// Simulator → driver: present position and load of the addressed servos.
#[derive(Debug, Clone, Copy)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("temper::ServoBusState")
)]
#[repr(C)]
pub struct ServoBusState {
    /// Reply header: echoes the write's `seq`.
    pub header: Header,
    /// Number of servos reported.
    pub count: u8,
    /// Dynamixel error bits per servo (0 = none).
    pub error: [u8; MAX_SERVOS],
    /// Present position per servo, counts.
    pub position: [u16; MAX_SERVOS],
    /// Present load per servo, counts.
    pub load: [u16; MAX_SERVOS],
    /// Simulated time after the command took effect, ns.
    pub sim_time_ns: u64,
    /// The servos' state after the command: it changes with every change of the simulated
    /// rig (a motion, a scene reset), never repeats, and is never 0.
    pub state_id: u64,
    /// 1: a conditional write ([`ServoBusWrite::if_state`]) found the state changed and moved
    /// nothing; the reply reports the present state.
    pub stale: u8,
}

impl_message!(ServoBusWrite, ServoBusState);

/// `rig/sim/gripper_bus/write`.
pub struct GripperBusWriteTopic;
impl Topic for GripperBusWriteTopic {
    type Payload = ServoBusWrite;
    const PATH: &'static str = "sim/gripper_bus/write";
    const SCOPE: Scope = Scope::Rig;
}

/// `rig/sim/gripper_bus/state`.
pub struct GripperBusStateTopic;
impl Topic for GripperBusStateTopic {
    type Payload = ServoBusState;
    const PATH: &'static str = "sim/gripper_bus/state";
    const SCOPE: Scope = Scope::Rig;
}

crate::wire_struct!(ServoBusWrite {
    header: Header,
    count: u8,
    write: u8,
    ids: [u8; MAX_SERVOS],
    goal_position: [u16; MAX_SERVOS],
    if_state: u64
});

crate::wire_struct!(ServoBusState {
    header: Header,
    count: u8,
    error: [u8; MAX_SERVOS],
    position: [u16; MAX_SERVOS],
    load: [u16; MAX_SERVOS],
    sim_time_ns: u64,
    state_id: u64,
    stale: u8
});

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bus_write_carries_one_goal_per_id_and_a_read_none() {
        let h = Header::new(3, 9);
        let w = ServoBusWrite::new(h, &[1, 2], Some(&[800, 1850]));
        assert_eq!((w.count, w.write), (2, 1));
        assert_eq!(
            (&w.ids[..2], &w.goal_position[..2]),
            (&[1, 2][..], &[800, 1850][..])
        );
        let r = ServoBusWrite::new(h, &[7], None);
        assert_eq!((r.count, r.write, r.goal_position), (1, 0, [0; MAX_SERVOS]));
        assert_eq!((w.if_state, w.if_unchanged(5).if_state), (0, 5));
        let many = [5u8; MAX_SERVOS + 3];
        assert_eq!(
            ServoBusWrite::new(h, &many, None).count as usize,
            MAX_SERVOS
        );
    }
}
