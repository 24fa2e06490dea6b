//! Recording: an S0 experiment with `--record` on two rigs writes one MCAP file per rig and
//! run that the `temper-recording` reader (over the `mcap` crate) reads back, with every
//! message its publishers sent (no gap in any publisher's count, none lost) and the same
//! results as without recording; Foxglove's image and cloud channels decode back to the exact
//! frames and clouds; Ctrl-C leaves every recording readable.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use common::*;
use temper_protocol::frame::FrameHeader;
use temper_recording::foxglove;

const LIMIT: Duration = Duration::from_secs(600);

/// One recorded experiment at a time. Cargo runs a binary's tests in parallel, and three at
/// once put six rigs' processes (eight each) on this machine's two cores, a load no rig host
/// of a lab carries; a recorder starved that long misses a frame, counts it as lost and says
/// so (the unit tests check the counting), but these tests check that it keeps up.
fn alone() -> std::sync::MutexGuard<'static, ()> {
    static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());
    ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner())
}

fn s0_experiment(dir: &Path, name: &str, seeds: u32) -> PathBuf {
    let mut text = format!(
        "name = \"{name}\"\nkind = \"graspability\"\nseed = 5\n\n[graspability]\n\
         objects = [\"cube\", \"ball\"]\nseeds = {seeds}\nresolution = [160, 120]\n\
         min_cluster_points = 250\n\n[[graspability.methods]]\nmethod = \"M3\"\n",
    );
    // Placed as the README advises a recorded rig: the rigs' actors on the last CPU, so the
    // recorders have the others to themselves (two rigs' fourteen processes on two cores
    // would starve a recorder now and then, and it would count a frame lost).
    let cpus = temper_runtime::placement::allowed_cpus();
    let placed = match cpus.as_slice() {
        [_, .., last] => format!("cpus = [{last}]\n"),
        _ => String::new(),
    };
    for r in 0..2 {
        text.push_str(&format!(
            "\n[[rigs]]\nid = \"rig{r}\"\nkind = \"sim\"\n{placed}"
        ));
    }
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

fn run_to_end(exp: &Path, out: &Path, record: bool) {
    let mut cmd = temper();
    cmd.arg("run").arg(exp).arg("--out").arg(out);
    if record {
        cmd.arg("--record");
    }
    let (status, _, stderr) = run(cmd, LIMIT);
    assert!(status.success(), "temper run failed: {stderr}");
}

/// Every `.mcap` below `out/recordings`, by rig.
fn recordings(out: &Path) -> BTreeMap<String, Vec<PathBuf>> {
    let mut by_rig = BTreeMap::new();
    for rig in std::fs::read_dir(out.join("recordings")).unwrap().flatten() {
        let mut files: Vec<PathBuf> = std::fs::read_dir(rig.path())
            .unwrap()
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|e| e == "mcap"))
            .collect();
        files.sort();
        by_rig.insert(rig.file_name().to_string_lossy().into_owned(), files);
    }
    by_rig
}

/// The publisher's count (`Header::sent`) of a data-plane message's exact bytes: the header
/// leads every payload, and `sent` is its fourth field.
fn sent_of(raw: &[u8]) -> u64 {
    u64::from_le_bytes(raw[24..32].try_into().unwrap())
}

/// A recorded slice's header and points, read as a replay reads them.
fn slice_points(raw: &[u8]) -> (FrameHeader, Vec<[f32; 3]>) {
    temper_recorder::replay::ports::split_slice("test", raw).unwrap()
}

fn count(rec: &temper_recording::Recording, topic: &str) -> usize {
    rec.messages.iter().filter(|m| m.topic == topic).count()
}

/// Checks one run's recording against the journal; returns its trials.
fn check_recording(path: &Path, journal_trials: &BTreeMap<String, usize>) -> usize {
    let rec = temper_recording::read(path).unwrap();
    assert!(!rec.truncated, "{} was not finished", path.display());
    let run_id = path.file_stem().unwrap().to_string_lossy().into_owned();
    assert_eq!(rec.metadata["temper"]["run"], run_id);
    let counts = &rec.metadata["temper.recorder"];
    assert!(
        counts.keys().all(|k| !k.starts_with("lost.")),
        "lost samples in {}: {counts:?}",
        path.display()
    );
    // No gap in any channel's sequence, nor in its publisher's count (one publisher per
    // channel within a run of one lease).
    let mut by_topic: BTreeMap<&str, Vec<&temper_recording::Message>> = BTreeMap::new();
    for m in &rec.messages {
        by_topic.entry(&m.topic).or_default().push(m);
    }
    for (topic, msgs) in &by_topic {
        let seqs: Vec<u32> = msgs.iter().map(|m| m.sequence).collect();
        if *topic != "recorder/stats" {
            let first = seqs[0];
            assert_eq!(
                seqs,
                (first..first + seqs.len() as u32).collect::<Vec<_>>(),
                "{topic}: sequence gap"
            );
        }
        if let Some(path) = topic.strip_prefix("raw/")
            && path != "learner/reports"
        {
            let sent: Vec<u64> = msgs.iter().map(|m| sent_of(&m.data)).collect();
            let first = sent[0];
            assert_eq!(
                sent,
                (first..first + sent.len() as u64).collect::<Vec<_>>(),
                "{topic}: its publisher's count has a gap"
            );
            assert_eq!(
                counts.get(&format!("recorded.{path}")).map(String::as_str),
                Some(msgs.len().to_string().as_str()),
                "{topic}: the recorder's own count"
            );
        }
    }
    // Every request has its reply, every frame its percept and edge cloud.
    let frames = count(&rec, "raw/camera/frame_request");
    assert!(frames > 0);
    for t in [
        "raw/camera/depth",
        "raw/perception/edges",
        "raw/perception/scene",
    ] {
        assert_eq!(count(&rec, t), frames, "{t}");
    }
    assert_eq!(
        count(&rec, "raw/gripper/command"),
        count(&rec, "raw/gripper/status")
    );
    assert_eq!(
        count(&rec, "raw/arm/s0_goal"),
        count(&rec, "raw/arm/s0_status")
    );
    assert_eq!(
        count(&rec, "raw/grasp/pairs_request"),
        count(&rec, "raw/grasp/pairs")
    );
    // The decisions: Started, one record per journaled trial, Finished.
    let reports: Vec<serde_json::Value> = rec
        .messages
        .iter()
        .filter(|m| m.topic == "learner/reports")
        .map(|m| serde_json::from_slice(&m.data).unwrap())
        .collect();
    assert!(reports[0].get("Started").is_some(), "{}", reports[0]);
    assert!(reports.last().unwrap().get("Finished").is_some());
    let trials = reports.iter().filter(|r| r.get("Trial").is_some()).count();
    assert_eq!(trials, journal_trials[&run_id], "run {run_id}");
    // Foxglove's channels give back the exact frames and clouds.
    let raw_frames: Vec<_> = rec
        .messages
        .iter()
        .filter(|m| m.topic == "raw/camera/depth")
        .collect();
    let images: Vec<_> = rec
        .messages
        .iter()
        .filter(|m| m.topic == "camera/depth")
        .collect();
    assert_eq!(images.len(), raw_frames.len());
    for (img, raw) in images.iter().zip(&raw_frames) {
        assert_eq!(img.schema_name, "foxglove.RawImage");
        let (h, points) = slice_points(&raw.data);
        let d = foxglove::decode_raw_image(&img.data).unwrap();
        assert_eq!(
            (d.width, d.height, d.encoding.as_str()),
            (h.width, h.height, "32FC1")
        );
        let z: Vec<u32> = points.iter().map(|p| p[2].to_bits()).collect();
        assert_eq!(d.data.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), z);
    }
    let raw_edges: Vec<_> = rec
        .messages
        .iter()
        .filter(|m| m.topic == "raw/perception/edges")
        .collect();
    let clouds: Vec<_> = rec
        .messages
        .iter()
        .filter(|m| m.topic == "perception/edges")
        .collect();
    assert_eq!(clouds.len(), raw_edges.len());
    let mut points_seen = 0;
    for (cloud, raw) in clouds.iter().zip(&raw_edges) {
        assert_eq!(cloud.schema_name, "foxglove.PointCloud");
        let (_, points) = slice_points(&raw.data);
        let d = foxglove::decode_point_cloud(&cloud.data).unwrap();
        assert_eq!(d.points, points);
        points_seen += points.len();
    }
    assert!(points_seen > 0, "no edge point in any cloud");
    trials
}

#[test]
fn an_s0_experiment_recorded_on_two_rigs_keeps_every_message_and_its_results() {
    let _alone = alone();
    let dir = scratch("record-s0");
    let exp = s0_experiment(&dir, "rec-s0", 2);
    let (plain, recorded) = (dir.join("plain"), dir.join("recorded"));
    run_to_end(&exp, &recorded, true);
    run_to_end(&exp, &plain, false);
    for f in ["summary.csv", "trials.csv"] {
        assert_eq!(
            std::fs::read(plain.join(f)).unwrap(),
            std::fs::read(recorded.join(f)).unwrap(),
            "{f} differs with recording on"
        );
    }
    assert!(!plain.join("recordings").exists());
    let mut journal_trials: BTreeMap<String, usize> = BTreeMap::new();
    let mut rig_of: BTreeMap<String, String> = BTreeMap::new();
    for e in journal(&recorded) {
        assert_ne!(e["event"], "recording-stopped", "{e}");
        if e["event"] == "trial" {
            *journal_trials
                .entry(e["run_id"].as_str().unwrap().into())
                .or_default() += 1;
            rig_of.insert(
                e["run_id"].as_str().unwrap().into(),
                e["rig"].as_str().unwrap().into(),
            );
        }
    }
    let by_rig = recordings(&recorded);
    assert_eq!(by_rig.keys().collect::<Vec<_>>(), ["rig0", "rig1"]);
    let mut total = 0;
    for (rig, files) in &by_rig {
        assert!(!files.is_empty(), "{rig} recorded no run");
        for f in files {
            let run = f.file_stem().unwrap().to_string_lossy().into_owned();
            assert_eq!(
                &rig_of[&run], rig,
                "run {run} was recorded on the wrong rig"
            );
            total += check_recording(f, &journal_trials);
        }
    }
    assert_eq!(total, journal_trials.values().sum::<usize>());
    // The report links each run's recording; `temper status` shows each rig's size.
    let report = std::fs::read_to_string(recorded.join("report.md")).unwrap();
    for (rig, files) in &by_rig {
        for f in files {
            let name = format!(
                "recordings/{rig}/{}",
                f.file_name().unwrap().to_string_lossy()
            );
            assert!(
                report.contains(&format!("[{name}]({name})")),
                "report lacks {name}"
            );
        }
    }
    let mut cmd = temper();
    cmd.arg("status").arg(&recorded);
    let (status, stdout, stderr) = run(cmd, Duration::from_secs(30));
    assert!(status.success(), "{stderr}");
    for rig in by_rig.keys() {
        assert!(
            stdout
                .lines()
                .any(|l| l.starts_with(&format!("recording {rig}: ")) && l.contains("MiB")),
            "status lacks {rig}'s recording:\n{stdout}"
        );
    }
    // `temper record info` and `export`.
    let file = &by_rig["rig0"][0];
    let mut cmd = temper();
    cmd.args(["record", "info"]).arg(file);
    let (status, stdout, stderr) = run(cmd, Duration::from_secs(30));
    assert!(status.success(), "{stderr}");
    for t in [
        "raw/camera/depth",
        "camera/depth",
        "foxglove.RawImage",
        "learner/reports",
    ] {
        assert!(stdout.contains(t), "info lacks {t}:\n{stdout}");
    }
    let mut cmd = temper();
    cmd.args(["record", "export"])
        .arg(file)
        .args(["--topic", "arm/s0_status", "--csv"]);
    let (status, csv, stderr) = run(cmd, Duration::from_secs(30));
    assert!(status.success(), "{stderr}");
    let header = csv.lines().next().unwrap();
    assert!(
        header.starts_with("log_time_ns,") && header.contains("tool_pose.0"),
        "{header}"
    );
    let rec = temper_recording::read(file).unwrap();
    assert_eq!(csv.lines().count() - 1, count(&rec, "arm/s0_status"));
    let mut cmd = temper();
    cmd.args(["record", "export"])
        .arg(file)
        .args(["--topic", "arm/s0_staus", "--csv"]);
    let (status, _, stderr) = run(cmd, Duration::from_secs(30));
    assert!(
        !status.success() && stderr.contains("arm/s0_staus") && stderr.contains("arm/s0_status"),
        "{stderr}"
    );
}

#[test]
fn ctrl_c_mid_run_leaves_every_recording_readable_and_no_shared_memory() {
    let _alone = alone();
    let dir = scratch("record-ctrl-c");
    let exp = s0_experiment(&dir, "rec-int", 3);
    let out = dir.join("out");
    let mut cmd = temper();
    cmd.arg("run")
        .arg(&exp)
        .arg("--out")
        .arg(&out)
        .arg("--record")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null());
    let mut orch = Guard::spawn(cmd);
    let domain = orchestrator_domain(orch.pid());
    // Until a few trials are journaled, so a recording has something in it.
    let start = Instant::now();
    loop {
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "no trials journaled"
        );
        let trials = std::fs::read_to_string(out.join("journal.jsonl"))
            .map(|j| {
                j.lines()
                    .filter(|l| l.contains("\"event\":\"trial\""))
                    .count()
            })
            .unwrap_or(0);
        if trials >= 3 {
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    orch.signal_group(libc::SIGINT);
    assert_eq!(orch.wait_for(Duration::from_secs(60)).code(), Some(130));
    assert!(processes_with_arg(&domain).is_empty());
    assert_eq!(shm_left(&domain), Vec::<String>::new());
    let mut messages = 0;
    for files in recordings(&out).values() {
        for f in files {
            let rec = temper_recording::read(f)
                .unwrap_or_else(|e| panic!("{} unreadable after Ctrl-C: {e}", f.display()));
            messages += rec.messages.len();
        }
    }
    assert!(messages > 0, "nothing recorded before Ctrl-C");
}

#[test]
fn a_recording_that_cannot_be_written_stops_with_a_journaled_reason_and_the_experiment_goes_on() {
    let _alone = alone();
    let dir = scratch("record-fail");
    let exp = s0_experiment(&dir, "rec-fail", 1);
    let out = dir.join("out");
    std::fs::create_dir_all(out.join("recordings")).unwrap();
    // rig0's folder is a file: its recorder's first write fails, as on a full disk.
    std::fs::write(out.join("recordings/rig0"), "").unwrap();
    run_to_end(&exp, &out, true);
    let events = journal(&out);
    let stopped: Vec<_> = events
        .iter()
        .filter(|e| e["event"] == "recording-stopped")
        .collect();
    assert_eq!(stopped.len(), 1, "{stopped:?}");
    assert_eq!(stopped[0]["rig"], "rig0");
    let reason = stopped[0]["reason"].as_str().unwrap();
    assert!(reason.contains("recordings/rig0"), "{reason}");
    // The experiment went on: every run finished, and rig1 recorded its runs.
    let last = events.last().unwrap();
    assert_eq!(
        (&last["event"], &last["status"]),
        (&"experiment-ended".into(), &"complete".into())
    );
    let rig1_runs = events
        .iter()
        .filter(|e| e["event"] == "run-started" && e["rig"] == "rig1")
        .count();
    assert_eq!(recordings_of(&out, "rig1"), rig1_runs);
    let mut cmd = temper();
    cmd.arg("status").arg(&out);
    let (_, stdout, _) = run(cmd, Duration::from_secs(30));
    assert!(
        stdout.contains("recording of rig rig0 stopped: "),
        "{stdout}"
    );
}

fn recordings_of(out: &Path, rig: &str) -> usize {
    std::fs::read_dir(out.join("recordings").join(rig))
        .map(|d| d.flatten().count())
        .unwrap_or(0)
}
