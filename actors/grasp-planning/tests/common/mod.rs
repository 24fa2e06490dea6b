//! Analytic edge clouds H for the shape tests: the outlines of horizontal cross-sections.

#![allow(dead_code)]

use nalgebra::{Point3, Vector3};
use temper_grasp_planning::GraspPair;

/// The outline of a box's horizontal sections, every `step` in z and along each side; the box
/// stands on the table (z from 0 to 2·half_z), centred at `centre` and turned by `yaw` about z.
/// The samples are point-symmetric about the box's axis, so every point's mirror image is in H.
pub fn box_edges(centre: [f64; 2], half: [f64; 3], yaw: f64, step: f64) -> Vec<Point3<f64>> {
    let (s, c) = yaw.sin_cos();
    let layers = (2.0 * half[2] / step).round() as usize;
    let nx = (2.0 * half[0] / step).round() as usize;
    let ny = (2.0 * half[1] / step).round() as usize;
    let mut outline = Vec::new();
    for k in 0..ny {
        outline.push([half[0], -half[1] + k as f64 * step]);
    }
    for k in 0..nx {
        outline.push([half[0] - k as f64 * step, half[1]]);
    }
    for k in 0..ny {
        outline.push([-half[0], half[1] - k as f64 * step]);
    }
    for k in 0..nx {
        outline.push([-half[0] + k as f64 * step, -half[1]]);
    }
    let mut h = Vec::new();
    for layer in 0..=layers {
        let z = layer as f64 * step;
        for [x, y] in &outline {
            h.push(Point3::new(
                centre[0] + c * x - s * y,
                centre[1] + s * x + c * y,
                z,
            ));
        }
    }
    h
}

/// The circles of a sphere's horizontal sections (`ring` points each, even), every `step` in z
/// from the bottom to the top, poles excluded; the sphere rests on the table at `centre` (x, y).
pub fn sphere_edges(centre: [f64; 2], radius: f64, step: f64, ring: usize) -> Vec<Point3<f64>> {
    let layers = (2.0 * radius / step).round() as usize;
    let mut h = Vec::new();
    for layer in 1..layers {
        let z = layer as f64 * step;
        let r = (radius * radius - (z - radius).powi(2)).sqrt();
        for k in 0..ring {
            let a = std::f64::consts::TAU * k as f64 / ring as f64;
            h.push(Point3::new(
                centre[0] + r * a.cos(),
                centre[1] + r * a.sin(),
                z,
            ));
        }
    }
    h
}

/// The mean of the points (μ of the tests).
pub fn centroid(h: &[Point3<f64>]) -> Point3<f64> {
    let sum: Vector3<f64> = h.iter().map(|p| p.coords).sum();
    Point3::from(sum / h.len() as f64)
}

/// The angular distance of φ from the nearest multiple of 90°, rad.
pub fn off_quarter_turn(phi: f64) -> f64 {
    let q = std::f64::consts::FRAC_PI_2;
    let r = phi.rem_euclid(q);
    r.min(q - r)
}

/// Whether two pairs hold the same two points, in either order.
pub fn same_points(a: &GraspPair, b: &GraspPair) -> bool {
    (a.p1 == b.p1 && a.p2 == b.p2) || (a.p1 == b.p2 && a.p2 == b.p1)
}

/// The circles of a solid of revolution's sections (profile as in `s0_world::ObjectShape::Lathe`),
/// every `step` in z from `step` below the top down to the base, `ring` points each.
pub fn lathe_edges(
    centre: [f64; 2],
    profile: &[(f64, f64)],
    step: f64,
    ring: usize,
) -> Vec<Point3<f64>> {
    let top = profile.last().map_or(0.0, |p| p.0);
    let layers = (top / step).round() as usize;
    let mut h = Vec::new();
    for layer in 0..layers {
        let z = layer as f64 * step;
        let Some(w) = profile.windows(2).find(|w| z >= w[0].0 && z <= w[1].0) else {
            continue;
        };
        let r = w[0].1 + (w[1].1 - w[0].1) * (z - w[0].0) / (w[1].0 - w[0].0);
        for k in 0..ring {
            let a = std::f64::consts::TAU * k as f64 / ring as f64;
            h.push(Point3::new(
                centre[0] + r * a.cos(),
                centre[1] + r * a.sin(),
                z,
            ));
        }
    }
    h
}
