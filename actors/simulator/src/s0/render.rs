//! The simulated Xtion (SPEC §1): an organized depth cloud, row-major, in the camera's optical
//! frame (z forward, x right, y down), NaN for invalid pixels, made by casting one ray per pixel
//! against the table (an analytic plane bounded by its extents) and the objects (parry).
//!
//! Per valid pixel, in this order: true depth z → axial noise z + σ_z(z)·N(0, 1) with
//! σ_z = 0.0012 + 0.0019·(z − 0.4)² (Nguyen et al. 2012), one standard-normal draw per valid
//! pixel in row-major order from `ChaCha8Rng::seed_from_u64(noise_seed)` through
//! [`super::depth_noise::NormalStream`] (a 2¹⁶-cell quantile table, four draws per 64-bit
//! output: rand_distr's ziggurat alone took a third of the frame budget) → quantisation in
//! inverse depth with step 2.9·10⁻³ m⁻¹, which is Δz = 2.9·10⁻³·z² (the structured-light
//! disparity step) → NaN outside 0.8–3.5 m. The point is the pixel's ray scaled to that depth.
//!
//! **Projector shadows.** The Xtion's IR projector sits `projector_baseline_m` (7.5 cm) along
//! the camera's +x. A surface point the projector cannot see gets no pattern and no depth:
//! NaN. Exact test, one extra ray per candidate pixel: the segment projector → point must not
//! meet an object before the point. Only pixels whose projector-image position falls inside
//! an object's projector-image bounding box are candidates; the table cannot shadow the scene.
//!
//! **Cost.** Table hits are analytic. An object is ray-cast only for pixels inside its
//! projected bounding box. Buffers are reused by [`render_into`].

use nalgebra::{Point3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use temper_protocol::s0_world::{axial_noise_sigma, depth_step};

use super::camera::DepthCamera;
use super::depth_noise::NormalStream;
use super::parry_glue::PlacedSolid;
use super::scene::{SceneObject, Table};

/// Label of a pixel with no valid depth.
pub const LABEL_NONE: u8 = 0;
/// Label of a table pixel.
pub const LABEL_TABLE: u8 = 1;
/// Label of object 0's pixels; object i is `LABEL_OBJECT0 + i`.
pub const LABEL_OBJECT0: u8 = 2;

/// What the renderer simulates of the sensor.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RenderConfig {
    /// Add SPEC §1's axial noise.
    pub axial_noise: bool,
    /// Quantise depth to SPEC §1's step.
    pub quantise: bool,
    /// NaN where the projector cannot see (SPEC §1 "projector shadows").
    pub projector_shadows: bool,
    /// \[I\] Projector offset along the camera's +x, m (the Xtion's baseline).
    pub projector_baseline_m: f64,
}

impl Default for RenderConfig {
    fn default() -> Self {
        Self {
            axial_noise: true,
            quantise: true,
            projector_shadows: true,
            projector_baseline_m: 0.075,
        }
    }
}

impl RenderConfig {
    /// The exact geometry: no noise, no quantisation (shadows as configured).
    pub fn noiseless(self) -> Self {
        Self {
            axial_noise: false,
            quantise: false,
            ..self
        }
    }
}

/// An organized depth frame.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Frame {
    /// Image width, px.
    pub width: u32,
    /// Image height, px.
    pub height: u32,
    /// Row-major points in the optical frame, m; `[NaN; 3]` where invalid.
    pub points: Vec<[f32; 3]>,
    /// Row-major labels: [`LABEL_NONE`], [`LABEL_TABLE`] or `LABEL_OBJECT0 + i`.
    pub labels: Vec<u8>,
}

/// An image-space box, px, inclusive bounds.
#[derive(Debug, Clone, Copy)]
struct PixelBox {
    u: (f64, f64),
    v: (f64, f64),
}

impl PixelBox {
    const ALL: Self = Self {
        u: (f64::NEG_INFINITY, f64::INFINITY),
        v: (f64::NEG_INFINITY, f64::INFINITY),
    };

    fn contains(&self, u: f64, v: f64) -> bool {
        u >= self.u.0 && u <= self.u.1 && v >= self.v.0 && v <= self.v.1
    }
}

/// The image box of a world AABB seen by a pinhole at `eye_cam` (optical-frame offset of the
/// pinhole from the camera) with the camera's orientation; everything if a corner is behind.
fn project_box(
    cam: &DepthCamera,
    eye_cam: &Vector3<f64>,
    (lo, hi): (Point3<f64>, Point3<f64>),
) -> PixelBox {
    let i = &cam.intrinsics;
    let mut b = PixelBox {
        u: (f64::INFINITY, f64::NEG_INFINITY),
        v: (f64::INFINITY, f64::NEG_INFINITY),
    };
    for c in 0..8 {
        let w = Point3::new(
            if c & 1 == 0 { lo.x } else { hi.x },
            if c & 2 == 0 { lo.y } else { hi.y },
            if c & 4 == 0 { lo.z } else { hi.z },
        );
        let p = cam.pose.inverse_transform_point(&w) - eye_cam;
        if p.z <= 1e-6 {
            return PixelBox::ALL;
        }
        let (u, v) = (i.fx * p.x / p.z + i.cx, i.fy * p.y / p.z + i.cy);
        b.u = (b.u.0.min(u - 1.0), b.u.1.max(u + 1.0));
        b.v = (b.v.0.min(v - 1.0), b.v.1.max(v + 1.0));
    }
    b
}

/// SPEC §1 quantisation: depths sit on inverse-depth levels 2.9·10⁻³ m⁻¹ apart, so that
/// Δz = 2.9·10⁻³·z². The depths of the levels that can fall in range are tabulated once per frame.
struct Levels {
    inv_step: f64,
    first: i64,
    depth: Vec<f64>,
}

impl Levels {
    fn new(min_m: f64, max_m: f64) -> Self {
        let step = depth_step(1.0);
        let first = (1.0 / (max_m.max(0.1) * step)) as i64 - 1;
        let last = (1.0 / (min_m.max(0.1) * step)) as i64 + 2;
        let depth = (first.max(1)..=last)
            .map(|k| 1.0 / (k as f64 * step))
            .collect();
        Self {
            inv_step: 1.0 / step,
            first: first.max(1),
            depth,
        }
    }

    /// The depth of the level nearest to 1/z (rounded through an integer: f64::round is a
    /// libm call on baseline x86-64); depths whose level is off the table keep the exact value.
    fn quantise(&self, z: f64) -> f64 {
        let level = (self.inv_step / z + 0.5) as i64;
        usize::try_from(level - self.first)
            .ok()
            .and_then(|k| self.depth.get(k))
            .map_or_else(|| 1.0 / (level as f64 / self.inv_step), |&d| d)
    }
}

/// The smallest optical-axis depth of a world AABB's corners from a pinhole at `eye_cam`.
fn nearest_depth(
    cam: &DepthCamera,
    eye_cam: &Vector3<f64>,
    (lo, hi): (Point3<f64>, Point3<f64>),
) -> f64 {
    (0..8)
        .map(|c| {
            let w = Point3::new(
                if c & 1 == 0 { lo.x } else { hi.x },
                if c & 2 == 0 { lo.y } else { hi.y },
                if c & 4 == 0 { lo.z } else { hi.z },
            );
            (cam.pose.inverse_transform_point(&w) - eye_cam).z
        })
        .fold(f64::INFINITY, f64::min)
}

fn f32s(v: &Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

/// Renders the scene seen by `camera` (SPEC §1); see the module doc for the sensor model.
pub fn render(
    objects: &[SceneObject],
    table: &Table,
    camera: &DepthCamera,
    cfg: &RenderConfig,
    noise_seed: u64,
) -> Frame {
    let mut frame = Frame::default();
    render_into(&mut frame, objects, table, camera, cfg, noise_seed);
    frame
}

/// [`render`] into a reused frame (no allocation once the buffers have the image's size).
pub fn render_into(
    frame: &mut Frame,
    objects: &[SceneObject],
    table: &Table,
    camera: &DepthCamera,
    cfg: &RenderConfig,
    noise_seed: u64,
) {
    let i = camera.intrinsics;
    let (w, h) = (i.width, i.height);
    let n = (w as usize) * (h as usize);
    frame.width = w;
    frame.height = h;
    // Every pixel is written below; resizing only allocates on the first frame of a size.
    frame.points.resize(n, [f32::NAN; 3]);
    frame.labels.resize(n, LABEL_NONE);

    let rot = camera.pose.rotation.to_rotation_matrix();
    let (cx_w, cy_w, cz_w) = (
        rot.matrix().column(0).into_owned(),
        rot.matrix().column(1).into_owned(),
        rot.matrix().column(2).into_owned(),
    );
    let eye = camera.pose.translation.vector;
    let baseline = Vector3::new(cfg.projector_baseline_m, 0.0, 0.0);
    let projector = camera.pose * Point3::from(baseline);
    let solids: Vec<PlacedSolid<'_>> = objects.iter().map(SceneObject::ray_solid).collect();
    let boxes: Vec<PixelBox> = solids
        .iter()
        .map(|s| project_box(camera, &Vector3::zeros(), s.aabb()))
        .collect();
    let shadow_boxes: Vec<PixelBox> = solids
        .iter()
        .map(|s| project_box(camera, &baseline, s.aabb()))
        .collect();
    // A point can only be shadowed by an object nearer to the projector than itself.
    let shadow_near: Vec<f64> = solids
        .iter()
        .map(|s| nearest_depth(camera, &baseline, s.aabb()))
        .collect();
    let (eye32, proj32) = (f32s(&eye), f32s(&projector.coords));
    let mut noise = NormalStream::new(ChaCha8Rng::seed_from_u64(noise_seed));

    let cols: Vec<f64> = (0..w).map(|u| (f64::from(u) - i.cx) / i.fx).collect();
    let levels = Levels::new(i.min_range_m, i.max_range_m);
    const INVALID: ([f32; 3], u8) = ([f32::NAN; 3], LABEL_NONE);
    for v in 0..h {
        let b = (f64::from(v) - i.cy) / i.fy;
        let row = cz_w + cy_w * b;
        let vf = f64::from(v);
        for (u, &a) in cols.iter().enumerate() {
            // World direction of the ray scaled so that its optical-frame z is 1: t = depth.
            let d = row + cx_w * a;
            let mut depth = f64::INFINITY;
            let mut label = LABEL_NONE;
            if d.z < 0.0 {
                let t = -eye.z / d.z;
                if table.contains_xy(eye.x + d.x * t, eye.y + d.y * t) {
                    depth = t;
                    label = LABEL_TABLE;
                }
            }
            let uf = u as f64;
            for (k, s) in solids.iter().enumerate() {
                if boxes[k].contains(uf, vf) {
                    let max = if depth.is_finite() {
                        depth as f32
                    } else {
                        10.0
                    };
                    if let Some(hit) = s.cast_ray_f32(eye32, f32s(&d), max)
                        && hit.distance < depth
                    {
                        depth = hit.distance;
                        label = LABEL_OBJECT0.saturating_add(k as u8);
                    }
                }
            }
            let idx = (v as usize) * (w as usize) + u;
            (frame.points[idx], frame.labels[idx]) = INVALID;
            if label == LABEL_NONE {
                continue;
            }
            if cfg.projector_shadows && !shadow_boxes.is_empty() {
                // The point in the projector's frame (camera axes, origin moved by the baseline).
                let pu = i.fx * (a - cfg.projector_baseline_m / depth) + i.cx;
                let pv = i.fy * b + i.cy;
                let shadowed =
                    solids
                        .iter()
                        .zip(&shadow_boxes)
                        .zip(&shadow_near)
                        .any(|((s, sb), &near)| {
                            depth > near && sb.contains(pu, pv) && {
                                let to_point = eye + d * depth - projector.coords;
                                let margin = 1.0 - 1e-3 / to_point.norm().max(1e-3);
                                s.hits_ray_f32(proj32, f32s(&to_point), margin as f32)
                            }
                        });
                if shadowed {
                    continue;
                }
            }
            let mut z = depth;
            if cfg.axial_noise {
                z += axial_noise_sigma(z) * noise.draw();
            }
            if cfg.quantise && z > 0.0 {
                z = levels.quantise(z);
            }
            if !(z >= i.min_range_m && z <= i.max_range_m) {
                continue;
            }
            frame.points[idx] = [(a * z) as f32, (b * z) as f32, z as f32];
            frame.labels[idx] = label;
        }
    }
}
