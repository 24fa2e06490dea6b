//! What a finger's push does to an object on the table (science §3.10: the
//! cube is nudged, the pin topples, the ball rolls), decided by the geometry of its support.
//!
//! - **Tip or slide** (quasi-static). The largest horizontal push the table lets through before
//!   the object slides is μ_table·m·g. Applied at height h it overturns the object about the
//!   far rim of its support, r_support from the centre of mass's vertical, when its moment
//!   exceeds the restoring moment m·g·r_support, i.e. when μ_table·h > r_support. The pin (base
//!   radius 11 mm) tips for pushes above 11/0.35 ≈ 3.1 cm; the cube (25 mm) never does.
//! - **Topple**. A tipping push topples the object when its stroke carries the contact past the
//!   tilt at which the centre of mass passes over the rim; the fall is [`super::topple`]'s.
//!   A shorter stroke tilts it and it settles back, pushed along by the stroke.
//! - **Slide**: the object moves with the pusher for the stroke.
//! - **Roll** (a sphere, or a lying pin across its axis; no support radius): the strike gives
//!   the centre the horizontal speed v₀ = (1 + e)·v_n / |n_h| that separates it from the pad
//!   (v_n the pad's speed along the contact normal n); rolling without slip on the table keeps
//!   v = v₀ / (1 + I/(m·r²)), and rolling resistance c_rr stops it after v² / (2·c_rr·g).

use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use temper_protocol::s0_world::ObjectShape;

use super::config::GraspConfig;
use super::lathe;
use super::scene::SceneObject;
use super::topple::{self, Silhouette};

const G: f64 = 9.81;

/// How an object moved.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum ObjectMotion {
    /// It did not move (beyond numerical noise).
    Still,
    /// It slid (or tilted and settled back) along the push.
    Slid,
    /// It fell over onto another side.
    Toppled,
    /// It rolled away.
    Rolled,
}

/// A finger pushing an object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Push {
    /// The contact point, world, m.
    pub point: Point3<f64>,
    /// The direction the contact pushes the object, world (its horizontal part is used).
    pub direction: Vector3<f64>,
    /// How far the pusher drives the contact along the horizontal push, m.
    pub stroke_m: f64,
    /// The pad's speed along the contact normal at the strike, m/s.
    pub normal_speed_mps: f64,
}

/// The object after a push.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PushResponse {
    /// What it did.
    pub motion: ObjectMotion,
    /// Its new pose (object frame → world).
    pub pose: Isometry3<f64>,
}

enum Support {
    Tips(Silhouette),
    Rolls { inertia_ratio: f64 },
    Slides,
}

/// Whether the object's own z axis is (nearly) vertical.
fn upright(o: &SceneObject) -> bool {
    (o.pose.rotation * Vector3::z()).z > 0.99
}

fn support(o: &SceneObject, dir: &Vector3<f64>, cfg: &GraspConfig) -> Support {
    let spec = o.body.spec;
    match spec.shape {
        ObjectShape::Sphere { .. } => Support::Rolls {
            inertia_ratio: cfg.ball_inertia_ratio,
        },
        ObjectShape::Lathe { profile } if upright(o) => Support::Tips(Silhouette {
            chain: lathe::silhouette_chain(profile),
            com: (0.0, spec.com_height_m),
            mass: spec.mass_kg,
            inertia: lathe::transverse_inertia(profile, spec.mass_kg, spec.com_height_m),
        }),
        ObjectShape::Lathe { .. } => {
            // Lying on its side: it rolls across its axis and slides along it.
            let axis = o.pose.rotation * Vector3::z();
            if axis.dot(dir).abs() > 0.7 {
                Support::Slides
            } else {
                Support::Rolls {
                    inertia_ratio: cfg.lying_inertia_ratio,
                }
            }
        }
        ObjectShape::Box { half } => {
            let axes = [
                o.pose.rotation * Vector3::x(),
                o.pose.rotation * Vector3::y(),
                o.pose.rotation * Vector3::z(),
            ];
            let up = (0..3)
                .max_by(|&a, &b| axes[a].z.abs().total_cmp(&axes[b].z.abs()))
                .unwrap_or(2);
            let r = (0..3)
                .filter(|&k| k != up)
                .map(|k| half[k] / axes[k].dot(dir).abs().max(1e-9))
                .fold(f64::INFINITY, f64::min);
            let h = half[up];
            let m = spec.mass_kg;
            Support::Tips(Silhouette {
                chain: vec![(r, 0.0), (r, 2.0 * h), (-r, 2.0 * h)],
                com: (0.0, h),
                mass: m,
                inertia: m * (4.0 * r * r + 4.0 * h * h) / 12.0,
            })
        }
    }
}

fn moved(pose: &Isometry3<f64>, by: Vector3<f64>) -> Isometry3<f64> {
    Translation3::from(by) * pose
}

/// Resolves a push on `o` (science §3.10: the objects' behaviour comes from their support
/// geometry).
pub fn resolve_push(o: &SceneObject, push: &Push, cfg: &GraspConfig) -> PushResponse {
    let dh = Vector3::new(push.direction.x, push.direction.y, 0.0);
    let still = PushResponse {
        motion: ObjectMotion::Still,
        pose: o.pose,
    };
    if dh.norm() < 1e-6 || !push.stroke_m.is_finite() {
        return still;
    }
    let d = dh.normalize();
    let stroke = push.stroke_m.max(0.0);
    let slide = PushResponse {
        motion: ObjectMotion::Slid,
        pose: moved(&o.pose, d * stroke),
    };
    match support(o, &d, cfg) {
        Support::Slides => slide,
        Support::Rolls { inertia_ratio } => {
            let v0 = (1.0 + cfg.restitution) * push.normal_speed_mps.max(0.0) / dh.norm().max(0.2);
            let v = v0 / (1.0 + inertia_ratio);
            let distance = stroke + v * v / (2.0 * cfg.rolling_resistance * G);
            PushResponse {
                motion: ObjectMotion::Rolled,
                pose: moved(&o.pose, d * distance),
            }
        }
        Support::Tips(sil) => {
            let com = o.com();
            let h = push.point.z.max(0.0);
            let r_support = sil.chain.first().map_or(0.0, |p| p.0);
            if cfg.table_friction * h <= r_support {
                return slide;
            }
            let contact = ((push.point - com).dot(&d), h);
            if stroke < topple::push_travel(&sil, contact, topple::critical_tilt(&sil)) {
                return slide;
            }
            let lever = (contact.0 - r_support).hypot(contact.1).max(1e-3);
            let rest = topple::fall(&sil, cfg.table_friction, push.normal_speed_mps / lever);
            PushResponse {
                motion: ObjectMotion::Toppled,
                pose: fallen(o, &d, &rest),
            }
        }
    }
}

/// An object squeezed up out of the grip drops back onto a rim: it falls over along `dir`
/// (horizontal part) when it tips easily, that is when a push at its centre of mass would tip
/// it rather than slide it (μ_table·h_com > r_support); otherwise it lands where it was.
pub fn resolve_pop(o: &SceneObject, dir: &Vector3<f64>, cfg: &GraspConfig) -> PushResponse {
    let dh = Vector3::new(dir.x, dir.y, 0.0);
    let still = PushResponse {
        motion: ObjectMotion::Still,
        pose: o.pose,
    };
    if dh.norm() < 1e-6 {
        return still;
    }
    let d = dh.normalize();
    match support(o, &d, cfg) {
        Support::Tips(sil)
            if cfg.table_friction * sil.com.1 > sil.chain.first().map_or(0.0, |p| p.0) =>
        {
            let rest = topple::fall(&sil, cfg.table_friction, 0.0);
            PushResponse {
                motion: ObjectMotion::Toppled,
                pose: fallen(o, &d, &rest),
            }
        }
        Support::Rolls { .. } => {
            let push = Push {
                point: o.com(),
                direction: d,
                stroke_m: 0.0,
                normal_speed_mps: 0.0,
            };
            resolve_push(o, &push, cfg)
        }
        _ => still,
    }
}

/// The pose of `o` after falling along `d` to `rest`.
fn fallen(o: &SceneObject, d: &Vector3<f64>, rest: &topple::Rest) -> Isometry3<f64> {
    let com = o.com();
    let axis = Unit::new_normalize(Vector3::z().cross(d));
    let rotation = UnitQuaternion::from_axis_angle(&axis, rest.tilt) * o.pose.rotation;
    let com_new = Point3::new(com.x, com.y, 0.0) + d * rest.com.0 + Vector3::z() * rest.com.1;
    let origin = com_new - rotation * o.body.com_local().coords;
    Isometry3::from_parts(Translation3::from(origin.coords), rotation)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graspability::scene::{Bodies, presented_pose};
    use temper_protocol::s0_world::ObjectKind;

    fn object(kind: ObjectKind) -> SceneObject {
        SceneObject {
            body: Bodies::new().expect("shapes").get(kind),
            pose: presented_pose(),
        }
    }

    fn side_push(o: &SceneObject, h: f64, stroke: f64) -> Push {
        Push {
            point: Point3::new(o.pose.translation.x - 0.02, 0.0, h),
            direction: Vector3::x(),
            stroke_m: stroke,
            normal_speed_mps: 0.1,
        }
    }

    #[test]
    fn a_cube_slides_where_a_pin_topples() {
        let cfg = GraspConfig::default();
        let cube = object(ObjectKind::Cube);
        let r = resolve_push(&cube, &side_push(&cube, 0.045, 0.005), &cfg);
        assert_eq!(r.motion, ObjectMotion::Slid);
        assert!((r.pose.translation.x - cube.pose.translation.x - 0.005).abs() < 1e-12);
        let pin = object(ObjectKind::Pin);
        let r = resolve_push(&pin, &side_push(&pin, 0.045, 0.03), &cfg);
        assert_eq!(r.motion, ObjectMotion::Toppled);
        let lying = r.pose.rotation * Vector3::z();
        assert!(
            lying.z.abs() < 0.3 && lying.x > 0.9,
            "the pin lies along the push: {lying}"
        );
        let after = SceneObject {
            pose: r.pose,
            ..pin.clone()
        };
        let moved = after.com() - pin.com();
        assert!(moved.x > 0.02 && moved.z < -0.015, "{moved}");
    }

    #[test]
    fn a_low_or_short_push_does_not_topple_the_pin() {
        let cfg = GraspConfig::default();
        let pin = object(ObjectKind::Pin);
        assert_eq!(
            resolve_push(&pin, &side_push(&pin, 0.02, 0.03), &cfg).motion,
            ObjectMotion::Slid,
            "below μ·h = r"
        );
        assert_eq!(
            resolve_push(&pin, &side_push(&pin, 0.06, 0.004), &cfg).motion,
            ObjectMotion::Slid,
            "short stroke"
        );
    }

    #[test]
    fn a_struck_ball_rolls_by_its_rolling_resistance() {
        let cfg = GraspConfig::default();
        let ball = object(ObjectKind::Ball);
        let r = resolve_push(&ball, &side_push(&ball, 0.04, 0.0), &cfg);
        assert_eq!(r.motion, ObjectMotion::Rolled);
        let v = 1.6 * 0.1 / (1.0 + 2.0 / 3.0);
        let expected = v * v / (2.0 * cfg.rolling_resistance * G);
        assert!((r.pose.translation.x - ball.pose.translation.x - expected).abs() < 1e-9);
    }
}
