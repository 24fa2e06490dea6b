//! science §2.5's feasibility filter: aperture, reach, inverse kinematics for at least one
//! approach, and fingers clear of the table and the object at the pre-grasp pose.

use nalgebra::{Isometry3, Translation3, Vector3};
use serde::{Deserialize, Serialize};
use temper_protocol::s0_world::{GripperSpec, ObjectShape};

use crate::collision_scene::{CollisionScene, ObjectSolid};
use crate::error::{non_negative, positive};
use crate::{Approach, GraspPair, Observation, PlanError, Reach, tool_pose, tool_pose_in_table};

/// The feasibility filter's own parameters (the gripper's come from [`GripperSpec`]).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct FeasibilityConfig {
    /// The midpoint must lie within this distance of the arm base, world frame, m
    /// (science §2.5: 0.45).
    pub reach_m: f64,
    /// \[I\] How far the fingertips reach past the contact points along the approach, m (0: the
    /// contacts lie in the fingertips' plane, the arm driver's finger model).
    pub finger_tip_depth_m: f64,
    /// \[I\] A finger closer than this to the table top counts as a finger–table collision, m
    /// (1 mm, so that a fingertip resting on the table, as for an edge point at z = 0, collides
    /// whatever the f32 rounding; the arm driver's envelope keeps fingers 5 mm above it).
    pub table_clearance_m: f64,
}

impl Default for FeasibilityConfig {
    fn default() -> Self {
        Self {
            reach_m: 0.45,
            finger_tip_depth_m: 0.0,
            table_clearance_m: 0.001,
        }
    }
}

impl FeasibilityConfig {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), PlanError> {
        positive("reach_m", self.reach_m)?;
        non_negative("finger_tip_depth_m", self.finger_tip_depth_m)?;
        non_negative("table_clearance_m", self.table_clearance_m)
    }
}

/// The object's solid for the finger–object collision test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ObjectModel {
    /// The convex hull of the edge cloud H (the default for unknown objects). It is as large as
    /// the visible outline; a camera that saw only one side makes it smaller than the object.
    EdgeHull,
    /// A known shape (the simulator's ground truth), its base centre at `base` (table frame,
    /// shape axis along the pose's z). A lathe (the pin) is replaced by its convex hull.
    Known {
        /// The shape.
        shape: ObjectShape,
        /// The pose of the shape's base centre in the table frame.
        base: Isometry3<f64>,
    },
}

/// The result of checking one approach of a pair (checks run in this order, the first failing
/// one is reported).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ApproachOutcome {
    /// Not checked, because the pair already failed on width or reach.
    NotChecked,
    /// IK solves the tool pose and both fingers are clear: the approach can be tried.
    Clear,
    /// [`Reach::reachable`] refused the tool pose.
    NoIk,
    /// A finger touches or penetrates the table.
    TableCollision,
    /// A finger touches or penetrates the object.
    ObjectCollision,
}

/// Why a pair is not feasible (science §2.5).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, thiserror::Error)]
#[serde(rename_all = "kebab-case")]
pub enum Rejection {
    /// Wider than the gripper opens.
    #[error("too wide: {width_m} m > max aperture {max_aperture_m} m")]
    TooWide {
        /// ‖p1 − p2‖, m.
        width_m: f64,
        /// The gripper's max aperture, m.
        max_aperture_m: f64,
    },
    /// The midpoint is too far from the arm base.
    #[error("out of reach: midpoint {distance_m} m from the base > {reach_m} m")]
    OutOfReach {
        /// The midpoint's distance from the base, world frame, m.
        distance_m: f64,
        /// The reach limit, m.
        reach_m: f64,
    },
    /// Neither approach has an IK solution.
    #[error("no IK solution for either approach")]
    NoIk,
    /// Every approach with an IK solution puts a finger into the table.
    #[error("finger–table collision")]
    FingerTableCollision,
    /// Some approach clears the table, but every such approach puts a finger into the object.
    #[error("finger–object collision")]
    FingerObjectCollision,
}

/// The filter's answer for one pair: each approach's outcome, and why the pair is not
/// feasible, if it is not.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PairFeasibility {
    /// The top-down approach's outcome.
    pub top_down: ApproachOutcome,
    /// The side approach's outcome.
    pub side: ApproachOutcome,
    /// `None` when feasible; otherwise why not.
    pub rejection: Option<Rejection>,
}

impl PairFeasibility {
    /// Whether the pair passed: at least one approach is [`ApproachOutcome::Clear`].
    pub fn is_feasible(&self) -> bool {
        self.rejection.is_none()
    }

    /// The outcome of one approach.
    pub fn outcome(&self, approach: Approach) -> ApproachOutcome {
        match approach {
            Approach::TopDown => self.top_down,
            Approach::Side => self.side,
        }
    }

    /// Whether this approach can be tried on the pair.
    pub fn allows(&self, approach: Approach) -> bool {
        self.outcome(approach) == ApproachOutcome::Clear
    }
}

/// The feasibility filter for one observed object, with the table, the object's solid and the
/// arm's reachability built once.
pub struct Feasibility<R> {
    cfg: FeasibilityConfig,
    gripper: GripperSpec,
    reach: R,
    table_to_world: Isometry3<f64>,
    base_in_table: nalgebra::Point3<f64>,
    scene: CollisionScene,
}

impl<R: Reach> Feasibility<R> {
    /// Builds the filter for `obs`; fails on bad input or a degenerate object hull.
    pub fn new(
        obs: &Observation<'_>,
        object: &ObjectModel,
        cfg: &FeasibilityConfig,
        gripper: GripperSpec,
        reach: R,
    ) -> Result<Self, PlanError> {
        obs.validate()?;
        cfg.validate()?;
        positive("max_aperture_m", gripper.max_aperture_m)?;
        positive("finger_width_m", gripper.finger_width_m)?;
        positive("finger_thickness_m", gripper.finger_thickness_m)?;
        positive("finger_length_m", gripper.finger_length_m)?;
        let solid = match object {
            ObjectModel::EdgeHull => ObjectSolid::Hull(obs.edges.to_vec()),
            ObjectModel::Known { shape, base } => ObjectSolid::Known(*shape, *base),
        };
        Ok(Self {
            cfg: cfg.clone(),
            gripper,
            reach,
            table_to_world: obs.table_to_world,
            base_in_table: obs.base_in_table(),
            scene: CollisionScene::new(&obs.centroid, cfg.table_clearance_m, &solid)?,
        })
    }

    /// science §2.5: width ≤ max aperture, then midpoint within reach, then each approach in turn.
    pub fn check(&self, pair: &GraspPair) -> Result<PairFeasibility, PlanError> {
        let untried = |rejection| PairFeasibility {
            top_down: ApproachOutcome::NotChecked,
            side: ApproachOutcome::NotChecked,
            rejection: Some(rejection),
        };
        // A NaN width (a hand-made pair) fails too.
        if pair.width.is_nan() || pair.width > self.gripper.max_aperture_m {
            return Ok(untried(Rejection::TooWide {
                width_m: pair.width,
                max_aperture_m: self.gripper.max_aperture_m,
            }));
        }
        let distance = (self.table_to_world * pair.midpoint).coords.norm();
        if distance.is_nan() || distance > self.cfg.reach_m {
            return Ok(untried(Rejection::OutOfReach {
                distance_m: distance,
                reach_m: self.cfg.reach_m,
            }));
        }
        let top_down = self.check_approach(pair, Approach::TopDown)?;
        let side = self.check_approach(pair, Approach::Side)?;
        let outcomes = [top_down, side];
        let rejection = if outcomes.contains(&ApproachOutcome::Clear) {
            None
        } else if outcomes.contains(&ApproachOutcome::ObjectCollision) {
            // The approach that came furthest (past IK and the table) names the reason.
            Some(Rejection::FingerObjectCollision)
        } else if outcomes.contains(&ApproachOutcome::TableCollision) {
            Some(Rejection::FingerTableCollision)
        } else {
            Some(Rejection::NoIk)
        };
        Ok(PairFeasibility {
            top_down,
            side,
            rejection,
        })
    }

    /// One approach: IK for the world-frame tool pose, then the fingers (opened to the max
    /// aperture at the grasp pose) against the table, then against the object.
    pub fn check_approach(
        &self,
        pair: &GraspPair,
        approach: Approach,
    ) -> Result<ApproachOutcome, PlanError> {
        if !self.reach.reachable(&self.tool_pose(pair, approach)) {
            return Ok(ApproachOutcome::NoIk);
        }
        let fingers = self.finger_boxes(pair, approach);
        for (half, pose) in &fingers {
            if self.scene.box_hits_table(half, pose)? {
                return Ok(ApproachOutcome::TableCollision);
            }
        }
        for (half, pose) in &fingers {
            if self.scene.box_hits_object(half, pose)? {
                return Ok(ApproachOutcome::ObjectCollision);
            }
        }
        Ok(ApproachOutcome::Clear)
    }

    /// The answers for all pairs, in order.
    pub fn check_all(&self, pairs: &[GraspPair]) -> Result<Vec<PairFeasibility>, PlanError> {
        pairs.iter().map(|p| self.check(p)).collect()
    }

    /// The feasible pairs, in their input order.
    pub fn feasible_pairs(&self, pairs: &[GraspPair]) -> Result<Vec<GraspPair>, PlanError> {
        let mut kept = Vec::new();
        for pair in pairs {
            if self.check(pair)?.is_feasible() {
                kept.push(*pair);
            }
        }
        Ok(kept)
    }

    /// The tool pose at the grasp for this pair and approach, world frame ([`crate::tool_pose`]).
    pub fn tool_pose(&self, pair: &GraspPair, approach: Approach) -> Isometry3<f64> {
        tool_pose(pair, approach, &self.table_to_world)
    }

    /// The two finger cuboids at the grasp pose, opened to the max aperture: (half extents,
    /// centre pose) each, table frame. In the tool frame a finger spans x ∈ ±[A/2, A/2 + t],
    /// y ∈ [−w/2, w/2] and z ∈ [d − L, d] (A aperture, t thickness, w width, L length, d tip depth).
    pub fn finger_boxes(
        &self,
        pair: &GraspPair,
        approach: Approach,
    ) -> [(Vector3<f64>, Isometry3<f64>); 2] {
        let g = &self.gripper;
        let half = Vector3::new(
            0.5 * g.finger_thickness_m,
            0.5 * g.finger_width_m,
            0.5 * g.finger_length_m,
        );
        let tool = tool_pose_in_table(pair, approach, &self.base_in_table);
        let x = 0.5 * g.max_aperture_m + half.x;
        let z = self.cfg.finger_tip_depth_m - half.z;
        [-x, x].map(|x| (half, tool * Translation3::new(x, 0.0, z)))
    }
}
