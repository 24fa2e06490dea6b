//! Learner ↔ camera messages of the S1 smart camera (coin detection).

#[cfg(feature = "ipc")]
use iceoryx2::prelude::ZeroCopySend;

use crate::{Header, Reason, Scope, Topic, impl_message};

/// Learner → camera: read the smart camera once.
#[derive(Debug, Clone, Copy)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("temper::CoinRequest")
)]
#[repr(C)]
pub struct CoinRequest {
    /// Request header; the detection echoes `seq`.
    pub header: Header,
}

/// What the smart camera saw.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum CoinOutcome {
    /// A coin (the OK state): position and diameter are set.
    Coin = 0,
    /// No coin (the Nothing state, an all-zeros datagram): the coin was picked.
    NoCoin = 1,
    /// No valid datagram arrived in time ([`CoinDetection::reason`] says what happened).
    NoAnswer = 2,
}

impl CoinOutcome {
    /// Decodes the wire value.
    pub fn from_wire(v: u32) -> Option<Self> {
        match v {
            0 => Some(Self::Coin),
            1 => Some(Self::NoCoin),
            2 => Some(Self::NoAnswer),
            _ => None,
        }
    }
}

/// Camera → learner: one smart-camera reading.
#[derive(Debug, Clone, Copy)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("temper::CoinDetection")
)]
#[repr(C)]
pub struct CoinDetection {
    /// Reply header: echoes the request's `seq`.
    pub header: Header,
    /// A [`CoinOutcome`] wire value.
    pub outcome: u32,
    /// Coin centre in the camera frame, mm.
    pub position_mm: [f32; 2],
    /// Coin diameter, mm.
    pub diameter_mm: f32,
    /// Malformed datagrams this camera has received since it started.
    pub malformed_datagrams: u64,
    /// Why there was no answer.
    pub reason: Reason,
}

impl_message!(CoinRequest, CoinDetection);

/// `rig/camera/coin_request`.
pub struct CoinRequestTopic;
impl Topic for CoinRequestTopic {
    type Payload = CoinRequest;
    const PATH: &'static str = "camera/coin_request";
    const SCOPE: Scope = Scope::Rig;
}

/// `rig/camera/coin`.
pub struct CoinDetectionTopic;
impl Topic for CoinDetectionTopic {
    type Payload = CoinDetection;
    const PATH: &'static str = "camera/coin";
    const SCOPE: Scope = Scope::Rig;
}

crate::wire_struct!(CoinRequest { header: Header });

crate::wire_struct!(CoinDetection {
    header: Header,
    outcome: u32,
    position_mm: [f32; 2],
    diameter_mm: f32,
    malformed_datagrams: u64,
    reason: Reason
});
