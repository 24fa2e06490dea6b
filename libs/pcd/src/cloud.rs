//! Organized point clouds: row-major `[f32; 3]` in the camera optical frame (z forward, x right,
//! y down), NaN for invalid pixels (science §1.1).

use thiserror::Error;

/// A slice that does not hold `width × height` points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
#[error("organized cloud of {width}×{height} needs {} points, got {len}", width.saturating_mul(*height))]
pub struct ShapeError {
    /// Points in the slice.
    pub len: usize,
    /// Claimed width.
    pub width: usize,
    /// Claimed height.
    pub height: usize,
}

/// An owned organized cloud (what a PCD file holds).
#[derive(Debug, Clone, PartialEq)]
pub struct OrganizedCloud {
    width: usize,
    height: usize,
    points: Vec<[f32; 3]>,
}

impl OrganizedCloud {
    /// A cloud of `width × height` points in row-major order; errors if the counts disagree.
    pub fn new(width: usize, height: usize, points: Vec<[f32; 3]>) -> Result<Self, ShapeError> {
        CloudView::new(&points, width, height)?;
        Ok(Self {
            width,
            height,
            points,
        })
    }

    /// Pixels per row.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Rows.
    pub fn height(&self) -> usize {
        self.height
    }

    /// The points, row-major.
    pub fn points(&self) -> &[[f32; 3]] {
        &self.points
    }

    /// The points, giving up the cloud.
    pub fn into_points(self) -> Vec<[f32; 3]> {
        self.points
    }

    /// A borrowed view of this cloud.
    pub fn view(&self) -> CloudView<'_> {
        CloudView {
            width: self.width,
            height: self.height,
            points: &self.points,
        }
    }
}

/// A borrowed organized cloud: a slice (e.g. an iceoryx2 sample's payload) plus its shape,
/// checked once so that every `row * width + col` below `len` is in bounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CloudView<'a> {
    width: usize,
    height: usize,
    points: &'a [[f32; 3]],
}

impl<'a> CloudView<'a> {
    /// Views `points` as `height` rows of `width`; errors if `points.len() != width × height`.
    pub fn new(points: &'a [[f32; 3]], width: usize, height: usize) -> Result<Self, ShapeError> {
        match width.checked_mul(height) {
            Some(n) if n == points.len() => Ok(Self {
                width,
                height,
                points,
            }),
            _ => Err(ShapeError {
                len: points.len(),
                width,
                height,
            }),
        }
    }

    /// Pixels per row.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Rows.
    pub fn height(&self) -> usize {
        self.height
    }

    /// The points, row-major.
    pub fn points(&self) -> &'a [[f32; 3]] {
        self.points
    }

    /// Number of pixels.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True for a 0-pixel cloud.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The point at pixel `index` if it is valid (all three coordinates finite).
    pub fn valid(&self, index: usize) -> Option<[f32; 3]> {
        self.points.get(index).copied().filter(is_valid)
    }

    /// Copies the view into an owned cloud.
    pub fn to_owned(&self) -> OrganizedCloud {
        OrganizedCloud {
            width: self.width,
            height: self.height,
            points: self.points.to_vec(),
        }
    }
}

/// A pixel is valid when x, y and z are all finite (PCL's `isFinite`); NaN marks "no return".
pub fn is_valid(p: &[f32; 3]) -> bool {
    p.iter().all(|v| v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shape_is_checked() {
        let pts = vec![[0.0f32; 3]; 6];
        assert!(CloudView::new(&pts, 3, 2).is_ok());
        assert_eq!(
            CloudView::new(&pts, 4, 2),
            Err(ShapeError {
                len: 6,
                width: 4,
                height: 2
            })
        );
        assert!(CloudView::new(&pts, usize::MAX, 2).is_err());
        let cloud = OrganizedCloud::new(2, 3, pts.clone()).unwrap();
        assert_eq!(
            (cloud.width(), cloud.height(), cloud.view().len()),
            (2, 3, 6)
        );
        assert_eq!(cloud.view().to_owned(), cloud);
        assert!(
            OrganizedCloud::new(0, 0, Vec::new())
                .unwrap()
                .view()
                .is_empty()
        );
    }

    #[test]
    fn validity_needs_all_coordinates_finite() {
        let pts = [
            [0.0, 0.0, 1.0],
            [f32::NAN, 0.0, 1.0],
            [0.0, 0.0, f32::INFINITY],
        ];
        let v = CloudView::new(&pts, 3, 1).unwrap();
        assert_eq!(v.valid(0), Some([0.0, 0.0, 1.0]));
        assert_eq!((v.valid(1), v.valid(2), v.valid(3)), (None, None, None));
    }
}
