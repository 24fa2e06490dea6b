//! temper's S0 trial through the rig's `temper actor` processes: simulator, camera,
//! perception, arm driver, gripper driver and grasp planning, configured as the orchestrator
//! configures a default sim rig (`orchestrator/src/rig_setup.rs`, `s0_rig_actor_configs`:
//! 640×480 frames, 250-point clusters, the cube's fixture pairs, 20 s / 10 s timeouts). This
//! process is the learner, through the learner crate's own [`ProcessTrialRig`] and
//! [`run_trial`]: the request sequence of DESIGN "One S0 trial".
//!
//! Each timed sample is one trial (pair and action cycling through the fixture's pairs and the
//! six actions, seeds derived per trial); its stages come from the headers' timestamps
//! ([`StageClock`]), the depth frame's read through a second frame reader (a tap, as a capture
//! tool would be). The wait mode is the learner's spin budget; the rig's actors block.

use std::path::Path;
use std::time::Duration;

use temper_graspability::{ACTION_COUNT, GraspAction, TrialError};
use temper_learner::graspability::{
    GraspabilityConfig, PairSourceSetting, ProcessTrialRig, TrialPlan, TrialPorts, run_trial,
};
use temper_protocol::Header;
use temper_protocol::control::ActorKind;
use temper_protocol::gripper::{GripperOp, GripperStatus};
use temper_protocol::header::Message;
use temper_protocol::percept::ScenePercept;
use temper_protocol::s0_trial::{S0ArmStatus, S0Step};
use temper_protocol::s0_world::ObjectKind;
use temper_protocol::scene::SceneReady;
use temper_protocol::seed::{Stream, derive};
use temper_runtime::channel::Role;
use temper_runtime::frame_channel::FrameReceiver;
use temper_runtime::shutdown::Shutdown;
use temper_runtime::{Actor, ActorArgs, now_ns};

use crate::actor_process::ActorProcess;
use crate::measure::{RoundTrip, histogram, measure};
use crate::path::{PathSpec, S0Stage, Transport, WaitMode};
use crate::report::Row;
use crate::s0_stages::StageClock;
use crate::s1::{CONNECT_TIMEOUT, REPLY_TIMEOUT, spin_budget};
use crate::{BenchError, Context, Summary};

/// The object every bench trial presents.
const OBJECT: ObjectKind = ObjectKind::Cube;
/// The cube's grasp pairs as `temper fixtures` made them (the orchestrator's built-in ones).
const CUBE_PAIRS: &str = include_str!("../../fixtures/cube.pairs.json");
/// The bench's run seed: trial seeds are derived from it.
const RUN_SEED: u64 = 5;

/// The rig's actors in start order with their JSON configurations, as
/// `s0_rig_actor_configs` gives them for a default sim rig and default timeouts.
fn actor_configs(fixtures: &Path) -> Vec<(ActorKind, String)> {
    let timeouts = r#""connect_timeout_s":20.0,"reply_timeout_s":10.0"#;
    let fixtures = serde_json::Value::from(fixtures.to_string_lossy().into_owned());
    vec![
        (ActorKind::Simulator, r#"{"realtime":false}"#.into()),
        (
            ActorKind::GripperDriver,
            format!(r#"{{"model":"cyton",{timeouts}}}"#),
        ),
        (
            ActorKind::ArmDriver,
            format!(r#"{{"mode":"graspability",{timeouts}}}"#),
        ),
        (
            ActorKind::Camera,
            format!(r#"{{"depth":{{"width":640,"height":480,"lens_cap":false,{timeouts}}}}}"#),
        ),
        (
            ActorKind::Perception,
            r#"{"scene":{"clusters":{"min_cluster_points":250}},"connect_timeout_s":20.0}"#.into(),
        ),
        (
            ActorKind::GraspPlanning,
            format!(
                r#"{{"fixtures_dir":{fixtures},"connect_timeout_s":20.0,"reply_timeout_s":5.0}}"#
            ),
        ),
    ]
}

fn aborted(e: impl std::fmt::Display) -> TrialError {
    TrialError::Aborted(e.to_string())
}

/// The learner's [`TrialPorts`]: the process rig's calls, each timed into a [`StageClock`].
struct TimedPorts<'r, 'a> {
    rig: &'r mut ProcessTrialRig<'a>,
    tap: &'r FrameReceiver,
    clock: StageClock,
}

impl TimedPorts<'_, '_> {
    fn timed<M: Message>(
        &mut self,
        stage: S0Stage,
        call: impl FnOnce(&mut ProcessTrialRig<'_>) -> Result<M, TrialError>,
    ) -> Result<M, TrialError> {
        let sent = now_ns();
        self.clock.sent(sent);
        let reply = call(self.rig)?;
        self.clock
            .replied(stage, sent, reply.header().stamp_ns, now_ns());
        Ok(reply)
    }

    /// The camera's stamp of the depth frame answering request `seq` (the newest one queued).
    fn frame_stamp(&self, seq: u64) -> Result<u64, TrialError> {
        let mut stamp = None;
        while let Some(frame) = self.tap.try_recv().map_err(aborted)? {
            let h = frame.header().header;
            if h.seq == seq {
                stamp = Some(h.stamp_ns);
            }
        }
        stamp.ok_or_else(|| aborted(format!("the frame tap saw no depth frame {seq}")))
    }
}

impl TrialPorts for TimedPorts<'_, '_> {
    fn present(
        &mut self,
        header: Header,
        trial_seed: u64,
        object: ObjectKind,
    ) -> Result<SceneReady, TrialError> {
        self.timed(S0Stage::Scene, |r| r.present(header, trial_seed, object))
    }

    fn frame(&mut self, header: Header) -> Result<ScenePercept, TrialError> {
        let sent = now_ns();
        self.clock.sent(sent);
        let percept = self.rig.frame(header)?;
        let read = now_ns();
        let frame = self.frame_stamp(header.seq)?;
        self.clock
            .perceived(sent, frame, percept.header.stamp_ns, read);
        Ok(percept)
    }

    fn arm(
        &mut self,
        header: Header,
        step: S0Step,
        action: GraspAction,
        pair: [f64; 6],
    ) -> Result<S0ArmStatus, TrialError> {
        self.timed(S0Stage::Arm, |r| r.arm(header, step, action, pair))
    }

    fn gripper(&mut self, header: Header, op: GripperOp) -> Result<GripperStatus, TrialError> {
        self.timed(S0Stage::Gripper, |r| r.gripper(header, op))
    }
}

/// Trials on the connected rig, one per round trip; each timed trial's stages (seqs above
/// `record_after`) go into `stages`.
pub struct Trials<'r, 'a> {
    rig: &'r mut ProcessTrialRig<'a>,
    tap: &'r FrameReceiver,
    on_table_max_m: f64,
    record_after: u64,
    stages: Vec<hdrhistogram::Histogram<u64>>,
    max: Vec<u64>,
}

impl RoundTrip for Trials<'_, '_> {
    fn round_trip(&mut self, seq: u64) -> Result<(), BenchError> {
        let pairs = self.rig.pairs();
        let n = pairs.len().max(1) as u64;
        let pair = pairs
            .get((seq % n) as usize)
            .copied()
            .ok_or_else(|| BenchError::Peer("grasp planning gave no pairs".into()))?;
        let action = GraspAction::from_index((seq % ACTION_COUNT as u64) as usize)
            .ok_or_else(|| BenchError::Option("action index out of range".into()))?;
        let plan = TrialPlan {
            index: seq,
            seed: derive(RUN_SEED, Stream::Episode, seq),
            object: OBJECT,
            pair,
            action,
            on_table_max_m: self.on_table_max_m,
        };
        let mut ports = TimedPorts {
            rig: &mut *self.rig,
            tap: self.tap,
            clock: StageClock::default(),
        };
        run_trial(&mut ports, &plan).map_err(|e| BenchError::Corrupt {
            path: "temper S0 trial".into(),
            seq,
            detail: e.to_string(),
        })?;
        if seq > self.record_after {
            for (i, stage) in S0Stage::ALL.iter().enumerate() {
                let ns = ports.clock.get(*stage).max(1);
                if let (Some(h), Some(m)) = (self.stages.get_mut(i), self.max.get_mut(i)) {
                    h.saturating_record(ns);
                    *m = (*m).max(ns);
                }
            }
        }
        Ok(())
    }
}

/// Starts the S0 rig's actors from `temper` on rig `bench<ctx.index>`, connects as the
/// learner spinning as `mode` says, loads the cube's pairs, and hands `f` the trials.
pub fn with_process_trials<R>(
    ctx: &Context,
    temper: &Path,
    mode: WaitMode,
    record_after: u64,
    f: impl FnOnce(&mut Trials<'_, '_>) -> Result<R, BenchError>,
) -> Result<R, BenchError> {
    let rig = format!("bench{}", ctx.index);
    let domain = ctx.domain.prefix();
    let fixtures = ctx.scratch.join(format!("fixtures{}", ctx.index));
    std::fs::create_dir_all(&fixtures)
        .map_err(BenchError::io(format!("creating {}", fixtures.display())))?;
    let file = fixtures.join(format!("{}.pairs.json", OBJECT.name()));
    std::fs::write(&file, CUBE_PAIRS)
        .map_err(BenchError::io(format!("writing {}", file.display())))?;
    let mut procs = Vec::new();
    for (kind, config) in actor_configs(&fixtures) {
        procs.push(ActorProcess::spawn(
            temper,
            kind,
            domain,
            &rig,
            Some(&config),
            Duration::ZERO,
            None,
        )?);
    }
    let actor = Actor::with_shutdown(
        ActorKind::Learner,
        &ActorArgs::new(domain, &rig),
        Shutdown::never(),
    )?;
    let cfg = GraspabilityConfig::default();
    let mut timing = cfg.timing();
    timing.connect = CONNECT_TIMEOUT;
    timing.reply = REPLY_TIMEOUT;
    timing.spin = spin_budget(mode).0;
    let mut process_rig = ProcessTrialRig::connect(&actor, timing, OBJECT, cfg.on_table_max_m)?;
    let tap = FrameReceiver::open(&actor, Role::Connect(CONNECT_TIMEOUT))?;
    process_rig
        .load_pairs(PairSourceSetting::Fixture, cfg.planning_seed())
        .map_err(|e| BenchError::Peer(e.to_string()))?;
    let mut trials = Trials {
        rig: &mut process_rig,
        tap: &tap,
        on_table_max_m: cfg.on_table_max_m,
        record_after,
        stages: S0Stage::ALL
            .iter()
            .map(|_| histogram())
            .collect::<Result<_, _>>()?,
        max: vec![0; S0Stage::ALL.len()],
    };
    // Returning drops the learner's ports, then the rig's processes (declared first).
    f(&mut trials)
}

/// Measures `spec.samples` S0 trials in `spec.mode`: the whole trial as timed here (one row)
/// and each stage from the timestamps (a row each).
pub fn measure_trial(
    spec: &PathSpec,
    ctx: &Context,
    temper: &Path,
) -> Result<Vec<Row>, BenchError> {
    let warmup = ctx.warmup.min(10);
    with_process_trials(ctx, temper, spec.mode, warmup as u64, |trials| {
        let whole = measure(trials, warmup, spec.samples)?;
        let mut rows = Vec::with_capacity(S0Stage::ALL.len());
        for (i, stage) in S0Stage::ALL.iter().enumerate() {
            let summary = match stage {
                S0Stage::Trial => whole,
                _ => match (trials.stages.get(i), trials.max.get(i)) {
                    (Some(h), Some(&m)) => Summary::of(h, m),
                    _ => continue,
                },
            };
            rows.push(Row {
                spec: PathSpec {
                    transport: Transport::TemperS0(*stage),
                    ..spec.clone()
                },
                summary,
            });
        }
        Ok(rows)
    })
}
