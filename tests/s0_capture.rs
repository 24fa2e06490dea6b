//! End to end: the S0 camera renders the simulator's world into the zero-copy frame service,
//! `temper capture` saves a frame as PCD, and `temper perceive` finds the presented object.

mod common;

use std::time::Duration;

use common::*;

#[test]
fn a_captured_frame_of_each_object_shows_one_object_on_the_table() {
    let rig = HandRig::start(
        "capture",
        &[("simulator", "{}"), ("camera", r#"{"depth":{}}"#)],
    );
    let dir = scratch("capture");
    for (object, encoding) in [
        ("cube", "binary-compressed"),
        ("pin", "binary"),
        ("ball", "ascii"),
    ] {
        let file = dir.join(format!("{object}.pcd"));
        let mut cmd = temper();
        cmd.args([
            "capture",
            "--domain",
            &rig.domain,
            "--present",
            object,
            "--encoding",
            encoding,
            "--pcd",
        ])
        .arg(&file);
        let (status, out, err) = run(cmd, Duration::from_secs(60));
        assert!(status.success(), "{out}\n{err}");
        assert!(out.contains("640×480"), "{out}");
        let mut cmd = temper();
        cmd.arg("perceive").arg(&file);
        let (status, out, err) = run(cmd, Duration::from_secs(60));
        assert!(status.success(), "{out}\n{err}");
        assert!(
            out.contains("objects: 1") && !out.contains("#1:"),
            "{object}: {out}"
        );
    }
    // A name that is no object is refused by name; nothing is sent.
    let mut cmd = temper();
    cmd.args([
        "capture",
        "--domain",
        &rig.domain,
        "--present",
        "mug",
        "--pcd",
    ])
    .arg(dir.join("x.pcd"));
    let (status, _, err) = run(cmd, Duration::from_secs(60));
    assert_eq!(status.code(), Some(1));
    assert!(err.contains("unknown object `mug`"), "{err}");
    rig.stop();
}
