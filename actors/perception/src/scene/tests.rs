use nalgebra::{Isometry3, Point3, Vector3};
use temper_protocol::s0_world::{self, PRESENT_AT, XTION};

use super::*;
use crate::describe::describe;
use crate::edges::is_occluding;
use crate::ransac::Plane;
use crate::synthetic::{Hit, Render, SceneSpec, Solid, look_at, true_plane, visible_centroid};

const BOX: Solid = Solid::Box {
    x: PRESENT_AT[0],
    y: PRESENT_AT[1],
    yaw: 0.3,
    half: [0.05, 0.03, 0.04],
};

fn cfg() -> PerceptionConfig {
    PerceptionConfig::default()
}

fn run(r: &Render, config: &PerceptionConfig) -> Result<Scene, PerceptionError> {
    perceive(r.cloud.points(), r.cloud.width(), r.cloud.height(), config)
}

/// The table frame perception should find, from the ground truth: the true plane and the
/// centroid of the pixels that really see the table.
fn true_frame(spec: &SceneSpec, r: &Render) -> Isometry3<f64> {
    let table: Vec<&Point3<f64>> = r
        .truth
        .iter()
        .zip(&r.hits)
        .filter(|(_, h)| **h == Hit::Table)
        .map(|(p, _)| p)
        .collect();
    let c = table.iter().fold(Vector3::zeros(), |s, p| s + p.coords) / table.len() as f64;
    crate::table_frame::table_frame(&true_plane(&spec.camera), &Point3::from(c))
}

fn plane_of(scene: &Scene) -> Plane {
    Plane {
        normal: scene.table.normal,
        d: scene.table.d,
    }
}

/// Checks plane (1 cm, 1°), object count and μ against the truth: the centroid of the
/// noise-free points of each solid more than 1 cm (the inlier threshold) above the table, in
/// the camera frame and in the true table frame (1 cm); point count (10 %) and height range
/// against the same points.
fn check(spec: &SceneSpec, r: &Render, scene: &Scene) {
    let truth = true_plane(&spec.camera);
    let angle = plane_of(scene).angle_to(&truth).to_degrees();
    assert!(angle < 1.0, "plane off by {angle}°");
    assert!(
        (scene.table.d - truth.d).abs() < 0.01,
        "d {} vs {}",
        scene.table.d,
        truth.d
    );
    assert_eq!(
        scene.objects.len(),
        spec.solids.len(),
        "{}",
        describe(scene)
    );
    let frame = true_frame(spec, r);
    for i in 0..spec.solids.len() {
        let (mu, n) = visible_centroid(r, &spec.camera, i, 0.01);
        let k = nearest_object(&scene.objects, &mu).unwrap();
        let o = &scene.objects[k];
        let err_cam = (o.centroid_camera - mu).norm();
        assert!(
            err_cam < 0.01,
            "solid {i}: μ off by {err_cam} m (camera frame)"
        );
        let err_table = (o.centroid - frame * mu).norm();
        assert!(
            err_table < 0.01,
            "solid {i}: μ off by {err_table} m (table frame)"
        );
        assert!(
            (o.point_count as f64 - n as f64).abs() < 0.1 * n as f64,
            "{} vs {n}",
            o.point_count
        );
        // Heights: the visible points above the threshold span the same range: 2 mm without
        // noise; with it the extremes of thousands of points reach ±3.5σ (σ ≈ 1.9 mm at 1 m).
        let tol = if spec.noise_seed.is_some() {
            0.012
        } else {
            0.002
        };
        let heights = r
            .truth
            .iter()
            .zip(&r.hits)
            .filter(|(_, h)| **h == Hit::Solid(i))
            .map(|(p, _)| (spec.camera * p).z);
        let (lo, hi) = heights
            .filter(|&z| z > 0.01)
            .fold((f64::MAX, f64::MIN), |(a, b), z| (a.min(z), b.max(z)));
        assert!(
            (o.min.z - lo).abs() < tol && (o.max.z - hi).abs() < tol,
            "z {}..{} vs {lo}..{hi}",
            o.min.z,
            o.max.z
        );
    }
}

fn s0(solids: Vec<Solid>, noise: Option<u64>) -> SceneSpec {
    let mut spec = SceneSpec::s0(solids);
    spec.noise_seed = noise;
    spec
}

#[test]
fn perceives_a_box_on_the_table() {
    for noise in [None, Some(31)] {
        let spec = s0(vec![BOX], noise);
        let r = spec.render();
        let scene = run(&r, &cfg()).unwrap();
        check(&spec, &r, &scene);
        let o = &scene.objects[0];
        // The box is 8 cm tall: its highest points are its top.
        assert!(
            (o.max.z - 0.08).abs() < if noise.is_some() { 0.012 } else { 0.002 },
            "{}",
            o.max.z
        );
        assert!(o.edge_count() > o.occluding_edges && o.occluding_edges > 100);
        // H holds the silhouette: every box pixel more than 1.5 cm up with a neighbour off
        // the box is occluding (noise-free) and its point is in H.
        if noise.is_none() {
            let (w, view) = (r.cloud.width(), r.cloud.view());
            let sil: Vec<usize> = (0..r.hits.len())
                .filter(|&i| r.hits[i] == Hit::Solid(0) && (spec.camera * r.truth[i]).z > 0.015)
                .filter(|&i| {
                    [1, w - 1, w, w + 1]
                        .iter()
                        .any(|&d| r.hits[i - d] != Hit::Solid(0) || r.hits[i + d] != Hit::Solid(0))
                })
                .collect();
            assert!(sil.len() > 150 && sil.iter().all(|&i| is_occluding(view, i, 0.02)));
            for &i in &sil {
                let p = scene.camera_to_table * crate::cloud::to_f64(r.cloud.points()[i]);
                assert!(
                    o.edges.iter().any(|h| (h - p).norm() < 1e-9),
                    "silhouette pixel {i} not in H"
                );
            }
        }
    }
}

#[test]
fn perceives_from_any_camera_pose() {
    let poses = [
        // From the other side, lower, rolled by 90° (image "up" along world x).
        look_at([0.3, 0.9, 0.45], [0.3, 0.0, 0.03], Vector3::x()),
        // From the arm's side, upside down.
        look_at([-0.6, 0.0, 0.6], [0.3, 0.0, 0.0], -Vector3::z()),
        // Straight down from 1 m.
        look_at([0.3, 0.0, 1.0], [0.3, 0.0, 0.0], Vector3::y()),
    ];
    for (k, pose) in poses.into_iter().enumerate() {
        let mut spec = s0(vec![BOX], Some(40 + k as u64));
        spec.camera = pose;
        let r = spec.render();
        let scene = run(&r, &cfg()).unwrap_or_else(|e| panic!("pose {k}: {e}"));
        check(&spec, &r, &scene);
    }
}

#[test]
fn two_objects_largest_first_and_deterministic() {
    let ball = Solid::Sphere {
        x: 0.40,
        y: 0.15,
        radius: 0.04,
    };
    let spec = s0(vec![ball, BOX], Some(50));
    let r = spec.render();
    let scene = run(&r, &cfg()).unwrap();
    check(&spec, &r, &scene);
    assert!(scene.objects[0].point_count > scene.objects[1].point_count);
    // The box (≈ 3600 points) comes before the ball (≈ 1700).
    let ball_k = nearest_object(
        &scene.objects,
        &visible_centroid(&r, &spec.camera, 0, 0.01).0,
    )
    .unwrap();
    assert_eq!(ball_k, 1);
    assert_eq!(run(&r, &cfg()).unwrap(), scene);
}

#[test]
fn displacement_between_frames_in_cm() {
    // The ball rolls 12 cm, the cube is nudged 0.5 cm (science §3.10).
    let ball = |x: f64| Solid::Sphere {
        x,
        y: 0.0,
        radius: 0.04,
    };
    let cube = |y: f64| Solid::Box {
        x: 0.20,
        y,
        yaw: 0.0,
        half: [0.03; 3],
    };
    let before_spec = s0(vec![ball(0.35), cube(0.0)], Some(61));
    let after_spec = s0(vec![ball(0.47), cube(0.005)], Some(62));
    let (rb, ra) = (before_spec.render(), after_spec.render());
    let (before, after) = (run(&rb, &cfg()).unwrap(), run(&ra, &cfg()).unwrap());
    for (i, true_move_cm) in [(0usize, 12.0), (1, 0.5)] {
        let (mb, _) = visible_centroid(&rb, &before_spec.camera, i, 0.01);
        let (ma, _) = visible_centroid(&ra, &after_spec.camera, i, 0.01);
        let visible_move = (ma - mb).norm() * 100.0;
        let b = &before.objects[nearest_object(&before.objects, &mb).unwrap()];
        let a = corresponding(b, &after).unwrap();
        let d = displacement_cm(b, a);
        assert!(
            (d - visible_move).abs() < 0.3,
            "solid {i}: {d} cm vs visible {visible_move} cm"
        );
        assert!(
            (d - true_move_cm).abs() < 1.5,
            "solid {i}: {d} cm vs {true_move_cm} cm"
        );
    }
    assert_eq!(displacement_cm(&before.objects[0], &before.objects[0]), 0.0);
}

#[test]
fn empty_table_nan_frames_and_no_table() {
    // A table with nothing on it: a scene without objects.
    let r = s0(vec![], Some(70)).render();
    let scene = run(&r, &cfg()).unwrap();
    assert!(scene.objects.is_empty());
    assert!(corresponding(&dummy_object(), &scene).is_none());
    // NaN only.
    let nan = vec![[f32::NAN; 3]; 640 * 480];
    assert_eq!(
        perceive(&nan, 640, 480, &cfg()),
        Err(PerceptionError::TooFewFinitePoints {
            finite: 0,
            needed: 3
        })
    );
    // A ball in front of the camera and no table: the best plane is far too small.
    let mut spec = s0(
        vec![Solid::Sphere {
            x: 0.3,
            y: 0.0,
            radius: 0.04,
        }],
        None,
    );
    spec.table_x = [0.0, 0.0];
    spec.table_y = [0.0, 0.0];
    match run(&spec.render(), &cfg()) {
        Err(PerceptionError::NoTable {
            inliers,
            needed: 10_000,
        }) => assert!(inliers < 1700, "{inliers}"),
        other => panic!("{other:?}"),
    }
    // Wrong shape and bad config are named.
    assert!(matches!(
        perceive(&nan, 640, 479, &cfg()),
        Err(PerceptionError::CloudShape { len: 307_200, .. })
    ));
    let mut bad = cfg();
    bad.edges.curvature_radius_px = 0;
    assert!(matches!(
        run(&r, &bad),
        Err(PerceptionError::InvalidConfig {
            field: "edges.curvature_radius_px",
            ..
        })
    ));
}

#[test]
fn clusters_below_the_table_are_dropped() {
    // Something under the table top, seen past the table's far edge (2 m away).
    let floor = Solid::Block {
        centre: [0.3, 1.2, -0.2],
        half: [0.15, 0.1, 0.1],
    };
    let r = s0(vec![BOX, floor], None).render();
    assert!(r.hits.iter().filter(|h| **h == Hit::Solid(1)).count() > 3000);
    let scene = run(&r, &cfg()).unwrap();
    assert_eq!(scene.objects.len(), 1);
    assert!(scene.objects[0].max.z > 0.07);
    let mut keep = cfg();
    keep.clusters.drop_below_table = false;
    let all = run(&r, &keep).unwrap();
    assert_eq!(all.objects.len(), 2);
    assert!(all.objects.iter().any(|o| o.max.z < -0.05));
}

fn dummy_object() -> ObjectPercept {
    ObjectPercept {
        centroid: Point3::origin(),
        centroid_camera: Point3::origin(),
        min: Point3::origin(),
        max: Point3::origin(),
        point_count: 0,
        edges: Vec::new(),
        occluding_edges: 0,
    }
}

#[test]
fn lower_resolution_scales_the_thresholds() {
    let mut spec = s0(vec![BOX], Some(80));
    spec.intrinsics = XTION.scaled(320, 240);
    let r = spec.render();
    let scene = run(&r, &cfg()).unwrap();
    check(&spec, &r, &scene);
    assert!(
        scene.objects[0].point_count < 1000,
        "a quarter of the VGA pixels, still kept"
    );
}

/// The S0 objects as presented, seen by the S0 camera with noise and quantisation: how many
/// points each keeps above the table against the default `min_cluster_points` of 1000.
#[test]
fn s0_cube_and_ball_are_found_with_the_default_cluster_size() {
    let s0_world::ObjectShape::Box { half } = s0_world::CUBE.shape else {
        panic!("cube is a box")
    };
    let s0_world::ObjectShape::Sphere { radius } = s0_world::BALL.shape else {
        panic!("ball is a sphere")
    };
    let cube = Solid::Box {
        x: PRESENT_AT[0],
        y: PRESENT_AT[1],
        yaw: 0.0,
        half,
    };
    let ball = Solid::Sphere {
        x: PRESENT_AT[0],
        y: PRESENT_AT[1],
        radius,
    };
    for (name, solid, lo, hi) in [("cube", cube, 1000, 1100), ("ball", ball, 1600, 1800)] {
        let mut spec = s0(vec![solid], Some(90));
        spec.quantise = true;
        let r = spec.render();
        let scene = run(&r, &cfg()).unwrap();
        check(&spec, &r, &scene);
        let n = scene.objects[0].point_count;
        assert!((lo..hi).contains(&n), "{name}: {n} points");
    }
}

/// PCL's organized table-top scene (`table_scene_mug_stereo_textured.pcd`, a stereo camera)
/// when `TEMPER_PCL_TEST_DIR` points at a PCL checkout's `test/` folder.
#[test]
#[ignore = "needs TEMPER_PCL_TEST_DIR"]
fn perceives_pcl_table_scene() {
    let dir = std::path::PathBuf::from(
        std::env::var("TEMPER_PCL_TEST_DIR").expect("TEMPER_PCL_TEST_DIR"),
    );
    let pcd = crate::pcd::read_pcd_file(&dir.join("table_scene_mug_stereo_textured.pcd")).unwrap();
    let c = &pcd.cloud;
    let scene = perceive(c.points(), c.width(), c.height(), &cfg()).unwrap();
    eprintln!("{}", describe(&scene));
    // The mug: one object on the table, about 10 cm tall.
    assert_eq!(scene.objects.len(), 1);
    assert!((0.08..0.13).contains(&scene.objects[0].max.z));
}
