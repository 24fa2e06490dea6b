//! The backend interface: what the driver needs from a servo bus, simulated or real.

use std::time::Duration;

use serde::{Deserialize, Serialize};

/// Which backend drives the fingers.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum BackendKind {
    /// The simulator's servo bus over iceoryx2 ([`crate::SimBackend`]).
    #[default]
    Sim,
    /// A Dynamixel bus on a serial port (a USB2Dynamixel, or the emulator's pty):
    /// [`crate::DynamixelFingers`], [`crate::DynamixelCyton`], configured by `dynamixel`.
    Dynamixel,
}

/// Bit 10 of a Dynamixel present-load value is the direction; the low 10 bits the magnitude.
const LOAD_MAGNITUDE_MASK: u16 = 1023;

/// The magnitude of a Dynamixel present-load value (0–1023 CCW, 1024–2047 CW; science §4.1).
pub fn load_magnitude(load: u16) -> u16 {
    load & LOAD_MAGNITUDE_MASK
}

/// Present position and load of both finger servos, and the device's clock.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FingerReadings {
    /// Present position per finger, counts.
    pub position: [u16; 2],
    /// Present load per finger, raw Dynamixel value (0–1023 CCW, 1024–2047 CW).
    pub load: [u16; 2],
    /// The device's clock, ns: simulated time on a sim rig, monotonic time on a real one.
    pub device_time_ns: u64,
}

/// Why a backend could not read or write the servos.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BackendFault {
    /// The bus did not answer in time.
    #[error("servo bus did not reply to request {seq} within {waited:?}")]
    Timeout {
        /// The request's sequence number.
        seq: u64,
        /// How long we waited.
        waited: Duration,
    },
    /// A servo reported Dynamixel error bits.
    #[error("servo {id} reported error bits {bits:#04x}")]
    ServoError {
        /// The servo's id.
        id: u8,
        /// Its Dynamixel error byte.
        bits: u8,
    },
    /// The reply was malformed (wrong servo count, wrong sequence, …).
    #[error("bad reply from the servo bus: {0}")]
    BadReply(String),
    /// The transport to the bus failed (no peer, IPC error, shutdown).
    #[error("servo bus transport: {0}")]
    Transport(String),
    /// A Dynamixel bus exchange failed (checksum, timeout, error bits, stuck servo, a goal
    /// outside the hard limits, …), with its reason.
    #[error(transparent)]
    Bus(#[from] temper_servo_bus::BusFault),
}

/// Present position and load of one servo (the Cyton gripper's), and the device's clock.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ServoReading {
    /// Present position, counts.
    pub position: u16,
    /// Present load, raw Dynamixel value (0–1023 CCW, 1024–2047 CW).
    pub load: u16,
    /// The device's clock, ns: simulated time on a sim rig, monotonic time on a real one.
    pub device_time_ns: u64,
}

/// A servo bus with the Cyton gripper's one servo on it (S0).
pub trait ServoBackend {
    /// Reads the servo's present position and load.
    fn read(&mut self) -> Result<ServoReading, BackendFault>;

    /// Writes the servo's goal position and returns its reading once the motion took effect.
    fn write_goal(&mut self, goal: u16) -> Result<ServoReading, BackendFault>;

    /// Tags the following bus traffic with the trace id of the command being served.
    fn set_trace(&mut self, _trace_id: u64) {}
}

/// A servo bus with the two finger servos on it: the one seam between sim and hardware.
pub trait GripperBackend {
    /// Reads present position and load of both fingers.
    fn read(&mut self) -> Result<FingerReadings, BackendFault>;

    /// Writes both goal positions and returns the readings once the motion took effect.
    fn write_goals(&mut self, goals: [u16; 2]) -> Result<FingerReadings, BackendFault>;

    /// One step: `plan` turns the present readings into goals (`None`: nothing moves), which
    /// are written. Returns the readings after the step. By default a read, then a write (a
    /// real finger's position must be read: an object may hold it); a bus that can write on
    /// condition of a known state saves the read ([`crate::SimBackend`]).
    fn step(
        &mut self,
        plan: &mut dyn FnMut(&FingerReadings) -> Option<[u16; 2]>,
    ) -> Result<FingerReadings, BackendFault> {
        let now = self.read()?;
        match plan(&now) {
            Some(goals) => self.write_goals(goals),
            None => Ok(now),
        }
    }

    /// Tags the following bus traffic with the trace id of the command being served.
    fn set_trace(&mut self, _trace_id: u64) {}
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_load_is_its_magnitude_in_either_direction() {
        assert_eq!(load_magnitude(2047), 1023);
        assert_eq!(load_magnitude(1024), 0);
        assert_eq!(load_magnitude(140), 140);
    }
}
