//! Where the closing line meets the object, and whether two frictional contacts hold it
//! (science §3.10: "friction cone at the contacts").
//!
//! The closing line is the tool's x axis through the tool origin. Finger 0 closes from −x
//! (squeezing toward +x), finger 1 from +x. Each contact is found by a ray cast from far
//! outside along the finger's squeeze direction; its normal is the object's smooth normal
//! (the pin's profile, not its mesh facets).

use nalgebra::{Isometry3, Point3, Vector3};

use super::scene::SceneObject;

/// Rays start this far out along the closing line, m (beyond any object).
const REACH: f64 = 0.5;
const G: f64 = 9.81;

/// The two contacts of the closing line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineContacts {
    /// Contact points, world, m: finger 0's, finger 1's.
    pub points: [Point3<f64>; 2],
    /// Outward surface normals there, world (unit).
    pub normals: [Vector3<f64>; 2],
    /// Squeeze direction of each finger, world (unit): +x and −x of the tool.
    pub squeeze: [Vector3<f64>; 2],
}

impl LineContacts {
    /// The object's width along the closing line, m.
    pub fn width(&self) -> f64 {
        (self.points[1] - self.points[0]).norm()
    }

    /// Signed offset of the contacts' midpoint from the tool origin along +x, m: the distance
    /// the first finger to touch pushes the object before the other arrives.
    pub fn offset(&self, tool: &Isometry3<f64>) -> f64 {
        let mid = nalgebra::center(&self.points[0], &self.points[1]);
        (mid - tool.translation.vector).coords.dot(&self.squeeze[0])
    }

    /// The angle between contact k's inward normal and its squeeze direction, rad.
    pub fn cone_angle(&self, k: usize) -> f64 {
        let k = k.min(1);
        (-self.normals[k])
            .dot(&self.squeeze[k])
            .clamp(-1.0, 1.0)
            .acos()
    }

    /// The same contacts with the object moved by `by`.
    pub fn shifted(&self, by: &Vector3<f64>) -> Self {
        Self {
            points: [self.points[0] + by, self.points[1] + by],
            ..*self
        }
    }
}

/// The closing line's contacts with `o` at tool pose `tool`, or None when the line misses it.
pub fn line_contacts(o: &SceneObject, tool: &Isometry3<f64>) -> Option<LineContacts> {
    let x = tool.rotation * Vector3::x();
    let origin = Point3::from(tool.translation.vector);
    let solid = o.ray_solid();
    let a = origin - x * REACH;
    let b = origin + x * REACH;
    let h0 = solid.cast_ray(&a, &x, 2.0 * REACH)?;
    let h1 = solid.cast_ray(&b, &-x, 2.0 * REACH)?;
    let p0 = a + x * h0.distance;
    let p1 = b - x * h1.distance;
    if (p1 - p0).dot(&x) <= 0.0 {
        return None;
    }
    Some(LineContacts {
        points: [p0, p1],
        normals: [o.normal_at(&p0), o.normal_at(&p1)],
        squeeze: [x, -x],
    })
}

/// Whether contact k lies inside the friction cone: the angle between −normal and the squeeze
/// direction is at most atan(μ).
pub fn in_friction_cone(c: &LineContacts, k: usize, mu: f64) -> bool {
    c.cone_angle(k) <= mu.atan()
}

/// Whether the two contacts can lift the object: each finger carries half its weight, and the
/// force it must apply, F·squeeze + (m·g/2)·ẑ, must press on the surface (N > 0) and stay
/// inside the cone (|tangential| ≤ μ·N). On a vertical face this is 2·μ·F ≥ m·g (science §3.10).
pub fn holds_weight(c: &LineContacts, mu: f64, grip_force_n: f64, mass_kg: f64) -> bool {
    (0..2).all(|k| {
        let f = c.squeeze[k] * grip_force_n + Vector3::z() * (mass_kg * G / 2.0);
        let inward = -c.normals[k];
        let n = f.dot(&inward);
        n > 0.0 && (f - inward * n).norm() <= mu * n
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graspability::scene::{Bodies, upright_pose};
    use nalgebra::{Translation3, UnitQuaternion};
    use temper_protocol::s0_world::{CUBE, ObjectKind};

    fn tool_at(x: f64, y: f64, z: f64, yaw: f64) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(x, y, z),
            UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, yaw),
        )
    }

    #[test]
    fn a_line_through_the_cube_at_an_angle_meets_two_faces() {
        let cube = SceneObject {
            body: Bodies::new().expect("shapes").get(ObjectKind::Cube),
            pose: upright_pose(0.3, 0.0, 0.0),
        };
        let phi = 20f64.to_radians();
        let c = line_contacts(&cube, &tool_at(0.3, 0.0, 0.025, -phi)).expect("hit");
        assert!((c.width() - 0.05 / phi.cos()).abs() < 1e-6, "{}", c.width());
        assert!((c.cone_angle(0) - phi).abs() < 1e-6 && (c.cone_angle(1) - phi).abs() < 1e-6);
        assert!(in_friction_cone(&c, 0, CUBE.friction) && !in_friction_cone(&c, 0, 0.3));
        assert!(
            line_contacts(&cube, &tool_at(0.3, 0.2, 0.025, 0.0)).is_none(),
            "a line beside the cube misses"
        );
    }

    #[test]
    fn lifting_needs_two_mu_f_above_the_weight_on_vertical_faces() {
        let cube = SceneObject {
            body: Bodies::new().expect("shapes").get(ObjectKind::Cube),
            pose: upright_pose(0.3, 0.0, 0.0),
        };
        let c = line_contacts(&cube, &tool_at(0.3, 0.0, 0.025, 0.0)).expect("hit");
        let w = CUBE.mass_kg * G;
        assert!(holds_weight(&c, 0.6, 1.01 * w / 1.2, CUBE.mass_kg));
        assert!(!holds_weight(&c, 0.6, 0.99 * w / 1.2, CUBE.mass_kg));
    }
}
