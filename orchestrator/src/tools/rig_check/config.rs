//! What the rig check checks: the bus, the servos with their hard limits (counts), the move
//! size, tolerance and timeout. Typed, validated once before any byte is sent; built from the
//! drivers' own Dynamixel configurations so the check enforces the limits they enforce.

use serde::{Deserialize, Serialize};
use temper_arm_driver::ArmDynamixel;
use temper_gripper_driver::{Config as GripperConfig, GripperModel};
use temper_kinematics::cyton::{self, GRIPPER_LIMITS, GRIPPER_SERVO_ID, JOINT_LIMITS, JOINT_NAMES};
use temper_protocol::Seconds;
use temper_servo_bus::{BROADCAST_ID, BusConfig, MAX_GOAL};

/// The longest a move may take, s: a servo that needs longer for a few degrees is faulty.
pub const MAX_MOVE_TIMEOUT_S: f64 = 60.0;

/// One servo the check moves.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckedServo {
    /// Its id on the bus.
    pub id: u8,
    /// What it drives, for the report (`finger 1`, `shoulder_roll`); may be empty.
    #[serde(default)]
    pub name: String,
    /// Hard limits `[min, max]`, counts: the check sends no goal outside them.
    pub limits: [u16; 2],
}

/// What `temper rig check` checks on one Dynamixel bus.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BusCheckConfig {
    /// Port, baud, protocol, control-table addresses, reply timeout, retries.
    pub bus: BusConfig,
    /// The servos, in the order they are checked.
    pub servos: Vec<CheckedServo>,
    /// How far each servo moves out and back, counts. Default 50: one S1 step (science §4.1), about
    /// 4.4° on an MX-28 (4096 counts a turn).
    pub move_counts: u16,
    /// A servo within this many counts of its goal has arrived; below `move_counts`, so a
    /// servo that never moved cannot pass.
    pub tolerance_counts: u16,
    /// How long one move (out, or back) may take, s (at most [`MAX_MOVE_TIMEOUT_S`]).
    pub move_timeout_s: Seconds,
    /// Time between two reads of a moving servo, ms.
    pub poll_ms: u64,
}

impl Default for BusCheckConfig {
    fn default() -> Self {
        Self {
            bus: BusConfig::default(),
            servos: Vec::new(),
            move_counts: 50,
            tolerance_counts: 10,
            move_timeout_s: Seconds::lit(1.0),
            poll_ms: 10,
        }
    }
}

/// A check configuration that cannot be run.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("rig check `{field}`: {problem}")]
pub struct CheckConfigError {
    /// The field.
    pub field: &'static str,
    /// What is wrong with it.
    pub problem: String,
}

fn bad(field: &'static str, problem: impl Into<String>) -> CheckConfigError {
    CheckConfigError {
        field,
        problem: problem.into(),
    }
}

impl BusCheckConfig {
    /// The check of a gripper driver's Dynamixel bus: S1's two fingers within their
    /// `[closed, open]` (science §4.1 Table II), or the Cyton gripper's servo 7 within its
    /// science §5.3 limits in the driver's counts; the limits the driver enforces.
    pub fn gripper(cfg: &GripperConfig) -> Self {
        let servos = match cfg.model {
            GripperModel::TwoFinger => cfg
                .servo_ids
                .iter()
                .zip(cfg.fingers)
                .enumerate()
                .map(|(k, (id, cal))| CheckedServo {
                    id: *id,
                    name: format!("finger {}", k + 1),
                    limits: [cal.closed, cal.open],
                })
                .collect(),
            GripperModel::Cyton => vec![cyton_gripper()],
        };
        Self {
            bus: cfg.dynamixel.clone(),
            servos,
            ..Self::default()
        }
    }

    /// The check of S0's Cyton bus (science §5.1: servos 0–7 on one 1 Mbps bus): the seven joints
    /// within their joint limits in the arm driver's counts, then the gripper's servo 7.
    pub fn cyton(arm: &ArmDynamixel) -> Result<Self, CheckConfigError> {
        let mut servos = Vec::with_capacity(JOINT_NAMES.len() + 1);
        for ((id, name), lim) in arm.joint_ids.iter().zip(JOINT_NAMES).zip(JOINT_LIMITS) {
            let counts = lim.map(|rad| arm.count(rad));
            let [Some(min), Some(max)] = counts else {
                return Err(bad(
                    "servos",
                    format!("{name}'s limits {lim:?} rad have no servo counts"),
                ));
            };
            servos.push(CheckedServo {
                id: *id,
                name: name.to_string(),
                limits: [min, max],
            });
        }
        servos.push(cyton_gripper());
        Ok(Self {
            bus: arm.bus.clone(),
            servos,
            ..Self::default()
        })
    }

    /// Checks every field once, before any byte is sent.
    pub fn validate(&self) -> Result<(), CheckConfigError> {
        self.bus.validate().map_err(|e| bad("bus", e.to_string()))?;
        // One SYNC_WRITE switches every servo's torque; the client sends at most 32 at once.
        if self.servos.is_empty() || self.servos.len() > 32 {
            return Err(bad(
                "servos",
                format!("must list 1–32 servos, lists {}", self.servos.len()),
            ));
        }
        let d = self.move_counts;
        for (k, s) in self.servos.iter().enumerate() {
            if s.id == BROADCAST_ID {
                return Err(bad("servos", format!("{BROADCAST_ID} is the broadcast id")));
            }
            if self.servos.iter().skip(k + 1).any(|o| o.id == s.id) {
                return Err(bad("servos", format!("servo {} is listed twice", s.id)));
            }
            let [min, max] = s.limits;
            if min >= max || u32::from(max) > MAX_GOAL {
                return Err(bad(
                    "servos",
                    format!(
                        "servo {}'s limits [{min}, {max}] are not an increasing range within 0–{MAX_GOAL}",
                        s.id
                    ),
                ));
            }
            // From anywhere within the limits, one direction then has room for the move.
            if u32::from(d) * 2 > u32::from(max - min) {
                return Err(bad(
                    "move_counts",
                    format!(
                        "{d} is more than half of servo {}'s range [{min}, {max}]",
                        s.id
                    ),
                ));
            }
        }
        if d == 0 || self.tolerance_counts >= d {
            return Err(bad(
                "tolerance_counts",
                format!(
                    "must be below move_counts ({d}), is {}: a servo that never moved would pass",
                    self.tolerance_counts
                ),
            ));
        }
        let t = self.move_timeout_s.get();
        if t > MAX_MOVE_TIMEOUT_S {
            return Err(bad(
                "move_timeout_s",
                format!("must be at most {MAX_MOVE_TIMEOUT_S} s, is {t}"),
            ));
        }
        if self.poll_ms == 0 || self.poll_ms > 1000 {
            return Err(bad(
                "poll_ms",
                format!("must be 1–1000, is {}", self.poll_ms),
            ));
        }
        Ok(())
    }

    /// The servos' ids, in check order.
    pub(super) fn ids(&self) -> Vec<u8> {
        self.servos.iter().map(|s| s.id).collect()
    }
}

/// The Cyton gripper's servo within science §5.3's gripper limits, in the gripper driver's counts.
fn cyton_gripper() -> CheckedServo {
    CheckedServo {
        id: GRIPPER_SERVO_ID,
        name: "gripper".into(),
        limits: GRIPPER_LIMITS.map(cyton::gripper_counts),
    }
}
