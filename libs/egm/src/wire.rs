//! The one place abbegm's protobuf messages are built and read: a controller's feedback
//! (`EgmRobot`) and a sensor's joint setpoint (`EgmSensor`), each checked on the way in.

use abbegm::msg::{
    EgmClock, EgmFeedBack, EgmHeader, EgmJoints, EgmMciState, EgmMotorState, EgmPlanned,
    EgmRapidCtrlExecState, EgmRobot, EgmSensor, egm_header::MessageType,
    egm_mci_state::MciStateType, egm_motor_state::MotorStateType,
    egm_rapid_ctrl_exec_state::RapidCtrlExecStateType,
};
use prost::Message;

/// The IRB 140's six axis angles, degrees (EGM's unit).
pub type JointsDeg = [f64; 6];

/// The largest datagram either side reads: an EGM message of six joints is about 200 bytes.
pub const MAX_DATAGRAM: usize = 1500;

/// The controller's motors.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Motors {
    /// Not reported.
    Undefined,
    /// Motors on.
    On,
    /// Motors off.
    Off,
}

/// The controller's RAPID program.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rapid {
    /// Not reported.
    Undefined,
    /// Running.
    Running,
    /// Stopped.
    Stopped,
}

/// The controller's EGM session (its motion control interface, MCI).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Egm {
    /// Not reported.
    Undefined,
    /// An error stopped it.
    Error,
    /// Not running.
    Stopped,
    /// Running: it follows setpoints.
    Running,
}

/// What the controller reports of itself each cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ControllerState {
    /// Motors on or off.
    pub motors: Motors,
    /// RAPID running or stopped.
    pub rapid: Rapid,
    /// EGM running, stopped or in error.
    pub egm: Egm,
}

impl ControllerState {
    /// A controller streaming and following: motors on, RAPID running, EGM running.
    pub const RUNNING: ControllerState = ControllerState {
        motors: Motors::On,
        rapid: Rapid::Running,
        egm: Egm::Running,
    };
}

/// One cycle's feedback from the controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Feedback {
    /// The controller's sequence number.
    pub seq: u32,
    /// The controller's clock, ms.
    pub time_ms: u32,
    /// Where the axes are, degrees.
    pub joints_deg: JointsDeg,
    /// Its state.
    pub state: ControllerState,
}

/// One joint setpoint from the sensor (temper).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setpoint {
    /// The sensor's sequence number.
    pub seq: u32,
    /// The controller time of the feedback this answers, ms.
    pub time_ms: u32,
    /// Where the axes should go, degrees.
    pub joints_deg: JointsDeg,
}

/// A datagram that is not a usable EGM message, naming what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WireError {
    /// Not protobuf, or not an EGM message.
    #[error("not an EGM message: {0}")]
    Decode(String),
    /// No header, or one without its sequence number or time.
    #[error("the EGM message has no header with a sequence number and a time")]
    NoHeader,
    /// A header of another message type.
    #[error("an EGM message of type {found}, where type {expected} was expected")]
    WrongType {
        /// The type in the header.
        found: i32,
        /// The type this side reads.
        expected: &'static str,
    },
    /// No joint positions.
    #[error("the EGM {0} carries no joint positions")]
    NoJoints(&'static str),
    /// Not six joints.
    #[error("the EGM {what} has {found} joints; the IRB 140 has 6")]
    JointCount {
        /// Feedback or setpoint.
        what: &'static str,
        /// How many it has.
        found: usize,
    },
    /// A joint that is NaN or infinite.
    #[error("the EGM {what}'s axis {axis} is not finite ({value})")]
    NonFinite {
        /// Feedback or setpoint.
        what: &'static str,
        /// The axis, 1-based as ABB counts them.
        axis: usize,
        /// Its value.
        value: f64,
    },
}

fn header(seq: u32, time_ms: u32, kind: MessageType) -> EgmHeader {
    EgmHeader::new(seq, time_ms, kind)
}

fn clock(time_ms: u32) -> EgmClock {
    EgmClock::new(u64::from(time_ms / 1000), u64::from(time_ms % 1000) * 1000)
}

fn joints(what: &'static str, j: Option<&EgmJoints>) -> Result<JointsDeg, WireError> {
    let j = j.ok_or(WireError::NoJoints(what))?;
    let q: JointsDeg = j
        .joints
        .as_slice()
        .try_into()
        .map_err(|_| WireError::JointCount {
            what,
            found: j.joints.len(),
        })?;
    if let Some((k, v)) = q.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(WireError::NonFinite {
            what,
            axis: k + 1,
            value: *v,
        });
    }
    Ok(q)
}

fn checked_header(h: Option<&EgmHeader>, kind: MessageType) -> Result<(u32, u32), WireError> {
    let h = h.ok_or(WireError::NoHeader)?;
    let (Some(seq), Some(tm)) = (h.seqno, h.tm) else {
        return Err(WireError::NoHeader);
    };
    // A missing type reads as the proto default (undefined); only the expected one passes.
    let found = h.mtype.unwrap_or(MessageType::MsgtypeUndefined as i32);
    if found != kind as i32 {
        return Err(WireError::WrongType {
            found,
            expected: match kind {
                MessageType::MsgtypeData => "data (a controller's feedback)",
                _ => "correction (a sensor's setpoint)",
            },
        });
    }
    Ok((seq, tm))
}

/// The controller's datagram for `f`.
pub fn encode_feedback(f: &Feedback) -> Vec<u8> {
    let s = f.state;
    let msg = EgmRobot {
        header: Some(header(f.seq, f.time_ms, MessageType::MsgtypeData)),
        feed_back: Some(EgmFeedBack {
            joints: Some(EgmJoints::from(f.joints_deg)),
            cartesian: None,
            external_joints: None,
            time: Some(clock(f.time_ms)),
        }),
        motor_state: Some(EgmMotorState {
            state: match s.motors {
                Motors::Undefined => MotorStateType::MotorsUndefined,
                Motors::On => MotorStateType::MotorsOn,
                Motors::Off => MotorStateType::MotorsOff,
            } as i32,
        }),
        mci_state: Some(EgmMciState {
            state: match s.egm {
                Egm::Undefined => MciStateType::MciUndefined,
                Egm::Error => MciStateType::MciError,
                Egm::Stopped => MciStateType::MciStopped,
                Egm::Running => MciStateType::MciRunning,
            } as i32,
        }),
        rapid_exec_state: Some(EgmRapidCtrlExecState {
            state: match s.rapid {
                Rapid::Undefined => RapidCtrlExecStateType::RapidUndefined,
                Rapid::Running => RapidCtrlExecStateType::RapidRunning,
                Rapid::Stopped => RapidCtrlExecStateType::RapidStopped,
            } as i32,
        }),
        ..EgmRobot::default()
    };
    msg.encode_to_vec()
}

/// Reads a controller's datagram: a data message with six finite joints. A state the
/// controller leaves out (or one of a value this side does not know) reads as undefined.
pub fn decode_feedback(bytes: &[u8]) -> Result<Feedback, WireError> {
    let m = EgmRobot::decode(bytes).map_err(|e| WireError::Decode(e.to_string()))?;
    let (seq, time_ms) = checked_header(m.header.as_ref(), MessageType::MsgtypeData)?;
    let joints_deg = joints(
        "feedback",
        m.feed_back.as_ref().and_then(|f| f.joints.as_ref()),
    )?;
    let motors = match m
        .motor_state
        .and_then(|s| MotorStateType::try_from(s.state).ok())
    {
        Some(MotorStateType::MotorsOn) => Motors::On,
        Some(MotorStateType::MotorsOff) => Motors::Off,
        _ => Motors::Undefined,
    };
    let rapid = match m
        .rapid_exec_state
        .and_then(|s| RapidCtrlExecStateType::try_from(s.state).ok())
    {
        Some(RapidCtrlExecStateType::RapidRunning) => Rapid::Running,
        Some(RapidCtrlExecStateType::RapidStopped) => Rapid::Stopped,
        _ => Rapid::Undefined,
    };
    let egm = match m
        .mci_state
        .and_then(|s| MciStateType::try_from(s.state).ok())
    {
        Some(MciStateType::MciRunning) => Egm::Running,
        Some(MciStateType::MciStopped) => Egm::Stopped,
        Some(MciStateType::MciError) => Egm::Error,
        _ => Egm::Undefined,
    };
    Ok(Feedback {
        seq,
        time_ms,
        joints_deg,
        state: ControllerState { motors, rapid, egm },
    })
}

/// The sensor's datagram for `s` (a correction message with a planned joint position).
pub fn encode_setpoint(s: &Setpoint) -> Vec<u8> {
    SetpointEncoder::default().encode(s).to_vec()
}

/// Encodes setpoints into one message and one buffer it keeps, so the stream allocates
/// nothing per cycle once the first is out.
#[derive(Debug)]
pub struct SetpointEncoder {
    msg: EgmSensor,
    buf: Vec<u8>,
}

impl Default for SetpointEncoder {
    fn default() -> Self {
        Self {
            msg: EgmSensor {
                header: Some(header(0, 0, MessageType::MsgtypeCorrection)),
                planned: Some(EgmPlanned::joints([0.0; 6], clock(0))),
                speed_ref: None,
            },
            buf: Vec::with_capacity(MAX_DATAGRAM),
        }
    }
}

impl SetpointEncoder {
    /// The datagram for `s`, valid until the next call.
    pub fn encode(&mut self, s: &Setpoint) -> &[u8] {
        if let Some(h) = self.msg.header.as_mut() {
            h.seqno = Some(s.seq);
            h.tm = Some(s.time_ms);
        }
        if let Some(p) = self.msg.planned.as_mut() {
            if let Some(j) = p.joints.as_mut() {
                j.joints.clear();
                j.joints.extend_from_slice(&s.joints_deg);
            }
            p.time = Some(clock(s.time_ms));
        }
        self.buf.clear();
        // A Vec grows as needed: encoding into one cannot fail.
        let _ = self.msg.encode(&mut self.buf);
        &self.buf
    }
}

/// Reads a sensor's datagram: a correction message with six finite planned joints.
pub fn decode_setpoint(bytes: &[u8]) -> Result<Setpoint, WireError> {
    let m = EgmSensor::decode(bytes).map_err(|e| WireError::Decode(e.to_string()))?;
    let (seq, time_ms) = checked_header(m.header.as_ref(), MessageType::MsgtypeCorrection)?;
    let joints_deg = joints(
        "setpoint",
        m.planned.as_ref().and_then(|p| p.joints.as_ref()),
    )?;
    Ok(Setpoint {
        seq,
        time_ms,
        joints_deg,
    })
}

#[cfg(test)]
mod tests {
    use rand::{RngExt, SeedableRng};

    use super::*;

    const Q: JointsDeg = [1.5, -20.0, 30.25, 0.0, 89.5, -179.0];

    #[test]
    fn feedback_and_setpoints_round_trip() {
        let f = Feedback {
            seq: 7,
            time_ms: 123_456,
            joints_deg: Q,
            state: ControllerState {
                motors: Motors::Off,
                rapid: Rapid::Stopped,
                egm: Egm::Error,
            },
        };
        assert_eq!(decode_feedback(&encode_feedback(&f)), Ok(f));
        let running = Feedback {
            state: ControllerState::RUNNING,
            ..f
        };
        assert_eq!(decode_feedback(&encode_feedback(&running)), Ok(running));
        let s = Setpoint {
            seq: 9,
            time_ms: 4,
            joints_deg: Q,
        };
        assert_eq!(decode_setpoint(&encode_setpoint(&s)), Ok(s));
        // One encoder, many setpoints: each datagram is its own setpoint's.
        let mut e = SetpointEncoder::default();
        for k in 0..3u32 {
            let next = Setpoint {
                seq: k,
                time_ms: 4 * k,
                joints_deg: [f64::from(k); 6],
            };
            assert_eq!(decode_setpoint(e.encode(&next)), Ok(next));
        }
        assert!(encode_feedback(&f).len() < MAX_DATAGRAM);
    }

    #[test]
    fn each_side_refuses_the_others_message_and_bad_joints_by_name() {
        let s = encode_setpoint(&Setpoint {
            seq: 1,
            time_ms: 0,
            joints_deg: Q,
        });
        let e = decode_feedback(&s).unwrap_err();
        // A setpoint's fields do not make a feedback: no joints, or the wrong type.
        assert!(
            matches!(
                e,
                WireError::WrongType { .. } | WireError::NoJoints(_) | WireError::Decode(_)
            ),
            "{e}"
        );
        let f = encode_feedback(&Feedback {
            seq: 1,
            time_ms: 0,
            joints_deg: Q,
            state: ControllerState::RUNNING,
        });
        assert!(decode_setpoint(&f).is_err());

        let five = EgmSensor::joint_target(1, vec![0.0; 5], clock(0)).encode_to_vec();
        assert_eq!(
            decode_setpoint(&five).unwrap_err().to_string(),
            "the EGM setpoint has 5 joints; the IRB 140 has 6"
        );
        let mut nan = Q;
        nan[2] = f64::NAN;
        let bad = EgmSensor::joint_target(1, nan, clock(0)).encode_to_vec();
        assert_eq!(
            decode_setpoint(&bad).unwrap_err().to_string(),
            "the EGM setpoint's axis 3 is not finite (NaN)"
        );
        let headless = EgmSensor {
            header: None,
            ..EgmSensor::joint_target(1, Q, clock(0))
        }
        .encode_to_vec();
        assert_eq!(decode_setpoint(&headless), Err(WireError::NoHeader));
        assert!(matches!(
            decode_feedback(b"x,y,d"),
            Err(WireError::Decode(_))
        ));
    }

    /// Random bytes, and valid messages with random bytes flipped, into both decoders: an
    /// error or a checked message, never a panic.
    #[test]
    fn random_bytes_into_either_decoder_never_panic() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(15);
        let valid = [
            encode_feedback(&Feedback {
                seq: 3,
                time_ms: 12,
                joints_deg: Q,
                state: ControllerState::RUNNING,
            }),
            encode_setpoint(&Setpoint {
                seq: 3,
                time_ms: 12,
                joints_deg: Q,
            }),
        ];
        let (mut ok, mut refused) = (0, 0);
        for i in 0..200_000 {
            let bytes: Vec<u8> = if i % 2 == 0 {
                let n = rng.random_range(0..300);
                (0..n).map(|_| rng.random()).collect()
            } else {
                let mut b = valid[i % 4 / 2].clone();
                for _ in 0..rng.random_range(1..4) {
                    let k = rng.random_range(0..b.len());
                    b[k] = rng.random();
                }
                b
            };
            for r in [
                decode_feedback(&bytes).map(|f| f.joints_deg),
                decode_setpoint(&bytes).map(|s| s.joints_deg),
            ] {
                match r {
                    Ok(q) => {
                        assert!(q.iter().all(|v| v.is_finite()));
                        ok += 1;
                    }
                    Err(_) => refused += 1,
                }
            }
        }
        // Both outcomes occur: the flips sometimes leave a valid message.
        assert!(ok > 0 && refused > 0, "{ok} {refused}");
    }
}
