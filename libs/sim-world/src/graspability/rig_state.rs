//! One S0 trial on the simulated rig (DESIGN "One S0 trial", steps 1–7): the presented object,
//! the arm's tool, the Cyton gripper and the trial's grasp RNG. Pure: the actor feeds it the
//! resets, the tool link's motions and the gripper servo's writes, and asks it for the world.
//!
//! - **Reset.** The object stands at its seeded presentation pose, the tool at home (the forward
//!   kinematics of [`RigConfig::home_joints`]), the gripper open, nothing held; the grasp RNG is
//!   seeded from `seed::derive(trial_seed, Stream::Episode, 1)`, so a trial's physics depends
//!   only on its seed and its commands, on any rig.
//! - **Tool.** Each motion puts the tool at its pose and the arm's joints at theirs (what the
//!   emulated joint servos report); a Reach's motions also set the approach ω the next close
//!   resolves with. A held object keeps its pose relative to the tool.
//! - **Gripper** (servo `cyton::GRIPPER_SERVO_ID`). A goal below the midpoint of the open and
//!   closed counts closes the fingers: [`simulate_grasp`] with the object where it is, the tool
//!   where it is and the last Reach's approach (top-down when none came since the reset; the
//!   tool is then at home, far from the object, and misses). A failure leaves the object at the
//!   outcome's pose; a success holds it. A goal at or above the midpoint opens the fingers: a
//!   held object is put back on the table at the outcome's pose (what the rig puts back).

use nalgebra::Isometry3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use temper_geometry::ShapeError;
use temper_kinematics::cyton::{self, Joints};
use temper_protocol::s0_world::{GRIPPER, ObjectKind, PRESENT_AT};
use temper_protocol::seed::{self, Stream};

use super::config::RigConfig;
use super::grasp::{Approach, Grasp, GraspOutcome, simulate_grasp};
use super::present::{PresentConfig, presented};
use super::scene::upright_pose;
use super::scene::{Bodies, SceneObject};

/// The gripper servo's count with the fingers fully open.
pub fn open_count() -> u16 {
    cyton::gripper_counts(cyton::GRIPPER_OPEN_RAD)
}

/// The gripper servo's count with the fingers closed on nothing.
pub fn closed_count() -> u16 {
    cyton::gripper_counts(cyton::GRIPPER_CLOSED_RAD)
}

/// Goals below this count close the gripper; goals at or above it open it.
pub fn close_below() -> u16 {
    // The counts are ≤ 4095, so the sum cannot overflow a u32.
    ((u32::from(open_count()) + u32::from(closed_count())) / 2) as u16
}

/// The servo count of fingers standing `width_m` apart: linear from closed (0 m) to open
/// (the gripper's full aperture).
pub fn width_count(width_m: f64) -> u16 {
    let (open, closed) = (f64::from(open_count()), f64::from(closed_count()));
    let share = (width_m / GRIPPER.max_aperture_m).clamp(0.0, 1.0);
    (closed + (open - closed) * share).round() as u16
}

/// The object between the fingers.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Held {
    /// Object frame → tool frame, fixed while it is held.
    in_tool: Isometry3<f64>,
    /// Where the rig puts it back when the fingers open (the grasp outcome's pose).
    put_back: Isometry3<f64>,
    /// The fingers' opening on it, m.
    width_m: f64,
}

/// What a write to the gripper servo did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GripperEvent {
    /// The fingers closed on the object: the grasp's outcome.
    Grasped(GraspOutcome),
    /// The fingers closed with no object on the table.
    ClosedOnNothing,
    /// The fingers opened and the held object was put back at this pose.
    Released(Isometry3<f64>),
    /// The fingers opened, holding nothing.
    Opened,
    /// The fingers already stood as asked: nothing moved.
    Unchanged,
}

/// A gripper write's event and the simulated time the fingers took.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GripperMotion {
    /// What happened.
    pub event: GripperEvent,
    /// Simulated time, s: each pad travels half the change of the opening at the grasp
    /// model's finger speed.
    pub duration_s: f64,
}

/// The S0 rig's trial state.
#[derive(Debug, Clone)]
pub struct RigState {
    cfg: RigConfig,
    present: PresentConfig,
    bodies: Bodies,
    home: Isometry3<f64>,
    object: Option<SceneObject>,
    tool: Isometry3<f64>,
    joints: Joints,
    approach: Approach,
    closed: bool,
    held: Option<Held>,
    rng: ChaCha8Rng,
}

/// The RNG of the grasps of the trial with seed `trial_seed`.
fn trial_rng(trial_seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed::derive(trial_seed, Stream::Episode, 1))
}

impl RigState {
    /// An empty table, the tool at home, the gripper open (as after a reset with seed 0 and no
    /// object). Builds the objects' shapes once.
    pub fn new(cfg: &RigConfig, present: &PresentConfig) -> Result<Self, ShapeError> {
        let home = cyton::fk(&cfg.home_joints);
        Ok(Self {
            cfg: cfg.clone(),
            present: *present,
            bodies: Bodies::new()?,
            home,
            object: None,
            tool: home,
            joints: cfg.home_joints,
            approach: Approach::TopDown,
            closed: false,
            held: None,
            rng: trial_rng(0),
        })
    }

    /// Step 1: presents `object` (none: clears the table) for the trial `trial_seed`; the tool
    /// at home, the gripper open, nothing held, the grasp RNG seeded anew.
    pub fn reset(&mut self, trial_seed: u64, object: Option<ObjectKind>) {
        self.object = object.map(|kind| SceneObject {
            body: self.bodies.get(kind),
            pose: presented(&self.present, trial_seed),
        });
        self.tool = self.home;
        self.joints = self.cfg.home_joints;
        self.approach = Approach::TopDown;
        self.closed = false;
        self.held = None;
        self.rng = trial_rng(trial_seed);
    }

    /// The tool moved to `tool` (tool frame → world), the arm's joints to `joints` (rad);
    /// `reach` is the approach the tool came in with when the motion belongs to a Reach, `None`
    /// for the other steps. A held object moves with the tool.
    pub fn tool_moved(&mut self, tool: Isometry3<f64>, joints: &Joints, reach: Option<Approach>) {
        self.tool = tool;
        self.joints = *joints;
        if let Some(a) = reach {
            self.approach = a;
        }
    }

    /// The gripper servo was written `goal`: closes or opens the fingers (module doc).
    pub fn gripper_written(&mut self, goal: u16) -> GripperMotion {
        let before = self.opening_m();
        let event = if goal < close_below() {
            self.close()
        } else {
            self.open()
        };
        GripperMotion {
            event,
            duration_s: (before - self.opening_m()).abs() / 2.0 / self.cfg.grasp.finger_speed_mps,
        }
    }

    fn close(&mut self) -> GripperEvent {
        if self.closed {
            return GripperEvent::Unchanged;
        }
        self.closed = true;
        let Some(object) = self.object.as_mut() else {
            return GripperEvent::ClosedOnNothing;
        };
        let grasp = Grasp {
            tool: self.tool,
            approach: self.approach,
        };
        let mut outcome = simulate_grasp(object, &grasp, &self.cfg.grasp, &mut self.rng);
        if !outcome.success {
            // The tray's rim stops what rolled or slid further (the displacement with it).
            let start = object.com();
            let p = &mut outcome.new_pose.translation.vector;
            for (k, half) in self.cfg.tray_half_m.iter().enumerate() {
                p[k] = p[k].clamp(PRESENT_AT[k] - half, PRESENT_AT[k] + half);
            }
            object.pose = outcome.new_pose;
            outcome.displacement_m = object.com() - start;
        }
        object.pose = outcome.new_pose;
        if outcome.success {
            // The rig sets a lifted object down standing on its base where it was held (a pin
            // held askew would otherwise be put back through the table).
            let t = outcome.new_pose.translation.vector;
            let (_, _, yaw) = outcome.new_pose.rotation.euler_angles();
            self.held = Some(Held {
                in_tool: self.tool.inverse() * outcome.new_pose,
                put_back: upright_pose(t.x, t.y, yaw),
                width_m: outcome.grip_width_m,
            });
        }
        GripperEvent::Grasped(outcome)
    }

    fn open(&mut self) -> GripperEvent {
        if !self.closed {
            return GripperEvent::Unchanged;
        }
        self.closed = false;
        match (self.held.take(), self.object.as_mut()) {
            (Some(held), Some(object)) => {
                object.pose = held.put_back;
                GripperEvent::Released(held.put_back)
            }
            _ => GripperEvent::Opened,
        }
    }

    /// The pads' opening, m.
    fn opening_m(&self) -> f64 {
        match (self.closed, &self.held) {
            (false, _) => self.cfg.grasp.approach_opening_m,
            (true, Some(h)) => h.width_m,
            (true, None) => 0.0,
        }
    }

    /// The gripper servo's present position and load, counts: open; closed on the object's
    /// width under the holding load; or closed on nothing, free.
    pub fn servo(&self) -> (u16, u16) {
        match (self.closed, &self.held) {
            (false, _) => (open_count(), 0),
            (true, Some(h)) => (width_count(h.width_m), self.cfg.holding_load),
            (true, None) => (closed_count(), 0),
        }
    }

    /// The object and its current pose (object frame → world): on the table, or in the air
    /// with the tool while held. `None` when the table is empty.
    pub fn world(&self) -> Option<(ObjectKind, Isometry3<f64>)> {
        let o = self.object.as_ref()?;
        let pose = match &self.held {
            Some(h) => self.tool * h.in_tool,
            None => o.pose,
        };
        Some((o.kind(), pose))
    }

    /// The tool pose (tool frame → world).
    pub fn tool(&self) -> Isometry3<f64> {
        self.tool
    }

    /// The arm's joints, rad: home after a reset, then the last motion's.
    pub fn joints(&self) -> Joints {
        self.joints
    }

    /// The tool's home pose.
    pub fn home(&self) -> Isometry3<f64> {
        self.home
    }

    /// Whether the fingers hold the object (it moves with the tool).
    pub fn holding(&self) -> bool {
        self.held.is_some()
    }
}

#[cfg(test)]
mod tests;
