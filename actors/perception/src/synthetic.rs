//! Test scenes: organized clouds ray-cast analytically (a finite table with boxes and spheres on
//! it) through the Xtion's pinhole model, with optional axial noise and quantisation
//! (science §1.8). Ground truth comes along: which surface each pixel saw, noise-free.

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use temper_protocol::s0_world::{self, CAMERA, Intrinsics, XTION};

use crate::cloud::OrganizedCloud;

/// A solid resting on the table (world frame = table frame, table top at z = 0).
#[derive(Debug, Clone, Copy)]
pub enum Solid {
    /// A box standing on the table, centred at (x, y), turned by `yaw` about z.
    Box {
        x: f64,
        y: f64,
        yaw: f64,
        half: [f64; 3],
    },
    /// A sphere touching the table at (x, y).
    Sphere { x: f64, y: f64, radius: f64 },
    /// An axis-aligned box anywhere (e.g. under the table, past its edge).
    Block { centre: [f64; 3], half: [f64; 3] },
}

/// What a pixel's ray hit first.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hit {
    /// Nothing (or out of range).
    None,
    /// The table top.
    Table,
    /// Solid number `i`.
    Solid(usize),
}

/// A scene and how to render it.
#[derive(Debug, Clone)]
pub struct SceneSpec {
    /// Table top extent in world x and y, m.
    pub table_x: [f64; 2],
    /// Table top extent in world y, m.
    pub table_y: [f64; 2],
    /// Objects on the table.
    pub solids: Vec<Solid>,
    /// Camera → world.
    pub camera: Isometry3<f64>,
    /// Intrinsics.
    pub intrinsics: Intrinsics,
    /// Axial noise (σ of science §1.8) with this seed.
    pub noise_seed: Option<u64>,
    /// Depth quantisation (science §1.8).
    pub quantise: bool,
}

/// The rendered frame and its ground truth.
#[derive(Debug, Clone)]
pub struct Render {
    /// The cloud in the camera frame.
    pub cloud: OrganizedCloud,
    /// What each pixel hit.
    pub hits: Vec<Hit>,
    /// Noise-free hit points, camera frame (NaN where nothing valid was hit).
    pub truth: Vec<Point3<f64>>,
}

/// Camera → world for a camera at `eye` looking at `target`, image "up" towards `up`
/// (optical frame: z forward, x right, y down).
pub fn look_at(eye: [f64; 3], target: [f64; 3], up: Vector3<f64>) -> Isometry3<f64> {
    let eye = Point3::from(eye);
    let z = (Point3::from(target) - eye).normalize();
    let x = z.cross(&up).normalize();
    let y = z.cross(&x);
    let rot = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
    Isometry3::from_parts(
        Translation3::from(eye.coords),
        UnitQuaternion::from_rotation_matrix(&rot),
    )
}

impl SceneSpec {
    /// The S0 rig: the protocol's camera placement and Xtion, a 1 m × 1 m table around the
    /// presentation point, noise-free.
    pub fn s0(solids: Vec<Solid>) -> Self {
        Self {
            table_x: [-0.2, 0.8],
            table_y: [-0.5, 0.5],
            solids,
            camera: look_at(CAMERA.eye, CAMERA.target, Vector3::z()),
            intrinsics: XTION,
            noise_seed: None,
            quantise: false,
        }
    }

    /// Renders the scene.
    pub fn render(&self) -> Render {
        let k = &self.intrinsics;
        let (w, h) = (k.width as usize, k.height as usize);
        let mut rng = ChaCha8Rng::seed_from_u64(self.noise_seed.unwrap_or(0));
        let (mut pts, mut hits, mut truth) = (
            Vec::with_capacity(w * h),
            Vec::with_capacity(w * h),
            Vec::new(),
        );
        let c = self.camera.translation.vector;
        let origin = [c.x, c.y, c.z];
        let m = self.camera.rotation.to_rotation_matrix();
        let rows = [0, 1, 2].map(|r| [m[(r, 0)], m[(r, 1)], m[(r, 2)]]);
        let unit = Normal::new(0.0, 1.0).expect("σ = 1 is valid");
        let solids: Vec<Prepared> = self.solids.iter().map(Solid::prepare).collect();
        for v in 0..h {
            for u in 0..w {
                let d_cam = [(u as f64 - k.cx) / k.fx, (v as f64 - k.cy) / k.fy, 1.0];
                let d = rows.map(|r| dot(&r, &d_cam));
                let (t, hit) = self.cast(&origin, &d, &solids);
                // t is the depth along the optical axis because d_cam.z = 1.
                if hit == Hit::None || t < k.min_range_m || t > k.max_range_m {
                    pts.push([f32::NAN; 3]);
                    hits.push(Hit::None);
                    truth.push(Point3::new(f64::NAN, f64::NAN, f64::NAN));
                    continue;
                }
                let mut z = t;
                if self.noise_seed.is_some() {
                    z += s0_world::axial_noise_sigma(t) * unit.sample(&mut rng);
                }
                if self.quantise {
                    let step = s0_world::depth_step(t);
                    z = (z / step).round() * step;
                }
                pts.push(d_cam.map(|v| (v * z) as f32));
                hits.push(hit);
                truth.push(Point3::from(d_cam.map(|v| v * t)));
            }
        }
        Render {
            cloud: OrganizedCloud::new(w, h, pts).expect("w*h points"),
            hits,
            truth,
        }
    }

    /// Nearest hit along the world ray `o + t·d`.
    fn cast(&self, o: &[f64; 3], d: &[f64; 3], solids: &[Prepared]) -> (f64, Hit) {
        let mut best = (f64::INFINITY, Hit::None);
        if d[2] < 0.0 {
            let t = -o[2] / d[2];
            let (x, y) = (o[0] + d[0] * t, o[1] + d[1] * t);
            if (self.table_x[0]..=self.table_x[1]).contains(&x)
                && (self.table_y[0]..=self.table_y[1]).contains(&y)
            {
                best = (t, Hit::Table);
            }
        }
        for (i, s) in solids.iter().enumerate() {
            if let Some(t) = s.intersect(o, d)
                && t < best.0
            {
                best = (t, Hit::Solid(i));
            }
        }
        best
    }
}

/// A solid ready for ray casting, in plain arrays (debug-build nalgebra is slow per ray).
enum Prepared {
    /// World → box frame as rows of a rotation plus a translation.
    Box {
        rows: [[f64; 3]; 3],
        shift: [f64; 3],
        half: [f64; 3],
    },
    Sphere {
        centre: [f64; 3],
        radius: f64,
    },
}

impl Solid {
    fn prepare(&self) -> Prepared {
        match *self {
            Solid::Box { x, y, yaw, half } => {
                // The box frame: centre at half height, turned by yaw.
                let to_box =
                    Isometry3::new(Vector3::new(x, y, half[2]), Vector3::z() * yaw).inverse();
                let m = to_box.rotation.to_rotation_matrix();
                let rows = [0, 1, 2].map(|r| [m[(r, 0)], m[(r, 1)], m[(r, 2)]]);
                let t = to_box.translation.vector;
                Prepared::Box {
                    rows,
                    shift: [t.x, t.y, t.z],
                    half,
                }
            }
            Solid::Sphere { x, y, radius } => Prepared::Sphere {
                centre: [x, y, radius],
                radius,
            },
            Solid::Block { centre: c, half } => {
                let rows = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
                Prepared::Box {
                    rows,
                    shift: [-c[0], -c[1], -c[2]],
                    half,
                }
            }
        }
    }
}

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl Prepared {
    /// Ray parameter of the first intersection of `o + t·d`, if any.
    fn intersect(&self, o: &[f64; 3], d: &[f64; 3]) -> Option<f64> {
        match self {
            Prepared::Box { rows, shift, half } => {
                let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
                for a in 0..3 {
                    let (ob, db) = (dot(&rows[a], o) + shift[a], dot(&rows[a], d));
                    if db.abs() < 1e-15 {
                        if ob.abs() > half[a] {
                            return None;
                        }
                        continue;
                    }
                    let (ta, tb) = ((-half[a] - ob) / db, (half[a] - ob) / db);
                    t0 = t0.max(ta.min(tb));
                    t1 = t1.min(ta.max(tb));
                }
                (t0 <= t1 && t0 > 0.0).then_some(t0)
            }
            Prepared::Sphere { centre, radius } => {
                let oc = [o[0] - centre[0], o[1] - centre[1], o[2] - centre[2]];
                let (a, b, c) = (
                    dot(d, d),
                    2.0 * dot(&oc, d),
                    dot(&oc, &oc) - radius * radius,
                );
                let disc = b * b - 4.0 * a * c;
                (disc >= 0.0)
                    .then(|| (-b - disc.sqrt()) / (2.0 * a))
                    .filter(|&t| t > 0.0)
            }
        }
    }
}

/// The true table plane in the camera frame, normal towards the camera.
pub fn true_plane(camera: &Isometry3<f64>) -> crate::ransac::Plane {
    let world_to_cam = camera.inverse();
    let normal = world_to_cam.rotation * Vector3::z();
    let on_table = world_to_cam * Point3::origin();
    crate::ransac::Plane {
        normal,
        d: -normal.dot(&on_table.coords),
    }
    .facing_camera()
}

/// Centroid (camera frame) of the noise-free points of solid `i` higher than `min_height`
/// above the table: what a cluster can contain once the table inliers are removed.
pub fn visible_centroid(
    r: &Render,
    camera: &Isometry3<f64>,
    i: usize,
    min_height: f64,
) -> (Point3<f64>, usize) {
    let mut sum = Vector3::zeros();
    let mut n = 0;
    for (p, hit) in r.truth.iter().zip(&r.hits) {
        if *hit == Hit::Solid(i) && (camera * p).z > min_height {
            sum += p.coords;
            n += 1;
        }
    }
    (Point3::from(sum / n.max(1) as f64), n)
}
