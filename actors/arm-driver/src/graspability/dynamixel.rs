//! The `dynamixel` backend of the S0 arm: the Cyton Veta's joints as servos 0–6 on one
//! Dynamixel bus (science §5.1: 1 Mbps), real or emulated. Each motion sync-writes the seven goal
//! positions, waits until the servos settle, and reads back the present positions; the tool
//! pose it reports is the forward kinematics of what it read.
//!
//! \[I\] Radians to counts (science §5.4: neither paper gives one):
//! `count = zero_count + rad · counts_per_rad`, defaults 2048 and 4096 / 2π (MX series: 4096 counts
//! per turn, 0 rad mid-range). The AX reading of `cyton::COUNTS_PER_RAD` (1024 counts over 300°)
//! cannot hold science §5.1's shoulder_roll limits of ±2.7 rad (300° is ±2.62 rad). Joint limits
//! (science §5.1) are hard limits on the bus client: a goal outside them is refused before any byte
//! is sent. Torque goes off on any bus fault and when the backend is dropped.
//!
//! [`JointGrid`]: the angles the servos can stand at (0.088° steps by default). The S0 driver
//! snaps every commanded joint goal onto it whatever its backend, so the `sim` backend
//! commands exactly what this one can reach and both move the simulated tool to the same
//! forward kinematics, bit for bit (the sim and emulated-bus parity of `tests/parity.rs`).

use std::time::Duration;

use serde::{Deserialize, Serialize};
use temper_kinematics::cyton::{self, JOINT_COUNT, JOINT_LIMITS, JOINT_NAMES, JointGrid, Joints};
use temper_protocol::s0_scene::pose_to_wire;
use temper_servo_bus::{BusClient, BusConfig, BusFault};

use crate::backend::BackendFault;
use crate::graspability::backend::{ToolBackend, ToolMove, ToolState};

/// The arm's Dynamixel bus and how its joints map to servo counts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ArmDynamixel {
    /// The bus (science §5.1: 1,000,000 baud). A `bus` section given in part takes the missing
    /// fields from [`BusConfig`]'s defaults (S1's 57,600 baud): write `baud` with it.
    pub bus: BusConfig,
    /// Servo id of each joint, in `cyton::JOINT_NAMES` order (science §5.1: 0–6).
    pub joint_ids: [u8; JOINT_COUNT],
    /// \[I\] The count at 0 rad.
    pub zero_count: u16,
    /// \[I\] Counts per radian (MX series: 4096 / 2π).
    pub counts_per_rad: f64,
}

impl Default for ArmDynamixel {
    fn default() -> Self {
        Self {
            bus: BusConfig {
                baud: 1_000_000,
                ..BusConfig::default()
            },
            joint_ids: [0, 1, 2, 3, 4, 5, 6],
            zero_count: JointGrid::default().zero_count,
            counts_per_rad: JointGrid::default().counts_per_rad,
        }
    }
}

impl ArmDynamixel {
    /// The joint angles these servos can stand at.
    pub fn grid(&self) -> JointGrid {
        JointGrid {
            zero_count: self.zero_count,
            counts_per_rad: self.counts_per_rad,
        }
    }

    /// Why this configuration cannot drive the arm, if it cannot.
    pub fn problem(&self) -> Option<String> {
        if let Err(e) = self.bus.validate() {
            return Some(e.to_string());
        }
        let mut ids = self.joint_ids.to_vec();
        ids.sort_unstable();
        ids.dedup();
        if ids.len() != JOINT_COUNT {
            return Some(format!(
                "joint_ids {:?} are not 7 distinct ids",
                self.joint_ids
            ));
        }
        self.grid().problem()
    }

    /// The goal count of `rad`, if it is one.
    pub fn count(&self, rad: f64) -> Option<u16> {
        self.grid().count(rad)
    }

    /// The angle of a present position, rad.
    pub fn rad(&self, count: u16) -> f64 {
        self.grid().rad(count)
    }
}

/// The Cyton's seven joints on a Dynamixel bus.
pub struct DynamixelJoints {
    client: BusClient,
    cfg: ArmDynamixel,
    torque_on: bool,
}

impl DynamixelJoints {
    /// The joints on `client`, each limited to science §5.1's joint limits.
    pub fn new(mut client: BusClient, cfg: &ArmDynamixel) -> Self {
        for (id, lim) in cfg.joint_ids.iter().zip(JOINT_LIMITS) {
            let [lo, hi] = lim.map(|r| cfg.count(r).unwrap_or(0));
            client.set_limits(*id, lo, hi);
        }
        Self {
            client,
            cfg: cfg.clone(),
            torque_on: false,
        }
    }

    /// Opens the bus of `cfg`.
    pub fn open(cfg: &ArmDynamixel) -> Result<Self, BusFault> {
        Ok(Self::new(BusClient::open(&cfg.bus)?, cfg))
    }

    fn guard<T>(&mut self, r: Result<T, BusFault>) -> Result<T, BackendFault> {
        r.map_err(|f| {
            if !matches!(f, BusFault::OutsideLimits { .. } | BusFault::Request(_)) {
                self.torque_off();
            }
            BackendFault::Bus(f)
        })
    }

    fn torque_off(&mut self) {
        if let Err(e) = self.client.set_torque(&self.cfg.joint_ids, false) {
            tracing::warn!("switching the arm torque off failed: {e}");
        }
        self.torque_on = false;
    }

    /// The goal counts of `q`, each checked against its joint's limits (nothing is sent).
    pub fn goals(&self, q: &Joints) -> Result<[u16; JOINT_COUNT], BackendFault> {
        let mut goals = [0u16; JOINT_COUNT];
        for (k, rad) in q.iter().enumerate() {
            let id = self.cfg.joint_ids[k];
            let g = self.cfg.count(*rad).ok_or_else(|| {
                BackendFault::Bus(BusFault::Request(format!(
                    "{} at {rad} rad has no servo count",
                    JOINT_NAMES[k]
                )))
            })?;
            self.client.check_goal(id, g).map_err(BackendFault::Bus)?;
            goals[k] = g;
        }
        Ok(goals)
    }

    /// Moves to `q` (one sync-write), waits up to `planned` + the settle timeout, and
    /// returns the joints read back.
    pub fn move_joints(&mut self, q: &Joints, planned: Duration) -> Result<Joints, BackendFault> {
        let goals = self.goals(q)?;
        let ids = self.cfg.joint_ids;
        if !self.torque_on {
            let r = self.client.set_torque(&ids, true);
            self.guard(r)?;
            self.torque_on = true;
        }
        let r = self.client.move_and_settle(&ids, &goals, planned);
        let states = self.guard(r)?;
        let mut out = [0.0; JOINT_COUNT];
        for (o, s) in out.iter_mut().zip(&states) {
            *o = self.cfg.rad(s.position);
        }
        Ok(out)
    }

    /// Reads the present joints.
    pub fn read_joints(&mut self) -> Result<Joints, BackendFault> {
        let ids = self.cfg.joint_ids;
        let r = self.client.read_states(&ids);
        let states = self.guard(r)?;
        let mut out = [0.0; JOINT_COUNT];
        for (o, s) in out.iter_mut().zip(&states) {
            *o = self.cfg.rad(s.position);
        }
        Ok(out)
    }
}

impl Drop for DynamixelJoints {
    fn drop(&mut self) {
        self.torque_off();
    }
}

impl ToolBackend for DynamixelJoints {
    fn move_tool(&mut self, m: &ToolMove) -> Result<ToolState, BackendFault> {
        let planned = Duration::try_from_secs_f64(m.duration_s).unwrap_or(Duration::ZERO);
        let q = self.move_joints(&m.joints, planned)?;
        let id = self.cfg.joint_ids[0];
        let r = self.client.device_time_ns(id);
        let device_time_ns = self.guard(r)?;
        Ok(ToolState {
            tool_pose: pose_to_wire(&cyton::fk(&q)),
            // The arm cannot tell; the gripper's load and the camera do.
            holding: false,
            device_time_ns,
        })
    }
}

#[cfg(test)]
#[path = "dynamixel_tests.rs"]
mod tests;
