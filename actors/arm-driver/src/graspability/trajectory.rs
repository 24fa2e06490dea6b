//! Joint-space trajectories of the Cyton Veta: time-stamped waypoints along a path of joint
//! configurations, each leg a straight line in joint space at constant speed, as fast as the
//! joint speed limit and the arm's tool speed (science §5.1: 0.4 m/s) allow.

use serde::{Deserialize, Serialize};
use temper_kinematics::cyton::{self, JOINT_COUNT, JOINT_NAMES, Joints};
use temper_protocol::Seconds;

/// How fast the arm may move, and how densely a trajectory is sampled.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpeedLimits {
    /// \[I\] Fastest any joint may turn, rad/s (1 rad/s moves the tool at most 0.48 m/s through
    /// one joint; the tool limit below binds first on long arms).
    pub joint_speed_rad_s: f64,
    /// science §5.1: the Veta's top tool speed, m/s.
    pub tool_speed_m_s: f64,
    /// \[I\] Longest time between two waypoints, s (50 Hz).
    pub period_s: Seconds,
}

impl Default for SpeedLimits {
    fn default() -> Self {
        Self {
            joint_speed_rad_s: 1.0,
            tool_speed_m_s: cyton::TOOL_SPEED_M_S,
            period_s: Seconds::lit(0.02),
        }
    }
}

impl SpeedLimits {
    /// Why these limits cannot be used (a speed not finite or not positive), if so; the
    /// period is a [`Seconds`], bounded when it is read.
    pub fn problem(&self) -> Option<String> {
        [
            ("joint_speed_rad_s", self.joint_speed_rad_s),
            ("tool_speed_m_s", self.tool_speed_m_s),
        ]
        .iter()
        .find(|(_, v)| !(v.is_finite() && *v > 0.0))
        .map(|(name, v)| format!("`speeds.{name}` = {v} must be a positive number"))
    }
}

/// A configuration the arm passes at a time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waypoint {
    /// Time from the trajectory's start, s.
    pub t_s: f64,
    /// Joint configuration, rad.
    pub joints: Joints,
}

/// Waypoints from the start (t = 0) to the end of a path, in time order.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// The waypoints; the first is the start at t = 0, the last the path's end.
    pub waypoints: Vec<Waypoint>,
}

impl Trajectory {
    /// Time of the last waypoint, s.
    pub fn duration_s(&self) -> f64 {
        self.waypoints.last().map_or(0.0, |w| w.t_s)
    }

    /// The final configuration.
    pub fn end(&self) -> Option<&Joints> {
        self.waypoints.last().map(|w| &w.joints)
    }
}

/// Why no trajectory was made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrajectoryError {
    /// The limits are unusable.
    #[error("unusable speed limits: {0}")]
    Limits(String),
    /// A configuration has a NaN or infinite joint.
    #[error("configuration {index} of the path has a non-finite joint")]
    NonFinite {
        /// 0 = the start, then the path's entries from 1.
        index: usize,
    },
    /// A configuration lies outside the joint limits.
    #[error(
        "configuration {index} of the path puts {joint} at {value:.3} rad, outside its limits [{min}, {max}]"
    )]
    OutOfLimits {
        /// 0 = the start, then the path's entries from 1.
        index: usize,
        /// The joint.
        joint: &'static str,
        /// Its value, rad.
        value: f64,
        /// Lower limit, rad.
        min: f64,
        /// Upper limit, rad.
        max: f64,
    },
}

fn check(index: usize, q: &Joints) -> Result<(), TrajectoryError> {
    if q.iter().any(|v| !v.is_finite()) {
        return Err(TrajectoryError::NonFinite { index });
    }
    for (i, [min, max]) in cyton::JOINT_LIMITS.iter().copied().enumerate() {
        if !(min..=max).contains(&q[i]) {
            return Err(TrajectoryError::OutOfLimits {
                index,
                joint: JOINT_NAMES[i],
                value: q[i],
                min,
                max,
            });
        }
    }
    Ok(())
}

fn lerp(a: &Joints, b: &Joints, s: f64) -> Joints {
    std::array::from_fn(|i| a[i] + (b[i] - a[i]) * s)
}

/// The longest tool-point chord between `n` equal joint-space steps from `a` to `b`, m.
fn longest_chord(a: &Joints, b: &Joints, n: usize) -> f64 {
    let tool = |k: usize| {
        cyton::fk(&lerp(a, b, k as f64 / n as f64))
            .translation
            .vector
    };
    let mut prev = tool(0);
    (1..=n)
        .map(|k| {
            let p = tool(k);
            let d = (p - prev).norm();
            prev = p;
            d
        })
        .fold(0.0, f64::max)
}

/// Duration and step count of one leg: the joint limit gives `max |Δq| / speed`; the tool
/// limit stretches it until no chord between the leg's waypoints is faster than allowed.
fn leg_timing(a: &Joints, b: &Joints, l: &SpeedLimits) -> (f64, usize) {
    let dq = (0..JOINT_COUNT)
        .map(|i| (b[i] - a[i]).abs())
        .fold(0.0, f64::max);
    let steps = |t: f64| ((t / l.period_s.get()).ceil() as usize).max(1);
    let mut t = dq / l.joint_speed_rad_s;
    let mut n = steps(t);
    // Finer samples find faster chords; a few rounds settle the count.
    for _ in 0..8 {
        let need = longest_chord(a, b, n) * n as f64 / l.tool_speed_m_s;
        if need <= t {
            break;
        }
        t = need;
        let more = steps(t);
        if more == n {
            break;
        }
        n = more;
    }
    let need = longest_chord(a, b, n) * n as f64 / l.tool_speed_m_s;
    (t.max(need), n)
}

/// A trajectory from `start` through every configuration of `path` in turn, each leg at the
/// constant speed [`SpeedLimits`] allow, waypoints at most `period_s` apart (except where the
/// tool limit needs longer steps). Legs that do not move are skipped.
pub fn joint_trajectory(
    start: &Joints,
    path: &[Joints],
    limits: &SpeedLimits,
) -> Result<Trajectory, TrajectoryError> {
    if let Some(p) = limits.problem() {
        return Err(TrajectoryError::Limits(p));
    }
    check(0, start)?;
    for (i, q) in path.iter().enumerate() {
        check(i + 1, q)?;
    }
    let mut waypoints = vec![Waypoint {
        t_s: 0.0,
        joints: *start,
    }];
    let mut t0 = 0.0;
    let mut a = *start;
    for b in path {
        if a == *b {
            continue;
        }
        let (t, n) = leg_timing(&a, b, limits);
        for k in 1..=n {
            let s = k as f64 / n as f64;
            let joints = if k == n { *b } else { lerp(&a, b, s) };
            waypoints.push(Waypoint {
                t_s: t0 + t * s,
                joints,
            });
        }
        t0 += t;
        a = *b;
    }
    Ok(Trajectory { waypoints })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn speeds(tr: &Trajectory) -> (f64, f64) {
        tr.waypoints.windows(2).fold((0.0, 0.0), |(jmax, tmax), w| {
            let dt = w[1].t_s - w[0].t_s;
            assert!(dt > 0.0, "time must increase");
            let dq = (0..JOINT_COUNT)
                .map(|i| (w[1].joints[i] - w[0].joints[i]).abs())
                .fold(0.0, f64::max);
            let dp = (cyton::fk(&w[1].joints).translation.vector
                - cyton::fk(&w[0].joints).translation.vector)
                .norm();
            (jmax.max(dq / dt), tmax.max(dp / dt))
        })
    }

    #[test]
    fn a_single_joint_move_takes_distance_over_speed() {
        // Only wrist_roll turns, arm straight: the tool point lies on its axis, so only the
        // joint limit binds.
        let a = [0.0; JOINT_COUNT];
        let mut b = a;
        b[4] = 1.5;
        let tr = joint_trajectory(&a, &[b], &SpeedLimits::default()).unwrap();
        assert!((tr.duration_s() - 1.5).abs() < 1e-12);
        assert_eq!(tr.waypoints.len(), 76, "1.5 s at 20 ms is 75 steps");
        assert_eq!(tr.waypoints[0].joints, a);
        assert_eq!(tr.end(), Some(&b));
        let (j, _) = speeds(&tr);
        assert!((j - 1.0).abs() < 1e-9, "{j}");
    }

    #[test]
    fn a_stretched_arm_is_held_to_the_tool_speed() {
        // The arm stretched 0.48 m out from the shoulder, turning about shoulder_pitch only:
        // the tool moves on a 0.48 m arc, 0.48 m/s at 1 rad/s, so the 0.4 m/s tool limit binds:
        // 1 rad × 0.48 m / 0.4 m/s = 1.2 s (chords are a hair shorter than the arc).
        let a = [0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0];
        let b = [0.0, 1.5, 0.0, 0.0, 0.0, 0.0, 0.0];
        let l = SpeedLimits::default();
        let tr = joint_trajectory(&a, &[b], &l).unwrap();
        assert!((tr.duration_s() - 1.2).abs() < 1e-4, "{}", tr.duration_s());
        let (j, t) = speeds(&tr);
        assert!(j < 0.84 && t <= 0.4 * (1.0 + 1e-9), "{j} {t}");
    }

    #[test]
    fn no_step_exceeds_the_joint_or_tool_speed() {
        let l = SpeedLimits::default();
        let start = cyton::READY;
        let path = [
            [0.8, 1.2, -0.5, 0.3, 1.0, -1.0, 0.5],
            [-1.0, 0.2, 0.4, 1.4, -0.3, 1.5, -1.2],
            [0.0; JOINT_COUNT],
        ];
        let tr = joint_trajectory(&start, &path, &l).unwrap();
        let (j, t) = speeds(&tr);
        assert!(j <= l.joint_speed_rad_s * (1.0 + 1e-9), "joint speed {j}");
        assert!(t <= l.tool_speed_m_s * (1.0 + 1e-9), "tool speed {t}");
        // Some leg runs at the joint limit, and the tool limit stretches others.
        assert!((j - l.joint_speed_rad_s).abs() < 1e-9, "{j}");
        let mut joint_limited = 0.0;
        let mut a = start;
        for b in &path {
            joint_limited += (0..JOINT_COUNT)
                .map(|i| (b[i] - a[i]).abs())
                .fold(0.0, f64::max)
                / l.joint_speed_rad_s;
            a = *b;
        }
        assert!(
            tr.duration_s() > joint_limited + 0.1,
            "{} vs {joint_limited}",
            tr.duration_s()
        );
        assert_eq!(tr.waypoints[0].joints, start);
        assert_eq!(tr.end(), Some(&path[2]));
        for q in &path {
            assert!(
                tr.waypoints.iter().any(|w| w.joints == *q),
                "the path's corners are waypoints"
            );
        }
    }

    #[test]
    fn a_path_that_does_not_move_is_the_start_alone() {
        let tr = joint_trajectory(&cyton::READY, &[cyton::READY], &SpeedLimits::default()).unwrap();
        assert_eq!(
            tr.waypoints,
            vec![Waypoint {
                t_s: 0.0,
                joints: cyton::READY
            }]
        );
    }

    #[test]
    fn bad_paths_and_limits_are_named() {
        let l = SpeedLimits::default();
        let mut bad = cyton::READY;
        bad[1] = 1.6;
        let e = joint_trajectory(&cyton::READY, &[cyton::READY, bad], &l).unwrap_err();
        assert_eq!(
            e.to_string(),
            "configuration 2 of the path puts shoulder_pitch at 1.600 rad, outside its limits [-1.5, 1.5]"
        );
        bad[1] = f64::NAN;
        assert_eq!(
            joint_trajectory(&bad, &[], &l),
            Err(TrajectoryError::NonFinite { index: 0 })
        );
        let slow = SpeedLimits {
            joint_speed_rad_s: 0.0,
            ..l
        };
        assert!(
            joint_trajectory(&cyton::READY, &[], &slow)
                .unwrap_err()
                .to_string()
                .contains("speeds.joint_speed_rad_s")
        );
        for (json, bound) in [
            (r#"{"period_s":1e20}"#, "beyond the bound of 1000000 s"),
            (r#"{"period_s":0}"#, "must be more than 0 s"),
            (r#"{"period_s":-1}"#, "must be more than 0 s"),
        ] {
            let e = serde_json::from_str::<SpeedLimits>(json).unwrap_err();
            assert!(e.to_string().contains(bound), "{json}: {e}");
        }
    }
}
