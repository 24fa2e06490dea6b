//! The pin as a solid of revolution about its z axis, from `temper_protocol::s0_world::PIN_PROFILE`
//! ((height, radius) pairs, bottom to top): the radius and slope at a height, the smooth outward
//! normal used for contact reasoning, the triangle mesh of revolution used for ray casting (the
//! pin is not convex: its neck), and the convex chain of its silhouette used when it topples.

use nalgebra::{Point3, Vector3};

/// Radius and slope dr/dh of the profile at height `h` (linear between the profile points);
/// None outside the profile's height range or for a profile of fewer than two points.
pub fn radius_at(profile: &[(f64, f64)], h: f64) -> Option<(f64, f64)> {
    profile
        .windows(2)
        .find(|w| h >= w[0].0 && h <= w[1].0)
        .map(|w| {
            let (h0, r0) = w[0];
            let (h1, r1) = w[1];
            let slope = (r1 - r0) / (h1 - h0);
            (r0 + slope * (h - h0), slope)
        })
}

/// The outward unit normal of the lathe at a surface point given in its own frame: the base
/// disc (−z), the top disc (+z), or the side, whose normal is (radial, −dr/dh) normalised.
pub fn normal_at(profile: &[(f64, f64)], p: &Point3<f64>) -> Vector3<f64> {
    const EPS: f64 = 2e-4;
    let (top_h, top_r) = profile.last().copied().unwrap_or((0.0, 0.0));
    let rho = p.x.hypot(p.y);
    if p.z <= EPS && rho < profile.first().map_or(0.0, |q| q.1) - EPS {
        return -Vector3::z();
    }
    if p.z >= top_h - EPS && rho < top_r - EPS {
        return Vector3::z();
    }
    let radial = if rho > 1e-12 {
        Vector3::new(p.x / rho, p.y / rho, 0.0)
    } else {
        Vector3::x()
    };
    let slope = radius_at(profile, p.z.clamp(0.0, top_h)).map_or(0.0, |(_, s)| s);
    (radial - Vector3::z() * slope).normalize()
}

/// The closed triangle mesh of revolution (`segments` around), counter-clockwise from outside,
/// with a centre vertex closing the base and the top.
pub fn mesh(profile: &[(f64, f64)], segments: u32) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
    let rings = profile.len() as u32;
    let mut v = Vec::with_capacity((rings * segments + 2) as usize);
    for &(h, r) in profile {
        for j in 0..segments {
            let a = std::f64::consts::TAU * f64::from(j) / f64::from(segments);
            v.push(Point3::new(r * a.cos(), r * a.sin(), h));
        }
    }
    let bottom = v.len() as u32;
    v.push(Point3::origin());
    let top = v.len() as u32;
    v.push(Point3::new(0.0, 0.0, profile.last().map_or(0.0, |p| p.0)));
    let at = |ring: u32, j: u32| ring * segments + (j % segments);
    let mut t = Vec::with_capacity((2 * segments * rings) as usize);
    for j in 0..segments {
        for i in 0..rings.saturating_sub(1) {
            t.push([at(i, j), at(i, j + 1), at(i + 1, j + 1)]);
            t.push([at(i, j), at(i + 1, j + 1), at(i + 1, j)]);
        }
        t.push([bottom, at(0, j + 1), at(0, j)]);
        t.push([top, at(rings - 1, j), at(rings - 1, j + 1)]);
    }
    (v, t)
}

/// The right-hand convex chain of the silhouette in (u = radius, z = height) from the base rim
/// up to the top rim, then across the top to (−r_top, h_top): the edges the pin can rest on
/// when it falls toward +u (science §3.10: toppled pins lie on their side).
pub fn silhouette_chain(profile: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut hull: Vec<(f64, f64)> = Vec::with_capacity(profile.len() + 1);
    for &(h, r) in profile {
        // Upper hull of r over h (monotone chain): drop points that make a left turn.
        while hull.len() >= 2 {
            let (a, b) = (hull[hull.len() - 2], hull[hull.len() - 1]);
            let cross = (b.1 - a.1) * (r - a.0) - (b.0 - a.0) * (h - a.1);
            if cross >= 0.0 {
                hull.pop();
            } else {
                break;
            }
        }
        hull.push((r, h));
    }
    if let Some(&(r, h)) = hull.last() {
        hull.push((-r, h));
    }
    hull
}

/// Moment of inertia about a horizontal axis through the centre of mass at `com_h`, for a
/// uniform solid of this profile scaled to `mass`, kg·m² (slices of π r² dh).
pub fn transverse_inertia(profile: &[(f64, f64)], mass: f64, com_h: f64) -> f64 {
    let top = profile.last().map_or(0.0, |p| p.0);
    let n = 400;
    let dh = top / f64::from(n);
    let (mut vol, mut i) = (0.0, 0.0);
    for k in 0..n {
        let h = (f64::from(k) + 0.5) * dh;
        let r = radius_at(profile, h).map_or(0.0, |(r, _)| r);
        let dv = std::f64::consts::PI * r * r * dh;
        vol += dv;
        i += dv * (r * r / 4.0 + (h - com_h).powi(2));
    }
    if vol > 0.0 { i * mass / vol } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use temper_protocol::s0_world::PIN_PROFILE;

    #[test]
    fn radius_and_slope_interpolate_the_profile() {
        let (r, s) = radius_at(PIN_PROFILE, 0.045).expect("inside");
        assert!(
            (r - 0.019).abs() < 1e-12 && (s + 0.2).abs() < 1e-12,
            "{r} {s}"
        );
        assert!(radius_at(PIN_PROFILE, 0.2).is_none());
    }

    #[test]
    fn the_side_normal_tilts_with_the_profile() {
        // Above the belly the radius shrinks (slope −0.2): the normal points up by atan(0.2).
        let n = normal_at(PIN_PROFILE, &Point3::new(0.019, 0.0, 0.045));
        assert!(
            (n.z - 0.2 / (1.0f64 + 0.04).sqrt()).abs() < 1e-9 && n.x > 0.9,
            "{n}"
        );
        assert_eq!(
            normal_at(PIN_PROFILE, &Point3::new(0.0, 0.0, 0.12)),
            Vector3::z()
        );
    }

    #[test]
    fn the_chain_is_convex_and_skips_the_neck() {
        let c = silhouette_chain(PIN_PROFILE);
        assert_eq!(c.first(), Some(&(0.011, 0.0)));
        assert!(
            !c.iter().any(|p| p.1 == 0.080 || p.1 == 0.060),
            "neck and waist are not on the hull: {c:?}"
        );
        assert!(c.contains(&(0.021, 0.035)) && c.contains(&(0.011, 0.108)));
    }

    #[test]
    fn the_mesh_closes_every_ring() {
        let (v, t) = mesh(PIN_PROFILE, 16);
        assert_eq!(v.len(), 8 * 16 + 2);
        assert_eq!(t.len(), 16 * (2 * 7 + 2));
        assert!(t.iter().flatten().all(|&i| (i as usize) < v.len()));
    }
}
