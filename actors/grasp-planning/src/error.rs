//! What can go wrong while planning grasp pairs: each variant names the bad input.

/// An error of pair generation or of the feasibility filter.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// The edge cloud H has no points.
    #[error("the edge cloud H is empty")]
    EmptyEdgeCloud,
    /// A point of H has a NaN or infinite coordinate.
    #[error("edge point {index} of H is not finite: {point:?}")]
    NonFiniteEdgePoint {
        /// Its index in H.
        index: usize,
        /// Its coordinates.
        point: [f64; 3],
    },
    /// The centroid μ has a NaN or infinite coordinate.
    #[error("the centroid μ is not finite: {0:?}")]
    NonFiniteCentroid([f64; 3]),
    /// The table→world isometry has a NaN or infinite entry.
    #[error("the table frame (table→world isometry) is not finite")]
    NonFiniteTableFrame,
    /// A configuration value is out of its range.
    #[error("config `{name}` = {value} is invalid: {why}")]
    BadParameter {
        /// The field's name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The rule it breaks.
        why: &'static str,
    },
    /// The convex hull of the object's points has no volume (all points on a plane or a line).
    #[error("the object's convex hull of {points} points is degenerate (all on a plane or a line)")]
    DegenerateHull {
        /// How many points went into the hull.
        points: usize,
    },
    /// parry refused a collision query for this pair of shapes.
    #[error("collision query between {0} is not supported by parry")]
    UnsupportedQuery(&'static str),
}

/// Checks that a config value is finite and strictly positive.
pub(crate) fn positive(name: &'static str, value: f64) -> Result<(), PlanError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(PlanError::BadParameter {
            name,
            value,
            why: "must be finite and > 0",
        })
    }
}

/// Checks that a config value is finite and not negative.
pub(crate) fn non_negative(name: &'static str, value: f64) -> Result<(), PlanError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(PlanError::BadParameter {
            name,
            value,
            why: "must be finite and ≥ 0",
        })
    }
}
