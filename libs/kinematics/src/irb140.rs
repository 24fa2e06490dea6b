//! The ABB IRB 140 of S1's rig: its six joints and their limits, forward kinematics, and the
//! closed-form inverse kinematics of an arm with a spherical wrist (`docs/irb140.md` derives
//! both).
//!
//! Frames: the base frame at the foot of axis 1 (z up along axis 1, x forward at axis 1 = 0);
//! the **flange frame** at the centre of the tool flange, its z axis out of the flange (the
//! approach direction of a tool mounted there). At every joint 0 the upper arm stands straight
//! up, the forearm points forward, and the flange faces forward at (0.515, 0, 0.712) m: ABB's
//! calibration pose. Every joint turns the way ABB's axis does (positive axis 1 turns the arm
//! counter-clockwise seen from above; positive axes 2, 3 and 5 tip the arm, forearm and flange
//! forward and down).
//!
//! The lengths are the IRB 140's (Almaged and Ismael, *Forward and inverse kinematics analysis
//! and validation of the ABB IRB 140 industrial robot*, JMET 9(2), 2017, from ABB's product
//! specification): base to axis 2 352 mm up and 70 mm forward, upper arm 360 mm, forearm to the
//! wrist centre 380 mm, wrist centre to flange 65 mm. The joint ranges are the product
//! specification's.

use nalgebra::{Isometry3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

/// Joints of the arm.
pub const JOINT_COUNT: usize = 6;

/// A joint configuration, rad, axis 1 first.
pub type Joints = [f64; JOINT_COUNT];

/// ABB's names of the joints.
pub const JOINT_NAMES: [&str; JOINT_COUNT] =
    ["axis 1", "axis 2", "axis 3", "axis 4", "axis 5", "axis 6"];

const DEG: f64 = std::f64::consts::PI / 180.0;

/// The joint ranges `[min, max]`, rad: ±180°, −90°..+110°, −230°..+50°, ±200°, ±115°, ±400°.
pub const JOINT_LIMITS: [[f64; 2]; JOINT_COUNT] = [
    [-180.0 * DEG, 180.0 * DEG],
    [-90.0 * DEG, 110.0 * DEG],
    [-230.0 * DEG, 50.0 * DEG],
    [-200.0 * DEG, 200.0 * DEG],
    [-115.0 * DEG, 115.0 * DEG],
    [-400.0 * DEG, 400.0 * DEG],
];

/// Axis 2 above the base, m.
pub const SHOULDER_HEIGHT_M: f64 = 0.352;
/// Axis 2 ahead of axis 1, m.
pub const SHOULDER_OFFSET_M: f64 = 0.070;
/// Axis 2 to axis 3, m.
pub const UPPER_ARM_M: f64 = 0.360;
/// Axis 3 to the wrist centre (where axes 4, 5 and 6 meet), m.
pub const FOREARM_M: f64 = 0.380;
/// The wrist centre to the flange, m.
pub const FLANGE_M: f64 = 0.065;

/// One link of the standard Denavit–Hartenberg chain: the joint turns `theta + offset` about
/// z, then the link moves `d` along z and `a` along the new x, and twists `alpha` about it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DhLink {
    /// Along x, m.
    pub a: f64,
    /// About x, rad.
    pub alpha: f64,
    /// Along z, m.
    pub d: f64,
    /// Added to the joint angle, rad.
    pub offset: f64,
}

/// One row of the table: a, alpha, d, offset.
const fn dh(a: f64, alpha: f64, d: f64, offset: f64) -> DhLink {
    DhLink {
        a,
        alpha,
        d,
        offset,
    }
}

const H: f64 = std::f64::consts::FRAC_PI_2;

/// The chain, axis 1 first (`docs/irb140.md`).
pub const DH: [DhLink; JOINT_COUNT] = [
    dh(SHOULDER_OFFSET_M, -H, SHOULDER_HEIGHT_M, 0.0),
    dh(UPPER_ARM_M, 0.0, 0.0, -H),
    dh(0.0, -H, 0.0, 0.0),
    dh(0.0, H, FOREARM_M, 0.0),
    dh(0.0, -H, 0.0, 0.0),
    dh(0.0, 0.0, FLANGE_M, 0.0),
];

fn link(l: &DhLink, theta: f64) -> Isometry3<f64> {
    let turn = Isometry3::from_parts(
        Translation3::new(0.0, 0.0, l.d),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta + l.offset),
    );
    let twist = Isometry3::from_parts(
        Translation3::new(l.a, 0.0, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), l.alpha),
    );
    turn * twist
}

/// The frames after the first `n` joints at `q`.
fn frames(q: &Joints, n: usize) -> Isometry3<f64> {
    DH.iter()
        .zip(q)
        .take(n)
        .fold(Isometry3::identity(), |t, (l, &theta)| t * link(l, theta))
}

/// The flange's pose in the base frame at `q`.
pub fn fk(q: &Joints) -> Isometry3<f64> {
    frames(q, JOINT_COUNT)
}

/// The wrist centre (where axes 4, 5 and 6 meet) in the base frame at `q`.
pub fn wrist_centre(q: &Joints) -> Point3<f64> {
    frames(q, 4) * Point3::origin()
}

/// Why a joint configuration is refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LimitError {
    /// A joint angle that is NaN or infinite.
    #[error("{joint} is not finite ({value})")]
    NonFinite {
        /// ABB's name of the joint.
        joint: &'static str,
        /// Its value.
        value: f64,
    },
    /// A joint beyond its range.
    #[error("{joint} at {value_deg:.2}° is outside its range {min_deg:.0}°..{max_deg:.0}°")]
    OutOfRange {
        /// ABB's name of the joint.
        joint: &'static str,
        /// Its value, °.
        value_deg: f64,
        /// The range's lower end, °.
        min_deg: f64,
        /// The range's upper end, °.
        max_deg: f64,
    },
}

/// Checks every joint against [`JOINT_LIMITS`]; the first one outside is named.
pub fn check_limits(q: &Joints) -> Result<(), LimitError> {
    for ((&value, [min, max]), joint) in q.iter().zip(JOINT_LIMITS).zip(JOINT_NAMES) {
        if !value.is_finite() {
            return Err(LimitError::NonFinite { joint, value });
        }
        if value < min || value > max {
            return Err(LimitError::OutOfRange {
                joint,
                value_deg: value / DEG,
                min_deg: min / DEG,
                max_deg: max / DEG,
            });
        }
    }
    Ok(())
}

/// Why a flange pose has no joint configuration.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IkError {
    /// The pose has a NaN or infinite component.
    #[error("the target pose is not finite")]
    NonFinite,
    /// The wrist centre the pose needs is farther from axis 2 than upper arm + forearm, or
    /// nearer than their difference.
    #[error(
        "unreachable: the wrist centre is {distance_m:.3} m from axis 2; the arm reaches {min_m:.3}..{max_m:.3} m"
    )]
    Unreachable {
        /// Distance of the wrist centre from axis 2, m.
        distance_m: f64,
        /// The nearest it reaches, m.
        min_m: f64,
        /// The farthest, m.
        max_m: f64,
    },
    /// Every configuration that reaches the pose has a joint beyond its range.
    #[error("every configuration reaching the pose is outside the joint ranges: {0}")]
    OutsideLimits(LimitError),
}

/// Below this sine of axis 5, the wrist is singular: axes 4 and 6 line up, and only their sum
/// is determined (axis 4 keeps the seed's angle).
const WRIST_SINGULAR: f64 = 1e-9;

/// Every joint configuration within the ranges that puts the flange at `pose`: up to eight
/// branches (axis 1 ahead or behind, elbow up or down, wrist flipped or not), each with the
/// multiples of a turn that axes 4 and 6 allow. `seed` chooses axis 4 at a wrist singularity.
pub fn ik_all(pose: &Isometry3<f64>, seed: &Joints) -> Result<Vec<Joints>, IkError> {
    let m = pose.to_homogeneous();
    if m.iter().any(|v| !v.is_finite()) {
        return Err(IkError::NonFinite);
    }
    let approach = pose.rotation * Vector3::z();
    let wc = pose.translation.vector - FLANGE_M * approach;
    let rho = wc.x.hypot(wc.y);
    let phi = wc.y.atan2(wc.x);
    let h = wc.z - SHOULDER_HEIGHT_M;
    let (min_m, max_m) = (FOREARM_M - UPPER_ARM_M, UPPER_ARM_M + FOREARM_M);
    let mut found = Vec::new();
    let mut first_refusal = None;
    let mut reached = false;
    for (q1, r) in [
        (phi, rho - SHOULDER_OFFSET_M),
        (phi + std::f64::consts::PI, -rho - SHOULDER_OFFSET_M),
    ] {
        let l = r.hypot(h);
        if l > max_m + 1e-12 || l < min_m - 1e-12 {
            continue;
        }
        reached = true;
        // |wc − shoulder|² = a2² + d4² − 2·a2·d4·sin q3.
        let s3 = ((UPPER_ARM_M.powi(2) + FOREARM_M.powi(2) - l * l)
            / (2.0 * UPPER_ARM_M * FOREARM_M))
            .clamp(-1.0, 1.0);
        let a3 = s3.asin();
        for q3 in [a3, std::f64::consts::PI - a3] {
            // The wrist centre relative to axis 2, (forward, up), is the upper arm and forearm
            // at q3 turned by q2 (an angle measured from up towards forward).
            let (fx, fz) = (FOREARM_M * q3.cos(), UPPER_ARM_M - FOREARM_M * q3.sin());
            let q2 = r.atan2(h) - fx.atan2(fz);
            let arm = [q1, q2, q3, 0.0, 0.0, 0.0];
            let r03 = frames(&arm, 3).rotation.to_rotation_matrix();
            let r36 = r03.inverse() * pose.rotation.to_rotation_matrix();
            for wrist in wrist_solutions(&r36, seed[3]) {
                let q = [q1, q2, q3, wrist[0], wrist[1], wrist[2]];
                for c in turns_within_limits(&q) {
                    match check_limits(&c) {
                        Ok(()) => found.push(c),
                        Err(e) => {
                            first_refusal.get_or_insert(e);
                        }
                    }
                }
            }
        }
    }
    if !reached {
        let l = (rho - SHOULDER_OFFSET_M).hypot(h);
        return Err(IkError::Unreachable {
            distance_m: l,
            min_m,
            max_m,
        });
    }
    match (found.is_empty(), first_refusal) {
        (true, Some(refused)) => Err(IkError::OutsideLimits(refused)),
        _ => Ok(found),
    }
}

/// Axes 4, 5 and 6 from the wrist's rotation (frame 3 to the flange). The links twist
/// +90° and −90°, so the wrist is `Rz(q4)·Ry(−q5)·Rz(q6)`: two branches, q5 ≥ 0 and its flip.
fn wrist_solutions(r36: &Rotation3<f64>, seed4: f64) -> Vec<[f64; 3]> {
    let r = r36.matrix();
    let s5 = r[(0, 2)].hypot(r[(1, 2)]);
    if s5 < WRIST_SINGULAR {
        // Axes 4 and 6 about one line: q4 + q6 at q5 = 0, or q4 − q6 at q5 = π (beyond axis
        // 5's range, so refused by it).
        if r[(2, 2)] > 0.0 {
            let sum = r[(1, 0)].atan2(r[(0, 0)]);
            return vec![[seed4, 0.0, sum - seed4]];
        }
        let difference = (-r[(1, 0)]).atan2(-r[(0, 0)]);
        return vec![[seed4, std::f64::consts::PI, seed4 - difference]];
    }
    let q5 = s5.atan2(r[(2, 2)]);
    let q4 = (-r[(1, 2)]).atan2(-r[(0, 2)]);
    let q6 = (-r[(2, 1)]).atan2(r[(2, 0)]);
    let pi = std::f64::consts::PI;
    vec![[q4, q5, q6], [q4 + pi, -q5, q6 + pi]]
}

/// `q` with each joint moved by whole turns, every combination that lies within the ranges
/// (axes 4 and 6 span more than a turn); `q` itself, wrapped, when none does.
fn turns_within_limits(q: &Joints) -> Vec<Joints> {
    let tau = std::f64::consts::TAU;
    let mut options: Vec<Vec<f64>> = Vec::with_capacity(JOINT_COUNT);
    for (&v, [min, max]) in q.iter().zip(JOINT_LIMITS) {
        let base = v.rem_euclid(tau);
        let lowest = ((min - base) / tau).ceil() as i32;
        let highest = ((max - base) / tau).floor() as i32;
        let mut o: Vec<f64> = (lowest..=highest)
            .map(|k| base + f64::from(k) * tau)
            .collect();
        if o.is_empty() {
            o.push(
                base - if base > std::f64::consts::PI {
                    tau
                } else {
                    0.0
                },
            );
        }
        options.push(o);
    }
    let mut out = vec![[0.0; JOINT_COUNT]];
    for (i, o) in options.iter().enumerate() {
        out = out
            .into_iter()
            .flat_map(|c| {
                o.iter().map(move |&v| {
                    let mut c = c;
                    c[i] = v;
                    c
                })
            })
            .collect();
    }
    out
}

/// The joint configuration nearest `seed` (the largest joint move smallest) that puts the
/// flange at `pose`, within the ranges.
pub fn ik(pose: &Isometry3<f64>, seed: &Joints) -> Result<Joints, IkError> {
    let largest_move = |q: &Joints| {
        q.iter()
            .zip(seed)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    };
    let all = ik_all(pose, seed)?;
    Ok(all
        .into_iter()
        .min_by(|a, b| largest_move(a).total_cmp(&largest_move(b)))
        .expect("ik_all returns at least one"))
}

/// The flange pose that puts a tool point `tcp_m` (flange frame, m) at `point_m` (base frame)
/// with the tool pointing straight down: the flange's z along the base's −z, its x along the
/// base's x (a half turn about x).
pub fn tool_down(point_m: [f64; 3], tcp_m: [f64; 3]) -> Isometry3<f64> {
    let rotation = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let flange = Vector3::from(point_m) - rotation * Vector3::from(tcp_m);
    Isometry3::from_parts(Translation3::from(flange), rotation)
}

/// Where the tool point `tcp_m` (flange frame, m) is in the base frame at `q`.
pub fn tool_point(q: &Joints, tcp_m: [f64; 3]) -> [f64; 3] {
    let p = fk(q) * Point3::from(tcp_m);
    [p.x, p.y, p.z]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &Isometry3<f64>, b: &Isometry3<f64>, tol: f64) -> bool {
        (a.translation.vector - b.translation.vector).norm() < tol
            && a.rotation.angle_to(&b.rotation) < tol
    }

    #[test]
    fn the_calibration_pose_puts_the_flange_ahead_at_shoulder_plus_upper_arm_height() {
        let t = fk(&[0.0; 6]);
        let p = t.translation.vector;
        assert!((p - Vector3::new(0.515, 0.0, 0.712)).norm() < 1e-12, "{p}");
        // The flange faces forward.
        assert!((t.rotation * Vector3::z() - Vector3::x()).norm() < 1e-12);
        let wc = wrist_centre(&[0.0; 6]);
        assert!((wc.coords - Vector3::new(0.450, 0.0, 0.712)).norm() < 1e-12);
    }

    #[test]
    fn each_axis_turns_the_way_abbs_does() {
        let wc = |q: Joints| wrist_centre(&q).coords;
        // Axis 1 positive: counter-clockwise seen from above.
        assert!(wc([0.3, 0.0, 0.0, 0.0, 0.0, 0.0]).y > 0.0);
        // Axis 2 at +90°: the upper arm lies forward, the forearm points down.
        let w = wc([0.0, 90.0 * DEG, 0.0, 0.0, 0.0, 0.0]);
        assert!(
            (w - Vector3::new(0.43, 0.0, 0.352 - 0.38)).norm() < 1e-12,
            "{w}"
        );
        // Axis 3 positive: the forearm tips down.
        assert!(wc([0.0, 0.0, 0.2, 0.0, 0.0, 0.0]).z < 0.712);
        // Axis 5 positive: the flange tips down.
        let down = fk(&[0.0, 0.0, 0.0, 0.0, 0.3, 0.0]).rotation * Vector3::z();
        assert!(down.z < 0.0 && down.y.abs() < 1e-12, "{down}");
    }

    /// A deterministic spread of configurations within the ranges (a Weyl sequence).
    fn configurations(n: usize) -> Vec<Joints> {
        let steps = [
            0.754_877_666,
            0.569_840_291,
            0.430_159_709,
            0.324_717_957,
            0.245_122_334,
            0.185_037_5,
        ];
        (1..=n)
            .map(|k| {
                let mut q = [0.0; 6];
                for ((v, step), [min, max]) in q.iter_mut().zip(steps).zip(JOINT_LIMITS) {
                    let u = (k as f64 * step).fract();
                    // Clear of the ends by a degree, and of the wrist singularity.
                    *v = min + DEG + u * (max - min - 2.0 * DEG);
                }
                if q[4].abs() < 2.0 * DEG {
                    q[4] = 2.0 * DEG;
                }
                q
            })
            .collect()
    }

    #[test]
    fn inverse_kinematics_round_trips_every_configuration_it_is_seeded_near() {
        for q in configurations(500) {
            let pose = fk(&q);
            let all = ik_all(&pose, &q).unwrap();
            for c in &all {
                assert!(close(&fk(c), &pose, 1e-9), "{q:?} → {c:?}");
                check_limits(c).unwrap();
            }
            // Seeded at the configuration itself, it is among them and the one chosen.
            let back = ik(&pose, &q).unwrap();
            let moved = back
                .iter()
                .zip(&q)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(moved < 1e-7, "{q:?} came back as {back:?}");
        }
    }

    #[test]
    fn a_singular_wrist_keeps_the_seeds_axis_4() {
        let q = [0.2, 0.3, -0.4, 0.5, 0.0, -0.1];
        let pose = fk(&q);
        let seed = [0.2, 0.3, -0.4, 1.0, 0.0, 0.0];
        let back = ik(&pose, &seed).unwrap();
        assert!(close(&fk(&back), &pose, 1e-9));
        assert!(
            (back[3] - 1.0).abs() < 1e-12 && back[4].abs() < 1e-12,
            "{back:?}"
        );
    }

    #[test]
    fn beyond_reach_and_beyond_the_ranges_are_refused_by_name() {
        let far = Isometry3::translation(2.0, 0.0, 0.5);
        let e = ik(&far, &[0.0; 6]).unwrap_err();
        assert!(matches!(e, IkError::Unreachable { .. }), "{e}");
        assert!(
            e.to_string().contains("the arm reaches 0.020..0.740 m"),
            "{e}"
        );
        let nan = Isometry3::translation(f64::NAN, 0.0, 0.5);
        assert_eq!(ik(&nan, &[0.0; 6]), Err(IkError::NonFinite));
        // The wrist centre 3 cm ahead of axis 2: the forearm would fold onto the upper arm,
        // axis 3 at about 90°, beyond its +50°.
        let folded = Isometry3::from_parts(
            Translation3::new(0.10 + FLANGE_M, 0.0, SHOULDER_HEIGHT_M),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_2),
        );
        let e = ik(&folded, &[0.0; 6]).unwrap_err();
        assert!(matches!(e, IkError::OutsideLimits(_)), "{e}");
        assert!(e.to_string().contains("outside its range"), "{e}");
        let e = check_limits(&[0.0, 0.0, 60.0 * DEG, 0.0, 0.0, 0.0]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "axis 3 at 60.00° is outside its range -230°..50°"
        );
        let e = check_limits(&[0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0]).unwrap_err();
        assert!(e.to_string().starts_with("axis 2 is not finite"), "{e}");
    }

    #[test]
    fn a_tool_pointing_down_reaches_the_table_and_comes_back_through_fk() {
        let tcp = [0.0, 0.0, 0.15];
        let seed = [0.0, 0.0, 0.0, 0.0, H, 0.0];
        for point in [
            [0.5, 0.0, 0.02],
            [0.35, 0.0, 0.5],
            [0.3, -0.35, 0.4],
            [0.75, 0.0, 0.0],
        ] {
            let q = ik(&tool_down(point, tcp), &seed).unwrap();
            let back = tool_point(&q, tcp);
            for (a, b) in back.iter().zip(point) {
                assert!((a - b).abs() < 1e-9, "{point:?} -> {back:?}");
            }
            // Pointing down: the flange's z is the base's −z.
            let z = fk(&q).rotation * Vector3::z();
            assert!((z.z + 1.0).abs() < 1e-9, "{z:?}");
        }
    }
}
