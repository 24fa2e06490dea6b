//! The live pair source: Algorithm 1 and the feasibility filter on the first object that stands
//! on the table in one perceived frame (science §2.7), the pairs mapped into the world frame.
//!
//! The plan is the one `temper fixtures` makes (orchestrator `fixtures.rs`), minus the fit to
//! the paper's counts: H and μ in perception's table frame, table → world = (camera → world of
//! the frame header) · (camera → table of the percept)⁻¹ so that reach and the Cyton IK see
//! world poses, the finger–object test against the hull of H, and the feasible pairs mapped into
//! the world frame (the table frame of a sim rig's trial messages) in canonical order.

use nalgebra::Isometry3;
use temper_protocol::percept::{MAX_OBJECTS, PerceptOutcome, ScenePercept};
use temper_protocol::s0_scene::pose_from_wire;
use temper_protocol::s0_world::GRIPPER;

use crate::config::LiveConfig;
use crate::live_scene::EdgeCloud;
use crate::{
    CytonReach, Feasibility, GraspPair, ObjectModel, Observation, PlanError, generate_pairs,
    sort_canonical,
};

/// What a live plan found, for the log.
#[derive(Debug, Clone, PartialEq)]
pub struct LivePlan {
    /// The feasible pairs, world frame, canonical order.
    pub pairs: Vec<GraspPair>,
    /// Pairs Algorithm 1 generated.
    pub generated: usize,
    /// |H| of the object planned on.
    pub edge_points: usize,
    /// Its index in the percept.
    pub object: usize,
}

/// Why a live plan found no pairs; every variant names the frame (its sequence number).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LivePlanError {
    /// Perception could not perceive the frame.
    #[error("perception failed on frame {seq}: {reason}")]
    PerceptionFailed {
        /// The frame.
        seq: u64,
        /// Perception's reason.
        reason: String,
    },
    /// The percept's outcome is no [`PerceptOutcome`].
    #[error("percept of frame {seq} has unknown outcome {outcome}")]
    UnknownOutcome {
        /// The frame.
        seq: u64,
        /// The wire value.
        outcome: u32,
    },
    /// The percept claims more objects than it can carry.
    #[error("percept of frame {seq} claims {count} objects (> {MAX_OBJECTS})")]
    TooManyObjects {
        /// The frame.
        seq: u64,
        /// The claimed count.
        count: usize,
    },
    /// The edge cloud and the percept's edge counts disagree.
    #[error("edge cloud of frame {seq} has {points} points, its percept counts {carried}")]
    EdgeCount {
        /// The frame.
        seq: u64,
        /// Points in the edge cloud.
        points: usize,
        /// The sum of the percept's per-object edge counts.
        carried: usize,
    },
    /// No perceived object stands on the table.
    #[error("no object on the table in frame {seq} ({count} seen)")]
    NothingOnTable {
        /// The frame.
        seq: u64,
        /// Objects perceived.
        count: usize,
    },
    /// The percept's camera → table transform is not a rigid pose.
    #[error("percept of frame {seq}: camera → table is not a rigid pose")]
    CameraToTable {
        /// The frame.
        seq: u64,
    },
    /// The frame's camera pose is not a rigid pose.
    #[error("frame {seq}: the camera pose is not a rigid pose")]
    CameraPose {
        /// The frame.
        seq: u64,
    },
    /// Algorithm 1 or the feasibility filter refused the observation.
    #[error("frame {seq}: {error}")]
    Plan {
        /// The frame.
        seq: u64,
        /// Why.
        error: PlanError,
    },
    /// Algorithm 1 found no pair.
    #[error("frame {seq}: Algorithm 1 found no pair on |H| = {edges}")]
    NoPair {
        /// The frame.
        seq: u64,
        /// |H|.
        edges: usize,
    },
    /// No generated pair passed the feasibility filter.
    #[error("frame {seq}: none of {generated} pairs is feasible (|H| = {edges})")]
    NoneFeasible {
        /// The frame.
        seq: u64,
        /// Pairs Algorithm 1 generated.
        generated: usize,
        /// |H|.
        edges: usize,
    },
}

/// Plans on `cloud` and `percept` (the same frame); a failure names the frame and the problem.
pub fn plan_live(
    cloud: &EdgeCloud,
    percept: &ScenePercept,
    cfg: &LiveConfig,
) -> Result<LivePlan, LivePlanError> {
    let seq = percept.header.seq;
    match PerceptOutcome::from_wire(percept.outcome) {
        Some(PerceptOutcome::Seen) => {}
        Some(PerceptOutcome::Failed) => {
            return Err(LivePlanError::PerceptionFailed {
                seq,
                reason: percept.reason.as_str().to_string(),
            });
        }
        None => {
            return Err(LivePlanError::UnknownOutcome {
                seq,
                outcome: percept.outcome,
            });
        }
    }
    let count = percept.count as usize;
    if count > MAX_OBJECTS {
        return Err(LivePlanError::TooManyObjects { seq, count });
    }
    let objects = &percept.objects[..count];
    let carried: usize = objects.iter().map(|o| o.edges as usize).sum();
    if carried != cloud.points.len() {
        return Err(LivePlanError::EdgeCount {
            seq,
            points: cloud.points.len(),
            carried,
        });
    }
    let Some(index) = objects.iter().position(|o| o.min[2] <= cfg.on_table_max_m) else {
        return Err(LivePlanError::NothingOnTable { seq, count });
    };
    let start: usize = objects[..index].iter().map(|o| o.edges as usize).sum();
    let edges = &cloud.points[start..start + objects[index].edges as usize];
    let camera_to_table =
        pose_from_wire(percept.camera_to_table).ok_or(LivePlanError::CameraToTable { seq })?;
    let camera_to_world =
        pose_from_wire(cloud.frame.camera_pose).ok_or(LivePlanError::CameraPose { seq })?;
    let table_to_world: Isometry3<f64> = camera_to_world * camera_to_table.inverse();
    let obs = Observation {
        edges,
        centroid: objects[index].centroid.into(),
        table_to_world,
    };
    let plan_err = |error: PlanError| LivePlanError::Plan { seq, error };
    let generated = generate_pairs(&obs, &cfg.pairs).map_err(plan_err)?;
    if generated.is_empty() {
        return Err(LivePlanError::NoPair {
            seq,
            edges: edges.len(),
        });
    }
    let feasibility = Feasibility::new(
        &obs,
        &ObjectModel::EdgeHull,
        &cfg.feasibility,
        GRIPPER,
        CytonReach,
    )
    .map_err(plan_err)?;
    let feasible = feasibility.feasible_pairs(&generated).map_err(plan_err)?;
    if feasible.is_empty() {
        return Err(LivePlanError::NoneFeasible {
            seq,
            generated: generated.len(),
            edges: edges.len(),
        });
    }
    let mut pairs: Vec<GraspPair> = feasible
        .iter()
        .map(|p| GraspPair::new(table_to_world * p.p1, table_to_world * p.p2, p.reference))
        .collect();
    sort_canonical(&mut pairs);
    Ok(LivePlan {
        pairs,
        generated: generated.len(),
        edge_points: edges.len(),
        object: index,
    })
}

#[cfg(test)]
mod tests {
    use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};
    use temper_protocol::percept::ObjectSummary;
    use temper_protocol::s0_scene::pose_to_wire;

    use super::*;
    use crate::live_scene::tests::{frame, percept};

    /// The outline of a 5 cm cube's sections at `centre` (table frame), every 5 mm.
    fn cube_edges(centre: [f64; 2]) -> Vec<Point3<f64>> {
        let step = 0.005;
        let mut h = Vec::new();
        for layer in 0..=10 {
            let z = layer as f64 * step;
            for k in 0..10 {
                let t = -0.025 + k as f64 * step;
                for (x, y) in [(0.025, t), (-t, 0.025), (-0.025, -t), (t, -0.025)] {
                    h.push(Point3::new(centre[0] + x, centre[1] + y, z));
                }
            }
        }
        h
    }

    fn summary(h: &[Point3<f64>], min_z: f64) -> ObjectSummary {
        let sum: Vector3<f64> = h.iter().map(|p| p.coords).sum();
        let mu = sum / h.len() as f64;
        ObjectSummary {
            centroid: mu.into(),
            min: [0.0, 0.0, min_z],
            max: [0.0, 0.0, 0.05],
            points: 1000,
            edges: h.len() as u32,
            ..ObjectSummary::default()
        }
    }

    #[test]
    fn a_cube_in_front_of_the_arm_gets_feasible_pairs_in_the_world_frame() {
        // Perception's table frame: origin at world (0.25, 0.05), turned 90° about z; the cube
        // stands at world (0.30, 0.0), i.e. table (−0.05, −0.05).
        let table_to_world = Isometry3::from_parts(
            Translation3::new(0.25, 0.05, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2),
        );
        let h = cube_edges([-0.05, -0.05]);
        let mut f = frame(3, 77);
        // Camera at the table frame's origin, axes as the table's: camera → world = table → world.
        f.camera_pose = pose_to_wire(&table_to_world);
        let cloud = EdgeCloud {
            frame: f,
            points: h.clone(),
        };
        let p = percept(3, 77, &[summary(&h, 0.0)]);
        let plan = plan_live(&cloud, &p, &LiveConfig::default()).unwrap();
        assert!(!plan.pairs.is_empty());
        assert!(plan.generated >= plan.pairs.len());
        assert_eq!((plan.object, plan.edge_points), (0, h.len()));
        for pair in &plan.pairs {
            let mid = pair.midpoint;
            assert!((mid.x - 0.30).abs() < 0.03 && mid.y.abs() < 0.03, "{mid:?}");
            assert!(pair.width <= GRIPPER.max_aperture_m);
        }
    }

    #[test]
    fn the_object_on_the_table_is_chosen_and_bad_frames_are_named() {
        let lifted = cube_edges([0.0, 0.0]);
        let standing = cube_edges([0.3, 0.0]);
        let points = [lifted.clone(), standing.clone()].concat();
        let cloud = EdgeCloud {
            frame: frame(9, 1),
            points,
        };
        let objects = [summary(&lifted, 0.10), summary(&standing, 0.001)];
        let cfg = LiveConfig::default();
        let plan = plan_live(&cloud, &percept(9, 1, &objects), &cfg).unwrap();
        assert_eq!(plan.object, 1);

        let e = plan_live(&cloud, &percept(9, 1, &objects[..1]), &cfg).unwrap_err();
        assert!(
            e.to_string()
                .contains("has 880 points, its percept counts 440"),
            "{e}"
        );
        let held = EdgeCloud {
            frame: frame(9, 1),
            points: lifted.clone(),
        };
        let e = plan_live(&held, &percept(9, 1, &objects[..1]), &cfg).unwrap_err();
        assert_eq!(e, LivePlanError::NothingOnTable { seq: 9, count: 1 });
        assert_eq!(e.to_string(), "no object on the table in frame 9 (1 seen)");

        let mut failed = percept(9, 1, &[]);
        failed.outcome = PerceptOutcome::Failed as u32;
        failed.reason = temper_protocol::Reason::new("no table");
        let empty = EdgeCloud {
            frame: frame(9, 1),
            points: Vec::new(),
        };
        let e = plan_live(&empty, &failed, &cfg).unwrap_err();
        assert_eq!(e.to_string(), "perception failed on frame 9: no table");
        failed.outcome = 7;
        assert!(
            plan_live(&empty, &failed, &cfg)
                .unwrap_err()
                .to_string()
                .contains("unknown outcome 7")
        );

        let mut bad_pose = percept(9, 1, &objects);
        bad_pose.camera_to_table[6] = 3.0;
        let e = plan_live(&cloud, &bad_pose, &cfg).unwrap_err();
        assert_eq!(e, LivePlanError::CameraToTable { seq: 9 });
        assert!(e.to_string().contains("not a rigid pose"), "{e}");
    }

    #[test]
    fn an_object_out_of_reach_has_no_feasible_pair() {
        let far = cube_edges([0.8, 0.0]);
        let cloud = EdgeCloud {
            frame: frame(2, 4),
            points: far.clone(),
        };
        let e = plan_live(
            &cloud,
            &percept(2, 4, &[summary(&far, 0.0)]),
            &LiveConfig::default(),
        )
        .unwrap_err();
        assert!(
            matches!(e, LivePlanError::NoneFeasible { seq: 2, .. }),
            "{e}"
        );
        assert!(e.to_string().starts_with("frame 2: none of "), "{e}");
    }
}
