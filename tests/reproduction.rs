//! The S1 reproduction targets on the embedded default experiment (SPEC §4), through real
//! processes: with ε = 1 the return has no trend over 500 episodes (OLS slope not
//! significantly ≠ 0 at 95 %), and after training the greedy policy closes in 24–50 actions.

mod common;

use std::time::Duration;

use common::*;

#[test]
fn the_default_experiment_reproduces_fig_10_and_fig_9() {
    let dir = scratch("default");
    let mut cmd = temper();
    cmd.arg("run")
        .arg("--out")
        .arg(dir.join("out"))
        .stdout(std::process::Stdio::piped());
    let mut orch = Guard::spawn(cmd);
    let domain = orchestrator_domain(orch.pid());
    let status = orch.wait_for(Duration::from_secs(900));
    let mut stdout = String::new();
    std::io::Read::read_to_string(orch.child.stdout.as_mut().unwrap(), &mut stdout).unwrap();
    assert!(status.success(), "{stdout}");
    assert!(stdout.contains("embedded default experiment"), "{stdout}");
    // After the run: no process and no shared memory of its domain are left.
    assert!(
        processes_with_arg(&domain).is_empty(),
        "{:?}",
        processes_with_arg(&domain)
    );
    assert_eq!(shm_left(&domain), Vec::<String>::new());
    let mut rows = csv::Reader::from_path(dir.join("out/coin_summary.csv")).unwrap();
    let headers = rows.headers().unwrap().clone();
    let col = |name: &str| headers.iter().position(|h| h == name).unwrap();
    let mut saw_random = false;
    for row in rows.records() {
        let row = row.unwrap();
        assert_eq!(&row[col("train_episodes")], "500");
        if &row[col("epsilon")] == "1" {
            saw_random = true;
            assert_eq!(
                &row[col("trend_at_95")],
                "false",
                "ε = 1 must show no trend: {row:?}"
            );
        }
        let greedy: u32 = row[col("greedy_episodes")].parse().unwrap();
        assert!(greedy > 0);
        assert_eq!(
            row[col("greedy_closed")].parse::<u32>().unwrap(),
            greedy,
            "every greedy episode closes: {row:?}"
        );
        let max: u32 = row[col("greedy_max_actions")].parse().unwrap();
        let mean: f64 = row[col("greedy_mean_actions")].parse().unwrap();
        assert!(
            max <= 50 && mean >= 24.0,
            "greedy actions outside 24–50: {row:?}"
        );
    }
    assert!(saw_random);
    let report = std::fs::read_to_string(dir.join("out/report.md")).unwrap();
    assert!(
        report.contains("not significantly different from 0 at 95 %"),
        "{report}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
