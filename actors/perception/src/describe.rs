//! A human-readable summary of a [`Scene`], for the CLI.

use std::fmt::Write as _;

use nalgebra::Point3;

use crate::scene::Scene;

/// The table plane and each object (μ, extent, point and edge counts) in the table frame, one
/// line each, in m.
pub fn describe(scene: &Scene) -> String {
    let mut s = String::new();
    let t = &scene.table;
    let camera = scene.camera_to_table * Point3::origin();
    // Writing to a String cannot fail.
    let _ = writeln!(
        s,
        "table: normal ({:.4}, {:.4}, {:.4}), d {:.4} m (camera frame), {} of {} valid points",
        t.normal.x, t.normal.y, t.normal.z, t.d, t.inliers, scene.valid_points
    );
    let _ = writeln!(
        s,
        "camera in the table frame: ({:.4}, {:.4}, {:.4}) m",
        camera.x, camera.y, camera.z
    );
    let _ = writeln!(s, "objects: {}", scene.objects.len());
    for (k, o) in scene.objects.iter().enumerate() {
        let (c, lo, hi) = (&o.centroid, &o.min, &o.max);
        let _ = writeln!(
            s,
            "  #{k}: μ ({:.4}, {:.4}, {:.4}) m, extent x [{:.4}, {:.4}] y [{:.4}, {:.4}] z [{:.4}, {:.4}] m, \
             {} points, {} edge points ({} occluding)",
            c.x,
            c.y,
            c.z,
            lo.x,
            hi.x,
            lo.y,
            hi.y,
            lo.z,
            hi.z,
            o.point_count,
            o.edge_count(),
            o.occluding_edges
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use nalgebra::{Isometry3, Vector3};

    use super::*;
    use crate::scene::{ObjectPercept, TablePlane};

    #[test]
    fn lists_the_table_and_every_object() {
        let object = ObjectPercept {
            centroid: Point3::new(0.01, -0.02, 0.025),
            centroid_camera: Point3::new(0.0, 0.1, 1.0),
            min: Point3::new(-0.015, -0.045, 0.01),
            max: Point3::new(0.035, 0.005, 0.05),
            point_count: 1040,
            edges: vec![Point3::origin(); 250],
            occluding_edges: 200,
        };
        let scene = Scene {
            table: TablePlane {
                normal: Vector3::new(0.0, -0.8, 0.6),
                d: 0.55,
                inliers: 100_000,
            },
            camera_to_table: Isometry3::translation(0.0, 0.0, 0.55),
            objects: vec![object.clone(), object],
            valid_points: 110_000,
        };
        let text = describe(&scene);
        assert!(text.starts_with(
            "table: normal (0.0000, -0.8000, 0.6000), d 0.5500 m (camera frame), 100000 of 110000"
        ));
        assert!(text.contains("camera in the table frame: (0.0000, 0.0000, 0.5500) m"));
        assert!(text.contains("objects: 2\n"));
        assert!(text.contains(
            "  #1: μ (0.0100, -0.0200, 0.0250) m, extent x [-0.0150, 0.0350] y [-0.0450, 0.0050] z [0.0100, 0.0500] m, \
             1040 points, 250 edge points (200 occluding)\n"
        ));
        assert_eq!(text.lines().count(), 5);
    }
}
