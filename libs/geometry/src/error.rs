//! What can go wrong with a shape or a query.

/// A shape could not be built.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum ShapeError {
    /// The triangle mesh was rejected by parry (degenerate or empty).
    #[error("triangle mesh rejected: {0}")]
    Mesh(String),
    /// The point set has no 3-D convex hull (fewer than 4 points, or all on a plane or a line).
    #[error("no convex hull for {0} points")]
    Hull(usize),
}

/// parry has no intersection test for this pair of shapes.
#[derive(Debug, Clone, Copy, thiserror::Error, PartialEq, Eq)]
#[error("parry has no intersection test for this pair of shapes")]
pub struct QueryError;
