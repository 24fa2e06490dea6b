//! S0 perception (science §1.10) against the simulator's ground truth, in one process: each object
//! presented on the rig (`s0_world::CAMERA`, the XTION at 640×480, axial noise, quantisation
//! and projector shadows on, fixed noise seeds) is rendered, perceived, and compared with what
//! the simulator knows; then the same frame goes through PCD files in all three encodings.
//!
//! Every comparison is in the camera's optical frame, where both sides are expressed:
//! perception's `TablePlane` and `centroid_camera`, the simulator's `GroundTruth`.

use temper_perception::pcd::{DataEncoding, read_pcd, write_pcd};
use temper_perception::{CloudView, PerceptionConfig, PerceptionError, Scene, perceive};
use temper_protocol::s0_world::{ObjectKind, XTION};
use temper_sim_world::graspability::{
    Bodies, DepthCamera, Frame, GroundTruth, RenderConfig, SceneObject, TABLE, ground_truth,
    presented_pose, render,
};

/// science §1.10 acceptance: the table plane's offset d within 1 cm.
const PLANE_DISTANCE_TOL_M: f64 = 0.01;
/// science §1.10 acceptance: the table normal within 1°.
const PLANE_ANGLE_TOL_DEG: f64 = 1.0;
/// science §1.10 acceptance: the object's centroid within 1 cm.
const CENTROID_TOL_M: f64 = 0.01;

/// A fixed noise seed per object, so every run sees the same frames.
fn noise_seed(kind: ObjectKind) -> u64 {
    match kind {
        ObjectKind::Cube => 0x5030_0001,
        ObjectKind::Pin => 0x5030_0002,
        ObjectKind::Ball => 0x5030_0003,
    }
}

/// One object at the presented pose, the rig camera, the full sensor model.
struct Shot {
    frame: Frame,
    truth: GroundTruth,
}

fn shoot(kind: ObjectKind) -> Shot {
    let bodies = Bodies::new().expect("the three bodies build");
    let objects = [SceneObject {
        body: bodies.get(kind),
        pose: presented_pose(),
    }];
    let camera = DepthCamera::rig();
    assert_eq!(
        (camera.intrinsics.width, camera.intrinsics.height),
        (640, 480)
    );
    let cfg = RenderConfig::default();
    assert!(cfg.axial_noise && cfg.quantise && cfg.projector_shadows);
    Shot {
        frame: render(&objects, &TABLE, &camera, &cfg, noise_seed(kind)),
        truth: ground_truth(&objects, &TABLE, &camera, &cfg),
    }
}

fn perceive_frame(points: &[[f32; 3]], frame: &Frame) -> Result<Scene, PerceptionError> {
    perceive(
        points,
        frame.width as usize,
        frame.height as usize,
        &PerceptionConfig::default(),
    )
}

#[test]
fn perception_finds_the_table_and_each_object_where_the_simulator_put_them() {
    for kind in ObjectKind::ALL {
        let shot = shoot(kind);
        let scene = perceive_frame(&shot.frame.points, &shot.frame)
            .unwrap_or_else(|e| panic!("{kind:?}: perception failed: {e}"));

        // The table: both planes are n·p + d = 0 with n towards the camera, so d is the
        // camera's distance to the table and the normals must agree in sign too.
        let truth = &shot.truth.table;
        let dd = (scene.table.d - truth.d).abs();
        let cos = scene.table.normal.dot(&truth.normal).clamp(-1.0, 1.0);
        let angle_deg = cos.acos().to_degrees();
        println!(
            "{kind:?}: table d {:.5} m (truth {:.5}), normal off by {angle_deg:.4}°",
            scene.table.d, truth.d
        );
        assert!(
            dd <= PLANE_DISTANCE_TOL_M,
            "{kind:?}: table d {} vs truth {} (|Δ| {dd} m)",
            scene.table.d,
            truth.d
        );
        assert!(
            angle_deg <= PLANE_ANGLE_TOL_DEG,
            "{kind:?}: table normal {} vs truth {} ({angle_deg}°)",
            scene.table.normal,
            truth.normal.into_inner()
        );

        // The object. Compare like with like: perception's μ is the centroid of the object's
        // *visible* points (science §1.4), not the centre of mass, so the reference is the
        // simulator's visible centroid (mean of the object's valid noiseless pixels), both in
        // the camera's optical frame (`centroid_camera`, not the table-frame `centroid`).
        // What remains between them is the noise and perception's own cut: object points
        // within the 1 cm RANSAC threshold of the table are table inliers, so for the cube and
        // the pin μ sits a few mm above the visible centroid (≈ 3.8 and 2.6 mm at these seeds;
        // the ball touches the table in a point and loses nothing).
        assert_eq!(
            scene.objects.len(),
            1,
            "{kind:?}: one object on the table, got {:?}",
            scene
                .objects
                .iter()
                .map(|o| (o.point_count, o.centroid))
                .collect::<Vec<_>>()
        );
        let seen = &scene.objects[0];
        let truth = &shot.truth.objects[0];
        let visible = truth
            .visible_centroid
            .unwrap_or_else(|| panic!("{kind:?}: the object is in view"));
        let off = (seen.centroid_camera - visible).norm();
        println!(
            "{kind:?}: μ off by {:.2} mm ({} of {} visible pixels clustered)",
            off * 1e3,
            seen.point_count,
            truth.visible_pixels
        );
        assert!(
            off <= CENTROID_TOL_M,
            "{kind:?}: μ {} vs visible centroid {visible} ({off} m)",
            seen.centroid_camera
        );
    }
}

/// The bits of every object's camera-frame centroid, in order.
fn centroid_bits(scene: &Scene) -> Vec<[u64; 3]> {
    scene
        .objects
        .iter()
        .map(|o| o.centroid_camera.coords.map(f64::to_bits).into())
        .collect()
}

#[test]
fn a_frame_through_pcd_in_each_encoding_perceives_the_same() {
    for kind in ObjectKind::ALL {
        let shot = shoot(kind);
        let (w, h) = (shot.frame.width as usize, shot.frame.height as usize);
        let direct = perceive_frame(&shot.frame.points, &shot.frame).expect("direct");
        let view = CloudView::new(&shot.frame.points, w, h).expect("a 640×480 frame");
        for encoding in [
            DataEncoding::Ascii,
            DataEncoding::Binary,
            DataEncoding::BinaryCompressed,
        ] {
            let bytes = write_pcd(view, encoding).expect("write");
            let back = read_pcd(&bytes).expect("read back");
            assert_eq!(back.encoding, encoding);
            assert_eq!((back.cloud.width(), back.cloud.height()), (w, h));
            let again = perceive_frame(back.cloud.points(), &shot.frame).expect("perceive");
            assert_eq!(
                again.objects.len(),
                direct.objects.len(),
                "{kind:?} {encoding:?}"
            );
            // binary and binary_compressed store the f32 bits, so perception sees the same
            // input and must give bitwise the same centroids. ascii writes Rust's shortest
            // round-trip formatting of each f32, whose precision is exact (the parsed value is
            // the written one, NaN aside, which perception skips whatever its bits), so the
            // centroids are bitwise identical for ascii too: the tolerance is 0 ulp.
            assert_eq!(
                centroid_bits(&again),
                centroid_bits(&direct),
                "{kind:?} {encoding:?}: centroids"
            );
            assert_eq!(again, direct, "{kind:?} {encoding:?}: the whole scene");
        }
    }
}

#[test]
fn a_nan_only_frame_is_the_named_error_not_a_panic() {
    let n = (XTION.width * XTION.height) as usize;
    let nan = vec![[f32::NAN; 3]; n];
    let got = perceive(
        &nan,
        XTION.width as usize,
        XTION.height as usize,
        &PerceptionConfig::default(),
    );
    assert!(
        matches!(
            got,
            Err(PerceptionError::TooFewFinitePoints { finite: 0, .. })
        ),
        "{got:?}"
    );
}
