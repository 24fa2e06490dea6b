//! Depth frames: an organized cloud as an iceoryx2 slice of `[f32; 3]`, with this header.

#[cfg(feature = "ipc")]
use iceoryx2::prelude::ZeroCopySend;

use crate::{Header, Scope, Topic, impl_message};

/// The user header of a depth frame; the payload is `width × height` points, row-major, in the
/// camera's optical frame (z forward, x right, y down), NaN where invalid.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("temper::FrameHeader")
)]
#[repr(C)]
pub struct FrameHeader {
    /// Header: `seq` echoes the [`FrameRequest`] that asked for the frame.
    pub header: Header,
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Intrinsics: fx, fy, cx, cy, px.
    pub intrinsics: [f64; 4],
    /// The camera's pose in the world frame: translation (m) and unit quaternion (i, j, k, w).
    pub camera_pose: [f64; 7],
    /// Device time of the exposure, ns (simulated on a sim rig).
    pub device_time_ns: u64,
}

/// Learner → camera: take one frame.
#[derive(Debug, Clone, Copy)]
#[cfg_attr(
    feature = "ipc",
    derive(ZeroCopySend),
    type_name("temper::FrameRequest")
)]
#[repr(C)]
pub struct FrameRequest {
    /// Request header; the frame echoes `seq`.
    pub header: Header,
}

impl_message!(FrameRequest);

/// `rig/camera/frame_request`.
pub struct FrameRequestTopic;
impl Topic for FrameRequestTopic {
    type Payload = FrameRequest;
    const PATH: &'static str = "camera/frame_request";
    const SCOPE: Scope = Scope::Rig;
}

/// The service path of depth frames (a slice service; see the runtime's frame channel).
pub const FRAME_PATH: &str = "camera/depth";

crate::wire_struct!(FrameHeader {
    header: Header,
    width: u32,
    height: u32,
    intrinsics: [f64; 4],
    camera_pose: [f64; 7],
    device_time_ns: u64
});

crate::wire_struct!(FrameRequest { header: Header });
