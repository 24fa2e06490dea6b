use nalgebra::Point3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::*;
use crate::cloud::OrganizedCloud;
use crate::synthetic::{SceneSpec, Solid, true_plane};

fn cfg() -> TableConfig {
    TableConfig::default()
}

fn s0_box_scene(noise: Option<u64>, quantise: bool) -> SceneSpec {
    let mut spec = SceneSpec::s0(vec![Solid::Box {
        x: 0.30,
        y: 0.0,
        yaw: 0.3,
        half: [0.05, 0.03, 0.04],
    }]);
    spec.noise_seed = noise;
    spec.quantise = quantise;
    spec
}

#[test]
fn finds_the_table_within_1cm_and_1deg() {
    for (noise, quantise) in [(None, false), (Some(1), false), (Some(2), true)] {
        let spec = s0_box_scene(noise, quantise);
        let r = spec.render();
        let fit = fit_plane(r.cloud.view(), &cfg()).unwrap();
        let truth = true_plane(&spec.camera);
        let angle = fit.plane.angle_to(&truth).to_degrees();
        assert!(angle < 1.0, "{noise:?}: {angle}°");
        assert!(
            (fit.plane.d - truth.d).abs() < 0.01,
            "{noise:?}: d {} vs {}",
            fit.plane.d,
            truth.d
        );
        assert!(
            fit.plane.normal.dot(&truth.normal) > 0.0,
            "normal faces the camera"
        );
        assert!(fit.plane.d > 0.0);
        // Without noise the fit is essentially exact.
        if noise.is_none() {
            assert!(
                angle < 0.01 && (fit.plane.d - truth.d).abs() < 1e-4,
                "{angle} {}",
                fit.plane.d - truth.d
            );
        }
        assert!(fit.iterations >= 1 && fit.iterations <= 50);
        // Every inlier is within the threshold of the refined plane.
        let pts = r.cloud.points();
        assert!(
            fit.inliers
                .iter()
                .all(|&i| fit.plane.signed_distance(&to_f64(pts[i])).abs() < 0.01)
        );
        assert!(fit.inliers.windows(2).all(|w| w[0] < w[1]));
    }
}

#[test]
fn fixed_seed_is_deterministic() {
    let r = s0_box_scene(Some(3), false).render();
    let a = fit_plane(r.cloud.view(), &cfg()).unwrap();
    let b = fit_plane(r.cloud.view(), &cfg()).unwrap();
    assert_eq!(a, b);
    let other = fit_plane(r.cloud.view(), &TableConfig { seed: 999, ..cfg() }).unwrap();
    assert!(a.plane.angle_to(&other.plane).to_degrees() < 0.2);
}

/// A 100×100 grid on the plane z = 1 (seen head-on), with `outliers` of the points replaced
/// by random points 5–50 cm in front of it.
fn grid(outliers: f64, seed: u64) -> OrganizedCloud {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let pts = (0..100 * 100)
        .map(|i| {
            let (x, y) = (
                f64::from(i % 100) * 0.005 - 0.25,
                f64::from(i / 100) * 0.005 - 0.25,
            );
            let z = if rng.random::<f64>() < outliers {
                1.0 - rng.random_range(0.05..0.5)
            } else {
                1.0
            };
            [x as f32, y as f32, z as f32]
        })
        .collect();
    OrganizedCloud::new(100, 100, pts).unwrap()
}

#[test]
fn adaptive_stop_follows_k() {
    // All inliers: w = 1, k ≈ 0 after the first model.
    let fit = fit_plane(grid(0.0, 1).view(), &cfg()).unwrap();
    assert_eq!(fit.iterations, 1);
    assert_eq!(fit.inliers.len(), 10_000);
    assert!((fit.plane.normal.z.abs() - 1.0).abs() < 1e-9 && (fit.plane.d - 1.0).abs() < 1e-6);
    // 30 % outliers: w ≈ 0.7, k = log(0.01)/log(1 − 0.343) ≈ 11 once the table is found.
    let fit = fit_plane(grid(0.3, 2).view(), &cfg()).unwrap();
    assert!(
        fit.iterations > 1 && fit.iterations <= 12,
        "{}",
        fit.iterations
    );
    assert!((fit.plane.d - 1.0).abs() < 1e-6);
    // 90 % outliers: k ≈ 4600, so the cap of 50 models decides.
    let fit = fit_plane(grid(0.9, 3).view(), &cfg()).unwrap();
    assert_eq!(fit.iterations, 50);
    let capped = fit_plane(
        grid(0.9, 3).view(),
        &TableConfig {
            max_iterations: 7,
            ..cfg()
        },
    )
    .unwrap();
    assert_eq!(capped.iterations, 7);
}

#[test]
fn too_few_points_and_degenerate_clouds_are_errors() {
    let nan = OrganizedCloud::new(4, 3, vec![[f32::NAN; 3]; 12]).unwrap();
    assert_eq!(
        fit_plane(nan.view(), &cfg()),
        Err(PerceptionError::TooFewFinitePoints {
            finite: 0,
            needed: 3
        })
    );
    let mut two = vec![[f32::NAN; 3]; 12];
    two[3] = [0.0, 0.0, 1.0];
    two[7] = [0.1, 0.0, 1.0];
    let two = OrganizedCloud::new(4, 3, two).unwrap();
    assert_eq!(
        fit_plane(two.view(), &cfg()),
        Err(PerceptionError::TooFewFinitePoints {
            finite: 2,
            needed: 3
        })
    );
    // Every point on one line: every sample is collinear.
    let line: Vec<[f32; 3]> = (0..50).map(|i| [i as f32 * 0.01, 0.0, 1.0]).collect();
    let line = OrganizedCloud::new(50, 1, line).unwrap();
    assert_eq!(
        fit_plane(line.view(), &cfg()),
        Err(PerceptionError::NoPlane { degenerate: 500 })
    );
}

#[test]
fn plane_helpers() {
    let (a, b, c) = (
        Point3::new(0.0, 0.0, 1.0),
        Point3::new(1.0, 0.0, 1.0),
        Point3::new(0.0, 1.0, 1.0),
    );
    let p = Plane::through(&a, &b, &c).unwrap();
    assert!((p.signed_distance(&Point3::new(3.0, -2.0, 1.0))).abs() < 1e-15);
    let f = p.facing_camera();
    assert!(f.d > 0.0 && f.signed_distance(&Point3::origin()) > 0.0);
    assert!(Plane::through(&a, &b, &Point3::new(2.0, 0.0, 1.0)).is_none());
    assert!(Plane::through(&a, &a, &c).is_none());
    assert!((f.angle_to(&p)).abs() < 1e-12);
}
