//! The `dynamixel` backends: S1's two finger servos and the Cyton gripper's servo on a real
//! Dynamixel bus (or the emulated one), through [`temper_servo_bus::BusClient`].
//!
//! Hard limits (the fingers' `[closed, open]`, the Cyton gripper's science §5.3 limits) are set on
//! the client, which refuses a goal outside them before any byte goes on the bus. Torque is
//! switched off on any bus fault; the next goal switches it on again. When the backend is
//! dropped (the driver's shutdown, SIGTERM included) it leaves the rig safe: a gripper whose
//! torque is on is opened first (within the bus's settle timeout), then the torque goes off.
//! So a gripper never keeps squeezing once no driver supervises it.

use std::time::Duration;

use temper_kinematics::cyton::{self, GRIPPER_LIMITS};
use temper_servo_bus::{BusClient, BusConfig, BusFault};

use crate::{
    BackendFault, FingerCalibration, FingerReadings, GripperBackend, ServoBackend, ServoReading,
};

/// The bus, the servos on it, their open goals, and whether their torque is on.
struct Servos {
    client: BusClient,
    ids: Vec<u8>,
    open: Vec<u16>,
    torque_on: bool,
}

impl Servos {
    fn new(mut client: BusClient, ids: &[u8], limits: &[[u16; 2]], open: &[u16]) -> Self {
        for (id, [lo, hi]) in ids.iter().zip(limits) {
            client.set_limits(*id, *lo, *hi);
        }
        Self {
            client,
            ids: ids.to_vec(),
            open: open.to_vec(),
            torque_on: false,
        }
    }

    /// Opens a gripper under torque (best effort, bounded by the settle timeout), then
    /// switches the torque off.
    fn leave_safe(&mut self) {
        if self.torque_on {
            let (ids, open) = (self.ids.clone(), self.open.clone());
            match self.client.move_and_settle(&ids, &open, Duration::ZERO) {
                Ok(_) => tracing::info!("gripper opened"),
                Err(e) => tracing::warn!("opening the gripper at shutdown failed: {e}"),
            }
        }
        self.torque_off();
    }

    /// Passes `r` on; a bus fault first switches the torque off (best effort: the bus may be
    /// what failed).
    fn guard<T>(&mut self, r: Result<T, BusFault>) -> Result<T, BackendFault> {
        r.map_err(|f| {
            if !matches!(f, BusFault::OutsideLimits { .. } | BusFault::Request(_)) {
                self.torque_off();
            }
            BackendFault::Bus(f)
        })
    }

    /// The servo whose clock register (on the emulator) gives the device time.
    fn clock_id(&self) -> u8 {
        self.ids.first().copied().unwrap_or(0)
    }

    fn torque_off(&mut self) {
        if let Err(e) = self.client.set_torque(&self.ids, false) {
            tracing::warn!("switching the gripper torque off failed: {e}");
        }
        self.torque_on = false;
    }

    fn read(&mut self) -> Result<(Vec<temper_servo_bus::ServoState>, u64), BackendFault> {
        let r = self.client.read_states(&self.ids).and_then(|s| {
            let t = self.client.device_time_ns(self.clock_id())?;
            Ok((s, t))
        });
        self.guard(r)
    }

    fn write(
        &mut self,
        goals: &[u16],
    ) -> Result<(Vec<temper_servo_bus::ServoState>, u64), BackendFault> {
        // Limits first: a refused goal sends nothing, torque included.
        let ids = self.ids.clone();
        for (id, g) in ids.iter().zip(goals) {
            self.client.check_goal(*id, *g).map_err(BackendFault::Bus)?;
        }
        if !self.torque_on {
            let r = self.client.set_torque(&self.ids, true);
            self.guard(r)?;
            self.torque_on = true;
        }
        let r = self
            .client
            .move_and_settle(&ids, goals, Duration::ZERO)
            .and_then(|s| {
                let t = self
                    .client
                    .device_time_ns(ids.first().copied().unwrap_or(0))?;
                Ok((s, t))
            });
        self.guard(r)
    }
}

impl Drop for Servos {
    fn drop(&mut self) {
        self.leave_safe();
    }
}

/// S1's two finger servos on a Dynamixel bus.
pub struct DynamixelFingers {
    servos: Servos,
}

impl DynamixelFingers {
    /// The fingers `ids` on `client`, each limited to its calibration's `[closed, open]`.
    pub fn new(client: BusClient, ids: [u8; 2], fingers: &[FingerCalibration; 2]) -> Self {
        let limits = fingers.map(|c| [c.closed, c.open]);
        Self {
            servos: Servos::new(client, &ids, &limits, &fingers.map(|c| c.open)),
        }
    }

    /// Opens the bus of `cfg`.
    pub fn open(
        cfg: &BusConfig,
        ids: [u8; 2],
        fingers: &[FingerCalibration; 2],
    ) -> Result<Self, BusFault> {
        Ok(Self::new(BusClient::open(cfg)?, ids, fingers))
    }

    fn readings(
        s: &[temper_servo_bus::ServoState],
        t: u64,
    ) -> Result<FingerReadings, BackendFault> {
        match s {
            [a, b] => Ok(FingerReadings {
                position: [a.position, b.position],
                load: [a.load, b.load],
                device_time_ns: t,
            }),
            _ => Err(BackendFault::BadReply(format!(
                "{} servos read, 2 expected",
                s.len()
            ))),
        }
    }
}

impl GripperBackend for DynamixelFingers {
    fn read(&mut self) -> Result<FingerReadings, BackendFault> {
        let (s, t) = self.servos.read()?;
        Self::readings(&s, t)
    }

    fn write_goals(&mut self, goals: [u16; 2]) -> Result<FingerReadings, BackendFault> {
        let (s, t) = self.servos.write(&goals)?;
        Self::readings(&s, t)
    }
}

/// The Cyton gripper's servo ([`cyton::GRIPPER_SERVO_ID`]) on a Dynamixel bus, limited to
/// science §5.3's `[−1, 1]` rad.
pub struct DynamixelCyton {
    servos: Servos,
}

impl DynamixelCyton {
    /// The gripper servo on `client`.
    pub fn new(client: BusClient) -> Self {
        let limits = [GRIPPER_LIMITS.map(cyton::gripper_counts)];
        let open = [cyton::gripper_counts(cyton::GRIPPER_OPEN_RAD)];
        Self {
            servos: Servos::new(client, &[cyton::GRIPPER_SERVO_ID], &limits, &open),
        }
    }

    /// Opens the bus of `cfg`.
    pub fn open(cfg: &BusConfig) -> Result<Self, BusFault> {
        Ok(Self::new(BusClient::open(cfg)?))
    }

    fn reading(s: &[temper_servo_bus::ServoState], t: u64) -> Result<ServoReading, BackendFault> {
        match s {
            [a] => Ok(ServoReading {
                position: a.position,
                load: a.load,
                device_time_ns: t,
            }),
            _ => Err(BackendFault::BadReply(format!(
                "{} servos read, 1 expected",
                s.len()
            ))),
        }
    }
}

impl ServoBackend for DynamixelCyton {
    fn read(&mut self) -> Result<ServoReading, BackendFault> {
        let (s, t) = self.servos.read()?;
        Self::reading(&s, t)
    }

    fn write_goal(&mut self, goal: u16) -> Result<ServoReading, BackendFault> {
        let (s, t) = self.servos.write(&[goal])?;
        Self::reading(&s, t)
    }
}

#[cfg(test)]
#[path = "dynamixel_backend_tests.rs"]
mod tests;
