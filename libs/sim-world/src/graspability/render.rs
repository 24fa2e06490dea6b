//! The simulated Xtion (science §1.9): an organized depth cloud, row-major, in the camera's optical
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
//! **Cost.** A row at a time: table hits are analytic; an object is ray-cast only for the
//! row's pixels inside its projected bounding box whose ray meets its world AABB (grown by
//! 1 mm, so culling never changes a hit); a projector ray is cast only from rows inside the
//! object's projector-image box, for points behind its nearest corner whose segment meets that
//! AABB. Then the sensor model runs over the row in order. Culling changes no bit of the
//! frame (`render_tests` checks it against an uncull reference). Buffers are reused by
//! [`render_into`].

use nalgebra::{Point3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use temper_geometry::PlacedSolid;
use temper_protocol::s0_world::{axial_noise_sigma, depth_step};

use super::camera::DepthCamera;
use super::depth_noise::NormalStream;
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
    /// Add science §1.8's axial noise.
    pub axial_noise: bool,
    /// Quantise depth to science §1.8's step.
    pub quantise: bool,
    /// NaN where the projector cannot see (science §1.9 "projector shadows").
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

/// science §1.9 quantisation: depths sit on inverse-depth levels 2.9·10⁻³ m⁻¹ apart, so that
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

/// Renders the scene seen by `camera` (science §1.9); see the module doc for the sensor model.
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

/// [`render`] into a reused frame (no allocation once the buffers have the image's size,
/// apart from a few per-frame scratch rows).
pub fn render_into(
    frame: &mut Frame,
    objects: &[SceneObject],
    table: &Table,
    camera: &DepthCamera,
    cfg: &RenderConfig,
    noise_seed: u64,
) {
    let i = camera.intrinsics;
    let (w, h) = (i.width as usize, i.height as usize);
    frame.width = i.width;
    frame.height = i.height;
    // Every pixel is written below; resizing only allocates on the first frame of a size.
    frame.points.resize(w * h, [f32::NAN; 3]);
    frame.labels.resize(w * h, LABEL_NONE);

    let rot = camera.pose.rotation.to_rotation_matrix();
    let axes = Axes {
        x: rot.matrix().column(0).into_owned(),
        y: rot.matrix().column(1).into_owned(),
        z: rot.matrix().column(2).into_owned(),
    };
    let eye = camera.pose.translation.vector;
    let baseline = Vector3::new(cfg.projector_baseline_m, 0.0, 0.0);
    let projector = camera.pose * Point3::from(baseline);
    let culled: Vec<Culled<'_>> = objects
        .iter()
        .map(|o| Culled::new(o.ray_solid(), camera, &baseline, w))
        .collect();
    let (eye32, proj32) = (f32s(&eye), f32s(&projector.coords));
    let mut noise = NormalStream::new(ChaCha8Rng::seed_from_u64(noise_seed));

    let cols: Vec<f64> = (0..w).map(|u| (u as f64 - i.cx) / i.fx).collect();
    let levels = Levels::new(i.min_range_m, i.max_range_m);
    let mut depths = vec![f64::INFINITY; w];
    let mut labels = vec![LABEL_NONE; w];
    const INVALID: [f32; 3] = [f32::NAN; 3];
    let rows = frame
        .points
        .chunks_exact_mut(w)
        .zip(frame.labels.chunks_exact_mut(w));
    for (v, (out_points, out_labels)) in rows.enumerate() {
        let (vf, b) = (v as f64, (v as f64 - i.cy) / i.fy);
        let row = axes.z + axes.y * b;
        // The table: an analytic plane, for every pixel of the row.
        for ((&a, depth), label) in cols.iter().zip(&mut depths).zip(&mut labels) {
            // World direction of the ray scaled so that its optical-frame z is 1: t = depth.
            let d = row + axes.x * a;
            let t = -eye.z / d.z;
            let on_table = d.z < 0.0 && table.contains_xy(eye.x + d.x * t, eye.y + d.y * t);
            (*depth, *label) = if on_table {
                (t, LABEL_TABLE)
            } else {
                (f64::INFINITY, LABEL_NONE)
            };
        }
        // The objects: exact casts, only for the pixels of the row inside their image box.
        for (k, c) in culled.iter().enumerate() {
            if !(vf >= c.image.v.0 && vf <= c.image.v.1) {
                continue;
            }
            for u in c.columns.clone() {
                let d = row + axes.x * cols[u];
                let max = if depths[u].is_finite() {
                    depths[u] as f32
                } else {
                    10.0
                };
                // Most of the box's pixels see past the object: the slab test is cheaper.
                if !c.segment_meets_box(&eye, &d, f64::from(max)) {
                    continue;
                }
                if let Some(hit) = c.solid.cast_ray_f32(eye32, f32s(&d), max)
                    && hit.distance < depths[u]
                {
                    depths[u] = hit.distance;
                    labels[u] = LABEL_OBJECT0.saturating_add(k as u8);
                }
            }
        }
        if cfg.projector_shadows {
            // The point in the projector's frame (camera axes, origin moved by the baseline):
            // its image row is the pixel's, so a whole row misses an object's projector box.
            let pv = i.fy * b + i.cy;
            for c in culled
                .iter()
                .filter(|c| pv >= c.shadow.v.0 && pv <= c.shadow.v.1)
            {
                for (u, &a) in cols.iter().enumerate() {
                    let depth = depths[u];
                    // A point can only be shadowed by an object nearer to the projector.
                    if labels[u] == LABEL_NONE || depth <= c.near {
                        continue;
                    }
                    let pu = i.fx * (a - cfg.projector_baseline_m / depth) + i.cx;
                    if !(pu >= c.shadow.u.0 && pu <= c.shadow.u.1) {
                        continue;
                    }
                    let to_point = eye + (row + axes.x * a) * depth - projector.coords;
                    let margin = 1.0 - 1e-3 / to_point.norm().max(1e-3);
                    if c.segment_meets_box(&projector.coords, &to_point, 1.0)
                        && c.solid.hits_ray_f32(proj32, f32s(&to_point), margin as f32)
                    {
                        labels[u] = LABEL_NONE;
                    }
                }
            }
        }
        // The sensor model, in row-major order: one noise draw per valid pixel.
        let pixels = out_points.iter_mut().zip(out_labels.iter_mut());
        for (((point, out_label), (&a, &depth)), &label) in
            pixels.zip(cols.iter().zip(&depths)).zip(&labels)
        {
            (*point, *out_label) = (INVALID, LABEL_NONE);
            if label == LABEL_NONE {
                continue;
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
            *point = [(a * z) as f32, (b * z) as f32, z as f32];
            *out_label = label;
        }
    }
}

/// The camera's axes in the world (the rotation's columns).
struct Axes {
    x: Vector3<f64>,
    y: Vector3<f64>,
    z: Vector3<f64>,
}

/// One object prepared for culling: its image boxes from the eye and from the projector.
struct Culled<'a> {
    solid: PlacedSolid<'a>,
    /// Its world AABB grown by 1 mm, so that a segment missing it cannot reach the solid
    /// whatever f32 rounding parry's own test sees.
    grown: (Vector3<f64>, Vector3<f64>),
    image: PixelBox,
    /// The pixel columns inside `image`: integer u with lo ≤ u ≤ hi.
    columns: std::ops::Range<usize>,
    shadow: PixelBox,
    near: f64,
}

impl<'a> Culled<'a> {
    fn new(solid: PlacedSolid<'a>, cam: &DepthCamera, baseline: &Vector3<f64>, w: usize) -> Self {
        let aabb = solid.aabb();
        let image = project_box(cam, &Vector3::zeros(), aabb);
        // Clamped in f64 before the (saturating) casts, so infinite bounds are safe.
        let lo = image.u.0.ceil().max(0.0);
        let hi = (image.u.1.floor() + 1.0).min(w as f64);
        let columns = lo as usize..(hi.max(lo) as usize);
        let grow = Vector3::repeat(1e-3);
        Self {
            solid,
            grown: (aabb.0.coords - grow, aabb.1.coords + grow),
            image,
            columns,
            shadow: project_box(cam, baseline, aabb),
            near: nearest_depth(cam, baseline, aabb),
        }
    }

    /// Whether the segment `origin + s·dir`, 0 ≤ s ≤ `end`, meets the grown AABB (slab test).
    fn segment_meets_box(&self, origin: &Vector3<f64>, dir: &Vector3<f64>, end: f64) -> bool {
        let (lo, hi) = &self.grown;
        let (mut enter, mut leave) = (0.0f64, end);
        for k in 0..3 {
            if dir[k].abs() < 1e-12 {
                if origin[k] < lo[k] || origin[k] > hi[k] {
                    return false;
                }
                continue;
            }
            let inv = 1.0 / dir[k];
            let (a, b) = ((lo[k] - origin[k]) * inv, (hi[k] - origin[k]) * inv);
            enter = enter.max(a.min(b));
            leave = leave.min(a.max(b));
        }
        enter <= leave
    }
}
