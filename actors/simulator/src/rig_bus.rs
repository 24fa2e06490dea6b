//! The rig's gripper bus, shared by both papers: S1's finger servos and the S0 Cyton gripper's
//! servo (`cyton::GRIPPER_SERVO_ID`, steps 4 and 7 of an S0 trial) answer on one bus, as on
//! the real rigs. Finger ids go to S1's handler ([`serve_gripper_bus`]) unchanged; servo 7
//! opens and closes the Cyton gripper on the S0 trial ([`RigState::gripper_written`]).

use temper_kinematics::cyton::GRIPPER_SERVO_ID;
use temper_protocol::servo::{MAX_SERVOS, ServoBusState, ServoBusWrite};
use temper_servo_bus::{ERR_INSTRUCTION, ERR_RANGE, MAX_GOAL};
use temper_sim_world::coin::{Motion, World};
use temper_sim_world::graspability::{GripperEvent, RigState};

use crate::coin::serve_gripper_bus;

/// Serves one gripper-bus message: servo `cyton::GRIPPER_SERVO_ID` is the S0 rig's Cyton
/// gripper (steps 4 and 7), every other id goes to the S1 fingers unchanged
/// ([`serve_gripper_bus`]). Bad goals or instructions set error bits, as a Dynamixel would.
pub fn serve_rig_bus(
    world: &mut World,
    rig: &mut RigState,
    servo_ids: [u8; 2],
    req: &ServoBusWrite,
) -> (ServoBusState, Motion) {
    let count = usize::from(req.count);
    if count > MAX_SERVOS || !req.ids[..count].contains(&GRIPPER_SERVO_ID) {
        return serve_gripper_bus(world, servo_ids, req);
    }
    // The S1 servos of the message, in order; `at[k]` is the message slot of sub-slot k.
    let mut s1 = *req;
    let mut at = [0; MAX_SERVOS];
    let mut n = 0;
    for i in (0..count).filter(|&i| req.ids[i] != GRIPPER_SERVO_ID) {
        s1.ids[n] = req.ids[i];
        s1.goal_position[n] = req.goal_position[i];
        at[n] = i;
        n += 1;
    }
    s1.count = n as u8;
    let mut reply = ServoBusState {
        header: req.header.reply(),
        count: req.count,
        error: [0; MAX_SERVOS],
        position: [0; MAX_SERVOS],
        load: [0; MAX_SERVOS],
        sim_time_ns: 0,
        state_id: 0,
        stale: 0,
    };
    let mut motion = Motion::IDLE;
    if n > 0 {
        let (sub, m) = serve_gripper_bus(world, servo_ids, &s1);
        for (k, &i) in at[..n].iter().enumerate() {
            reply.error[i] = sub.error[k];
            reply.position[i] = sub.position[k];
            reply.load[i] = sub.load[k];
        }
        motion = m;
        reply.stale = sub.stale;
    }
    for i in (0..count).filter(|&i| req.ids[i] == GRIPPER_SERVO_ID) {
        let goal = req.goal_position[i];
        match req.write {
            0 => {}
            // Conditional writes are S1's finger steps; the Cyton gripper only opens and closes.
            _ if req.if_state != 0 => reply.error[i] = ERR_INSTRUCTION,
            1 if u32::from(goal) <= MAX_GOAL => {
                let m = rig.gripper_written(goal);
                log_gripper(req, &m.event);
                motion.duration += world.elapse(m.duration_s).duration;
            }
            1 => reply.error[i] = ERR_RANGE,
            _ => reply.error[i] = ERR_INSTRUCTION,
        }
        if reply.error[i] != 0 {
            tracing::warn!(
                "servo bus message {}: gripper servo {GRIPPER_SERVO_ID} write {} of goal {goal} refused (error {:#04x})",
                req.header.seq,
                req.write,
                reply.error[i]
            );
        }
    }
    let (position, load) = rig.servo();
    for i in (0..count).filter(|&i| req.ids[i] == GRIPPER_SERVO_ID) {
        reply.position[i] = position;
        reply.load[i] = load;
    }
    reply.sim_time_ns = world.sim_time_ns();
    reply.state_id = world.state_id();
    (reply, motion)
}

fn log_gripper(req: &ServoBusWrite, event: &GripperEvent) {
    let trace = req.header.trace_id;
    match event {
        GripperEvent::Grasped(o) => tracing::debug!(
            trace,
            reason = ?o.reason,
            success = o.success,
            motion = ?o.motion,
            displacement_cm = o.displacement_m.norm() * 100.0,
            "grasp resolved"
        ),
        GripperEvent::ClosedOnNothing => {
            tracing::debug!(trace, "gripper closed with no object on the table")
        }
        GripperEvent::Released(pose) => {
            tracing::debug!(trace, at = ?pose.translation.vector, "object put back on the table")
        }
        GripperEvent::Opened | GripperEvent::Unchanged => {}
    }
}
