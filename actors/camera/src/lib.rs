//! temper-camera: the camera actor of a rig. It serves two things:
//!
//! - **coin readings** (S1) from the smart-camera UDP source (science §4.4), below;
//! - **depth frames** (S0) on request ([`temper_protocol::frame::FrameRequestTopic`]), as
//!   organized `[f32; 3]` clouds on the zero-copy frame service, from one of two sources
//!   ([`graspability::DepthSource`]): `depth`, rendered from the simulator's world
//!   ([`graspability::sim`], a sim rig), or `pcd`, replayed from recorded PCD files
//!   ([`graspability::replay`], see "PCD replay" below). Perception and planning cannot tell
//!   the two apart, except by the frames' content.
//!
//! # Layout
//! - [`coin`] (S1): the smart camera's UDP link, its receiver thread, the reading board and
//!   the coin detection; the `udp` section ([`coin::UdpConfig`]).
//! - [`graspability`] (S0): the depth sources (sim renderer, PCD replay with its pacing and
//!   playlist); the `depth` and `pcd` sections ([`graspability::config`]).
//! - [`config`]: the actor's JSON, one section per source; [`actor`]: the actor ([`run`]).
//!
//! # Dependencies
//! - `temper-protocol`, `temper-runtime`: the messages and the actor harness (IPC).
//! - `temper-sim-world`: the sim source's world model and renderer (the library the simulator
//!   serves too), and the S0 camera mount used as the replay's default pose.
//! - `temper-pcd`: PCL's PCD reader for the replay, the same one perception uses.
//! - `serde`/`serde_json`: the typed JSON configuration; `thiserror` in the library, `anyhow`
//!   in [`run`]; `tracing` for logs.
//!
//! # The smart-camera datagram
//!
//! The smart camera (science §4.4) runs a Read → OK / Nothing state machine
//! and reports each reading as one UDP datagram of ASCII text:
//!
//! | datagram | meaning |
//! |---|---|
//! | `x,y,d\n`, e.g. `12.5,-3.0,28.4\n` | OK: a coin centred at (x, y) mm in the camera frame, diameter d mm |
//! | `0,0,0\n` | Nothing: no coin on the table (after a grasp: the coin was picked) |
//! | `READ\n` | the trigger this camera sends to an on-request smart camera |
//!
//! Numbers are decimal; spaces around them and a trailing `\r\n` are accepted. Anything else
//! (wrong field count, a non-number, NaN or infinity, a non-positive diameter with a position,
//! non-text, more than 128 bytes) is **malformed**: it is counted, logged (the first 5, then one
//! line per 1000) and otherwise ignored, never fatal. Datagrams from a source not listed in
//! `udp.allow_from` are counted the same way. Every reply carries the count so far in
//! `malformed_datagrams`. The one parser is `temper_protocol::smart_camera::parse`.
//!
//! # Modes
//!
//! - **Passive** (`udp.trigger` unset, the paper's camera): the smart camera pushes a datagram
//!   every cycle (2 s in the paper) to `udp.bind`. A coin request waits for the next valid
//!   reading that arrives after the request.
//! - **On request** (`udp.trigger = "host:port"`): a coin request sends `READ\n` from the
//!   bound socket to that address and waits for a valid reading that arrives after it.
//!
//! Either way a request waits at most `udp.answer_timeout_s` (3 s, longer than the 2 s cycle)
//! and is answered `Coin`, `NoCoin`, or `NoAnswer` with a reason naming the timeout. A
//! receiver thread drains the socket continuously and only valid readings wake a waiting
//! request, so a flood of garbage cannot starve a real answer.
//!
//! # Configuration (JSON, all fields optional)
//!
//! ```json
//! { "udp": { "bind": "127.0.0.1:0", "trigger": null, "answer_timeout_s": 3.0, "allow_from": [] } }
//! ```
//!
//! `bind` port 0 picks a free port (logged at info on start); a passive camera needs a fixed
//! port, since the smart camera must know where to push.
//!
//! # PCD replay
//!
//! The `pcd` source answers each frame request with the next recorded cloud, so perception and
//! planning run on clouds from a real Xtion or RealSense with no camera driver attached:
//!
//! ```json
//! { "pcd": {
//!     "dir": "/data/rig1/session3",
//!     "files": [],
//!     "loop": true,
//!     "fps": 30.0,
//!     "width": 640, "height": 480,
//!     "intrinsics": [575.8157, 575.8157, 314.5, 235.5],
//!     "camera_pose": [0.30, -0.85, 0.55, -0.8723, 0.0, 0.0, 0.4889]
//! } }
//! ```
//!
//! | field | default | meaning |
//! |---|---|---|
//! | `files` | `[]` | the files, played in this order |
//! | `dir` | none | or a folder: its `*.pcd` files (any case) in name (byte) order, listed once at start |
//! | `loop` | `true` | after the last file start again; `false`: later requests are refused with "replay is over" |
//! | `fps` | `30` | frames per second (science §1.8: the Xtion's 30 fps), at most 1000; `0` = as fast as asked |
//! | `width`, `height` | 640, 480 | the image: every file must be an organized cloud of exactly this size |
//! | `intrinsics` | Xtion scaled | `[fx, fy, cx, cy]` in px (science §1.8 Xtion at 640×480, scaled to the image), copied into each frame header |
//! | `camera_pose` | the S0 mount | optical frame → world (robot base) as `[tx, ty, tz, qx, qy, qz, qw]`, m; the quaternion is normalised (its norm must be within 10⁻³ of 1) |
//!
//! Exactly one of `files` and `dir` is given; relative paths resolve against the camera
//! process's working directory, so prefer absolute ones. `depth` and `pcd` cannot both be set.
//! A PCD file carries only a VIEWPOINT, which the replay ignores: the header's intrinsics and
//! pose come from the configuration. Use the values of the camera that recorded the clouds and
//! its hand-eye calibration (most tools print translation then quaternion x y z w, this order);
//! the grasp planner turns the cloud into world coordinates with `camera_pose`.
//!
//! **Pacing** ([`graspability::pacing`]): at `fps > 0` frames go out on a grid of ticks
//! `k / fps` s after the source started, one frame per tick, a request waiting for the next
//! free tick (at most one period, a burst is spread out); `device_time_ns` in the header is
//! the tick's time. At
//! `fps = 0` each request is answered as soon as its file is read. Keep `1 / fps` well below
//! the requesters' reply timeouts.
//!
//! **What a file must be**: PCD v0.7, ascii, binary or binary_compressed, with float x y z
//! (other fields such as rgb/rgba are skipped), organized (`WIDTH × HEIGHT` = the image, so an
//! unorganized `HEIGHT 1` cloud is refused), in metres in the camera *optical* frame (z
//! forward, x right, y down), NaN for pixels without a return. A file that cannot be read, is
//! truncated or malformed, has another size, or has no valid point is refused with an error
//! naming the file and the problem ([`ReplayError`]): the request gets no frame (the
//! requester times out), the camera logs a warning and the next request gets the next file.
//! A configuration error (a missing folder, an empty list, a bad pose) stops the camera at
//! start with the field named.
//!
//! # Recording clouds to replay
//!
//! - **From a temper rig** (sim or real, any depth source): with the rig's actors running,
//!   `temper capture --domain D --rig rig0 --pcd /data/rec/0001.pcd` writes one frame
//!   (binary_compressed by default, `--encoding ascii|binary` otherwise; `--present cube`
//!   first puts an object on a sim rig). Number the files with zero padding so name order is
//!   capture order.
//! - **With PCL** and an OpenNI camera (Xtion, Kinect): PCL's `pcl_openni_pcd_recorder` app
//!   writes the grabber's organized 640×480 `PointXYZRGBA` clouds, in metres in the optical
//!   frame, one file per frame named by its time: they replay as they are. Any program that
//!   calls `pcl::io::savePCDFile` on an organized cloud from a PCL grabber works the same.
//! - **From ROS** (a RealSense driver publishing an ordered point cloud, or openni2_launch):
//!   `rosrun pcl_ros pointcloud_to_pcd input:=/camera/depth/color/points` writes one file per
//!   message named by its time stamp. Check the cloud is organized and its `frame_id` is an
//!   optical frame, and set `width`, `height` and `intrinsics` to the stream's (e.g. 848×480
//!   for a D435 at its native depth resolution).
//!
//! `temper perceive FILE.pcd` checks a recording reads and shows a table and objects before a
//! replay. To replay, give the rig's camera the `pcd` section (by hand:
//! `temper actor camera --domain D --rig rig0 --config '{"pcd":{"dir":"/data/rec"}}'`).

#![warn(missing_docs)]

pub mod actor;
pub mod coin;
pub mod config;
pub mod graspability;

pub use actor::run;
pub use coin::{Mode, NoAnswer, SmartCameraLink, UdpConfig, UdpSettings};
pub use config::Config;
pub use graspability::{
    PcdReplayConfig, Replay, ReplayError, ReplayFrame, ReplaySettings, load_frame,
};
