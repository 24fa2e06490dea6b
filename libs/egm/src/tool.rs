//! The S1 tool on the IRB 140 in EGM's units: the joint goal (°) that puts the tool point at a
//! position with the tool pointing down, and where the tool point is at given axes. Both ends
//! of a rig (the arm driver and the emulated controller's world) compute a tool position with
//! [`tool_position`] from the same degrees, so they agree to the bit.

use temper_kinematics::irb140::{self, IkError};

use crate::wire::JointsDeg;

/// The axes (°) nearest `seed_deg` that put the tool point `tcp_m` (flange frame, m) at
/// `target_m` (base frame, m) with the tool pointing down, within the joint ranges.
pub fn joint_goal(
    target_m: [f64; 3],
    tcp_m: [f64; 3],
    seed_deg: &JointsDeg,
) -> Result<JointsDeg, IkError> {
    let seed = seed_deg.map(f64::to_radians);
    let q = irb140::ik(&irb140::tool_down(target_m, tcp_m), &seed)?;
    Ok(q.map(f64::to_degrees))
}

/// Where the tool point `tcp_m` is at `q_deg`, base frame, m, to f32: the precision every
/// tool position of the simulator has (its arm link carries f32 metres).
pub fn tool_position(q_deg: &JointsDeg, tcp_m: [f64; 3]) -> [f32; 3] {
    irb140::tool_point(&q_deg.map(f64::to_radians), tcp_m).map(|v| v as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_goal_comes_back_as_its_position_to_f32() {
        let tcp = [0.0, 0.0, 0.15];
        let seed = [0.0, 0.0, 0.0, 0.0, 90.0, 0.0];
        for t in [
            [0.5f32, 0.0, 0.02],
            [0.35, 0.0, 0.5],
            [0.3, -0.35, 0.4],
            [0.62, 0.13, 0.02],
        ] {
            let q = joint_goal(t.map(f64::from), tcp, &seed).unwrap();
            let back = tool_position(&q, tcp);
            for (a, b) in back.iter().zip(t) {
                assert!((a - b).abs() < 1e-6, "{t:?} -> {back:?}");
            }
        }
        let far = joint_goal([1.5, 0.0, 0.0], tcp, &seed).unwrap_err();
        assert!(far.to_string().starts_with("unreachable"), "{far}");
    }
}
