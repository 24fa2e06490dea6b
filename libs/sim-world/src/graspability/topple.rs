//! A pushed object falling over (science §3.9: "failures topple the pin"): a planar rigid-body fall
//! about the support rim, with Coulomb friction at the rim, then an inelastic landing and a
//! rolling settle over the convex chain of its silhouette onto the edge that holds its centre
//! of mass. The plane is the vertical plane of the push; u runs along the push, z up, u = 0 on
//! the centre of mass's vertical line before the fall.
//!
//! Stick phase: rotation about the fixed rim, θ̈ = m·g·ρ_u / (I_c + m·d²). The rim slips when
//! the friction it needs exceeds μ_table·N; it then slides with F = −μ_table·N·sign(v). That
//! slip is why a light pin's centre of mass ends nearer its start than a rolling polygon's.

/// A body seen in the plane of the push.
#[derive(Debug, Clone, PartialEq)]
pub struct Silhouette {
    /// Convex chain from the support rim (first, on z = 0) onward, body (u, z) coordinates, m.
    pub chain: Vec<(f64, f64)>,
    /// Centre of mass, body (u, z), m.
    pub com: (f64, f64),
    /// Mass, kg.
    pub mass: f64,
    /// Moment of inertia about the centre of mass (axis normal to the plane), kg·m².
    pub inertia: f64,
}

/// Where a fallen body comes to rest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rest {
    /// Rotation about the axis ẑ × push (toward the push), rad.
    pub tilt: f64,
    /// Final centre of mass (u along the push from the old centre's vertical, z up), m.
    pub com: (f64, f64),
}

const G: f64 = 9.81;
const DT: f64 = 1e-4;
const MAX_STEPS: usize = 50_000;

/// Rotates body vector (a, b) by `t` toward +u (clockwise in the (u, z) plane).
fn rot(t: f64, (a, b): (f64, f64)) -> (f64, f64) {
    (a * t.cos() + b * t.sin(), -a * t.sin() + b * t.cos())
}

/// The tilt at which the centre of mass passes over the rim: tipping is irreversible beyond it.
pub fn critical_tilt(s: &Silhouette) -> f64 {
    let (pu, pz) = s.chain.first().copied().unwrap_or((0.0, 0.0));
    (pu - s.com.0).atan2(s.com.1 - pz)
}

/// How far a point at body (u, z) moves along +u while the body tilts by `t` about the rim.
pub fn push_travel(s: &Silhouette, point: (f64, f64), t: f64) -> f64 {
    let (pu, pz) = s.chain.first().copied().unwrap_or((0.0, 0.0));
    let rel = (point.0 - pu, point.1 - pz);
    rot(t, rel).0 - rel.0
}

/// The fall from just past the critical tilt with angular rate `omega0`, on a table of friction
/// `mu_table`, and the settle onto a resting edge.
pub fn fall(s: &Silhouette, mu_table: f64, omega0: f64) -> Rest {
    let Some(&p0) = s.chain.first() else {
        return Rest {
            tilt: 0.0,
            com: s.com,
        };
    };
    let c = (s.com.0 - p0.0, s.com.1 - p0.1);
    let (m, ic) = (s.mass, s.inertia);
    let land = s.chain.get(1).map_or(std::f64::consts::FRAC_PI_2, |p1| {
        (p1.1 - p0.1).atan2(p1.0 - p0.0)
    });
    let (mut th, mut om) = (critical_tilt(s) + 1e-3, omega0.max(0.0));
    let (mut xp, mut vp) = (p0.0 - s.com.0, 0.0_f64);
    for _ in 0..MAX_STEPS {
        if th >= land {
            break;
        }
        let (rx, rz) = rot(th, c);
        let stick_acc = m * G * rx / (ic + m * (rx * rx + rz * rz));
        let f_need = m * (rz * stick_acc - rx * om * om);
        let n_stick = m * G - m * (rx * stick_acc + rz * om * om);
        let (acc, ap) = if vp.abs() < 1e-9 && f_need.abs() <= mu_table * n_stick {
            vp = 0.0;
            (stick_acc, 0.0)
        } else {
            let sgn = if vp.abs() >= 1e-9 {
                vp.signum()
            } else {
                -f_need.signum()
            };
            let k = rx + sgn * mu_table * rz;
            let acc = m * k * (G - rz * om * om) / (ic + m * rx * k);
            let n = (m * (G - rx * acc - rz * om * om)).max(0.0);
            (acc, -sgn * mu_table * n / m - rz * acc + rx * om * om)
        };
        om += acc * DT;
        th += om * DT;
        let v_new = vp + ap * DT;
        // Kinetic friction stops the slide; it does not reverse it within a step.
        vp = if vp != 0.0 && v_new.signum() != vp.signum() {
            0.0
        } else {
            v_new
        };
        xp += vp * DT;
    }
    settle(s, xp)
}

/// Rolls the landed body (rim at table u = `xp`) over the chain until an edge holds the
/// centre of mass; each vertex touches the table where the rolled edge lengths put it.
fn settle(s: &Silhouette, xp: f64) -> Rest {
    let mut u_at = xp;
    let mut rest = Rest {
        tilt: 0.0,
        com: s.com,
    };
    for (i, w) in s.chain.windows(2).enumerate() {
        let (a, b) = (w[0], w[1]);
        let tilt = (b.1 - a.1).atan2(b.0 - a.0);
        let len = (b.0 - a.0).hypot(b.1 - a.1);
        let (cu, cz) = rot(tilt, (s.com.0 - a.0, s.com.1 - a.1));
        rest = Rest {
            tilt,
            com: (u_at + cu, cz),
        };
        let last = i + 2 == s.chain.len();
        if cu <= len || last {
            break;
        }
        u_at += len;
    }
    rest
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube() -> Silhouette {
        let (h, m) = (0.025, 0.06);
        Silhouette {
            chain: vec![(h, 0.0), (h, 2.0 * h), (-h, 2.0 * h)],
            com: (0.0, h),
            mass: m,
            inertia: m * (8.0 * h * h) / 12.0,
        }
    }

    #[test]
    fn a_cube_tips_onto_its_next_face() {
        let s = cube();
        assert!((critical_tilt(&s) - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
        let r = fall(&s, 10.0, 0.0);
        assert!((r.tilt - std::f64::consts::FRAC_PI_2).abs() < 1e-9, "{r:?}");
        // No slip: it turns about its edge, so the centre moves one cube width along the push.
        assert!(
            (r.com.0 - 0.05).abs() < 1e-6 && (r.com.1 - 0.025).abs() < 1e-9,
            "{r:?}"
        );
    }

    #[test]
    fn a_slippery_table_keeps_the_centre_of_mass_nearer_its_start() {
        let s = cube();
        let rough = fall(&s, 10.0, 0.0).com.0;
        let slick = fall(&s, 0.05, 0.0).com.0;
        assert!(slick < rough - 0.005, "slick {slick} rough {rough}");
    }

    #[test]
    fn push_travel_grows_with_the_tilt() {
        let s = cube();
        assert_eq!(push_travel(&s, (-0.025, 0.04), 0.0), 0.0);
        assert!(push_travel(&s, (-0.025, 0.04), 0.2) > 0.007);
    }
}
