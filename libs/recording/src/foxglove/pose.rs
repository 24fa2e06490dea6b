//! Poses as `foxglove.PoseInFrame` (the tool pose) and `foxglove.FrameTransform` (the camera
//! mount, or any frame in another).

use super::messages::{FrameTransform, Pose, PoseInFrame, Timestamp, to_json};

/// A pose `[x, y, z, qx, qy, qz, qw]` (m, unit quaternion) in `frame_id`, as foxglove.PoseInFrame.
pub fn pose_in_frame(stamp_ns: u64, frame_id: &str, pose: [f64; 7]) -> Vec<u8> {
    to_json(&PoseInFrame {
        timestamp: Timestamp::from_ns(stamp_ns),
        frame_id: frame_id.to_owned(),
        pose: Pose::from_array(pose),
    })
}

/// Frame `child` in frame `parent` at `pose` `[x, y, z, qx, qy, qz, qw]`, as foxglove.FrameTransform.
pub fn frame_transform(stamp_ns: u64, parent: &str, child: &str, pose: [f64; 7]) -> Vec<u8> {
    let Pose {
        position,
        orientation,
    } = Pose::from_array(pose);
    to_json(&FrameTransform {
        timestamp: Timestamp::from_ns(stamp_ns),
        parent_frame_id: parent.to_owned(),
        child_frame_id: child.to_owned(),
        translation: position,
        rotation: orientation,
    })
}
