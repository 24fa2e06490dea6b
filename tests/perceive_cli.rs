//! End to end: `temper perceive FILE.pcd` on a PCL-style ASCII file.

mod common;

use std::fmt::Write as _;
use std::time::Duration;

use common::*;

/// A 160×120 organized cloud from a camera 1 m above a table, looking straight down, with a
/// 10 cm × 10 cm box, 5 cm tall, under the image centre. Camera frame: z forward (down).
fn scene_pcd() -> String {
    let (w, h) = (160usize, 120usize);
    let (f, cx, cy) = (575.8157 / 4.0, 79.5, 59.5);
    let mut out = format!(
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH {w}\nHEIGHT {h}\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {}\nDATA ascii\n",
        w * h
    );
    for v in 0..h {
        for u in 0..w {
            let (rx, ry) = ((u as f64 - cx) / f, (v as f64 - cy) / f);
            // The box top (z = 0.95) where its 10 cm square is hit, else the table (z = 1.0).
            let top = 0.95;
            let z = if (rx * top).abs() <= 0.05 && (ry * top).abs() <= 0.05 {
                top
            } else {
                1.0
            };
            let _ = writeln!(out, "{} {} {}", rx * z, ry * z, z);
        }
    }
    out
}

#[test]
fn perceive_prints_the_table_and_the_box() {
    let dir = scratch("perceive");
    let file = dir.join("box.pcd");
    std::fs::write(&file, scene_pcd()).unwrap();
    let mut cmd = temper();
    cmd.arg("perceive").arg(&file);
    let (status, out, err) = run(cmd, Duration::from_secs(60));
    assert!(status.success(), "{out}\n{err}");
    assert!(out.contains("160×120"), "{out}");
    assert!(out.to_lowercase().contains("table"), "{out}");
    assert!(
        out.contains("objects: 1") && out.contains("#0:") && !out.contains("#1:"),
        "{out}"
    );
    // The box top is 5 cm above the table, centred under the camera.
    assert!(out.contains("μ (0.0000, 0.0000, 0.0500) m"), "{out}");

    // A file that is not PCD is refused with the problem named.
    std::fs::write(&file, "VERSION 0.7\nFIELDS x y z\n").unwrap();
    let mut cmd = temper();
    cmd.arg("perceive").arg(&file);
    let (status, _, err) = run(cmd, Duration::from_secs(60));
    assert_eq!(status.code(), Some(1));
    assert!(err.contains("temper: error"), "{err}");
}
