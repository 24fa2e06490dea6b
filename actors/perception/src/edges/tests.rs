use nalgebra::{Isometry3, Vector3};

use super::*;
use crate::cloud::OrganizedCloud;
use crate::components::{Components, connected_components};
use crate::config::TableConfig;
use crate::ransac::fit_plane;
use crate::synthetic::{Hit, Render, SceneSpec, Solid};

const HALF: [f64; 3] = [0.025; 3];
const YAW: f64 = 0.5;

/// The S0 view of a 5 cm cube turned by 0.5 rad (two side faces and the top visible) and its
/// cluster, found the way `perceive` finds it.
fn cube(noise: Option<u64>, quantise: bool) -> (SceneSpec, Render, Components) {
    let mut spec = SceneSpec::s0(vec![Solid::Box {
        x: 0.30,
        y: 0.0,
        yaw: YAW,
        half: HALF,
    }]);
    spec.noise_seed = noise;
    spec.quantise = quantise;
    let r = spec.render();
    let fit = fit_plane(r.cloud.view(), &TableConfig::default()).unwrap();
    let mut excluded = vec![false; r.cloud.view().len()];
    fit.inliers.iter().for_each(|&i| excluded[i] = true);
    let cc = connected_components(r.cloud.view(), &excluded, 0.01, 500);
    assert_eq!(cc.clusters.len(), 1, "one cluster: the cube");
    (spec, r, cc)
}

/// Cube pixels higher than 1.5 cm with an 8-neighbour that does not see the cube: the
/// silhouette (lower down, the table next to the cube is within 2 % depth: a contact, no jump).
fn silhouette(spec: &SceneSpec, r: &Render, cc: &Components) -> Vec<usize> {
    let w = r.cloud.width();
    cc.clusters[0]
        .iter()
        .copied()
        .filter(|&i| (spec.camera * r.truth[i]).z > 0.015)
        .filter(|&i| {
            NEIGHBOURS.iter().any(|&(dr, dc)| {
                let j = (i as isize + dr * w as isize + dc) as usize;
                r.hits[j] != Hit::Solid(0)
            })
        })
        .collect()
}

#[test]
fn occluding_edges_are_the_silhouette() {
    let cfg = EdgeConfig {
        high_curvature: false,
        ..EdgeConfig::default()
    };
    for (noise, quantise, wanted) in [
        (None, false, 1.0),
        (Some(11), false, 0.97),
        (Some(12), true, 0.97),
    ] {
        let (spec, r, cc) = cube(noise, quantise);
        let edges = cluster_edges(r.cloud.view(), &cc.labels, 1, &cc.clusters[0], &cfg);
        assert!(edges.iter().all(|(_, k)| *k == EdgeKind::Occluding));
        let found: std::collections::HashSet<usize> = edges.iter().map(|(i, _)| *i).collect();
        let sil = silhouette(&spec, &r, &cc);
        assert!(sil.len() > 80, "{}", sil.len());
        let hit = sil.iter().filter(|i| found.contains(i)).count() as f64 / sil.len() as f64;
        assert!(hit >= wanted, "{noise:?}: {hit} of the silhouette");
        // Occluding points are on the outline, not inside the faces: every one has a
        // non-cube neighbour within 2 pixels.
        let w = r.cloud.width() as isize;
        let near_outline = |i: usize| {
            (-2..=2).any(|dr| {
                (-2..=2).any(|dc| r.hits[(i as isize + dr * w + dc) as usize] != Hit::Solid(0))
            })
        };
        assert!(found.iter().all(|&i| near_outline(i)), "{noise:?}");
    }
}

/// Pixels within `within` m of the cube's front vertical crease (the corner at −x, −y of the
/// box frame faces the camera), between 1.5 cm above its base and 1 cm below its top; and the
/// pixels of its faces at least 12 mm from every crease.
fn crease_and_flat(
    spec: &SceneSpec,
    r: &Render,
    cc: &Components,
    within: f64,
) -> (Vec<usize>, Vec<usize>) {
    let to_box = Isometry3::new(Vector3::new(0.30, 0.0, HALF[2]), Vector3::z() * YAW).inverse();
    let (mut crease, mut flat) = (Vec::new(), Vec::new());
    for &i in &cc.clusters[0] {
        let q = to_box * (spec.camera * r.truth[i]);
        let off: Vec<f64> = (0..3).map(|a| (q[a].abs() - HALF[a]).abs()).collect();
        let front = q.x < 0.0 && q.y < 0.0;
        if front
            && off[0] < within
            && off[1] < within
            && q.z < HALF[2] - 0.01
            && q.z > -HALF[2] + 0.015
        {
            crease.push(i);
        } else if off.iter().filter(|&&d| d < 0.012).count() < 2 {
            flat.push(i);
        }
    }
    (crease, flat)
}

#[test]
fn high_curvature_marks_creases_not_faces() {
    let cfg = EdgeConfig::default();
    for (noise, quantise, wanted) in [
        (None, false, 1.0),
        (Some(21), false, 0.8),
        (Some(22), true, 0.8),
    ] {
        let (spec, r, cc) = cube(noise, quantise);
        let edges = cluster_edges(r.cloud.view(), &cc.labels, 1, &cc.clusters[0], &cfg);
        let curved: std::collections::HashSet<usize> = edges
            .iter()
            .filter(|(_, k)| *k == EdgeKind::HighCurvature)
            .map(|(i, _)| *i)
            .collect();
        // Each image row crossing the crease has a curved pixel within 3 mm of it.
        let (crease, flat) = crease_and_flat(&spec, &r, &cc, 0.003);
        let w = r.cloud.width();
        let rows: std::collections::BTreeSet<usize> = crease.iter().map(|i| i / w).collect();
        let marked = rows
            .iter()
            .filter(|&&row| crease.iter().any(|&i| i / w == row && curved.contains(&i)))
            .count();
        assert!(
            rows.len() >= 8 && flat.len() >= 100,
            "{} {}",
            rows.len(),
            flat.len()
        );
        let rate = marked as f64 / rows.len() as f64;
        assert!(
            rate >= wanted,
            "{noise:?}: {marked} of {} crease rows",
            rows.len()
        );
        let on_flat = flat.iter().filter(|i| curved.contains(i)).count();
        assert_eq!(on_flat, 0, "{noise:?}: flat pixels marked");
    }
}

/// A 6×5 cloud: a fronto-parallel patch at 1 m with a step to 1.5 m on the right and a NaN.
fn step() -> OrganizedCloud {
    let pts = (0..30)
        .map(|i| {
            let (r, c) = (i / 6, i % 6);
            let z = if c >= 4 { 1.5 } else { 1.0 };
            if (r, c) == (1, 1) {
                [f32::NAN; 3]
            } else {
                [c as f32 * 0.002, r as f32 * 0.002, z]
            }
        })
        .collect();
    OrganizedCloud::new(6, 5, pts).unwrap()
}

#[test]
fn occlusion_rules() {
    let c = step();
    let v = c.view();
    let occ: Vec<usize> = (0..30).filter(|&i| is_occluding(v, i, 0.02)).collect();
    // Column 3 is in front of the step; the NaN at (1,1) makes its 8 neighbours edges; the far
    // side (columns 4, 5) is occluded, not occluding; the image border is no edge by itself.
    assert_eq!(occ, vec![0, 1, 2, 3, 6, 8, 9, 12, 13, 14, 15, 21, 27]);
    // A 60 % threshold sees no jump from 1 m to 1.5 m, only the NaN.
    let occ: Vec<usize> = (0..30).filter(|&i| is_occluding(v, i, 0.6)).collect();
    assert_eq!(occ, vec![0, 1, 2, 6, 8, 12, 13, 14]);
    assert!(!is_occluding(v, 7, 0.02), "an invalid pixel is no edge");
}

#[test]
fn curvature_needs_enough_same_cluster_points() {
    let c = step();
    let mut labels = vec![1u32; 30];
    // The 3×3 window at (3,2) holds 9 valid points: enough.
    assert!(curvature(c.view(), &labels, 1, 20, 1).is_some_and(|k| k.is_finite()));
    // At (2,2) one of the 9 is NaN; at (3,2) with one neighbour in another cluster: too few.
    assert_eq!(curvature(c.view(), &labels, 1, 14, 1), None);
    labels[15] = 2;
    assert_eq!(curvature(c.view(), &labels, 1, 20, 1), None);
    // A flat neighbourhood has zero curvature.
    let flat = curvature(c.view(), &[1; 30], 1, 20, 1).unwrap();
    assert!(flat < 1e-9, "{flat}");
}

/// The largest difference between the summed-area curvature and the direct window PCA over
/// the pixels of `pixels`, and how many pixels had an estimate (both must agree on which).
fn fast_vs_direct(
    cloud: crate::cloud::CloudView<'_>,
    labels: &[u32],
    label: u32,
    pixels: &[usize],
    radius: usize,
) -> (f64, usize) {
    let mut sums = WindowSums::default();
    sums.build(cloud, labels, label, pixels, radius);
    let (mut worst, mut estimated) = (0.0f64, 0);
    for &i in pixels {
        let fast = sums.curvature(
            cloud.width(),
            cloud.height(),
            i,
            radius,
            MIN_CURVATURE_POINTS,
        );
        let direct = curvature(cloud, labels, label, i, radius);
        assert_eq!(fast.is_some(), direct.is_some(), "pixel {i}");
        if let (Some(f), Some(d)) = (fast, direct) {
            worst = worst.max((f - d).abs());
            estimated += 1;
        }
    }
    (worst, estimated)
}

/// Tolerance of the summed-area curvature against the direct window PCA (curvature is in
/// [0, 1/3]; thresholds are ~0.06).
const FAST_CURVATURE_TOLERANCE: f64 = 1e-9;

#[test]
fn fast_curvature_equals_the_direct_window_pca() {
    // The noisy, quantised S0 cube: creases, faces and the silhouette, at ~1 m from the camera.
    for radius in [1, 2, 5] {
        let (_, r, cc) = cube(Some(31), true);
        let (worst, n) = fast_vs_direct(r.cloud.view(), &cc.labels, 1, &cc.clusters[0], radius);
        assert!(n > 1000, "{n}");
        assert!(worst < FAST_CURVATURE_TOLERANCE, "r = {radius}: {worst}");
    }
    // A random 40×30 cloud 1 m away with NaNs and three interleaved labels, so windows are cut
    // by other clusters, invalid pixels and the image border.
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let (w, h) = (40usize, 30usize);
    let pts: Vec<[f32; 3]> = (0..w * h)
        .map(|i| {
            if rng.random::<f64>() < 0.1 {
                [f32::NAN; 3]
            } else {
                let (r, c) = ((i / w) as f32, (i % w) as f32);
                let z = 1.0 + 0.01 * rng.random::<f32>() + 0.002 * c;
                [c * 0.002 * z, r * 0.002 * z, z]
            }
        })
        .collect();
    let cloud = OrganizedCloud::new(w, h, pts).unwrap();
    let labels: Vec<u32> = (0..w * h)
        .map(|i| ((i / w) / 7 + (i % w) / 9) as u32 % 3)
        .collect();
    for label in 0..3 {
        let pixels: Vec<usize> = (0..w * h).filter(|&i| labels[i] == label).collect();
        for radius in [1, 3, 5] {
            let (worst, n) = fast_vs_direct(cloud.view(), &labels, label, &pixels, radius);
            assert!(n > 20, "{n}");
            assert!(
                worst < FAST_CURVATURE_TOLERANCE,
                "label {label}, r = {radius}: {worst}"
            );
        }
    }
}

#[test]
fn closed_form_curvature_matches_the_eigen_decomposition() {
    use nalgebra::{Matrix3, SymmetricEigen};
    for cov in [
        [1.0, 0.0, 0.0, 2.0, 0.0, 3.0],
        [2.0, 0.5, -0.3, 1.0, 0.2, 1e-6],
        [1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
        [1e-5, 2e-6, 1e-7, 3e-5, -4e-6, 2e-8],
    ] {
        let [xx, xy, xz, yy, yz, zz] = cov;
        let m: Matrix3<f64> = Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz);
        let e = SymmetricEigen::new(m).eigenvalues;
        let want = e.min().max(0.0) / e.sum();
        let got = window_sums::surface_curvature(cov);
        assert!((got - want).abs() < 1e-12, "{cov:?}: {got} vs {want}");
    }
    assert_eq!(window_sums::surface_curvature([0.0; 6]), 0.0);
}
