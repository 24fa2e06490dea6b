//! The Cyton Veta's inverse kinematics: damped least squares on the 6-D pose error, from the
//! caller's seed and then from fixed restart postures, after a geometric reach check.

use std::f64::consts::PI;

use nalgebra::{Isometry3, Point3, SMatrix, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use super::chain::{FOREARM_M, HAND_M, REACH_M, UPPER_ARM_M, fk, jacobian, shoulder};
use super::limits::{JOINT_COUNT, JOINT_LIMITS, JOINT_NAMES, Joints, clamp};

/// \[I\] A ready pose, bent over the table in front of the base: the default IK seed.
pub const READY: Joints = [0.0, 0.6, 0.0, -1.2, 0.0, -1.2, 0.0];

/// \[I\] The postures of joints 1–6 that IK restarts from, each with shoulder_roll turned
/// towards the target (fixed, so restarts are deterministic).
pub const IK_POSTURES: [[f64; 6]; 6] = [
    [0.6, 0.0, -1.2, 0.0, -1.2, 0.0],
    [0.2, 0.0, -1.4, 0.0, -1.4, 0.0],
    [1.0, 0.0, -0.6, 0.0, -1.0, 0.0],
    [0.6, 1.5, -1.0, -1.5, -1.0, 0.0],
    [-0.6, 0.0, 1.2, 0.0, 1.2, 0.0],
    [0.4, -1.5, -1.2, 1.5, 0.8, 0.5],
];

/// How far pose `b` is from pose `a`: (position error m, orientation error rad).
pub fn pose_error(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    (
        (a.translation.vector - b.translation.vector).norm(),
        a.rotation.angle_to(&b.rotation),
    )
}

/// Settings of [`ik`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IkOptions {
    /// \[I\] Damping λ of the least-squares step (m or rad).
    pub damping: f64,
    /// \[I\] Largest change of any joint in one iteration, rad.
    pub max_step_rad: f64,
    /// \[I\] Iterations per start.
    pub max_iterations: u32,
    /// \[I\] Accepted tool position error, m.
    pub position_tolerance_m: f64,
    /// \[I\] Accepted tool orientation error, rad (1°).
    pub orientation_tolerance_rad: f64,
    /// Whether to restart from the [`IK_POSTURES`] when the caller's seed does not converge.
    pub restarts: bool,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            damping: 0.05,
            max_step_rad: 0.2,
            max_iterations: 200,
            position_tolerance_m: 1e-3,
            orientation_tolerance_rad: 1f64.to_radians(),
            restarts: true,
        }
    }
}

impl IkOptions {
    /// Why these options cannot be used (a value not finite or not positive), if so.
    pub fn problem(&self) -> Option<String> {
        let fields = [
            ("damping", self.damping),
            ("max_step_rad", self.max_step_rad),
            ("position_tolerance_m", self.position_tolerance_m),
            ("orientation_tolerance_rad", self.orientation_tolerance_rad),
            ("max_iterations", f64::from(self.max_iterations)),
        ];
        fields
            .iter()
            .find(|(_, v)| !(v.is_finite() && *v > 0.0))
            .map(|(name, v)| format!("`{name}` = {v} must be a positive number"))
    }
}

/// Why [`ik`] found no configuration.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IkError {
    /// The target pose or the seed has a NaN or infinite component.
    #[error("the IK {0} is not finite")]
    NonFinite(&'static str),
    /// The options are unusable.
    #[error("unusable IK options: {0}")]
    InvalidOptions(String),
    /// The tool point lies beyond the arm's reach.
    #[error(
        "unreachable: the tool point is {distance_m:.3} m from the shoulder, beyond the reach of {reach_m:.3} m"
    )]
    BeyondReach {
        /// Distance of the target tool point from the shoulder, m.
        distance_m: f64,
        /// [`REACH_M`].
        reach_m: f64,
    },
    /// The wrist centre that the target orientation needs lies beyond upper arm + forearm.
    #[error(
        "unreachable in this orientation: the wrist centre is {distance_m:.3} m from the shoulder, beyond upper arm + forearm {reach_m:.3} m"
    )]
    WristBeyondReach {
        /// Distance of the wrist centre from the shoulder, m.
        distance_m: f64,
        /// [`UPPER_ARM_M`] + [`FOREARM_M`].
        reach_m: f64,
    },
    /// The wrist centre is so close to the shoulder that the elbow would bend past its limit.
    #[error(
        "joint limits: the wrist centre is {distance_m:.3} m from the shoulder, closer than the {min_m:.3} m elbow_pitch's limits allow"
    )]
    TooClose {
        /// Distance of the wrist centre from the shoulder, m.
        distance_m: f64,
        /// The closest the elbow's limits allow, m.
        min_m: f64,
    },
    /// Every start ended against a joint limit short of the target.
    #[error("joint limits: {joint} stops at {limit:.3} rad; best of {starts} starts is {:.1} mm and {:.2}° off", .position_error_m * 1e3, .orientation_error_rad.to_degrees())]
    JointLimit {
        /// The first joint at a limit in the best attempt.
        joint: &'static str,
        /// That limit, rad.
        limit: f64,
        /// Starts tried.
        starts: usize,
        /// Best tool position error, m.
        position_error_m: f64,
        /// Best tool orientation error, rad.
        orientation_error_rad: f64,
    },
    /// No start converged, and the best one was not held by a limit.
    #[error("no convergence: best of {starts} starts is {:.1} mm and {:.2}° off", .position_error_m * 1e3, .orientation_error_rad.to_degrees())]
    NoConvergence {
        /// Starts tried.
        starts: usize,
        /// Best tool position error, m.
        position_error_m: f64,
        /// Best tool orientation error, rad.
        orientation_error_rad: f64,
    },
}

/// One damped-least-squares descent from `start`; returns the end and its errors.
fn descend(target: &Isometry3<f64>, start: &Joints, o: &IkOptions) -> (Joints, f64, f64) {
    let mut q = clamp(start);
    let lambda2 = o.damping * o.damping;
    for _ in 0..o.max_iterations {
        let pose = fk(&q);
        let (ep, eo) = pose_error(target, &pose);
        if ep <= o.position_tolerance_m && eo <= o.orientation_tolerance_rad {
            break;
        }
        let dp = target.translation.vector - pose.translation.vector;
        let dr = (target.rotation * pose.rotation.inverse()).scaled_axis();
        let e = Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z);
        let mut j = jacobian(&q);
        let mut dq = dls_step(&j, &e, lambda2);
        // A joint at a limit that the step pushes further out takes no part: drop its column
        // and solve again, so the other joints do the work instead of stalling.
        let mut blocked = false;
        for i in 0..JOINT_COUNT {
            let [lo, hi] = JOINT_LIMITS[i];
            if (q[i] <= lo && dq[i] < 0.0) || (q[i] >= hi && dq[i] > 0.0) {
                j.column_mut(i).fill(0.0);
                blocked = true;
            }
        }
        if blocked {
            dq = dls_step(&j, &e, lambda2);
        }
        if dq.iter().any(|v| !v.is_finite()) {
            break;
        }
        let scale = (o.max_step_rad / dq.amax()).min(1.0);
        q = clamp(&std::array::from_fn(|i| q[i] + scale * dq[i]));
    }
    let (ep, eo) = pose_error(target, &fk(&q));
    (q, ep, eo)
}

/// Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e.
fn dls_step(
    j: &SMatrix<f64, 6, JOINT_COUNT>,
    e: &Vector6<f64>,
    lambda2: f64,
) -> SMatrix<f64, JOINT_COUNT, 1> {
    let a = j * j.transpose() + nalgebra::Matrix6::identity() * lambda2;
    match a.cholesky() {
        Some(c) => j.transpose() * c.solve(e),
        None => SMatrix::<f64, JOINT_COUNT, 1>::from_element(f64::NAN),
    }
}

/// Refuses targets that no configuration can reach, by geometry alone.
fn check_reach(target: &Isometry3<f64>) -> Result<(), IkError> {
    let tip = Point3::from(target.translation.vector);
    let distance_m = (tip - shoulder()).norm();
    if distance_m > REACH_M {
        return Err(IkError::BeyondReach {
            distance_m,
            reach_m: REACH_M,
        });
    }
    let wrist = tip - target.rotation * Vector3::z() * HAND_M;
    let distance_m = (wrist - shoulder()).norm();
    let reach_m = UPPER_ARM_M + FOREARM_M;
    if distance_m > reach_m {
        return Err(IkError::WristBeyondReach {
            distance_m,
            reach_m,
        });
    }
    // |wrist − shoulder|² = L1² + L2² + 2·L1·L2·cos(elbow_pitch); the widest bend is the
    // larger |limit|.
    let bend = JOINT_LIMITS[3][0].abs().max(JOINT_LIMITS[3][1].abs());
    let min_m =
        (UPPER_ARM_M.powi(2) + FOREARM_M.powi(2) + 2.0 * UPPER_ARM_M * FOREARM_M * bend.cos())
            .sqrt();
    if distance_m < min_m {
        return Err(IkError::TooClose { distance_m, min_m });
    }
    Ok(())
}

/// The starts [`ik`] tries in turn: the caller's seed, then (when `restarts`) each
/// [`IK_POSTURES`] entry with shoulder_roll towards the target, then each mirrored
/// (shoulder_roll turned by π and the pitches negated: the same tool point reached leaning the
/// other way).
pub fn ik_starts(target: &Isometry3<f64>, seed: &Joints, restarts: bool) -> Vec<Joints> {
    let mut out = vec![*seed];
    if restarts {
        let p = target.translation.vector;
        let azimuth = if p.x.hypot(p.y) > 1e-9 {
            p.y.atan2(p.x)
        } else {
            0.0
        };
        let mirrored = if azimuth > 0.0 {
            azimuth - PI
        } else {
            azimuth + PI
        };
        for r in IK_POSTURES {
            out.push([azimuth, r[0], r[1], r[2], r[3], r[4], r[5]]);
        }
        for r in IK_POSTURES {
            out.push([mirrored, -r[0], r[1], -r[2], r[3], -r[4], r[5]]);
        }
    }
    out
}

/// Inverse kinematics by damped least squares on the 6-D pose error, from `seed` and then
/// (if `opts.restarts`) from the fixed [`IK_POSTURES`]; the first start to reach the target
/// within the tolerances wins. Every returned configuration is within [`JOINT_LIMITS`].
pub fn ik(target: &Isometry3<f64>, seed: &Joints, opts: &IkOptions) -> Result<Joints, IkError> {
    if let Some(p) = opts.problem() {
        return Err(IkError::InvalidOptions(p));
    }
    let finite = target
        .translation
        .vector
        .iter()
        .chain(target.rotation.coords.iter())
        .all(|v| v.is_finite());
    if !finite {
        return Err(IkError::NonFinite("target pose"));
    }
    if seed.iter().any(|v| !v.is_finite()) {
        return Err(IkError::NonFinite("seed"));
    }
    check_reach(target)?;
    let starts = ik_starts(target, seed, opts.restarts);
    let mut best: Option<(Joints, f64, f64)> = None;
    for start in &starts {
        let (q, ep, eo) = descend(target, start, opts);
        if ep <= opts.position_tolerance_m && eo <= opts.orientation_tolerance_rad {
            return Ok(q);
        }
        // Compare attempts by one number: 1° of orientation weighs like 1 cm of position.
        let cost = |p: f64, r: f64| p / 0.01 + r.to_degrees();
        if best.as_ref().is_none_or(|b| cost(ep, eo) < cost(b.1, b.2)) {
            best = Some((q, ep, eo));
        }
    }
    let (q, position_error_m, orientation_error_rad) = best.unwrap_or((*seed, f64::NAN, f64::NAN));
    let at_limit = (0..JOINT_COUNT).find_map(|i| {
        JOINT_LIMITS[i]
            .into_iter()
            .find(|&l| (q[i] - l).abs() < 1e-9)
            .map(|l| (JOINT_NAMES[i], l))
    });
    let n = starts.len();
    Err(match at_limit {
        Some((joint, limit)) => IkError::JointLimit {
            joint,
            limit,
            starts: n,
            position_error_m,
            orientation_error_rad,
        },
        None => IkError::NoConvergence {
            starts: n,
            position_error_m,
            orientation_error_rad,
        },
    })
}

/// Whether [`ik`] with the default options, seeded at [`READY`], reaches `target`.
pub fn reachable(target: &Isometry3<f64>) -> bool {
    ik(target, &READY, &IkOptions::default()).is_ok()
}

#[cfg(test)]
mod tests {
    use std::f64::consts::FRAC_PI_2;

    use nalgebra::{Translation3, UnitQuaternion};

    use super::super::chain::BASE_HEIGHT_M;
    use super::super::limits::within_limits;
    use super::*;

    /// A deterministic uniform draw in [0, 1) from a counter (SplitMix64, as `seed` uses).
    fn uniform(counter: &mut u64) -> f64 {
        *counter += 1;
        (temper_protocol::seed::mix64(*counter ^ 0x5eed) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn random_joints(counter: &mut u64) -> Joints {
        std::array::from_fn(|i| {
            let [lo, hi] = JOINT_LIMITS[i];
            lo + (hi - lo) * uniform(counter)
        })
    }

    #[test]
    fn ik_round_trips_random_reachable_poses() {
        let mut counter = 0;
        let opts = IkOptions::default();
        let mut solved = 0;
        for _ in 0..200 {
            let target = fk(&random_joints(&mut counter));
            if let Ok(q) = ik(&target, &READY, &opts) {
                assert!(within_limits(&q), "{q:?}");
                let (ep, eo) = pose_error(&target, &fk(&q));
                assert!(ep <= opts.position_tolerance_m && eo <= opts.orientation_tolerance_rad);
                solved += 1;
            }
        }
        assert!(solved >= 190, "{solved} of 200 solved");
    }

    #[test]
    fn a_target_beyond_reach_is_refused() {
        let far = Isometry3::translation(0.6, 0.0, BASE_HEIGHT_M);
        let e = ik(&far, &READY, &IkOptions::default()).unwrap_err();
        let IkError::BeyondReach {
            distance_m,
            reach_m,
        } = e.clone()
        else {
            panic!("{e}")
        };
        assert!((distance_m - 0.6).abs() < 1e-12 && reach_m == REACH_M);
        assert!(
            e.to_string()
                .starts_with("unreachable: the tool point is 0.600 m"),
            "{e}"
        );
        assert!(!reachable(&far));
        // Within 0.48 m of the shoulder, but pointing back at the base: the wrist would be
        // 0.53 m out.
        let back = Isometry3::from_parts(
            Translation3::new(0.45, 0.0, BASE_HEIGHT_M),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -FRAC_PI_2),
        );
        assert!(matches!(
            ik(&back, &READY, &IkOptions::default()),
            Err(IkError::WristBeyondReach { .. })
        ));
    }

    #[test]
    fn a_target_at_the_shoulder_is_refused_by_the_elbow_limit() {
        let t = Isometry3::translation(0.0, 0.0, BASE_HEIGHT_M + HAND_M);
        let e = ik(&t, &READY, &IkOptions::default()).unwrap_err();
        assert!(matches!(e, IkError::TooClose { .. }), "{e}");
        assert!(e.to_string().contains("elbow_pitch"), "{e}");
    }

    #[test]
    fn a_top_down_grasp_over_the_table_is_reachable() {
        // The object's place (s0_world::PRESENT_AT), tool pointing down 3 cm above the table.
        let [x, y] = temper_protocol::s0_world::PRESENT_AT;
        let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
        let t = Isometry3::from_parts(Translation3::new(x, y, 0.03), down);
        let q = ik(&t, &READY, &IkOptions::default()).unwrap();
        assert!(within_limits(&q));
        assert!(pose_error(&t, &fk(&q)).0 < 1e-3);
    }

    #[test]
    fn bad_inputs_are_named() {
        let o = IkOptions::default();
        let nan = Isometry3::translation(f64::NAN, 0.0, 0.3);
        assert_eq!(ik(&nan, &READY, &o), Err(IkError::NonFinite("target pose")));
        let mut seed = READY;
        seed[2] = f64::INFINITY;
        assert_eq!(ik(&fk(&READY), &seed, &o), Err(IkError::NonFinite("seed")));
        let bad = IkOptions { damping: -1.0, ..o };
        assert!(
            ik(&fk(&READY), &READY, &bad)
                .unwrap_err()
                .to_string()
                .contains("`damping`")
        );
    }
}
