//! The replay without IPC: configuration, order, looping, pacing through the replay, the
//! errors for bad files (each naming the file), and random or truncated files (no panic).

use std::path::{Path, PathBuf};

use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use temper_pcd::{DataEncoding, OrganizedCloud, write_pcd, write_pcd_file};
use temper_protocol::s0_scene::pose_from_wire;
use temper_protocol::seed::Stream;

use super::*;
use crate::graspability::config::{PcdReplayConfig, ReplayConfigError};
use crate::graspability::playlist::{Playlist, PlaylistError, list_dir};

const W: u32 = 4;
const H: u32 = 3;

/// A fresh folder for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("temper-replay-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A W×H cloud whose valid points all have x = `mark`, with one NaN hole.
fn marked(mark: f32) -> OrganizedCloud {
    let mut pts = vec![[mark, 0.0, 1.0]; (W * H) as usize];
    pts[5] = [f32::NAN; 3];
    OrganizedCloud::new(W as usize, H as usize, pts).unwrap()
}

/// Writes frames marked 0, 1, … as `name`s in `dir`, cycling through the encodings.
fn write_frames(dir: &Path, names: &[&str]) -> Vec<PathBuf> {
    let encodings = [
        DataEncoding::Ascii,
        DataEncoding::Binary,
        DataEncoding::BinaryCompressed,
    ];
    names
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let path = dir.join(name);
            write_pcd_file(&path, marked(i as f32).view(), encodings[i % 3]).unwrap();
            path
        })
        .collect()
}

fn settings(files: Vec<PathBuf>, looping: bool, fps: f64) -> ReplaySettings {
    PcdReplayConfig {
        files,
        looping,
        fps,
        width: W,
        height: H,
        ..PcdReplayConfig::default()
    }
    .validate()
    .unwrap()
}

/// The mark (x of the first point) of the next frame, or the error's text.
fn next_mark(r: &mut Replay, now_ns: u64) -> Result<f32, String> {
    r.next(now_ns)
        .map(|f| f.points[0][0])
        .map_err(|e| e.to_string())
}

#[test]
fn defaults_are_the_xtion_at_30_fps_looping_from_the_s0_mount() {
    let dir = scratch("defaults");
    write_frames(&dir, &["a.pcd"]);
    let c: PcdReplayConfig =
        serde_json::from_str(&format!(r#"{{"dir": {:?}}}"#, dir.display().to_string())).unwrap();
    assert!(c.looping);
    let s = c.validate().unwrap();
    assert_eq!((s.width, s.height), (640, 480));
    assert_eq!(s.pacing.period_ns(), Some(33_333_333));
    assert_eq!(s.intrinsics, [575.8157, 575.8157, 314.5, 235.5]);
    let sim = temper_sim_world::graspability::DepthCamera::rig().pose;
    let pose = pose_from_wire(s.camera_pose).unwrap();
    assert!((pose.translation.vector - sim.translation.vector).norm() < 1e-12);
    assert!(pose.rotation.angle_to(&sim.rotation) < 1e-12);
    // Intrinsics follow the configured size.
    let half = PcdReplayConfig {
        width: 320,
        height: 240,
        ..c
    };
    assert_eq!(half.validate().unwrap().intrinsics[0], 575.8157 / 2.0);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_documented_json_parses_and_validates() {
    let dir = scratch("doc");
    write_frames(&dir, &["0001.pcd"]);
    // The example of the crate docs, with its folder pointed here.
    let doc = r#"{ "pcd": { "dir": "/data/rig1/session3", "files": [], "loop": true, "fps": 30.0,
        "width": 640, "height": 480, "intrinsics": [575.8157, 575.8157, 314.5, 235.5],
        "camera_pose": [0.30, -0.85, 0.55, -0.8723, 0.0, 0.0, 0.4889] } }"#;
    let doc = doc.replace("/data/rig1/session3", &dir.display().to_string());
    let c: crate::Config = serde_json::from_str(&doc).unwrap();
    let s = c.pcd.clone().unwrap().validate().unwrap();
    assert_eq!(s.playlist.files(), [dir.join("0001.pcd")]);
    // The example's pose is the S0 mount, to the 4 digits printed, normalised to a unit quaternion.
    let pose = pose_from_wire(s.camera_pose).unwrap();
    let default = PcdReplayConfig {
        camera_pose: None,
        ..c.pcd.unwrap()
    };
    let mount = pose_from_wire(default.validate().unwrap().camera_pose).unwrap();
    assert!(pose.rotation.angle_to(&mount.rotation) < 1e-3);
    assert!(c.depth.is_none());
    let e = serde_json::from_str::<crate::Config>(r#"{"pcd":{"folder":"x"}}"#).unwrap_err();
    assert!(e.to_string().contains("folder"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_configurations_name_the_field() {
    let dir = scratch("badcfg");
    let files = write_frames(&dir, &["a.pcd"]);
    let ok = PcdReplayConfig {
        files: files.clone(),
        ..PcdReplayConfig::default()
    };
    assert!(ok.validate().is_ok());
    let bad = |f: &dyn Fn(&mut PcdReplayConfig)| {
        let mut c = ok.clone();
        f(&mut c);
        c.validate().unwrap_err().to_string()
    };
    type Change<'a> = &'a dyn Fn(&mut PcdReplayConfig);
    let cases: [(Change, &str); 10] = [
        (&|c| c.dir = Some(dir.clone()), "exactly one of `files`"),
        (&|c| c.files.clear(), "`pcd.files` is empty"),
        (&|c| c.fps = -1.0, "`pcd.fps` = -1"),
        (&|c| c.fps = f64::NAN, "`pcd.fps`"),
        (&|c| c.width = 0, "`pcd.width`"),
        (&|c| c.height = 5000, "`pcd.height`"),
        (
            &|c| c.intrinsics = Some([0.0, 500.0, 320.0, 240.0]),
            "`pcd.intrinsics`",
        ),
        (
            &|c| c.intrinsics = Some([500.0, 500.0, f64::NAN, 240.0]),
            "`pcd.intrinsics`",
        ),
        (
            &|c| c.camera_pose = Some([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.01]),
            "`pcd.camera_pose`",
        ),
        (
            &|c| c.camera_pose = Some([f64::INFINITY, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]),
            "`pcd.camera_pose`",
        ),
    ];
    let rounded = PcdReplayConfig {
        camera_pose: Some([0.1, 0.2, 0.3, 0.6001, 0.0, 0.0, 0.8]),
        ..ok.clone()
    };
    let q = rounded.validate().unwrap().camera_pose;
    assert!(pose_from_wire(q).is_some(), "normalised: {q:?}");
    for (change, want) in cases {
        let msg = bad(change);
        assert!(msg.contains(want), "wanted {want:?} in {msg:?}");
    }
    let empty = scratch("badcfg-empty");
    std::fs::write(empty.join("notes.txt"), "not a cloud").unwrap();
    let in_dir = |d: &Path| {
        PcdReplayConfig {
            dir: Some(d.to_path_buf()),
            ..PcdReplayConfig::default()
        }
        .validate()
        .unwrap_err()
    };
    assert!(matches!(
        in_dir(&empty),
        ReplayConfigError::Playlist(PlaylistError::EmptyDir { .. })
    ));
    let missing = in_dir(&dir.join("nowhere")).to_string();
    assert!(
        missing.contains("nowhere") && missing.contains("cannot list"),
        "{missing}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
    std::fs::remove_dir_all(&empty).unwrap();
}

#[test]
fn a_folder_plays_its_pcd_files_in_name_order() {
    let dir = scratch("order");
    write_frames(&dir, &["0010.pcd", "0002.pcd", "0009.PCD"]);
    std::fs::write(dir.join("0001.txt"), "skip me").unwrap();
    std::fs::create_dir(dir.join("0000.pcd")).unwrap();
    let files = list_dir(&dir).unwrap();
    let names: Vec<_> = files.iter().map(|f| f.file_name().unwrap()).collect();
    assert_eq!(names, ["0002.pcd", "0009.PCD", "0010.pcd"]);
    // Marks were given in write order: 0010 → 0, 0002 → 1, 0009 → 2.
    let mut r = Replay::new(&settings(files, true, 0.0));
    let marks: Vec<f32> = (0..7).map(|_| next_mark(&mut r, 0).unwrap()).collect();
    assert_eq!(marks, [1.0, 2.0, 0.0, 1.0, 2.0, 0.0, 1.0]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_list_plays_in_its_order_and_ends_without_loop() {
    let dir = scratch("once");
    let mut files = write_frames(&dir, &["a.pcd", "b.pcd", "c.pcd"]);
    files.swap(0, 2);
    let mut r = Replay::new(&settings(files, false, 0.0));
    assert_eq!(r.points(), (W * H) as usize);
    for want in [2.0, 1.0, 0.0] {
        assert_eq!(next_mark(&mut r, 0), Ok(want));
    }
    for _ in 0..2 {
        let e = next_mark(&mut r, 0).unwrap_err();
        assert!(
            e.contains("over") && e.contains("3 files") && e.contains("a.pcd"),
            "{e}"
        );
    }
    let mut p = Playlist::new(vec!["x".into()], false).unwrap();
    assert_eq!(p.advance(), Some(Path::new("x")));
    assert_eq!(p.advance(), None);
    assert!(matches!(
        Playlist::new(Vec::new(), true),
        Err(PlaylistError::NoFiles)
    ));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_replay_paces_frames_on_the_tick_grid() {
    let dir = scratch("pace");
    let files = write_frames(&dir, &["a.pcd", "b.pcd"]);
    let mut r = Replay::new(&settings(files, true, 10.0));
    let ms = 1_000_000;
    let mut at = |now| r.next(now).map(|f| (f.slot.tick, f.slot.at_ns)).unwrap();
    assert_eq!(at(0), (0, 0));
    assert_eq!(at(0), (1, 100 * ms), "a burst waits for the next tick");
    assert_eq!(at(250 * ms), (3, 300 * ms));
    assert_eq!(at(300 * ms), (4, 400 * ms), "tick 3 is taken");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_files_are_errors_naming_the_file_and_are_passed_over() {
    let dir = scratch("bad");
    let good = write_frames(&dir, &["good.pcd"]).remove(0);
    let nan = dir.join("nan.pcd");
    let nan_cloud = OrganizedCloud::new(4, 3, vec![[f32::NAN; 3]; 12]).unwrap();
    write_pcd_file(&nan, nan_cloud.view(), DataEncoding::Binary).unwrap();
    let small = dir.join("small.pcd");
    write_pcd_file(&small, marked(0.0).view(), DataEncoding::Ascii).unwrap();
    let unorganized = dir.join("flat.pcd");
    let flat = OrganizedCloud::new(12, 1, vec![[0.0, 0.0, 1.0]; 12]).unwrap();
    write_pcd_file(&unorganized, flat.view(), DataEncoding::Ascii).unwrap();
    let truncated = dir.join("cut.pcd");
    let bytes = write_pcd(marked(0.0).view(), DataEncoding::Binary).unwrap();
    std::fs::write(&truncated, &bytes[..bytes.len() - 7]).unwrap();
    let malformed = dir.join("junk.pcd");
    std::fs::write(&malformed, "VERSION 0.7\nFIELDS x y z\nWIDTH four\n").unwrap();
    let missing = dir.join("missing.pcd");

    // `small` is the right file for a 4×3 camera; a 5×3 camera is the mismatch.
    let cases: [(&PathBuf, u32, u32, &str); 6] = [
        (&nan, W, H, "no valid point, all 12 points are NaN"),
        (
            &small,
            5,
            3,
            "the cloud is 4×3, the camera is configured for 5×3",
        ),
        (
            &unorganized,
            W,
            H,
            "12×1, the camera is configured for 4×3 (an unorganized cloud",
        ),
        (
            &truncated,
            W,
            H,
            "truncated: needs 144 bytes of binary points, file has 137",
        ),
        (&malformed, W, H, "bad WIDTH value \"four\""),
        (&missing, W, H, "missing.pcd: No such file"),
    ];
    for (file, w, h, want) in cases {
        let e = load_frame(file, w, h).unwrap_err().to_string();
        assert!(e.contains(&file.display().to_string()), "{e}");
        assert!(e.contains(want), "wanted {want:?} in {e:?}");
    }
    assert!(load_frame(&good, W, H).is_ok());
    assert!(load_frame(&small, W, H).is_ok());

    // In a replay a bad file fails its request, takes no tick, and the next file follows.
    let list = vec![good.clone(), nan.clone(), truncated, good];
    let mut r = Replay::new(&settings(list, true, 10.0));
    assert_eq!(r.next(0).map(|f| f.slot.tick).unwrap(), 0);
    let e = r.next(0).unwrap_err();
    assert!(
        matches!(&e, ReplayError::NoValidPoints { file, .. } if *file == nan),
        "{e}"
    );
    assert!(matches!(r.next(0), Err(ReplayError::Read { .. })));
    assert_eq!(r.next(0).map(|f| f.slot.tick).unwrap(), 1);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_one_file_loop_reads_its_file_once_and_a_longer_list_never_serves_a_stale_cloud() {
    let dir = scratch("cache");
    let files = write_frames(&dir, &["a.pcd", "b.pcd"]);
    let mut one = Replay::new(&settings(vec![files[0].clone()], true, 0.0));
    assert_eq!(next_mark(&mut one, 0), Ok(0.0));
    let mut two = Replay::new(&settings(files.clone(), true, 0.0));
    assert_eq!(next_mark(&mut two, 0), Ok(0.0));
    assert_eq!(next_mark(&mut two, 0), Ok(1.0));
    std::fs::remove_file(&files[0]).unwrap();
    assert_eq!(next_mark(&mut one, 0), Ok(0.0), "served from memory");
    let e = next_mark(&mut two, 0).unwrap_err();
    assert!(e.contains("a.pcd"), "{e}");
    // The failed read dropped b's cloud: b is read again, and its own frame comes back.
    assert_eq!(next_mark(&mut two, 0), Ok(1.0));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn random_and_truncated_files_are_errors_or_right_sized_clouds_never_panics() {
    let dir = scratch("fuzz");
    let file = dir.join("fuzz.pcd");
    let mut rng = ChaCha8Rng::seed_from_u64(temper_protocol::seed::derive(7, Stream::Order, 0));
    let valid: Vec<Vec<u8>> = [
        DataEncoding::Ascii,
        DataEncoding::Binary,
        DataEncoding::BinaryCompressed,
    ]
    .iter()
    .map(|&e| write_pcd(marked(2.5).view(), e).unwrap())
    .collect();
    let check = |bytes: &[u8]| {
        std::fs::write(&file, bytes).unwrap();
        match load_frame(&file, W, H) {
            Ok(c) => assert_eq!(c.points().len(), (W * H) as usize),
            Err(e) => assert!(e.to_string().contains("fuzz.pcd"), "{e}"),
        }
    };
    for _ in 0..400 {
        let mut junk = vec![0u8; rng.random_range(0..300)];
        rng.fill_bytes(&mut junk);
        check(&junk);
        let v = &valid[rng.random_range(0..valid.len())];
        let cut = rng.random_range(0..v.len() - 1);
        std::fs::write(&file, &v[..cut]).unwrap();
        assert!(
            load_frame(&file, W, H).is_err(),
            "truncated at {cut} accepted"
        );
        let mut flipped = v.clone();
        let at = rng.random_range(0..flipped.len());
        flipped[at] = rng.random();
        check(&flipped);
        let mut spliced = v[..rng.random_range(0..v.len())].to_vec();
        spliced.extend_from_slice(&junk);
        check(&spliced);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
