//! Control-plane messages (serde, through [`crate::codec`]): heartbeats and learner reports.

use serde::{Deserialize, Serialize};

use crate::{ControlTopic, Qos, Scope};

/// The kinds of actor process.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ActorKind {
    /// The physics of one simulated rig.
    Simulator,
    /// Finger steps, limits and load.
    GripperDriver,
    /// Arm motions and the safety envelope.
    ArmDriver,
    /// Depth frames and the smart camera.
    Camera,
    /// S0 perception.
    Perception,
    /// S0 grasp planning.
    GraspPlanning,
    /// One learning run.
    Learner,
    /// A real rig's scene presenter: the operator or a fixture, in place of a simulator.
    Presenter,
    /// A rig's recorder: every message between the rig's actors into MCAP.
    Recorder,
    /// The orchestrator's own control-plane endpoint.
    Orchestrator,
}

impl ActorKind {
    /// The kinds a process can be started as (`temper actor <name>`).
    pub const STARTABLE: [ActorKind; 9] = [
        Self::Simulator,
        Self::GripperDriver,
        Self::ArmDriver,
        Self::Camera,
        Self::Perception,
        Self::GraspPlanning,
        Self::Learner,
        Self::Presenter,
        Self::Recorder,
    ];

    /// The startable kind with this command-line name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::STARTABLE.into_iter().find(|k| k.name() == name)
    }

    /// The name used on the command line (`temper actor <name>`) and in logs.
    pub fn name(self) -> &'static str {
        match self {
            Self::Simulator => "simulator",
            Self::GripperDriver => "gripper-driver",
            Self::ArmDriver => "arm-driver",
            Self::Camera => "camera",
            Self::Perception => "perception",
            Self::GraspPlanning => "grasp-planning",
            Self::Learner => "learner",
            Self::Presenter => "presenter",
            Self::Recorder => "recorder",
            Self::Orchestrator => "orchestrator",
        }
    }
}

impl core::fmt::Display for ActorKind {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

/// Sent by every actor about once a second: "I am alive".
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Heartbeat {
    /// Which actor.
    pub kind: ActorKind,
    /// Its rig (or run id for a learner).
    pub rig: String,
    /// Its process id.
    pub pid: u32,
    /// Counts up from 0.
    pub seq: u64,
}

/// The episode phases of the S1 learner.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Phase {
    /// Learning with ε-greedy exploration.
    Train,
    /// The greedy policy after training, no learning (S1 Fig 9).
    Greedy,
}

/// How an S1 episode ended (Table III terminal cases).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CoinEnding {
    /// Closed and the coin gone: +20.
    ClosedCoinGone,
    /// Closed and the coin still there: −30.
    ClosedCoinThere,
    /// The coin gone without full closure: +25.
    OpenCoinGone,
    /// Epoch limit with the coin still there: −30.
    LimitCoinThere,
    /// The camera saw no coin at the start; the episode is skipped and not counted.
    Skipped,
}

/// One S1 episode, as journaled.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRecord {
    /// The learning run's content-addressed id.
    pub run_id: String,
    /// Episode index within its phase.
    pub episode: u32,
    /// Training or greedy evaluation.
    pub phase: Phase,
    /// The episode seed sent to the rig.
    pub seed: u64,
    /// Gripper actions taken.
    pub actions: u32,
    /// Actions that pushed a finger past its closed limit.
    pub clamped: u32,
    /// Sum of rewards.
    pub episode_return: f64,
    /// How it ended.
    pub ending: CoinEnding,
    /// Device time from the first gripper action to the last, s (simulated on a sim rig).
    pub grasp_time_s: f64,
    /// Malformed datagrams the camera had counted when the episode ended.
    pub malformed_datagrams: u64,
}

/// A learner's report to the orchestrator.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Report {
    /// The learner connected to its rig and starts.
    Started {
        /// Run id.
        run_id: String,
        /// Learner pid.
        pid: u32,
    },
    /// One finished episode.
    Episode(EpisodeRecord),
    /// One finished S0 trial.
    Trial {
        /// Run id.
        run_id: String,
        /// The trial.
        record: crate::s0_record::TrialRecord,
    },
    /// The run finished after `episodes` records.
    Finished {
        /// Run id.
        run_id: String,
        /// Records sent.
        episodes: u32,
    },
    /// The lease's quantum is used up before the run finished: the learner's state is in its
    /// checkpoint after `records` records, and it leaves the rig for the next lease.
    Yielded {
        /// Run id.
        run_id: String,
        /// Records of the run so far (this lease's and the earlier ones').
        records: u32,
    },
    /// The learner's attempt failed on its rig (a device's fault, a malformed reply), and it
    /// exits next: why, naming the device and the fault.
    Aborted {
        /// Run id.
        run_id: String,
        /// Why.
        reason: String,
    },
    /// A rig's self-test ended: `passed`, or the first check that failed in `detail`.
    SelfTest {
        /// The rig instance tested.
        rig: String,
        /// Whether every check passed.
        passed: bool,
        /// The checks run, or the failing one and why.
        detail: String,
    },
    /// A rig's recording stopped before the stage's end (a write failed: a full disk); the
    /// rig and the experiment go on.
    RecordingStopped {
        /// The rig.
        rig: String,
        /// Why.
        reason: String,
    },
    /// A run left a rig (finished or yielded), and the rig's recorder flushed the run's
    /// file: where the file is and what it holds so far.
    Recorded {
        /// The rig.
        rig: String,
        /// Run id.
        run_id: String,
        /// The file, a path on the recorder's host.
        file: String,
        /// Its size on disk, bytes.
        bytes: u64,
        /// Messages recorded.
        messages: u64,
        /// Samples its publishers sent that the recorder missed.
        lost: u64,
    },
}

/// `deployment/control/heartbeat`: lossy by nature, newest wins.
pub struct HeartbeatTopic;
impl ControlTopic for HeartbeatTopic {
    type Message = Heartbeat;
    const PATH: &'static str = "control/heartbeat";
    const QOS: Qos = Qos {
        buffer: 64,
        history: 0,
        max_publishers: 64,
        max_subscribers: 2,
        safe_overflow: true,
    };
    const MAX_LEN: usize = 256;
}

/// `deployment/control/reports`: never overflows; a full queue makes the learner wait.
pub struct ReportTopic;
impl ControlTopic for ReportTopic {
    type Message = Report;
    const PATH: &'static str = "control/reports";
    const QOS: Qos = Qos {
        buffer: 256,
        history: 0,
        max_publishers: 32,
        max_subscribers: 2,
        safe_overflow: false,
    };
    const MAX_LEN: usize = 1024;
}

/// A learner's report as its rig hears it (for the rig's recorder): numbered from 1 by the
/// learner, because this topic may lose a report to a reader that falls behind, and such a
/// reader must find out.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RigReport {
    /// This learner's count of rig reports, from 1.
    pub sent: u64,
    /// When it was sent, `CLOCK_MONOTONIC` ns: a recorder orders it among the rig's messages.
    pub stamp_ns: u64,
    /// The report, as sent to the orchestrator.
    pub report: Report,
    /// The learner's `--config` JSON, on its process's first report (a recording keeps it,
    /// so a replay starts the learner as it ran).
    pub config: Option<String>,
}

/// `rig/learner/reports`: every report of the rig's learner, again on its rig; newest wins,
/// so a slow reader never holds a learner up.
pub struct RigReportTopic;
impl ControlTopic for RigReportTopic {
    type Message = RigReport;
    const PATH: &'static str = "learner/reports";
    const SCOPE: Scope = Scope::Rig;
    const QOS: Qos = Qos {
        buffer: 8,
        history: 0,
        max_publishers: 4,
        max_subscribers: 2,
        safe_overflow: true,
    };
    const MAX_LEN: usize = 8 * 1024;
}
