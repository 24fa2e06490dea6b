//! The planner's input: one object as perception sees it (science §1.4, §1.5: μ and H).

use nalgebra::{Isometry3, Point3};

use crate::PlanError;

/// One object on the table: its edge cloud H, its centroid μ and where the table is.
///
/// H and μ are in the **table frame** (z along the table normal, up; the table top at z = 0).
/// `table_to_world` maps table-frame points into the world frame of
/// [`temper_protocol::s0_world`], whose origin is the arm's base; every tool pose this crate
/// hands out is expressed in that world frame.
#[derive(Debug, Clone, Copy)]
pub struct Observation<'a> {
    /// The edge cloud H, table frame, m.
    pub edges: &'a [Point3<f64>],
    /// The centroid μ of the object's points, table frame, m.
    pub centroid: Point3<f64>,
    /// The table frame's pose in the world frame (table → world).
    pub table_to_world: Isometry3<f64>,
}

impl<'a> Observation<'a> {
    /// An observation whose table frame is the world frame (as in the simulated S0 rig).
    pub fn in_world(edges: &'a [Point3<f64>], centroid: Point3<f64>) -> Self {
        Self {
            edges,
            centroid,
            table_to_world: Isometry3::identity(),
        }
    }

    /// Checks that H is not empty and that every number is finite.
    pub fn validate(&self) -> Result<(), PlanError> {
        if self.edges.is_empty() {
            return Err(PlanError::EmptyEdgeCloud);
        }
        if let Some((index, p)) = self.edges.iter().enumerate().find(|(_, p)| !finite(p)) {
            return Err(PlanError::NonFiniteEdgePoint {
                index,
                point: [p.x, p.y, p.z],
            });
        }
        if !finite(&self.centroid) {
            let c = self.centroid;
            return Err(PlanError::NonFiniteCentroid([c.x, c.y, c.z]));
        }
        let t = &self.table_to_world;
        let q = t.rotation.quaternion().coords;
        if !(t.translation.vector.iter().all(|v| v.is_finite()) && q.iter().all(|v| v.is_finite()))
        {
            return Err(PlanError::NonFiniteTableFrame);
        }
        Ok(())
    }

    /// The arm base (the world origin) expressed in the table frame.
    pub fn base_in_table(&self) -> Point3<f64> {
        self.table_to_world
            .inverse_transform_point(&Point3::origin())
    }
}

fn finite(p: &Point3<f64>) -> bool {
    p.iter().all(|v| v.is_finite())
}
