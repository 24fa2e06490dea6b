//! One S0 grasp trial on the simulated rig (science §3.10): the hand
//! approaches with the pads open, closes along its x axis, and lifts. The outcome comes from
//! the geometry and friction of the contacts, never from a table of outcomes.
//!
//! Steps, in order (each \[I\] number a [`GraspConfig`] field):
//! 1. **Errors.** The seeded trial RNG draws, in this order, the tool's position error (x, y, z
//!    of the tool frame, σ = `position_sigma_m`; z adds the approach's mean overshoot), its yaw
//!    error about the approach axis, and the pad friction factor (uniform ±`friction_variation`).
//! 2. **Table.** Fingertips that would go below the table stop `table_clearance_m` above it.
//! 3. **Approach.** Both pads, open to `approach_opening_m`, sweep in along the approach from
//!    `STANDOFF` back. A touch pushes the object ([`resolve_push`]): along the touch normal,
//!    for the overlap still left at the grasp pose; a pad landing on a flat top rides off its
//!    rounded tip when the overlap is at most `tip_chamfer_m`, and is blocked otherwise.
//! 4. **Closing line.** Ray casts along the tool x from both sides find the two contacts and
//!    their normals; none → miss; wider than the aperture → too wide.
//! 5. **First touch.** The finger nearer the object touches first and pushes it along the line
//!    by the offset of the contacts' midpoint from the tool origin, until the other finger
//!    arrives: the object is centred, or it topples or rolls.
//! 6. **Friction cone.** Each contact's inward normal must lie within atan(μ) of its squeeze
//!    direction. A contact outside slips: the two normal forces then squeeze the object out
//!    along their horizontal resultant, at the contacts' height, for half its width; when
//!    their upward resultant exceeds its weight (pads slipping on a flare that widens
//!    upward) it pops out of the grip and lands on a rim ([`resolve_pop`]).
//! 7. **Lift.** Each finger must carry half the weight within its friction cone
//!    ([`holds_weight`]); else the object drops back.
//!
//! The displacement is that of the centre of mass, new pose minus start pose. On success the
//! new pose is where the fingers held it (what the rig puts back), so the displacement is the
//! few-mm centring of step 5.

use nalgebra::{Isometry3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use temper_protocol::s0_world::GRIPPER;

use super::config::GraspConfig;
use super::contact::{holds_weight, in_friction_cone, line_contacts};
use super::push::{ObjectMotion, Push, resolve_pop, resolve_push};
use super::scene::{FingerPads, SceneObject};

/// The pads start their approach this far back along the approach direction, m.
pub const STANDOFF: f64 = 0.08;

const G: f64 = 9.81;

pub use temper_protocol::grasp::Approach;

/// A grasp pair cannot be turned into a tool pose.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum GraspError {
    /// A coordinate is NaN or infinite.
    #[error("grasp pair has a non-finite coordinate")]
    NonFinite,
    /// The two points (nearly) coincide.
    #[error("grasp pair points are {0} m apart: no closing line")]
    Degenerate(f64),
    /// The closing line is (nearly) vertical: no horizontal approach frame.
    #[error("grasp pair axis is vertical")]
    Vertical,
}

/// The grasp to execute: the tool pose (closing line = tool x through the origin, approach =
/// tool z) and the approach it was planned for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grasp {
    /// Tool frame → world.
    pub tool: Isometry3<f64>,
    /// The approach ω.
    pub approach: Approach,
}

impl Grasp {
    /// The grasp of the pair [p1, p2]: origin at the midpoint, x from p1 to p2, z down
    /// (top-down) or horizontal and perpendicular to the pair, pointing away from the base.
    pub fn from_pair(
        p1: &Point3<f64>,
        p2: &Point3<f64>,
        approach: Approach,
    ) -> Result<Self, GraspError> {
        if !p1.iter().chain(p2.iter()).all(|c| c.is_finite()) {
            return Err(GraspError::NonFinite);
        }
        let axis = p2 - p1;
        if axis.norm() < 1e-6 {
            return Err(GraspError::Degenerate(axis.norm()));
        }
        let x = axis.normalize();
        if x.z.abs() > 0.95 {
            return Err(GraspError::Vertical);
        }
        let mid = nalgebra::center(p1, p2);
        let z = match approach {
            Approach::TopDown => (-Vector3::z() + x * x.z).normalize(),
            Approach::Side => {
                let z = Vector3::z().cross(&x).normalize();
                if z.dot(&mid.coords) < 0.0 { -z } else { z }
            }
        };
        let y = z.cross(&x);
        let rotation =
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_basis_unchecked(&[x, y, z]));
        Ok(Self {
            tool: Isometry3::from_parts(Translation3::from(mid.coords), rotation),
            approach,
        })
    }

    /// The same grasp slid by `by_m` along world x (science §3.1 action |R_v|; \[I\] +x, as the
    /// arm driver moves it).
    pub fn slid(&self, by_m: f64) -> Self {
        Self {
            tool: Translation3::new(by_m, 0.0, 0.0) * self.tool,
            ..*self
        }
    }
}

/// Why a grasp ended as it did.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum GraspReason {
    /// Held and lifted.
    Lifted,
    /// The closing line missed the object.
    Miss,
    /// The object is wider along the closing line than the gripper opens, m.
    TooWide(f64),
    /// A pad landed on the object's top and could not pass.
    Blocked,
    /// Contact `0` or `1` lay outside its friction cone and slipped.
    Slip(u8),
    /// The object fell over.
    Toppled,
    /// The object rolled away.
    Rolled,
    /// The fingers held it but could not carry its weight.
    Dropped,
}

/// The result of one grasp trial.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraspOutcome {
    /// Lifted.
    pub success: bool,
    /// Why.
    pub reason: GraspReason,
    /// How the object moved on the table.
    pub motion: ObjectMotion,
    /// Centre-of-mass displacement, world, m (science §1.6 measures its norm in cm).
    pub displacement_m: Vector3<f64>,
    /// The object's pose afterwards (object frame → world).
    pub new_pose: Isometry3<f64>,
    /// Where the pads stopped closing: the object's width along the closing line when it was
    /// lifted, 0 otherwise (the fingers closed on nothing), m.
    pub grip_width_m: f64,
}

/// The tool pose the arm actually reaches: planned pose with the trial's errors (step 1).
fn perturbed(grasp: &Grasp, cfg: &GraspConfig, rng: &mut ChaCha8Rng) -> (Isometry3<f64>, f64) {
    let mut n = || -> f64 { StandardNormal.sample(rng) };
    let overshoot = match grasp.approach {
        Approach::TopDown => cfg.top_down_overshoot_m,
        Approach::Side => cfg.side_overshoot_m,
    };
    let s = cfg.position_sigma_m;
    let offset = Vector3::new(s * n(), s * n(), s * n() + overshoot);
    let yaw = cfg.yaw_sigma_rad * n();
    let f = cfg.friction_variation;
    let friction = 1.0 + rng.random_range(-f..=f);
    let error = Isometry3::from_parts(
        Translation3::from(offset),
        UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
    );
    (grasp.tool * error, friction)
}

/// Runs one grasp trial of `object` (science §3.10), drawing its small random parts from `rng`.
pub fn simulate_grasp(
    object: &SceneObject,
    grasp: &Grasp,
    cfg: &GraspConfig,
    rng: &mut ChaCha8Rng,
) -> GraspOutcome {
    let (mut tool, factor) = perturbed(grasp, cfg, rng);
    let mu = object.body.spec.friction * factor;
    let start = object.com();
    let mut obj = object.clone();
    let end = |obj: &SceneObject, reason: GraspReason, motion: ObjectMotion| GraspOutcome {
        success: reason == GraspReason::Lifted,
        reason,
        motion,
        displacement_m: obj.com() - start,
        new_pose: obj.pose,
        grip_width_m: 0.0,
    };
    let mut motion = ObjectMotion::Still;
    // Step 2: the table stops the fingertips.
    let lowest = FingerPads::new(&tool, cfg.approach_opening_m, cfg.contact_from_tip_m).lowest_z();
    if lowest < cfg.table_clearance_m {
        tool = Translation3::new(0.0, 0.0, cfg.table_clearance_m - lowest) * tool;
    }
    // Step 3: the open pads sweep in.
    let approach = tool.rotation * Vector3::z();
    let pre = Translation3::from(-approach * STANDOFF) * tool;
    let pads_pre = FingerPads::new(&pre, cfg.approach_opening_m, cfg.contact_from_tip_m);
    let pads = FingerPads::new(&tool, cfg.approach_opening_m, cfg.contact_from_tip_m);
    let touch = (0..2)
        .filter_map(|k| {
            pads_pre
                .pad(k)
                .sweep(&(approach * STANDOFF), &obj.contact_solid())
                .map(|h| (k, h))
        })
        .min_by(|a, b| a.1.fraction.total_cmp(&b.1.fraction));
    if let Some((k, hit)) = touch {
        let overlap = pads.pad(k).penetration(&obj.contact_solid());
        let depth = overlap.map_or(0.0, |p| p.depth);
        let direction = if hit.normal.xy().norm() >= 0.2 {
            hit.normal
        } else {
            // Landed on a flat top: a small overlap rides off the rounded tip, pushing the object
            // aside by the overlap; a larger one stops the hand.
            match overlap {
                Some(p) if p.normal.xy().norm() >= 0.2 && p.depth <= cfg.tip_chamfer_m => p.normal,
                _ => return end(&obj, GraspReason::Blocked, motion),
            }
        };
        // The pad shoves the object until they no longer overlap: by the penetration depth.
        let stroke = depth;
        let push = Push {
            point: hit.point,
            direction,
            stroke_m: stroke,
            normal_speed_mps: cfg.finger_speed_mps * approach.dot(&hit.normal).max(0.0),
        };
        let r = resolve_push(&obj, &push, cfg);
        obj.pose = r.pose;
        motion = r.motion;
        match r.motion {
            ObjectMotion::Toppled => return end(&obj, GraspReason::Toppled, motion),
            ObjectMotion::Rolled => return end(&obj, GraspReason::Rolled, motion),
            ObjectMotion::Still | ObjectMotion::Slid => {}
        }
    }
    // Step 4: the closing line.
    let Some(mut contacts) = line_contacts(&obj, &tool) else {
        return end(&obj, GraspReason::Miss, motion);
    };
    if !between_pads(&contacts, &tool, cfg.approach_opening_m) {
        // The line meets the object beyond the open pads (a tool far from it): they close on air.
        return end(&obj, GraspReason::Miss, motion);
    }
    if contacts.width() > GRIPPER.max_aperture_m {
        return end(&obj, GraspReason::TooWide(contacts.width()), motion);
    }
    // Step 5: the first finger to touch centres the object (or knocks it over).
    let e = contacts.offset(&tool);
    if e.abs() > 1e-6 {
        let k = if e < 0.0 { 0 } else { 1 };
        let s = contacts.squeeze[k];
        let before = obj.com();
        let push = Push {
            point: contacts.points[k],
            direction: s,
            stroke_m: e.abs() * s.xy().norm(),
            normal_speed_mps: cfg.finger_speed_mps * (-contacts.normals[k]).dot(&s).max(0.0),
        };
        let r = resolve_push(&obj, &push, cfg);
        obj.pose = r.pose;
        match r.motion {
            ObjectMotion::Toppled => return end(&obj, GraspReason::Toppled, r.motion),
            ObjectMotion::Rolled => return end(&obj, GraspReason::Rolled, r.motion),
            ObjectMotion::Slid => motion = ObjectMotion::Slid,
            ObjectMotion::Still => {}
        }
        contacts = contacts.shifted(&(obj.com() - before));
    }
    // Step 6a: jaws squeezing an upright object off its faces turn it about the vertical until
    // a face lies flat on a pad (Goldberg's squeeze grasp: parallel jaws orient a polygon).
    if cfg.squeeze_align
        && (0..2).any(|k| !in_friction_cone(&contacts, k, mu))
        && let Some(turned) = squeeze_aligned(&obj, &contacts, &tool)
    {
        obj = turned.0;
        contacts = turned.1;
        motion = ObjectMotion::Slid;
    }
    // Step 6: both contacts inside their friction cones.
    if let Some(k) = (0..2).find(|&k| !in_friction_cone(&contacts, k, mu)) {
        let reason = |m: ObjectMotion| match m {
            ObjectMotion::Toppled => GraspReason::Toppled,
            ObjectMotion::Rolled => GraspReason::Rolled,
            _ => GraspReason::Slip(k as u8),
        };
        let squeeze_out = -(contacts.normals[0] + contacts.normals[1]);
        if cfg.grip_force_n * squeeze_out.z > obj.body.spec.mass_kg * G {
            // The slipping pads squeeze it upward harder than its weight: it pops out of the
            // grip and lands on a rim; an object that tips easily falls over.
            let side = tool.rotation * Vector3::y();
            let dir = if squeeze_out.xy().norm() > 1e-3 {
                squeeze_out
            } else {
                side
            };
            let r = resolve_pop(&obj, &dir, cfg);
            obj.pose = r.pose;
            let m = if r.motion == ObjectMotion::Still {
                motion
            } else {
                r.motion
            };
            return end(&obj, reason(r.motion), m);
        }
        let horizontal = squeeze_out.xy().norm();
        if horizontal > 0.2 {
            let push = Push {
                point: nalgebra::center(&contacts.points[0], &contacts.points[1]),
                direction: squeeze_out,
                stroke_m: contacts.width() / 2.0,
                normal_speed_mps: cfg.finger_speed_mps * horizontal / 2.0,
            };
            let r = resolve_push(&obj, &push, cfg);
            obj.pose = r.pose;
            let m = if r.motion == ObjectMotion::Still {
                motion
            } else {
                r.motion
            };
            return end(&obj, reason(r.motion), m);
        }
        return end(&obj, GraspReason::Slip(k as u8), motion);
    }
    // Step 7: lift.
    if !holds_weight(&contacts, mu, cfg.grip_force_n, obj.body.spec.mass_kg) {
        return end(&obj, GraspReason::Dropped, motion);
    }
    GraspOutcome {
        grip_width_m: contacts.width(),
        ..end(&obj, GraspReason::Lifted, motion)
    }
}

/// The object turned about the vertical through its centre of mass so that the face under a pad
/// is square to the closing line, with its new contacts; None when the contacts are not on
/// side faces (|n_z| ≥ 0.2), the turn would exceed 45° (another face pair is nearer), or the
/// turned object no longer fits between the pads. A solid of revolution turns into itself: its
/// contacts do not change.
fn squeeze_aligned(
    obj: &SceneObject,
    contacts: &super::contact::LineContacts,
    tool: &Isometry3<f64>,
) -> Option<(SceneObject, super::contact::LineContacts)> {
    if contacts.normals.iter().any(|n| n.z.abs() >= 0.2) {
        return None;
    }
    // The pad whose face is nearer square to the squeeze turns the object (the smaller turn).
    let angle = (0..2)
        .map(|k| {
            let inward = -contacts.normals[k].xy().normalize();
            let squeeze = contacts.squeeze[k].xy().normalize();
            inward.perp(&squeeze).atan2(inward.dot(&squeeze))
        })
        .min_by(|a, b| a.abs().total_cmp(&b.abs()))?;
    if angle.abs() > std::f64::consts::FRAC_PI_4 + 1e-9 || angle.abs() < 1e-6 {
        return None;
    }
    let com = obj.com();
    let turn = Translation3::from(com.coords)
        * UnitQuaternion::from_euler_angles(0.0, 0.0, angle)
        * Translation3::from(-com.coords);
    let mut turned = obj.clone();
    turned.pose = turn * obj.pose;
    let c = line_contacts(&turned, tool)?;
    (c.width() <= GRIPPER.max_aperture_m).then_some((turned, c))
}

/// Whether some of the object's chord on the closing line lies between the open pads.
fn between_pads(
    contacts: &super::contact::LineContacts,
    tool: &Isometry3<f64>,
    opening: f64,
) -> bool {
    let along = |k: usize| {
        (contacts.points[k] - tool.translation.vector)
            .coords
            .dot(&contacts.squeeze[0])
    };
    along(0) <= opening / 2.0 && along(1) >= -opening / 2.0
}
