//! Where the camera frame sits in the arm's base frame (science §4.8: coin positions in mm, camera
//! frame).

use serde::{Deserialize, Serialize};

/// The rig's fixed geometry: the camera frame's origin on the table, in the base frame.
///
/// \[I\] The camera's x and y axes are aligned with the base's x and y, and its origin lies on
/// the table, so a coin at camera (x, y) mm is at `origin + (x, y, 0) / 1000` in the base frame.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct RigGeometry {
    /// The camera-frame origin in the base frame, m (its z is the table's height).
    pub camera_origin_in_base_m: [f32; 3],
}

impl Default for RigGeometry {
    fn default() -> Self {
        Self {
            camera_origin_in_base_m: [0.5, 0.0, 0.0],
        }
    }
}

impl RigGeometry {
    /// The base-frame point `height_m` above the table over the camera-frame point `target_mm`.
    pub fn over_table(&self, target_mm: [f32; 2], height_m: f32) -> [f32; 3] {
        let [ox, oy, oz] = self.camera_origin_in_base_m;
        [
            ox + target_mm[0] / 1000.0,
            oy + target_mm[1] / 1000.0,
            oz + height_m,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_coin_in_camera_mm_lands_in_base_m() {
        let g = RigGeometry::default();
        assert_eq!(g.over_table([0.0, 0.0], 0.02), [0.5, 0.0, 0.02]);
        let [x, y, z] = g.over_table([120.0, -80.0], 0.02);
        assert!((x - 0.62).abs() < 1e-6 && (y + 0.08).abs() < 1e-6 && z == 0.02);
        let raised = RigGeometry {
            camera_origin_in_base_m: [0.4, 0.1, 0.05],
        };
        let [x, y, z] = raised.over_table([-100.0, 50.0], 0.02);
        assert!((x - 0.3).abs() < 1e-6 && (y - 0.15).abs() < 1e-6 && (z - 0.07).abs() < 1e-6);
    }
}
