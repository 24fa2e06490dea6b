//! The writing side of the recorder: which run a message belongs to, gaps in each publisher's
//! count, and one MCAP file per run with exact-bytes and viewable channels.
//!
//! A run begins on this rig with its learner's `Started` report and ends with `Finished` or
//! `Yielded`; a run that comes back (a later lease) goes on in the same file. What its learner
//! sent before `Started` (it fetches its grasp pairs first) is the run's too: everything since
//! the rig's previous run or self-test ended. The self-tests' own traffic is not recorded. With a trial filter, a trial's messages are
//! held until its record says which trial it was.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use serde_json::{Value, json};
use temper_protocol::Topic as _;
use temper_protocol::control::Report;
use temper_recording::{ChannelId, ChannelKind, FoxgloveSchema, RecordingError, Writer, foxglove};

use crate::config::RecorderConfig;
use crate::topics::{Captured, REPORTS_PATH, View, points_of, slice_parts};

/// A JSON schema that admits any object (Foxglove plots any numeric field of it).
const ANY_OBJECT: &str = r#"{"type":"object"}"#;

/// The topic of the recorder's own counts, written at every flush.
pub const STATS_TOPIC: &str = "recorder/stats";

/// The metadata record of a finished recording's counts.
pub const COUNTS_METADATA: &str = "temper.recorder";

/// The metadata record of the rig's actors' configurations (kind name → `--config` JSON).
pub const ACTORS_METADATA: &str = "temper.actors";

/// The metadata record of a run's learner: its `--config` JSON as its first lease here began.
pub const LEARNER_METADATA: &str = "temper.learner";

/// The most messages kept between two runs for the next one.
const BETWEEN_RUNS: usize = 4096;

/// The file of `run` in the rig's recordings folder.
pub fn run_file(dir: &Path, run_id: &str) -> PathBuf {
    dir.join(format!("{run_id}.mcap"))
}

/// Which of a path's channels: its exact bytes, its view, or a second view (the camera's
/// transform beside a depth frame, the tool pose beside an arm status).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Slot {
    Raw,
    View,
    Extra,
}

struct RunFile {
    writer: Writer,
    path: PathBuf,
    /// The channels made so far, by path and slot (a message's channel is found without
    /// building its topic's name).
    channels: HashMap<(&'static str, Slot), ChannelId>,
    seq: HashMap<&'static str, u32>,
    recorded: BTreeMap<&'static str, u64>,
    lost: BTreeMap<&'static str, u64>,
    /// Its learner's configuration is in the file.
    learner_known: bool,
}

impl RunFile {
    /// Channel `slot` of `path`, made by `make` on first use.
    fn channel(
        &mut self,
        path: &'static str,
        slot: Slot,
        make: impl FnOnce(&mut Writer) -> Result<ChannelId, RecordingError>,
    ) -> Result<ChannelId, RecordingError> {
        if let Some(&id) = self.channels.get(&(path, slot)) {
            return Ok(id);
        }
        let id = make(&mut self.writer)?;
        self.channels.insert((path, slot), id);
        Ok(id)
    }

    /// Writes `data` on channel `slot` of `c`'s path (made by `make` on first use).
    fn put(
        &mut self,
        slot: Slot,
        c: &Captured,
        seq: u32,
        data: &[u8],
        make: impl FnOnce(&mut Writer) -> Result<ChannelId, RecordingError>,
    ) -> Result<(), RecordingError> {
        let id = self.channel(c.path, slot, make)?;
        self.writer.write(id, seq, c.read_ns, c.stamp_ns, data)
    }

    /// Writes `c`: its exact bytes, then its views. `gap`: samples of its publisher missed
    /// just before it (the channel's sequence skips them too).
    fn write(&mut self, c: &Captured, gap: u64) -> Result<(), RecordingError> {
        let seq = self.seq.entry(c.path).or_insert(0);
        *seq = seq.wrapping_add(1 + gap as u32);
        let seq = *seq;
        *self.recorded.entry(c.path).or_default() += 1;
        if gap > 0 {
            *self.lost.entry(c.path).or_default() += gap;
        }
        let raw = ChannelKind::Raw {
            type_name: c.type_name,
            fields: c.fields,
        };
        self.put(Slot::Raw, c, seq, &c.raw, |w| {
            w.channel(&format!("{}{}", temper_recording::RAW_PREFIX, c.path), raw)
        })?;
        let foxglove =
            |schema| move |w: &mut Writer| w.channel(c.path, ChannelKind::Foxglove(schema));
        match &c.view {
            View::Fields(json_of) => {
                let value = json_of(&c.raw).unwrap_or(Value::Null);
                self.put(Slot::View, c, seq, &to_json(&value), |w| {
                    // Its own schema name: the exact bytes' schema has the type's name.
                    let schema_name = format!("{}.json", c.type_name);
                    w.channel(c.path, json_kind(&schema_name))
                })?;
                if let Some(pose) = tool_pose(c.path, &value) {
                    let data = foxglove::pose_in_frame(c.stamp_ns, "world", pose);
                    let kind = ChannelKind::Foxglove(FoxgloveSchema::PoseInFrame);
                    self.put(Slot::Extra, c, seq, &data, |w| {
                        w.channel("arm/tool_pose", kind)
                    })?;
                }
            }
            View::Depth => {
                // The exact bytes were made by the tapping thread: always a header and points.
                let Some((header, points)) = slice_parts(&c.raw) else {
                    return Ok(());
                };
                let depth_m: Vec<f32> = points_of(points).map(|p| p[2]).collect();
                let data = foxglove::raw_image(
                    c.stamp_ns,
                    "camera",
                    header.width,
                    header.height,
                    &depth_m,
                );
                self.put(
                    Slot::View,
                    c,
                    seq,
                    &data,
                    foxglove(FoxgloveSchema::RawImage),
                )?;
                let data =
                    foxglove::frame_transform(c.stamp_ns, "world", "camera", header.camera_pose);
                let kind = ChannelKind::Foxglove(FoxgloveSchema::FrameTransform);
                self.put(Slot::Extra, c, seq, &data, |w| w.channel("tf/camera", kind))?;
            }
            View::Cloud => {
                let Some((_, points)) = slice_parts(&c.raw) else {
                    return Ok(());
                };
                let points: Vec<[f32; 3]> = points_of(points).collect();
                let identity = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
                let data = foxglove::point_cloud(c.stamp_ns, "table", identity, &points);
                self.put(
                    Slot::View,
                    c,
                    seq,
                    &data,
                    foxglove(FoxgloveSchema::PointCloud),
                )?;
            }
            View::Report(_, value) => {
                self.put(Slot::View, c, seq, &to_json(value), |w| {
                    w.channel(c.path, json_kind("temper::Report"))
                })?;
            }
        }
        Ok(())
    }

    /// What the orchestrator is told of this file of `run_id` on `rig`, as it stands.
    fn recorded(&self, rig: &str, run_id: &str) -> Report {
        Report::Recorded {
            rig: rig.into(),
            run_id: run_id.into(),
            file: self.path.display().to_string(),
            bytes: std::fs::metadata(&self.path).map_or(0, |m| m.len()),
            messages: self.recorded.values().sum(),
            lost: self.lost.values().sum(),
        }
    }

    fn counts(&self) -> Value {
        json!({ "recorded": self.recorded, "lost": self.lost })
    }

    fn flush(&mut self, now_ns: u64) -> Result<(), RecordingError> {
        let id = self.channel(STATS_TOPIC, Slot::View, |w| {
            w.channel(STATS_TOPIC, json_kind("temper::RecorderStats"))
        })?;
        let data = to_json(&self.counts());
        self.writer.write(id, 0, now_ns, now_ns, &data)?;
        self.writer.flush()
    }

    fn finish(mut self) -> Result<(), RecordingError> {
        let mut map = BTreeMap::new();
        for (k, v) in &self.recorded {
            map.insert(format!("recorded.{k}"), v.to_string());
        }
        for (k, v) in &self.lost {
            map.insert(format!("lost.{k}"), v.to_string());
        }
        self.writer.metadata(COUNTS_METADATA, &map)?;
        self.writer.finish()
    }
}

/// A JSON channel of schema `schema_name`, which admits any object.
fn json_kind(schema_name: &str) -> ChannelKind<'_> {
    ChannelKind::Json {
        schema_name,
        json_schema: ANY_OBJECT,
    }
}

fn to_json(v: &Value) -> Vec<u8> {
    serde_json::to_vec(v).unwrap_or_default()
}

/// The tool pose of an S0 arm status, for a `foxglove.PoseInFrame` channel.
fn tool_pose(path: &str, value: &Value) -> Option<[f64; 7]> {
    if path != temper_protocol::s0_trial::S0ArmStatusTopic::PATH {
        return None;
    }
    let a = value.get("tool_pose")?.as_array()?;
    let mut pose = [0.0; 7];
    for (p, v) in pose.iter_mut().zip(a) {
        *p = v.as_f64()?;
    }
    (a.len() == 7).then_some(pose)
}

/// The run a rig is serving, as its learner's reports tell.
struct Current {
    run_id: String,
    /// Messages of a trial not yet known (with a trial filter).
    held: Vec<(Captured, u64)>,
}

/// The recorder's state between batches.
pub struct Recording {
    cfg: RecorderConfig,
    rig: String,
    files: BTreeMap<String, RunFile>,
    current: Option<Current>,
    /// The run that ended last, and the send time of its end: a message sent before that end
    /// but read after it (the recorder reads its taps one after the other) is still its.
    ended: Option<(String, u64)>,
    /// Messages read outside any run since the last run or self-test ended (at most
    /// [`BETWEEN_RUNS`], the newest): the next run's, when its `Started` comes.
    between: Vec<(Captured, u64)>,
    /// The send time of the rig's last self-test's end: nothing sent before it is a run's.
    floor_ns: u64,
    last_sent: HashMap<(&'static str, u128), u64>,
    /// What to tell the orchestrator: a [`Report::Recorded`] per run that left the rig.
    told: Vec<Report>,
}

impl Recording {
    /// A recording of `rig` as `cfg` says; no file is created before a run begins.
    pub fn new(rig: &str, cfg: RecorderConfig) -> Self {
        Self {
            cfg,
            rig: rig.into(),
            files: BTreeMap::new(),
            current: None,
            ended: None,
            between: Vec::new(),
            floor_ns: 0,
            last_sent: HashMap::new(),
            told: Vec::new(),
        }
    }

    /// The reports for the orchestrator since the last call: a [`Report::Recorded`] for each
    /// run that left the rig, its file flushed.
    pub fn reports(&mut self) -> Vec<Report> {
        std::mem::take(&mut self.told)
    }

    /// The gap before `c` in its publisher's count (0 for a publisher's first sample).
    fn gap(&mut self, c: &Captured) -> u64 {
        let last = self.last_sent.insert((c.path, c.publisher), c.sent);
        match last {
            Some(l) if c.sent > l + 1 => c.sent - l - 1,
            _ => 0,
        }
    }

    /// Takes one batch of samples, in send order.
    pub fn take(&mut self, batch: Vec<Captured>) -> Result<(), RecordingError> {
        for c in batch {
            let gap = self.gap(&c);
            if c.path == REPORTS_PATH {
                self.report(c, gap)?;
            } else if self.cfg.keeps_topic(c.path) {
                self.keep(c, gap)?;
            }
        }
        Ok(())
    }

    fn keep(&mut self, c: Captured, gap: u64) -> Result<(), RecordingError> {
        let ended_run = match &self.ended {
            Some((run_id, end)) if c.stamp_ns <= *end => Some(run_id.clone()),
            _ => None,
        };
        if ended_run.is_none() && c.stamp_ns <= self.floor_ns {
            // Sent before the rig's last self-test ended: the self-test's.
            return Ok(());
        }
        match (&mut self.current, ended_run) {
            // Sent before the last run ended, read after: still that run's, after its last
            // record, so part of no trial and kept only without a trial filter.
            (_, Some(run_id)) => {
                if self.cfg.trials.is_none() {
                    self.file(&run_id)?.write(&c, gap)?;
                }
                Ok(())
            }
            (Some(cur), None) if self.cfg.trials.is_some() => {
                cur.held.push((c, gap));
                Ok(())
            }
            (Some(cur), None) => {
                let run_id = cur.run_id.clone();
                self.file(&run_id)?.write(&c, gap)
            }
            // Between runs: a learner's first requests come before its `Started`.
            (None, None) => {
                if self.between.len() == BETWEEN_RUNS {
                    self.between.remove(0);
                }
                self.between.push((c, gap));
                Ok(())
            }
        }
    }

    fn file(&mut self, run_id: &str) -> Result<&mut RunFile, RecordingError> {
        if !self.files.contains_key(run_id) {
            let path = run_file(&self.cfg.dir, run_id);
            let mut meta = BTreeMap::new();
            meta.insert("rig".to_string(), self.rig.clone());
            meta.insert("run".to_string(), run_id.to_string());
            meta.insert(
                "protocol_version".to_string(),
                temper_protocol::PROTOCOL_VERSION.to_string(),
            );
            meta.insert("clock".to_string(), "CLOCK_MONOTONIC, ns".to_string());
            let mut filters = self.cfg.clone();
            let actors = std::mem::take(&mut filters.actors);
            meta.insert(
                "recorder".to_string(),
                serde_json::to_string(&filters).unwrap_or_default(),
            );
            let mut writer =
                Writer::create(&path, self.cfg.compression, self.cfg.chunk_bytes, &meta)?;
            writer.metadata(ACTORS_METADATA, &actors)?;
            self.files.insert(
                run_id.to_string(),
                RunFile {
                    writer,
                    path,
                    channels: HashMap::new(),
                    seq: HashMap::new(),
                    recorded: BTreeMap::new(),
                    lost: BTreeMap::new(),
                    learner_known: false,
                },
            );
        }
        Ok(self.files.get_mut(run_id).expect("inserted above"))
    }

    fn report(&mut self, c: Captured, gap: u64) -> Result<(), RecordingError> {
        let View::Report(report, _) = &c.view else {
            return Ok(());
        };
        match report.as_ref() {
            Some(Report::Started { run_id, .. }) => {
                self.current = self.cfg.keeps_run(run_id).then(|| Current {
                    run_id: run_id.clone(),
                    held: Vec::new(),
                });
                // What the learner sent before it said so (its grasp pairs, say) is the run's.
                for (m, g) in std::mem::take(&mut self.between) {
                    self.keep(m, g)?;
                }
                if let (Some(config), true) = (&c.learner_config, self.current.is_some()) {
                    let run_id = run_id.clone();
                    let file = self.file(&run_id)?;
                    if !file.learner_known {
                        file.learner_known = true;
                        let map = BTreeMap::from([("config".to_string(), config.clone())]);
                        file.writer.metadata(LEARNER_METADATA, &map)?;
                    }
                }
                self.write_report(c, gap)
            }
            Some(Report::Trial { record, .. }) => {
                let n = record.trial;
                self.record_done(c, gap, n)
            }
            Some(Report::Episode(e)) => {
                let n = e.episode + 1;
                self.record_done(c, gap, n)
            }
            Some(Report::Finished { .. } | Report::Yielded { .. }) => {
                let end_ns = c.stamp_ns;
                self.write_report(c, gap)?;
                if let Some(cur) = self.current.take() {
                    let now = temper_runtime::now_ns();
                    let rig = self.rig.clone();
                    let file = self.file(&cur.run_id)?;
                    file.flush(now)?;
                    let told = file.recorded(&rig, &cur.run_id);
                    self.told.push(told);
                    self.ended = Some((cur.run_id, end_ns));
                }
                Ok(())
            }
            // The recorders' own (this one's among them): no learner's message.
            Some(Report::Recorded { .. } | Report::RecordingStopped { .. }) => Ok(()),
            Some(Report::SelfTest { .. }) => {
                // The self-test's traffic is no run's, even what is read after this.
                self.floor_ns = self.floor_ns.max(c.stamp_ns);
                self.between.clear();
                Ok(())
            }
            _ => self.write_report(c, gap),
        }
    }

    /// A record ended trial `n`: its held messages are written if the trial is kept.
    fn record_done(&mut self, c: Captured, gap: u64, n: u32) -> Result<(), RecordingError> {
        let keep = self.cfg.keeps_trial(n);
        let Some(cur) = &mut self.current else {
            return Ok(());
        };
        let held = std::mem::take(&mut cur.held);
        let run_id = cur.run_id.clone();
        if keep {
            let file = self.file(&run_id)?;
            for (m, g) in &held {
                file.write(m, *g)?;
            }
            file.write(&c, gap)?;
        }
        Ok(())
    }

    fn write_report(&mut self, c: Captured, gap: u64) -> Result<(), RecordingError> {
        let Some(cur) = &self.current else {
            return Ok(());
        };
        let run_id = cur.run_id.clone();
        self.file(&run_id)?.write(&c, gap)
    }

    /// Ends every file's chunk and writes the counts (once a second, so a crash loses little).
    pub fn flush(&mut self) -> Result<(), RecordingError> {
        let now = temper_runtime::now_ns();
        for f in self.files.values_mut() {
            f.flush(now)?;
        }
        Ok(())
    }

    /// Finishes every file (summary, index, counts); the first error is returned after all
    /// were tried.
    pub fn finish(self) -> Result<(), RecordingError> {
        let mut first = Ok(());
        for (_, f) in self.files {
            let r = f.finish();
            if first.is_ok() {
                first = r;
            }
        }
        first
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use temper_protocol::control::{CoinEnding, EpisodeRecord, Phase};

    const COMMAND: &str = temper_protocol::gripper::GripperCommandTopic::PATH;

    fn captured(path: &'static str, sent: u64, stamp_ns: u64, view: View) -> Captured {
        Captured {
            path,
            type_name: "test",
            fields: "",
            publisher: 1,
            sent,
            stamp_ns,
            read_ns: stamp_ns,
            raw: stamp_ns.to_le_bytes().to_vec(),
            view,
            learner_config: None,
        }
    }

    /// A gripper command sent at `stamp_ns`, its publisher's `sent`-th.
    fn command(sent: u64, stamp_ns: u64) -> Captured {
        captured(
            COMMAND,
            sent,
            stamp_ns,
            View::Fields(|_| Some(json!({"n": 1}))),
        )
    }

    fn report(sent: u64, stamp_ns: u64, r: Report) -> Captured {
        let json = serde_json::to_value(&r).unwrap();
        let mut c = captured(REPORTS_PATH, sent, stamp_ns, View::Report(Some(r), json));
        c.publisher = 2;
        c
    }

    fn episode(n: u32) -> Report {
        Report::Episode(EpisodeRecord {
            run_id: "run".into(),
            episode: n,
            phase: Phase::Train,
            seed: 0,
            actions: 0,
            clamped: 0,
            episode_return: 0.0,
            ending: CoinEnding::ClosedCoinGone,
            grasp_time_s: 0.0,
            malformed_datagrams: 0,
        })
    }

    /// A self-test, then a run of three episodes with commands between its reports, and a
    /// command sent before the run's end but read after it; returns the stamps recorded on
    /// the command's exact-bytes channel, the file's counts and what the orchestrator is told.
    fn record(trials: Option<[u32; 2]>) -> (Vec<u64>, BTreeMap<String, String>, Vec<Report>) {
        let dir = std::env::temp_dir().join(format!(
            "temper-recording-{}-{}",
            std::process::id(),
            trials.is_some()
        ));
        let _ = std::fs::remove_dir_all(&dir);
        let cfg = RecorderConfig {
            dir: dir.clone(),
            trials,
            ..RecorderConfig::default()
        };
        std::fs::create_dir_all(&dir).unwrap();
        let mut rec = Recording::new("rig0", cfg);
        let self_test = Report::SelfTest {
            rig: "rig0".into(),
            passed: true,
            detail: String::new(),
        };
        let started = Report::Started {
            run_id: "run".into(),
            pid: 1,
        };
        let finished = Report::Finished {
            run_id: "run".into(),
            episodes: 3,
        };
        rec.take(vec![
            report(1, 10, self_test),
            // Sent during the self-test, read after its end: the self-test's.
            command(1, 5),
            // The learner's first request, before its `Started`: the run's.
            command(2, 20),
            report(2, 30, started),
            command(3, 40),
            report(3, 50, episode(0)),
            // Two commands missed here: publisher count 4 and 5.
            command(6, 60),
            command(7, 70),
            report(4, 80, episode(1)),
            command(8, 90),
            report(5, 100, episode(2)),
            report(6, 110, finished),
            // Sent before the end, read after.
            command(9, 105),
            // Sent after the end: no run's.
            command(10, 120),
            // The recorder's own report on the reports service: no learner's.
            report(
                7,
                130,
                Report::Recorded {
                    rig: "rig0".into(),
                    run_id: "run".into(),
                    file: String::new(),
                    bytes: 0,
                    messages: 0,
                    lost: 0,
                },
            ),
        ])
        .unwrap();
        let told = rec.reports();
        rec.finish().unwrap();
        let file = temper_recording::read(&run_file(&dir, "run")).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        let raw = format!("{}{COMMAND}", temper_recording::RAW_PREFIX);
        let stamps = file
            .messages
            .iter()
            .filter(|m| m.topic == raw)
            .map(|m| u64::from_le_bytes(m.data[..8].try_into().unwrap()))
            .collect();
        (stamps, file.metadata[COUNTS_METADATA].clone(), told)
    }

    #[test]
    fn a_run_keeps_what_its_learner_sent_before_it_started_and_after_it_ended_never_a_self_tests() {
        let (stamps, counts, told) = record(None);
        assert_eq!(stamps, vec![20, 40, 60, 70, 90, 105]);
        assert_eq!(counts["recorded.gripper/command"], "6");
        assert_eq!(counts["lost.gripper/command"], "2");
        assert_eq!(counts["recorded.learner/reports"], "5");
        // As the run ended: its file, 5 commands and 5 reports so far, 2 lost.
        let [
            Report::Recorded {
                rig,
                run_id,
                file,
                bytes,
                messages,
                lost,
            },
        ] = told.as_slice()
        else {
            panic!("one Recorded report expected: {told:?}");
        };
        assert_eq!((rig.as_str(), run_id.as_str()), ("rig0", "run"));
        assert!(file.ends_with("/run.mcap") && *bytes > 0, "{file}: {bytes}");
        assert_eq!((*messages, *lost), (10, 2));
    }

    #[test]
    fn a_trial_filter_keeps_only_the_messages_of_its_trials() {
        // Episode 2 of 3 (1-based): the commands between the first and second records.
        let (stamps, counts, _) = record(Some([2, 2]));
        assert_eq!(stamps, vec![60, 70]);
        assert_eq!(counts["recorded.gripper/command"], "2");
        // The lost count comes with the message after the gap, which is kept.
        assert_eq!(counts["lost.gripper/command"], "2");
        // Started, episode 2's record, Finished.
        assert_eq!(counts["recorded.learner/reports"], "3");
    }
}
