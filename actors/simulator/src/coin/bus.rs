//! S1's simulated buses: the finger servos on the gripper's servo bus and the arm's command
//! link, as messages. Bad input sets Dynamixel error bits (`temper_servo_bus::ERR_RANGE`: a
//! goal beyond 0–4095; `ERR_INSTRUCTION`: an undefined instruction, or an id nobody answers to).

use std::time::Duration;

use temper_protocol::arm::{SimArmCommand, SimArmState};
use temper_protocol::servo::{MAX_SERVOS, ServoBusState, ServoBusWrite};
use temper_servo_bus::{ERR_INSTRUCTION, ERR_RANGE, MAX_GOAL};
use temper_sim_world::coin::{Motion, World};

/// Serves one servo-bus message: writes the goals of the addressed fingers (when `write` is 1)
/// and reports their state after the motion. Bad ids, goals or counts set error bits instead
/// of moving anything, as a Dynamixel would; a count beyond [`MAX_SERVOS`] gets an empty reply.
/// A conditional write ([`ServoBusWrite::if_state`]) planned on a state that no longer holds
/// moves nothing and replies `stale` with the present state.
pub fn serve_gripper_bus(
    world: &mut World,
    servo_ids: [u8; 2],
    req: &ServoBusWrite,
) -> (ServoBusState, Motion) {
    let mut reply = ServoBusState {
        header: req.header.reply(),
        count: 0,
        error: [0; MAX_SERVOS],
        position: [0; MAX_SERVOS],
        load: [0; MAX_SERVOS],
        sim_time_ns: world.sim_time_ns(),
        state_id: world.state_id(),
        stale: 0,
    };
    let idle = Motion {
        duration: Duration::ZERO,
        extraction: None,
    };
    let count = usize::from(req.count);
    if count > MAX_SERVOS {
        tracing::warn!(
            "servo bus message {} addresses {count} servos",
            req.header.seq
        );
        return (reply, idle);
    }
    reply.count = req.count;
    let bad_instruction = req.write > 1;
    let mut goals = [None; 2];
    let finger_of = |id: u8| servo_ids.iter().position(|s| *s == id);
    for i in 0..count {
        match finger_of(req.ids[i]) {
            _ if bad_instruction => reply.error[i] = ERR_INSTRUCTION,
            None => reply.error[i] = ERR_INSTRUCTION,
            Some(_) if req.write == 1 && u32::from(req.goal_position[i]) > MAX_GOAL => {
                reply.error[i] = ERR_RANGE
            }
            Some(k) if req.write == 1 => goals[k] = Some(req.goal_position[i]),
            Some(_) => {}
        }
    }
    if reply.error[..count].iter().any(|e| *e != 0) {
        tracing::warn!(
            "servo bus message {} has bad ids, goals or instruction: {:?}",
            req.header.seq,
            &reply.error[..count]
        );
    }
    reply.stale = u8::from(req.write == 1 && req.if_state != 0 && req.if_state != world.state_id());
    let motion = if reply.stale == 0 && goals.iter().any(Option::is_some) {
        world.write_goals(goals)
    } else {
        idle
    };
    for i in 0..count {
        if let Some(k) = finger_of(req.ids[i]) {
            reply.position[i] = world.finger(k).position;
            reply.load[i] = world.load(k);
        }
    }
    reply.sim_time_ns = world.sim_time_ns();
    reply.state_id = world.state_id();
    (reply, motion)
}

/// Serves one arm command: the tool moves to the target (base frame, m). A non-finite target
/// is not moved to; the reply then reports where the tool still is.
pub fn serve_arm(world: &mut World, req: &SimArmCommand) -> (SimArmState, Motion) {
    let target = req.target_m.map(f64::from);
    let motion = match world.move_tool(target) {
        Ok(m) => m,
        Err(e) => {
            tracing::warn!("arm command {} not executed: {e}", req.header.seq);
            Motion {
                duration: Duration::ZERO,
                extraction: None,
            }
        }
    };
    let state = SimArmState {
        header: req.header.reply(),
        position_m: world.tool_m().map(|v| v as f32),
        sim_time_ns: world.sim_time_ns(),
    };
    (state, motion)
}

#[cfg(test)]
mod tests {
    use temper_protocol::Header;

    use super::*;
    use crate::Config;

    fn write(ids: &[u8], goals: &[u16], write: u8) -> ServoBusWrite {
        // `write` beyond 1 is a bad instruction, on purpose in some tests.
        let mut m = ServoBusWrite::new(Header::new(7, 3), ids, Some(goals));
        m.write = write;
        m
    }

    #[test]
    fn writes_move_and_reads_cost_nothing() {
        let mut w = World::new(&Config::default().world());
        let (s, m) = serve_gripper_bus(&mut w, [1, 2], &write(&[1, 2], &[1950, 1800], 1));
        assert_eq!(s.header.seq, 7);
        assert_eq!(s.header.trace_id, 3);
        assert_eq!(s.count, 2);
        assert_eq!(&s.position[..2], &[1950, 1800]);
        assert_eq!(&s.load[..2], &[0, 0]);
        assert_eq!(&s.error[..2], &[0, 0]);
        assert_eq!(m.duration, Duration::from_millis(210));
        assert_eq!(s.sim_time_ns, 210_000_000);
        let (s, m) = serve_gripper_bus(&mut w, [1, 2], &write(&[2, 1], &[], 0));
        assert_eq!(&s.position[..2], &[1800, 1950]);
        assert_eq!(m.duration, Duration::ZERO);
        assert_eq!(s.sim_time_ns, 210_000_000);
    }

    #[test]
    fn a_conditional_write_moves_only_on_the_state_it_was_planned_on() {
        let mut w = World::new(&Config::default().world());
        let (read, _) = serve_gripper_bus(&mut w, [1, 2], &write(&[1, 2], &[], 0));
        let (s, m) = serve_gripper_bus(
            &mut w,
            [1, 2],
            &write(&[1, 2], &[1950, 1800], 1).if_unchanged(read.state_id),
        );
        assert_eq!((s.stale, &s.position[..2]), (0, &[1950, 1800][..]));
        assert_eq!(m.duration, Duration::from_millis(210));
        assert_ne!(s.state_id, read.state_id, "a motion changes the state");
        // A scene reset behind the driver's back: a write planned before it moves nothing
        // and reports the open fingers.
        w.reset(5);
        let (stale, m) = serve_gripper_bus(
            &mut w,
            [1, 2],
            &write(&[1, 2], &[1900, 1750], 1).if_unchanged(s.state_id),
        );
        assert_eq!(stale.stale, 1);
        assert_eq!(m.duration, Duration::ZERO);
        assert_eq!(
            &stale.position[..2],
            &[w.finger(0).position, w.finger(1).position]
        );
        assert_ne!(&stale.position[..2], &[1900, 1750]);
        assert_eq!(stale.state_id, w.state_id());
        // Reads are never stale; unconditional writes always move.
        let (r, _) = serve_gripper_bus(&mut w, [1, 2], &write(&[1, 2], &[], 0).if_unchanged(1));
        assert_eq!(r.stale, 0);
    }

    #[test]
    fn bad_ids_goals_and_counts_set_error_bits() {
        let mut w = World::new(&Config::default().world());
        let (s, _) = serve_gripper_bus(&mut w, [1, 2], &write(&[1, 9], &[1950, 1000], 1));
        assert_eq!(&s.error[..2], &[0, ERR_INSTRUCTION]);
        assert_eq!(s.position[0], 1950);
        let (s, _) = serve_gripper_bus(&mut w, [1, 2], &write(&[1, 2], &[5000, 1800], 1));
        assert_eq!(&s.error[..2], &[ERR_RANGE, 0]);
        assert_eq!(&s.position[..2], &[1950, 1800]);
        let (s, _) = serve_gripper_bus(&mut w, [1, 2], &write(&[1, 2], &[1000, 1000], 7));
        assert_eq!(&s.error[..2], &[ERR_INSTRUCTION, ERR_INSTRUCTION]);
        assert_eq!(&s.position[..2], &[1950, 1800]);
        let mut big = write(&[1, 2], &[1000, 1000], 1);
        big.count = 200;
        let (s, _) = serve_gripper_bus(&mut w, [1, 2], &big);
        assert_eq!(s.count, 0);
    }

    #[test]
    fn the_arm_moves_at_its_speed() {
        let mut w = World::new(&Config::default().world());
        let start = w.tool_m();
        let cmd = SimArmCommand {
            header: Header::new(1, 0),
            target_m: [start[0] as f32, start[1] as f32 + 0.5, start[2] as f32],
        };
        let (s, m) = serve_arm(&mut w, &cmd);
        assert!((m.duration.as_secs_f64() - 1.0).abs() < 1e-6, "{m:?}");
        assert!((s.position_m[1] - (start[1] as f32 + 0.5)).abs() < 1e-6);
        let bad = SimArmCommand {
            header: Header::new(2, 0),
            target_m: [f32::NAN, 0.0, 0.0],
        };
        let (s2, m) = serve_arm(&mut w, &bad);
        assert_eq!(m.duration, Duration::ZERO);
        assert_eq!(s2.position_m, s.position_m);
        assert_eq!(s2.header.seq, 2);
    }
}
