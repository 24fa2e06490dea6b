//! Whether the arm can put its tool at a pose: the inverse-kinematics question of science §2.5's
//! feasibility filter, behind a trait: [`CytonReach`] asks the Cyton Veta's inverse
//! kinematics (`temper_kinematics::cyton`), [`SphereReach`] is a geometric stand-in for tests.

use nalgebra::Isometry3;

/// Answers "has the inverse kinematics a solution for this tool pose?".
pub trait Reach {
    /// Whether the arm can reach `tool_pose` (the tool frame of [`crate::tool_pose`]), world frame.
    fn reachable(&self, tool_pose: &Isometry3<f64>) -> bool;
}

impl<T: Reach + ?Sized> Reach for &T {
    fn reachable(&self, tool_pose: &Isometry3<f64>) -> bool {
        (**self).reachable(tool_pose)
    }
}

/// A stand-in for IK: every orientation is reachable within `radius` of the base (world origin).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SphereReach {
    /// Reach radius from the base, m.
    pub radius: f64,
}

impl Default for SphereReach {
    /// science §2.5/§5.1: the Cyton's "about 45 cm".
    fn default() -> Self {
        Self { radius: 0.45 }
    }
}

impl Reach for SphereReach {
    fn reachable(&self, tool_pose: &Isometry3<f64>) -> bool {
        tool_pose.translation.vector.norm() <= self.radius
    }
}

/// The Cyton Veta's damped-least-squares IK (science §5.2, joint limits §5.1) decides.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CytonReach;

impl Reach for CytonReach {
    fn reachable(&self, tool_pose: &Isometry3<f64>) -> bool {
        temper_kinematics::cyton::reachable(tool_pose)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Translation3;

    #[test]
    fn sphere_reach_is_a_ball_about_the_base() {
        let r = SphereReach::default();
        assert!(r.reachable(&Translation3::new(0.3, 0.3, 0.0).into()));
        assert!(!r.reachable(&Translation3::new(0.3, 0.3, 0.2).into()));
        fn through<R: Reach>(reach: R) -> bool {
            reach.reachable(&Isometry3::identity())
        }
        let dynamic: &dyn Reach = &r;
        assert!(through(dynamic));
    }

    #[test]
    fn the_cyton_reaches_a_top_down_grasp_in_front_and_not_one_far_away() {
        let down = nalgebra::UnitQuaternion::from_axis_angle(
            &nalgebra::Vector3::x_axis(),
            std::f64::consts::PI,
        );
        let near = Isometry3::from_parts(Translation3::new(0.30, 0.0, 0.03), down);
        let far = Isometry3::from_parts(Translation3::new(0.70, 0.0, 0.03), down);
        assert!(CytonReach.reachable(&near));
        assert!(!CytonReach.reachable(&far));
    }
}
