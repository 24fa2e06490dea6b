//! The reproduction targets on the embedded default experiment, through real processes.
//! S0 (science §3.9): on the ball, trials to a decision order M4(Γ=100) ≤ M4(Γ=0.01) < M3 < M1, M2
//! (Fig 7); on the cube, f stays below F(84) and the decision is graspable in ≥ 90 % of seeds
//! (Fig 4). S1 (science §4.6): with ε = 1 the return has no trend over 500 episodes (OLS slope not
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
    check_s0(&dir.join("out"));
    let report = std::fs::read_to_string(dir.join("out/report.md")).unwrap();
    assert!(
        report.contains("not significantly different from 0 at 95 %"),
        "{report}"
    );
}

/// The S0 targets from `summary.csv` and `trials.csv`.
fn check_s0(out: &std::path::Path) {
    let mut rows = csv::Reader::from_path(out.join("summary.csv")).unwrap();
    let headers = rows.headers().unwrap().clone();
    let col = |name: &str| headers.iter().position(|h| h == name).unwrap();
    let mut median = std::collections::BTreeMap::new();
    let mut graspable = std::collections::BTreeMap::new();
    for row in rows.records() {
        let row = row.unwrap();
        let key = (
            row[col("object")].to_string(),
            row[col("method")].to_string(),
        );
        assert!(
            row[col("runs")].parse::<u32>().unwrap() >= 20,
            "≥ 20 seeds: {row:?}"
        );
        assert_eq!(
            row[col("runs")],
            row[col("decided")],
            "every run decided: {row:?}"
        );
        median.insert(
            key.clone(),
            row[col("trials_median")].parse::<f64>().unwrap(),
        );
        graspable.insert(
            key,
            row[col("graspable")].parse::<f64>().unwrap()
                / row[col("runs")].parse::<f64>().unwrap(),
        );
    }
    let ball = |m: &str| median[&("ball".to_string(), m.to_string())];
    assert!(
        ball("M4 Γ=100") <= ball("M4 Γ=0.01")
            && ball("M4 Γ=0.01") < ball("M3")
            && ball("M3") < ball("M1 ε=0.1").min(ball("M2 τ=1")),
        "Fig 7 ordering on the ball: {median:?}"
    );
    // Golden structure on the ball (every trial fails): M3 exhausts 92 pairs, M1/M2 552 trials.
    assert_eq!(ball("M1 ε=0.1"), 552.0);
    assert!((92.0..=93.0).contains(&ball("M3")), "{median:?}");
    for m in ["M3", "M4 Γ=0.01", "M4 Γ=100"] {
        let share = graspable[&("cube".to_string(), m.to_string())];
        assert!(share >= 0.9, "cube {m}: graspable in {share} of seeds");
    }
    // Fig 4: per M3/M4 run on the cube, f stays below F(84) in ≥ 90 % of seeds.
    let limit = (1.0 / 84f64.sqrt()).exp();
    let mut trials = csv::Reader::from_path(out.join("trials.csv")).unwrap();
    let h = trials.headers().unwrap().clone();
    let c = |name: &str| h.iter().position(|x| x == name).unwrap();
    let mut reached: std::collections::BTreeMap<(String, String), bool> = Default::default();
    for row in trials.records() {
        let row = row.unwrap();
        if &row[c("object")] != "cube"
            || row[c("method")].starts_with("M1")
            || row[c("method")].starts_with("M2")
        {
            continue;
        }
        let f: f64 = row[c("f")].parse().unwrap();
        *reached
            .entry((row[c("method")].to_string(), row[c("run_id")].to_string()))
            .or_default() |= f >= limit;
    }
    for m in ["M3", "M4 Γ=0.01", "M4 Γ=100"] {
        let runs: Vec<bool> = reached
            .iter()
            .filter(|((method, _), _)| method == m)
            .map(|(_, r)| *r)
            .collect();
        let over = runs.iter().filter(|r| **r).count();
        assert!(
            runs.len() >= 20 && over * 10 <= runs.len(),
            "cube {m}: {over}/{} runs reached F(84)",
            runs.len()
        );
    }
}
