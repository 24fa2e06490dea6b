//! The science compiles with no IPC crate: the model libraries and the protocol's plain types
//! have no `temper-runtime`, iceoryx2 or tokio in their dependency tree.
//!
//! The check asks cargo itself (`cargo tree -e normal`, offline, locked), so it sees features
//! as cargo resolves them for that crate alone: `temper-protocol` pulls iceoryx2 only with its
//! `ipc` feature, which the runtime turns on and the models do not.

use std::process::Command;

/// The crates the compiler must keep pure, and what none of them may reach.
const PURE: &[&str] = &[
    "temper-protocol",
    "temper-graspability",
    "temper-coin",
    "temper-sim-world",
    "temper-kinematics",
    "temper-policy-rng",
    "temper-geometry",
];
const FORBIDDEN: &[&str] = &["temper-runtime", "iceoryx2", "tokio"];

fn tree(package: &str) -> String {
    let out = Command::new(env!("CARGO"))
        .args([
            "tree",
            "--offline",
            "--locked",
            "-e",
            "normal",
            "--prefix",
            "none",
            "-p",
        ])
        .arg(package)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run cargo tree");
    assert!(
        out.status.success(),
        "cargo tree -p {package} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("cargo tree prints UTF-8")
}

#[test]
fn the_model_crates_have_no_ipc_crate_in_their_dependency_tree() {
    let mut found = Vec::new();
    for package in PURE {
        let tree = tree(package);
        assert!(
            tree.lines().next().is_some_and(|l| l.starts_with(package)),
            "cargo tree -p {package} does not start with it:\n{tree}"
        );
        for line in tree.lines() {
            let name = line.split_whitespace().next().unwrap_or("");
            if FORBIDDEN.contains(&name) {
                found.push(format!("{package} → {line}"));
            }
        }
    }
    assert!(
        found.is_empty(),
        "IPC crates in a pure crate's tree:\n{}",
        found.join("\n")
    );
}

#[test]
fn the_runtime_does_reach_iceoryx2_so_the_check_can_see_it() {
    let tree = tree("temper-runtime");
    assert!(tree.lines().any(|l| l.starts_with("iceoryx2 ")), "{tree}");
}
