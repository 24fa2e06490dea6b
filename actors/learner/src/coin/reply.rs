//! Reading the rig's replies: wire values become [`FingerState`] and [`CameraReading`], and a
//! declined or malformed reply becomes a [`RigError`] carrying the peer's reason.

use temper_coin::state::MAX_STEP;
use temper_coin::{CameraReading, CoinSighting, FingerState};
use temper_protocol::Reason;
use temper_protocol::arm::{ArmOutcome, ArmStatus};
use temper_protocol::camera::{CoinDetection, CoinOutcome};
use temper_protocol::gripper::{GripperOutcome, GripperStatus};

use crate::rig_error::{Declined, Device, RigError, reason_text};

fn declined(device: Device, declined: Declined, reason: &Reason) -> RigError {
    let reason = reason_text(reason);
    // The caller decides what a refusal means (a self-test asks for one on purpose); a fault
    // that ends the episode is reported there.
    tracing::info!("{device} {declined}: {reason}");
    RigError::Peer {
        device,
        declined,
        reason,
    }
}

fn malformed(device: Device, what: String) -> RigError {
    tracing::warn!("{device} sent a malformed reply: {what}");
    RigError::Malformed { device, what }
}

/// The finger state in a gripper status, or why there is none.
pub fn finger_state(status: &GripperStatus) -> Result<FingerState, RigError> {
    match GripperOutcome::from_wire(status.outcome) {
        Some(GripperOutcome::Done) => {}
        Some(GripperOutcome::Rejected) => {
            return Err(declined(
                Device::Gripper,
                Declined::Rejected,
                &status.reason,
            ));
        }
        Some(GripperOutcome::Fault) => {
            return Err(declined(Device::Gripper, Declined::Fault, &status.reason));
        }
        None => {
            return Err(malformed(
                Device::Gripper,
                format!("unknown outcome {}", status.outcome),
            ));
        }
    }
    if status.step.iter().any(|&i| i > MAX_STEP) {
        return Err(malformed(
            Device::Gripper,
            format!("step indices {:?} are outside 0..={MAX_STEP}", status.step),
        ));
    }
    Ok(FingerState {
        step: status.step,
        closed: status.closed.map(|c| c != 0),
        clamped: status.clamped.map(|c| c != 0),
        device_time_ns: status.device_time_ns,
    })
}

/// Ok when the arm reached its goal.
pub fn arm_reached(status: &ArmStatus) -> Result<(), RigError> {
    match ArmOutcome::from_wire(status.outcome) {
        Some(ArmOutcome::Reached) => Ok(()),
        Some(ArmOutcome::Refused) => Err(declined(Device::Arm, Declined::Refused, &status.reason)),
        Some(ArmOutcome::Fault) => Err(declined(Device::Arm, Declined::Fault, &status.reason)),
        None => Err(malformed(
            Device::Arm,
            format!("unknown outcome {}", status.outcome),
        )),
    }
}

/// The camera reading in a coin detection, or why there is none.
pub fn camera_reading(d: &CoinDetection) -> Result<CameraReading, RigError> {
    let coin = match CoinOutcome::from_wire(d.outcome) {
        Some(CoinOutcome::Coin) => {
            if !d.position_mm.iter().all(|v| v.is_finite()) || !d.diameter_mm.is_finite() {
                return Err(malformed(
                    Device::Camera,
                    format!(
                        "coin at {:?} mm with diameter {} mm is not finite",
                        d.position_mm, d.diameter_mm
                    ),
                ));
            }
            Some(CoinSighting {
                position_mm: d.position_mm,
                diameter_mm: d.diameter_mm,
            })
        }
        Some(CoinOutcome::NoCoin) => None,
        Some(CoinOutcome::NoAnswer) => {
            return Err(declined(Device::Camera, Declined::NoAnswer, &d.reason));
        }
        None => {
            return Err(malformed(
                Device::Camera,
                format!("unknown outcome {}", d.outcome),
            ));
        }
    };
    Ok(CameraReading {
        coin,
        malformed_datagrams: d.malformed_datagrams,
    })
}

#[cfg(test)]
mod tests {
    use temper_protocol::Header;

    use super::*;

    fn gripper(outcome: u32, step: [u8; 2], reason: &str) -> GripperStatus {
        GripperStatus {
            header: Header::new(1, 2),
            outcome,
            position: [2000, 1850],
            load: [0, 0],
            step,
            closed: [0, 1],
            clamped: [1, 0],
            device_time_ns: 42,
            reason: Reason::new(reason),
        }
    }

    fn detection(outcome: u32, position_mm: [f32; 2], reason: &str) -> CoinDetection {
        CoinDetection {
            header: Header::new(1, 2),
            outcome,
            position_mm,
            diameter_mm: 28.0,
            malformed_datagrams: 5,
            reason: Reason::new(reason),
        }
    }

    #[test]
    fn a_done_gripper_status_becomes_a_finger_state() {
        let f = finger_state(&gripper(0, [3, 24], "")).unwrap();
        assert_eq!(
            f,
            FingerState {
                step: [3, 24],
                closed: [false, true],
                clamped: [true, false],
                device_time_ns: 42,
            }
        );
    }

    #[test]
    fn declined_gripper_commands_carry_the_peer_reason() {
        let e = finger_state(&gripper(1, [0, 0], "action 9 is not in Table I")).unwrap_err();
        assert!(matches!(
            e,
            RigError::Peer {
                declined: Declined::Rejected,
                ..
            }
        ));
        assert!(e.to_string().contains("action 9 is not in Table I"), "{e}");
        let e = finger_state(&gripper(2, [0, 0], "")).unwrap_err();
        assert!(e.to_string().contains("no reason given"), "{e}");
    }

    #[test]
    fn bad_gripper_statuses_are_malformed() {
        for s in [gripper(9, [0, 0], ""), gripper(0, [25, 0], "")] {
            assert!(matches!(
                finger_state(&s),
                Err(RigError::Malformed {
                    device: Device::Gripper,
                    ..
                })
            ));
        }
    }

    #[test]
    fn arm_outcomes() {
        let status = |outcome, reason: &str| ArmStatus {
            header: Header::new(1, 2),
            outcome,
            position_m: [0.0; 3],
            reason: Reason::new(reason),
        };
        assert!(arm_reached(&status(0, "")).is_ok());
        let e = arm_reached(&status(1, "target outside the envelope")).unwrap_err();
        assert!(matches!(
            e,
            RigError::Peer {
                device: Device::Arm,
                declined: Declined::Refused,
                ..
            }
        ));
        assert!(e.to_string().contains("outside the envelope"), "{e}");
        assert!(matches!(
            arm_reached(&status(2, "joint 3 stalled")),
            Err(RigError::Peer {
                declined: Declined::Fault,
                ..
            })
        ));
        assert!(matches!(
            arm_reached(&status(7, "")),
            Err(RigError::Malformed { .. })
        ));
    }

    #[test]
    fn camera_outcomes() {
        let r = camera_reading(&detection(0, [1.0, 2.0], "")).unwrap();
        assert_eq!(r.coin.map(|c| c.position_mm), Some([1.0, 2.0]));
        assert_eq!(r.malformed_datagrams, 5);
        let r = camera_reading(&detection(1, [0.0, 0.0], "")).unwrap();
        assert_eq!(r.coin, None);
        let e = camera_reading(&detection(2, [0.0, 0.0], "no datagram in 2 s")).unwrap_err();
        assert!(matches!(
            e,
            RigError::Peer {
                declined: Declined::NoAnswer,
                ..
            }
        ));
        assert!(e.to_string().contains("no datagram in 2 s"), "{e}");
        assert!(matches!(
            camera_reading(&detection(0, [f32::NAN, 0.0], "")),
            Err(RigError::Malformed { .. })
        ));
        assert!(matches!(
            camera_reading(&detection(4, [0.0, 0.0], "")),
            Err(RigError::Malformed { .. })
        ));
    }
}
