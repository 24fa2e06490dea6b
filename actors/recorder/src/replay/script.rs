//! What a replay of one actor does, read from a recording: the services it uses, and their
//! recorded messages in send order, each an input to send or an output to await.

use std::collections::BTreeMap;

use temper_protocol::Topic;
use temper_protocol::arm::{ArmGoalTopic, ArmStatusTopic, SimArmCommandTopic, SimArmStateTopic};
use temper_protocol::camera::{CoinDetectionTopic, CoinRequestTopic};
use temper_protocol::control::{ActorKind, Report, RigReport};
use temper_protocol::frame::{FRAME_PATH, FrameRequestTopic};
use temper_protocol::gripper::{GripperCommandTopic, GripperStatusTopic};
use temper_protocol::percept::ScenePerceptTopic;
use temper_protocol::s0_scene::ObjectResetTopic;
use temper_protocol::s0_trial::{
    GraspPairsRequestTopic, GraspPairsTopic, S0ArmGoalTopic, S0ArmStatusTopic, SimToolCommandTopic,
    SimToolStateTopic,
};
use temper_protocol::scene::{SceneReadyTopic, SceneResetTopic};
use temper_protocol::servo::{GripperBusStateTopic, GripperBusWriteTopic};
use temper_recording::{RAW_PREFIX, Recording};
use temper_runtime::Actor;
use temper_runtime::slice_channel::EDGES_PATH;

use super::ReplayError;
use super::ports::{self, EdgesIn, EdgesOut, FramesIn, Port, ReportsOut};
use crate::record::{ACTORS_METADATA, LEARNER_METADATA};
use crate::topics::REPORTS_PATH;

/// One recorded message of the replayed actor's services.
#[derive(Debug, Clone)]
pub struct Step {
    /// Index into the script's ports.
    pub port: usize,
    /// Sent to the actor (true) or awaited from it.
    pub input: bool,
    /// Its exact bytes.
    pub raw: Vec<u8>,
    /// Its send time, ns.
    pub publish_ns: u64,
}

/// A replay's plan.
#[derive(Debug, Clone)]
pub struct Script {
    /// The rig the recording is of.
    pub rig: String,
    /// The actor's `--config`.
    pub config: String,
    /// Each port's path and direction (input: true).
    pub ports: Vec<(&'static str, bool)>,
    /// The messages, in send order.
    pub steps: Vec<Step>,
    /// The largest frame's points (for the frame service's memory).
    pub max_points: usize,
    /// Each reply input that echoes the `seq` of a request output: (reply port, request
    /// port).
    pub echoes: Vec<(usize, usize)>,
    /// The actor's start-up read, when the recording does not hold it (see [`Startup`]).
    pub startup: Option<Startup>,
}

/// A driver that reads its bus once as it starts, before it serves (the gripper driver): the
/// live read came before the recorded run, so the recording does not hold it. The replay
/// answers it with the run's first recorded bus state, the servos as the run found them, and
/// compares it with nothing. A start-up read decides no output: a status carries the
/// readings of its own command's exchange.
#[derive(Debug, Clone)]
pub struct Startup {
    /// The port the actor sends its read on.
    pub request: usize,
    /// The port the replay answers on.
    pub reply: usize,
    /// The answer: the first recorded reply.
    pub raw: Vec<u8>,
    /// The port the actor serves once it has read: the start-up is over when it reads it.
    pub serves: usize,
}

/// The services of `kind` a replay can play: (path, input to the actor).
fn services(kind: ActorKind) -> Result<&'static [(&'static str, bool)], ReplayError> {
    Ok(match kind {
        ActorKind::Perception => &[
            (FRAME_PATH, true),
            (EDGES_PATH, false),
            (ScenePerceptTopic::PATH, false),
        ],
        ActorKind::GraspPlanning => &[
            (EDGES_PATH, true),
            (ScenePerceptTopic::PATH, true),
            (GraspPairsRequestTopic::PATH, true),
            (GraspPairsTopic::PATH, false),
        ],
        ActorKind::Learner => &[
            (REPORTS_PATH, false),
            (SceneResetTopic::PATH, false),
            (ObjectResetTopic::PATH, false),
            (SceneReadyTopic::PATH, true),
            (GripperCommandTopic::PATH, false),
            (GripperStatusTopic::PATH, true),
            (ArmGoalTopic::PATH, false),
            (ArmStatusTopic::PATH, true),
            (S0ArmGoalTopic::PATH, false),
            (S0ArmStatusTopic::PATH, true),
            (CoinRequestTopic::PATH, false),
            (CoinDetectionTopic::PATH, true),
            (FrameRequestTopic::PATH, false),
            (ScenePerceptTopic::PATH, true),
            (GraspPairsRequestTopic::PATH, false),
            (GraspPairsTopic::PATH, true),
        ],
        ActorKind::GripperDriver => &[
            (GripperCommandTopic::PATH, true),
            (GripperStatusTopic::PATH, false),
            (GripperBusWriteTopic::PATH, false),
            (GripperBusStateTopic::PATH, true),
        ],
        ActorKind::ArmDriver => &[
            (ArmGoalTopic::PATH, true),
            (ArmStatusTopic::PATH, false),
            (S0ArmGoalTopic::PATH, true),
            (S0ArmStatusTopic::PATH, false),
            (SimArmCommandTopic::PATH, false),
            (SimArmStateTopic::PATH, true),
            (SimToolCommandTopic::PATH, false),
            (SimToolStateTopic::PATH, true),
        ],
        other => {
            return Err(ReplayError::Unsupported(format!(
                "`{other}` cannot be replayed: perception, grasp-planning, learner, gripper-driver or arm-driver"
            )));
        }
    })
}

/// A start-up read of `kind` (see [`Startup`]): (reply, request, the service it then serves).
fn startup_read(kind: ActorKind) -> Option<(&'static str, &'static str, &'static str)> {
    (kind == ActorKind::GripperDriver).then_some((
        GripperBusStateTopic::PATH,
        GripperBusWriteTopic::PATH,
        GripperCommandTopic::PATH,
    ))
}

/// The replies among `kind`'s inputs that echo the `seq` of its own requests: (reply,
/// request). A driver counts its requests from its process's start, and the live one had
/// served self-tests and earlier runs before the recording began; so the replay maps each
/// recorded request's `seq` to the replayed one's, and sends the reply with it.
fn echoes(kind: ActorKind) -> &'static [(&'static str, &'static str)] {
    match kind {
        ActorKind::GripperDriver => &[(GripperBusStateTopic::PATH, GripperBusWriteTopic::PATH)],
        ActorKind::ArmDriver => &[
            (SimArmStateTopic::PATH, SimArmCommandTopic::PATH),
            (SimToolStateTopic::PATH, SimToolCommandTopic::PATH),
        ],
        _ => &[],
    }
}

fn meta<'a>(rec: &'a Recording, record: &str, key: &str) -> Option<&'a String> {
    rec.metadata.get(record)?.get(key)
}

/// The learner's configuration for a replay: as recorded, but with no checkpoint, so the
/// replay starts where the recorded lease started and touches no file of the run.
fn learner_config(rec: &Recording) -> Result<String, ReplayError> {
    let text = meta(rec, LEARNER_METADATA, "config").ok_or_else(|| {
        ReplayError::Recording("the recording holds no learner configuration".into())
    })?;
    let mut v: serde_json::Value = serde_json::from_str(text)
        .map_err(|e| ReplayError::Recording(format!("its learner configuration: {e}")))?;
    if let Some(lease) = v.get_mut("lease").and_then(|l| l.as_object_mut()) {
        lease.insert("checkpoint".into(), serde_json::Value::Null);
    }
    Ok(v.to_string())
}

/// Checks that a recorded channel's sequence numbers have no gap.
pub(super) fn no_gap(rec: &Recording, topic: &str) -> Result<(), ReplayError> {
    let mut last: Option<u32> = None;
    for m in rec.messages.iter().filter(|m| m.topic == topic) {
        if let Some(l) = last
            && m.sequence != l.wrapping_add(1)
        {
            return Err(ReplayError::Gap {
                topic: topic.into(),
                after: l,
                next: m.sequence,
            });
        }
        last = Some(m.sequence);
    }
    Ok(())
}

/// Whether a learner report ends its lease.
fn ends_lease(raw: &[u8]) -> bool {
    matches!(
        temper_protocol::codec::decode::<RigReport>(raw).map(|r| r.report),
        Ok(Report::Finished { .. } | Report::Yielded { .. })
    )
}

impl Script {
    /// The replay of `kind` from `rec`.
    pub fn plan(rec: &Recording, kind: ActorKind) -> Result<Self, ReplayError> {
        let services = services(kind)?;
        let rig = meta(rec, "temper", "rig")
            .ok_or_else(|| ReplayError::Recording("the recording names no rig".into()))?
            .clone();
        let config = match kind {
            ActorKind::Learner => learner_config(rec)?,
            _ => meta(rec, ACTORS_METADATA, kind.name())
                .ok_or_else(|| {
                    ReplayError::Recording(format!(
                        "the recording holds no configuration of the rig's {kind}"
                    ))
                })?
                .clone(),
        };
        // Every service, even one with no message here: the actor opens them all, and waits
        // for a reader of each it sends requests on.
        let ports: Vec<(&'static str, bool)> = services.to_vec();
        let mut index = BTreeMap::new();
        for (i, &(path, _)) in ports.iter().enumerate() {
            let topic = format!("{RAW_PREFIX}{path}");
            no_gap(rec, &topic)?;
            index.insert(topic, i);
        }
        let mut steps: Vec<Step> = Vec::new();
        let mut max_points = 0;
        for m in &rec.messages {
            let Some(&port) = index.get(&m.topic) else {
                continue;
            };
            let (path, input) = ports[port];
            if path == FRAME_PATH {
                max_points =
                    max_points.max(m.data.len().saturating_sub(ports::FRAME_HEADER_BYTES) / 12);
            }
            steps.push(Step {
                port,
                input,
                raw: m.data.clone(),
                publish_ns: m.publish_time_ns,
            });
        }
        steps.sort_by_key(|s| s.publish_ns);
        if !steps.iter().any(|s| !s.input) {
            return Err(ReplayError::Unsupported(format!(
                "the recording has none of the {kind}'s outputs (recorded with a topic filter, or a run that did not use it?)"
            )));
        }
        if kind == ActorKind::Learner {
            // One learner process: the first lease, up to its `Finished` or `Yielded`.
            let reports = ports.iter().position(|(p, _)| *p == REPORTS_PATH);
            if let Some(end) = steps
                .iter()
                .position(|s| Some(s.port) == reports && ends_lease(&s.raw))
            {
                steps.truncate(end + 1);
            }
        }
        let port_of = |path: &str| ports.iter().position(|(p, _)| *p == path);
        let echoes = echoes(kind)
            .iter()
            .filter_map(|(reply, request)| Some((port_of(reply)?, port_of(request)?)))
            .collect();
        let startup = startup_read(kind).and_then(|(reply, request, serves)| {
            let (reply, request, serves) = (port_of(reply)?, port_of(request)?, port_of(serves)?);
            // Held by the recording when its first request comes before the first command.
            let first = |port| steps.iter().position(|s| s.port == port);
            if first(request) < first(serves) {
                return None;
            }
            let raw = steps.iter().find(|s| s.port == reply)?.raw.clone();
            Some(Startup {
                request,
                reply,
                raw,
                serves,
            })
        });
        Ok(Self {
            rig,
            config,
            ports,
            steps,
            max_points,
            echoes,
            startup,
        })
    }

    /// Opens every port in `node`'s domain (before the actor starts, so nothing it sends
    /// is missed).
    pub fn open_ports(&self, node: &Actor) -> Result<Vec<Box<dyn Port>>, ReplayError> {
        self.ports
            .iter()
            .map(|&(path, input)| open(node, path, input, self.max_points))
            .collect()
    }
}

fn open(
    node: &Actor,
    path: &str,
    input: bool,
    max_points: usize,
) -> Result<Box<dyn Port>, ReplayError> {
    use ports::{typed_in, typed_out};
    macro_rules! typed {
        ($($t:ty),*) => {
            $(if path == <$t>::PATH {
                return if input { typed_in::<$t>(node) } else { typed_out::<$t>(node) };
            })*
        };
    }
    match (path, input) {
        (FRAME_PATH, true) => return FramesIn::open(node, max_points),
        (EDGES_PATH, true) => return EdgesIn::open(node),
        (EDGES_PATH, false) => return EdgesOut::open(node),
        (REPORTS_PATH, false) => return ReportsOut::open(node),
        _ => {}
    }
    typed!(
        ScenePerceptTopic,
        GraspPairsRequestTopic,
        GraspPairsTopic,
        SceneResetTopic,
        ObjectResetTopic,
        SceneReadyTopic,
        GripperCommandTopic,
        GripperStatusTopic,
        ArmGoalTopic,
        ArmStatusTopic,
        S0ArmGoalTopic,
        S0ArmStatusTopic,
        CoinRequestTopic,
        CoinDetectionTopic,
        FrameRequestTopic,
        GripperBusWriteTopic,
        GripperBusStateTopic,
        SimArmCommandTopic,
        SimArmStateTopic,
        SimToolCommandTopic,
        SimToolStateTopic
    );
    Err(ReplayError::Unsupported(format!(
        "no replay port for `{path}`"
    )))
}
