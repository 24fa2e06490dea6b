//! Why perception of a frame failed.

use thiserror::Error;

/// Why [`perceive`](crate::perceive) (or one of its steps) could not describe a frame.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PerceptionError {
    /// The slice does not hold `width × height` points.
    #[error("organized cloud of {width}×{height} needs {} points, got {len}", width.saturating_mul(*height))]
    CloudShape {
        /// Points in the slice.
        len: usize,
        /// Claimed width.
        width: usize,
        /// Claimed height.
        height: usize,
    },
    /// Not enough valid (finite) points to fit a plane; a NaN-only frame gives this.
    #[error("cloud has {finite} valid points, a plane needs at least {needed}")]
    TooFewFinitePoints {
        /// Valid points in the frame.
        finite: usize,
        /// The minimum.
        needed: usize,
    },
    /// Every RANSAC sample was degenerate (collinear points), so no plane model exists.
    #[error("no plane: all {degenerate} RANSAC samples were degenerate (collinear points)")]
    NoPlane {
        /// Degenerate samples drawn before giving up.
        degenerate: usize,
    },
    /// The best plane is too small to be the table.
    #[error("no table: the best plane has {inliers} inliers, the table needs at least {needed}")]
    NoTable {
        /// Inliers of the best plane.
        inliers: usize,
        /// `min_table_points` scaled to this resolution.
        needed: usize,
    },
    /// A configuration value is out of its range.
    #[error("invalid perception config: {field} = {value} ({why})")]
    InvalidConfig {
        /// The field.
        field: &'static str,
        /// Its value, printed.
        value: String,
        /// The allowed range.
        why: &'static str,
    },
}
