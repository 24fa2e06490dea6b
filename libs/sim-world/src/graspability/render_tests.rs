//! The renderer against analytic values: the table's depth, determinism, noise, shadows.

use nalgebra::{Point3, Vector3};
use rand::SeedableRng;
use temper_protocol::s0_world::{ObjectKind, XTION, axial_noise_sigma, depth_step};

use super::camera::DepthCamera;
use super::depth_noise::NormalStream;
use super::ground_truth::{ground_truth, table_plane};
use super::render::{Frame, LABEL_NONE, LABEL_OBJECT0, LABEL_TABLE, RenderConfig, render};
use super::scene::{Bodies, SceneObject, TABLE, presented_pose};

fn scene(kind: ObjectKind) -> Vec<SceneObject> {
    vec![SceneObject {
        body: Bodies::new().expect("shapes").get(kind),
        pose: presented_pose(),
    }]
}

/// The analytic depth of the table at pixel (u, v): the ray's world z must fall by the eye's height.
fn table_depth(cam: &DepthCamera, u: u32, v: u32) -> f64 {
    let d = cam.pose.rotation * cam.pixel_ray(u, v);
    -cam.pose.translation.vector.z / d.z
}

#[test]
fn the_table_depth_at_the_image_centre_is_the_analytic_one() {
    let cam = DepthCamera::rig();
    let exact = render(&[], &TABLE, &cam, &RenderConfig::default().noiseless(), 1);
    let (u, v) = (320, 240);
    let idx = (v * XTION.width + u) as usize;
    let z = table_depth(&cam, u, v);
    assert_eq!(exact.labels[idx], LABEL_TABLE);
    assert!(
        (f64::from(exact.points[idx][2]) - z).abs() < 1e-5,
        "{:?} vs {z}",
        exact.points[idx]
    );
    // On the table plane: n·p + d = 0 in the optical frame.
    let p = exact.points[idx].map(f64::from);
    assert!(
        table_plane(&cam)
            .distance(&Point3::new(p[0], p[1], p[2]))
            .abs()
            < 1e-5
    );
    // With the sensor model the depth stays within 5 σ plus one quantisation step.
    let noisy = render(&[], &TABLE, &cam, &RenderConfig::default(), 1);
    let dz = f64::from(noisy.points[idx][2]) - z;
    assert!(
        dz.abs() < 5.0 * axial_noise_sigma(z) + depth_step(z),
        "{dz}"
    );
}

#[test]
fn a_seed_gives_the_same_frame_and_another_seed_another() {
    let cam = DepthCamera::rig();
    let objects = scene(ObjectKind::Pin);
    let a = render(&objects, &TABLE, &cam, &RenderConfig::default(), 7);
    let b = render(&objects, &TABLE, &cam, &RenderConfig::default(), 7);
    let c = render(&objects, &TABLE, &cam, &RenderConfig::default(), 8);
    let bits = |f: &super::render::Frame| {
        f.points
            .iter()
            .flatten()
            .map(|x| x.to_bits())
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&a), bits(&b));
    assert_ne!(bits(&a), bits(&c));
}

#[test]
fn noise_follows_sigma_z_and_depths_sit_on_quantisation_levels() {
    let cam = DepthCamera::rig();
    let cfg = RenderConfig {
        quantise: false,
        ..RenderConfig::default()
    };
    let f = render(&[], &TABLE, &cam, &cfg, 3);
    let (mut sum, mut n) = (0.0, 0usize);
    for v in (200..280).step_by(4) {
        for u in (280..360).step_by(4) {
            let p = f.points[(v * XTION.width + u) as usize];
            let z = table_depth(&cam, u, v);
            sum += ((f64::from(p[2]) - z) / axial_noise_sigma(z)).powi(2);
            n += 1;
        }
    }
    let var = sum / n as f64;
    assert!(
        (0.7..1.3).contains(&var),
        "normalised variance {var} over {n}"
    );
    let q = render(&[], &TABLE, &cam, &RenderConfig::default(), 3);
    let z = f64::from(q.points[(240 * XTION.width + 320) as usize][2]);
    let level = 1.0 / z / depth_step(1.0);
    assert!((level - level.round()).abs() < 1e-3, "{level}");
}

#[test]
fn objects_occlude_the_table_and_their_truth_matches_the_pose() {
    let cam = DepthCamera::rig();
    let objects = scene(ObjectKind::Cube);
    let truth = ground_truth(&objects, &TABLE, &cam, &RenderConfig::default());
    let t = &truth.objects[0];
    assert!(
        t.visible_pixels > 1000,
        "a 5 cm cube at ≈1 m covers thousands of VGA pixels: {}",
        t.visible_pixels
    );
    let c = t.visible_centroid.expect("visible");
    // The visible surface faces the camera: its centroid is nearer than the cube's centre,
    // by at most the cube's half diagonal.
    assert!(
        (c - t.com).norm() < 0.035 && c.z < t.com.z,
        "{c} vs {}",
        t.com
    );
    assert!(t.pose.translation.vector.z > 0.9);
}

#[test]
fn the_projector_shadow_lies_left_of_an_object() {
    let cam = DepthCamera::rig();
    let objects = scene(ObjectKind::Pin);
    let lit = render(
        &objects,
        &TABLE,
        &cam,
        &RenderConfig {
            projector_shadows: false,
            ..RenderConfig::default().noiseless()
        },
        0,
    );
    let shaded = render(
        &objects,
        &TABLE,
        &cam,
        &RenderConfig::default().noiseless(),
        0,
    );
    let (mut left, mut right) = (0usize, 0usize);
    let (uc, _) = cam
        .project(&(cam.pose.inverse() * objects[0].com()))
        .expect("in front");
    for (idx, (&a, &b)) in lit.labels.iter().zip(&shaded.labels).enumerate() {
        if a == LABEL_TABLE && b == LABEL_NONE {
            let u = (idx % XTION.width as usize) as f64;
            if u < uc { left += 1 } else { right += 1 }
        }
    }
    assert!(
        left > 50 && left > 10 * right,
        "shadow pixels left {left}, right {right}"
    );
    assert!(shaded.labels.contains(&LABEL_OBJECT0));
}

#[test]
fn a_half_resolution_camera_sees_the_same_table() {
    let full = DepthCamera::rig();
    let half = DepthCamera::new(full.pose, XTION.scaled(320, 240)).expect("camera");
    let f = render(&[], &TABLE, &half, &RenderConfig::default().noiseless(), 0);
    assert_eq!(f.points.len(), 320 * 240);
    let p = f.points[(120 * 320 + 160) as usize];
    assert!((f64::from(p[2]) - table_depth(&half, 160, 120)).abs() < 1e-5);
}

/// The renderer without any culling, for reference: every pixel's ray is cast against every
/// object and every valid pixel's projector ray tested against every object, with the same
/// arithmetic as the renderer so that the frames agree bit for bit.
fn render_uncull(
    objects: &[SceneObject],
    cam: &DepthCamera,
    cfg: &RenderConfig,
    seed: u64,
) -> Frame {
    let i = cam.intrinsics;
    let rot = cam.pose.rotation.to_rotation_matrix();
    let m = rot.matrix();
    let (x, y, zc) = (
        m.column(0).into_owned(),
        m.column(1).into_owned(),
        m.column(2).into_owned(),
    );
    let eye = cam.pose.translation.vector;
    let projector = cam.pose * Point3::new(cfg.projector_baseline_m, 0.0, 0.0);
    let f32s = |v: &Vector3<f64>| [v.x as f32, v.y as f32, v.z as f32];
    let step = depth_step(1.0);
    let mut noise = NormalStream::new(rand_chacha::ChaCha8Rng::seed_from_u64(seed));
    let mut f = Frame {
        width: i.width,
        height: i.height,
        ..Frame::default()
    };
    for v in 0..i.height {
        let b = (f64::from(v) - i.cy) / i.fy;
        let row = zc + y * b;
        for u in 0..i.width {
            let a = (f64::from(u) - i.cx) / i.fx;
            let d = row + x * a;
            let (mut depth, mut label) = (f64::INFINITY, LABEL_NONE);
            let t = -eye.z / d.z;
            if d.z < 0.0 && TABLE.contains_xy(eye.x + d.x * t, eye.y + d.y * t) {
                (depth, label) = (t, LABEL_TABLE);
            }
            for (k, o) in objects.iter().enumerate() {
                let max = if depth.is_finite() {
                    depth as f32
                } else {
                    10.0
                };
                if let Some(hit) = o.ray_solid().cast_ray_f32(f32s(&eye), f32s(&d), max)
                    && hit.distance < depth
                {
                    (depth, label) = (hit.distance, LABEL_OBJECT0 + k as u8);
                }
            }
            if label != LABEL_NONE && cfg.projector_shadows {
                let to_point = eye + d * depth - projector.coords;
                let margin = 1.0 - 1e-3 / to_point.norm().max(1e-3);
                let origin = f32s(&projector.coords);
                if objects.iter().any(|o| {
                    o.ray_solid()
                        .hits_ray_f32(origin, f32s(&to_point), margin as f32)
                }) {
                    label = LABEL_NONE;
                }
            }
            let mut z = depth;
            if label != LABEL_NONE && cfg.axial_noise {
                z += axial_noise_sigma(z) * noise.draw();
            }
            if cfg.quantise && z > 0.0 {
                // science §1.9: the nearest inverse-depth level.
                z = 1.0 / ((1.0 / step / z + 0.5) as i64 as f64 * step);
            }
            let valid = label != LABEL_NONE && z >= i.min_range_m && z <= i.max_range_m;
            f.points.push(if valid {
                [(a * z) as f32, (b * z) as f32, z as f32]
            } else {
                [f32::NAN; 3]
            });
            f.labels.push(if valid { label } else { LABEL_NONE });
        }
    }
    f
}

#[test]
fn the_culled_render_equals_the_uncull_reference_on_each_object() {
    let cam = DepthCamera::rig();
    let bits = |f: &Frame| {
        f.points
            .iter()
            .flatten()
            .map(|x| x.to_bits())
            .collect::<Vec<_>>()
    };
    let exact = RenderConfig::default().noiseless();
    for kind in ObjectKind::ALL {
        let objects = scene(kind);
        for cfg in [RenderConfig::default(), exact] {
            let culled = render(&objects, &TABLE, &cam, &cfg, 11);
            let reference = render_uncull(&objects, &cam, &cfg, 11);
            let differ = culled
                .labels
                .iter()
                .zip(&reference.labels)
                .filter(|(a, b)| a != b);
            assert_eq!(differ.count(), 0, "{kind:?} {cfg:?}: labels differ");
            assert!(
                bits(&culled) == bits(&reference),
                "{kind:?} {cfg:?}: points differ"
            );
            assert!(culled.labels.contains(&LABEL_OBJECT0), "{kind:?} visible");
        }
    }
}
