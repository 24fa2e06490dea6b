//! Every service of a rig the recorder can tap, and how each sample is captured: its exact
//! bytes (the payload's wire form, see `temper_protocol::wire`) and what view of it to write.

use temper_protocol::arm::{ArmGoalTopic, ArmStatusTopic, SimArmCommandTopic, SimArmStateTopic};
use temper_protocol::camera::{CoinDetectionTopic, CoinRequestTopic};
use temper_protocol::control::{RigReport, RigReportTopic};
use temper_protocol::frame::{FRAME_PATH, FrameHeader, FrameRequestTopic};
use temper_protocol::gripper::{GripperCommandTopic, GripperStatusTopic};
use temper_protocol::header::Message as _;
use temper_protocol::percept::ScenePerceptTopic;
use temper_protocol::s0_scene::{ObjectResetTopic, WorldRequestTopic, WorldStateTopic};
use temper_protocol::s0_trial::{
    GraspPairsRequestTopic, GraspPairsTopic, S0ArmGoalTopic, S0ArmStatusTopic, SimToolCommandTopic,
    SimToolStateTopic,
};
use temper_protocol::scene::{SceneReadyTopic, SceneResetTopic};
use temper_protocol::servo::{GripperBusStateTopic, GripperBusWriteTopic};
use temper_protocol::wire::{self, Wire};
use temper_protocol::{ControlTopic, Topic, codec};
use temper_runtime::slice_channel::EDGES_PATH;
use temper_runtime::tap::{ControlTap, PublisherId, SliceTap, TopicTap};
use temper_runtime::{Actor, RuntimeError};

/// The rig path of a learner's reports, as the recorder hears them.
pub const REPORTS_PATH: &str = RigReportTopic::PATH;

/// Every recordable path below a rig, in the order the recorder reads them.
pub const PATHS: &[&str] = &[
    FRAME_PATH,
    EDGES_PATH,
    FrameRequestTopic::PATH,
    ScenePerceptTopic::PATH,
    GraspPairsRequestTopic::PATH,
    GraspPairsTopic::PATH,
    S0ArmGoalTopic::PATH,
    S0ArmStatusTopic::PATH,
    GripperCommandTopic::PATH,
    GripperStatusTopic::PATH,
    ObjectResetTopic::PATH,
    WorldRequestTopic::PATH,
    WorldStateTopic::PATH,
    SimToolCommandTopic::PATH,
    SimToolStateTopic::PATH,
    SceneResetTopic::PATH,
    SceneReadyTopic::PATH,
    CoinRequestTopic::PATH,
    CoinDetectionTopic::PATH,
    ArmGoalTopic::PATH,
    ArmStatusTopic::PATH,
    SimArmCommandTopic::PATH,
    SimArmStateTopic::PATH,
    GripperBusWriteTopic::PATH,
    GripperBusStateTopic::PATH,
    REPORTS_PATH,
];

/// What the viewable channel of a captured sample shows.
#[derive(Debug, Clone)]
pub enum View {
    /// The payload's fields as JSON (decoded from the exact bytes when written).
    Fields(fn(&[u8]) -> Option<serde_json::Value>),
    /// A depth frame: `foxglove.RawImage` of the points' z, and the camera's mount (made
    /// from the exact bytes when written).
    Depth,
    /// An edge cloud in the table frame: `foxglove.PointCloud` (made from the exact bytes).
    Cloud,
    /// A learner report, decoded (`None`: it did not decode), and as JSON: the trial's
    /// decision, or what was wrong with it.
    Report(Option<temper_protocol::control::Report>, serde_json::Value),
}

/// One sample as the recorder took it from shared memory.
#[derive(Debug, Clone)]
pub struct Captured {
    /// Its path below the rig.
    pub path: &'static str,
    /// The type name of its exact bytes.
    pub type_name: &'static str,
    /// The field list of its exact bytes.
    pub fields: &'static str,
    /// The publisher it came from.
    pub publisher: PublisherId,
    /// The publisher's count of it ([`temper_protocol::Header::sent`]).
    pub sent: u64,
    /// Its send time, `CLOCK_MONOTONIC` ns.
    pub stamp_ns: u64,
    /// When the recorder read it, `CLOCK_MONOTONIC` ns.
    pub read_ns: u64,
    /// The exact bytes.
    pub raw: Vec<u8>,
    /// The viewable form.
    pub view: View,
    /// A learner's `--config`, on the first report of its process.
    pub learner_config: Option<String>,
}

/// A tapped service: attaches when ready, then yields its samples.
pub trait Source {
    /// Its path below the rig.
    fn path(&self) -> &'static str;
    /// Subscribes if the service is ready; true once subscribed.
    fn attach(&mut self, actor: &Actor) -> Result<bool, RuntimeError>;
    /// Appends every queued sample to `out`.
    fn drain(&mut self, out: &mut Vec<Captured>) -> Result<(), RuntimeError>;
}

fn fields_json<T: Wire>(bytes: &[u8]) -> Option<serde_json::Value> {
    wire::from_bytes::<T>(bytes).ok().map(|v| v.json())
}

struct Typed<T: Topic> {
    tap: TopicTap<T>,
}

impl<T: Topic> Source for Typed<T>
where
    T::Payload: Wire,
{
    fn path(&self) -> &'static str {
        T::PATH
    }
    fn attach(&mut self, actor: &Actor) -> Result<bool, RuntimeError> {
        self.tap.attach(actor)
    }
    fn drain(&mut self, out: &mut Vec<Captured>) -> Result<(), RuntimeError> {
        while let Some((publisher, msg)) = self.tap.try_recv()? {
            let h = *msg.header();
            out.push(Captured {
                path: T::PATH,
                type_name: <T::Payload as Wire>::NAME,
                fields: <T::Payload as Wire>::FIELDS,
                publisher,
                sent: h.sent,
                stamp_ns: h.stamp_ns,
                read_ns: temper_runtime::now_ns(),
                raw: wire::to_bytes(&msg),
                view: View::Fields(fields_json::<T::Payload>),
                learner_config: None,
            });
        }
        Ok(())
    }
}

/// The field list of a slice sample's exact bytes.
pub const SLICE_FIELDS: &str =
    "header: FrameHeader; points: [[f32; 3]; width × height, or the rest of the message]; ";

/// The wire length of a [`FrameHeader`], which leads a slice's exact bytes.
pub const FRAME_HEADER_BYTES: usize = 136;

/// A slice's exact bytes split into its header and its points' bytes (12 a point, x, y, z
/// little-endian); `None` when they are not a header and whole points.
pub fn slice_parts(raw: &[u8]) -> Option<(FrameHeader, &[u8])> {
    if raw.len() < FRAME_HEADER_BYTES || !(raw.len() - FRAME_HEADER_BYTES).is_multiple_of(12) {
        return None;
    }
    let header = wire::from_bytes(&raw[..FRAME_HEADER_BYTES]).ok()?;
    Some((header, &raw[FRAME_HEADER_BYTES..]))
}

/// The points of a slice's points' bytes, each x, y, z.
pub fn points_of(bytes: &[u8]) -> impl Iterator<Item = [f32; 3]> + '_ {
    let f = |b: &[u8]| f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
    bytes
        .chunks_exact(12)
        .map(move |p| [f(&p[..4]), f(&p[4..8]), f(&p[8..])])
}

/// The exact bytes of a slice sample: its header's wire bytes, then every point's x, y, z.
pub fn slice_bytes(header: &FrameHeader, points: &[[f32; 3]]) -> Vec<u8> {
    let mut raw = wire::to_bytes(header);
    if cfg!(target_endian = "little") {
        // The points' memory is their wire form already: copied in one go.
        raw.extend_from_slice(bytemuck::cast_slice::<[f32; 3], u8>(points));
    } else {
        raw.reserve(points.len() * 12);
        for p in points {
            p.put(&mut raw);
        }
    }
    raw
}

struct Slices {
    path: &'static str,
    depth: bool,
    tap: SliceTap<FrameHeader>,
}

impl Source for Slices {
    fn path(&self) -> &'static str {
        self.path
    }
    fn attach(&mut self, actor: &Actor) -> Result<bool, RuntimeError> {
        self.tap.attach(actor)
    }
    fn drain(&mut self, out: &mut Vec<Captured>) -> Result<(), RuntimeError> {
        while let Some((publisher, slice)) = self.tap.try_recv()? {
            // One copy out of shared memory; the views are the writer's work.
            let header = *slice.header();
            let raw = slice_bytes(&header, slice.points());
            drop(slice);
            let view = if self.depth { View::Depth } else { View::Cloud };
            out.push(Captured {
                path: self.path,
                type_name: "temper::FrameSlice",
                fields: SLICE_FIELDS,
                publisher,
                sent: header.header.sent,
                stamp_ns: header.header.stamp_ns,
                read_ns: temper_runtime::now_ns(),
                raw,
                view,
                learner_config: None,
            });
        }
        Ok(())
    }
}

struct Reports {
    tap: ControlTap<RigReportTopic>,
}

impl Source for Reports {
    fn path(&self) -> &'static str {
        REPORTS_PATH
    }
    fn attach(&mut self, actor: &Actor) -> Result<bool, RuntimeError> {
        self.tap.attach(actor)
    }
    fn drain(&mut self, out: &mut Vec<Captured>) -> Result<(), RuntimeError> {
        while let Some((publisher, raw)) = self.tap.try_recv()? {
            let read_ns = temper_runtime::now_ns();
            // A report that does not decode is kept as bytes, with the problem as its view.
            let (sent, stamp_ns, view, learner_config) = match codec::decode::<RigReport>(&raw) {
                Ok(r) => {
                    let json = serde_json::to_value(&r.report).unwrap_or_default();
                    (
                        r.sent,
                        r.stamp_ns,
                        View::Report(Some(r.report), json),
                        r.config,
                    )
                }
                Err(e) => {
                    let json = serde_json::json!({ "undecodable": e.to_string() });
                    (0, read_ns, View::Report(None, json), None)
                }
            };
            out.push(Captured {
                path: REPORTS_PATH,
                type_name: "temper::RigReport",
                fields: "bincode of temper_protocol::control::RigReport; ",
                publisher,
                sent,
                stamp_ns,
                read_ns,
                raw,
                view,
                learner_config,
            });
        }
        Ok(())
    }
}

fn typed<T: Topic + 'static>(actor: &Actor, request: bool) -> Result<Box<dyn Source>, RuntimeError>
where
    T::Payload: Wire,
{
    Ok(Box::new(Typed::<T> {
        tap: TopicTap::new(actor, request)?,
    }))
}

/// The taps of every path `keep` accepts, in [`PATHS`] order. A request service (its sender
/// needs a receiver) is tapped only once its server subscribed.
pub fn sources(
    actor: &Actor,
    keep: impl Fn(&str) -> bool,
) -> Result<Vec<Box<dyn Source>>, RuntimeError> {
    let all: Vec<Box<dyn Source>> = vec![
        Box::new(Slices {
            path: FRAME_PATH,
            depth: true,
            tap: SliceTap::new(actor, FRAME_PATH)?,
        }),
        Box::new(Slices {
            path: EDGES_PATH,
            depth: false,
            tap: SliceTap::new(actor, EDGES_PATH)?,
        }),
        typed::<FrameRequestTopic>(actor, true)?,
        typed::<ScenePerceptTopic>(actor, false)?,
        typed::<GraspPairsRequestTopic>(actor, true)?,
        typed::<GraspPairsTopic>(actor, false)?,
        typed::<S0ArmGoalTopic>(actor, true)?,
        typed::<S0ArmStatusTopic>(actor, false)?,
        typed::<GripperCommandTopic>(actor, true)?,
        typed::<GripperStatusTopic>(actor, false)?,
        typed::<ObjectResetTopic>(actor, true)?,
        typed::<WorldRequestTopic>(actor, true)?,
        typed::<WorldStateTopic>(actor, false)?,
        typed::<SimToolCommandTopic>(actor, true)?,
        typed::<SimToolStateTopic>(actor, false)?,
        typed::<SceneResetTopic>(actor, true)?,
        typed::<SceneReadyTopic>(actor, false)?,
        typed::<CoinRequestTopic>(actor, true)?,
        typed::<CoinDetectionTopic>(actor, false)?,
        typed::<ArmGoalTopic>(actor, true)?,
        typed::<ArmStatusTopic>(actor, false)?,
        typed::<SimArmCommandTopic>(actor, true)?,
        typed::<SimArmStateTopic>(actor, false)?,
        typed::<GripperBusWriteTopic>(actor, true)?,
        typed::<GripperBusStateTopic>(actor, false)?,
        Box::new(Reports {
            tap: ControlTap::new(actor)?,
        }),
    ];
    debug_assert_eq!(all.len(), PATHS.len());
    // Reports always: they say which run a message belongs to.
    Ok(all
        .into_iter()
        .filter(|s| s.path() == REPORTS_PATH || keep(s.path()))
        .collect())
}
