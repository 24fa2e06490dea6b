//! Replay: a recorded S0 run (live grasp pairs) and a recorded S1 run replayed into
//! perception, grasp planning and the S1 learner, each a real `temper actor` process in a
//! fresh domain, give byte-identical outputs; one flipped byte in a recorded depth frame gives
//! a different percept, reported with its trace id; a recording with a message cut out is
//! refused before any actor starts. The arm and gripper drivers replay byte-identical too, and
//! `--rate 1 --loop` replays pass after pass at the recorded pace until Ctrl-C.

mod common;

use std::path::{Path, PathBuf};
use std::time::Duration;

use common::*;
use temper_protocol::Header;
use temper_protocol::control::ActorKind;
use temper_protocol::frame::{FrameRequest, FrameRequestTopic};
use temper_recording::{ChannelKind, FoxgloveSchema, Message, Writer};
use temper_runtime::channel::{Role, Sender};
use temper_runtime::frame_channel::FrameReceiver;
use temper_runtime::shutdown::Shutdown;
use temper_runtime::{Actor, ActorArgs};

const LIMIT: Duration = Duration::from_secs(600);

/// A recorded experiment, S0 with live pairs then S1: its folder, the S0 run's recording and
/// the S1 run's.
fn recorded() -> (Scratch, PathBuf, PathBuf) {
    let dir = scratch("replay");
    let exp = dir.join("both.toml");
    std::fs::write(
        &exp,
        "name = \"replay\"\nkind = [\"graspability\", \"coin\"]\nseed = 5\n\n\
         [graspability]\nobjects = [\"cube\"]\nseeds = 1\npair_source = \"live\"\n\
         resolution = [160, 120]\nmin_cluster_points = 250\n\n\
         [[graspability.methods]]\nmethod = \"M3\"\n\n\
         [coin]\nepisodes = 4\nepsilon = [0.3]\nseeds = 1\ngreedy_episodes = 2\n\n\
         [[rigs]]\nid = \"rig0\"\nkind = \"sim\"\n\n[timeouts]\nreply_s = 30.0\n",
    )
    .unwrap();
    let out = dir.join("out");
    let mut cmd = temper();
    cmd.arg("run")
        .arg(&exp)
        .arg("--out")
        .arg(&out)
        .arg("--record");
    let (status, _, stderr) = run(cmd, LIMIT);
    assert!(status.success(), "{stderr}");
    let runs = |kind: &str| {
        journal(&out)
            .into_iter()
            .find(|e| e["event"] == kind)
            .and_then(|e| e["run_id"].as_str().map(str::to_string))
            .unwrap()
    };
    let rig = out.join("recordings/rig0");
    (
        dir,
        rig.join(format!("{}.mcap", runs("trial"))),
        rig.join(format!("{}.mcap", runs("episode"))),
    )
}

fn replay(file: &Path, actor: &str) -> (Option<i32>, String, String) {
    let mut cmd = temper();
    cmd.arg("replay").arg(file).args(["--actor", actor]);
    let (status, stdout, stderr) = run(cmd, Duration::from_secs(300));
    (status.code(), stdout, stderr)
}

/// A copy of `src` with `edit` applied to each message (false: leave it out).
fn rewrite(src: &Path, dst: &Path, mut edit: impl FnMut(&mut Message) -> bool) {
    let rec = temper_recording::read(src).unwrap();
    let mut w = Writer::create(
        dst,
        temper_recording::Compression::Zstd,
        1 << 20,
        &rec.metadata["temper"],
    )
    .unwrap();
    for (name, map) in rec.metadata.iter().filter(|(n, _)| *n != "temper") {
        w.metadata(name, map).unwrap();
    }
    for mut m in rec.messages {
        if !edit(&mut m) {
            continue;
        }
        let kind = if m.topic.starts_with("raw/") {
            ChannelKind::Raw {
                type_name: &m.schema_name,
                fields: "",
            }
        } else if let Some(f) = FoxgloveSchema::ALL
            .iter()
            .find(|f| f.name() == m.schema_name)
        {
            ChannelKind::Foxglove(*f)
        } else {
            ChannelKind::Json {
                schema_name: &m.schema_name,
                json_schema: "{}",
            }
        };
        let ch = w.channel(&m.topic, kind).unwrap();
        w.write(ch, m.sequence, m.log_time_ns, m.publish_time_ns, &m.data)
            .unwrap();
    }
    w.finish().unwrap();
}

#[test]
fn recorded_runs_replay_byte_identical_a_flipped_byte_differs_and_a_gap_is_refused() {
    let (dir, s0, s1) = recorded();
    identical(&s0, &s1);
    loops_at_the_recorded_pace_until_ctrl_c(&s1);
    a_flipped_byte_is_reported(&dir, &s0);
    a_gap_is_refused(&dir, &s0);
    frames_play_into_a_live_rig(&s0);
}

/// Perception, grasp planning, the S1 learner, the arm driver and the gripper driver give
/// byte-identical outputs.
fn identical(s0: &Path, s1: &Path) {
    for (file, actor) in [
        (s0, "perception"),
        (s0, "grasp-planning"),
        (s1, "learner"),
        (s0, "arm-driver"),
        (s1, "gripper-driver"),
    ] {
        let (code, stdout, stderr) = replay(file, actor);
        assert_eq!(code, Some(0), "{actor}: {stdout}{stderr}");
        assert!(stdout.contains("byte-identical"), "{actor}: {stdout}");
        // Something was compared: the outputs count is in the line.
        assert!(!stdout.contains(" 0 outputs"), "{actor}: {stdout}");
    }
}

/// `--rate 1 --loop`: pass after pass byte-identical, none faster than the recording, until
/// Ctrl-C ends the replay cleanly with the passes it finished.
fn loops_at_the_recorded_pace_until_ctrl_c(s1: &Path) {
    let mut cmd = temper();
    cmd.arg("replay")
        .arg(s1)
        .args(["--actor", "learner", "--rate", "1", "--loop"])
        .stdout(std::process::Stdio::piped());
    let mut replay = Guard::spawn(cmd);
    let stdout = replay.child.stdout.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in std::io::BufRead::lines(std::io::BufReader::new(stdout)) {
            if tx.send(line.unwrap()).is_err() {
                break;
            }
        }
    });
    let mut passes = Vec::new();
    while passes.len() < 2 {
        let line = rx
            .recv_timeout(Duration::from_secs(120))
            .expect("two passes within the limit");
        if line.contains(": pass ") {
            passes.push(line);
        }
    }
    replay.signal(libc::SIGINT);
    let status = replay.wait_for(Duration::from_secs(60));
    assert!(status.success(), "{status:?}");
    let rest: Vec<String> = rx.iter().collect();
    let last = rest.last().expect("a closing line");
    assert!(last.contains("byte-identical"), "{rest:?}");
    let counted: usize = last
        .split(", ")
        .last()
        .and_then(|t| t.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no pass count in {last}"));
    assert!(counted >= 2, "{last}");
    // "… in 1.234 s (recorded: 1.200 s)": paced, so never faster than the recording.
    for line in &passes {
        let secs = |after: &str| -> f64 {
            let from = line.find(after).unwrap() + after.len();
            line[from..].split(' ').next().unwrap().parse().unwrap()
        };
        let (took, recorded) = (secs(" in "), secs("(recorded: "));
        assert!(recorded > 0.0 && took >= recorded, "{line}");
    }
}

/// One flipped byte in a depth frame changes the percept, reported with its trace id.
fn a_flipped_byte_is_reported(dir: &Path, s0: &Path) {
    let flipped = dir.join("flipped.mcap");
    // A point of the first frame near its first object: its z changes by a quarter.
    let rec = temper_recording::read(s0).unwrap();
    let percept = rec
        .messages
        .iter()
        .find(|m| m.topic == "perception/scene")
        .map(|m| serde_json::from_slice::<serde_json::Value>(&m.data).unwrap())
        .unwrap();
    let c: Vec<f32> = percept["objects"][0]["centroid_camera"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap() as f32)
        .collect();
    let trace = percept["header"]["trace_id"].as_u64().unwrap();
    let mut done = false;
    rewrite(s0, &flipped, |m| {
        if m.topic == "raw/camera/depth" && !done {
            done = true;
            let points = &mut m.data[136..];
            let nearest = (0..points.len() / 12)
                .filter(|i| {
                    f32::from_le_bytes(points[i * 12 + 8..i * 12 + 12].try_into().unwrap())
                        .is_finite()
                })
                .min_by(|&a, &b| {
                    let d = |i: usize| {
                        (0..3)
                            .map(|k| {
                                let v = f32::from_le_bytes(
                                    points[i * 12 + 4 * k..i * 12 + 4 * k + 4]
                                        .try_into()
                                        .unwrap(),
                                );
                                (v - c[k]).powi(2)
                            })
                            .sum::<f32>()
                    };
                    d(a).total_cmp(&d(b))
                })
                .unwrap();
            points[nearest * 12 + 10] ^= 0x40;
        }
        true
    });
    assert!(done);
    let (code, stdout, stderr) = replay(&flipped, "perception");
    assert_eq!(code, Some(1), "{stdout}{stderr}");
    assert!(stdout.contains("differs: `perception/"), "{stdout}");
    assert!(stdout.contains(&format!("(trace {trace})")), "{stdout}");
}

/// A recording with a message cut out is refused before the actor starts.
fn a_gap_is_refused(dir: &Path, s0: &Path) {
    let cut = dir.join("cut.mcap");
    let mut frames = 0;
    rewrite(s0, &cut, |m| {
        if m.topic == "raw/camera/depth" {
            frames += 1;
            return frames != 3;
        }
        true
    });
    let (code, stdout, stderr) = replay(&cut, "perception");
    assert_eq!(code, Some(2), "{stdout}{stderr}");
    assert!(
        stderr.contains("`raw/camera/depth` skips from message 2 to 4 (1 missing")
            && stderr.contains("none is started"),
        "{stderr}"
    );
    // The actor was never started: it would have said so on stderr as it connected.
    assert!(!stderr.contains("actor perception"), "{stderr}");
}

/// `--into`: each frame request of a live rig is answered with the next recorded frame, its
/// points bit for bit, its header echoing the request.
fn frames_play_into_a_live_rig(s0: &Path) {
    let domain = format!("temper_{}_into_", std::process::id());
    let mut cmd = temper();
    cmd.arg("replay")
        .arg(s0)
        .args(["--into", "rig0", "--domain", &domain])
        .stdout(std::process::Stdio::piped());
    let mut player = Guard::spawn(cmd);
    let recorded: Vec<Vec<u32>> = temper_recording::read(s0)
        .unwrap()
        .messages
        .iter()
        .filter(|m| m.topic == "raw/camera/depth")
        .map(|m| {
            m.data[136..]
                .chunks_exact(4)
                .map(|b| u32::from_le_bytes(b.try_into().unwrap()))
                .collect()
        })
        .collect();
    assert!(recorded.len() > 2);
    {
        let learner = Actor::with_shutdown(
            ActorKind::Learner,
            &ActorArgs::new(&domain, "rig0"),
            Shutdown::never(),
        )
        .unwrap();
        let wait = Duration::from_secs(20);
        let tx = Sender::<FrameRequestTopic>::open(&learner, Role::Connect(wait)).unwrap();
        let rx = FrameReceiver::open(&learner, Role::Connect(wait)).unwrap();
        tx.wait_for_receiver(&learner, wait).unwrap();
        for (i, points) in recorded.iter().enumerate() {
            let seq = i as u64 + 1;
            tx.request(FrameRequest {
                header: Header::new(seq, 77),
            })
            .unwrap();
            let frame = rx.recv_frame(&learner, seq, wait).unwrap();
            assert_eq!(frame.header().header.trace_id, 77);
            let got: Vec<u32> = frame
                .points()
                .iter()
                .flat_map(|p| p.map(f32::to_bits))
                .collect();
            assert_eq!(&got, points, "frame {i}");
        }
    }
    player.signal(libc::SIGINT);
    assert!(player.wait_for(Duration::from_secs(20)).success());
    let mut stdout = String::new();
    use std::io::Read as _;
    player
        .child
        .stdout
        .take()
        .unwrap()
        .read_to_string(&mut stdout)
        .unwrap();
    assert!(
        stdout.contains(&format!(
            "{} recorded frames played into rig0",
            recorded.len()
        )),
        "{stdout}"
    );
    assert_eq!(shm_left(&domain), Vec::<String>::new());
    remove_global_mgmt(&domain);
}
