//! Orchestrator benchmarks (`cargo bench --bench orchestrator`):
//!
//! 1. **Memory at 10,000 finished runs against 100**: one `temper run` of tiny coin runs (one
//!    episode each) on 4 sim rigs; the orchestrator's resident memory (VmRSS) is read when the
//!    journal shows 100 finished runs and again at the last. Target: flat.
//! 2. **Bookkeeping overhead**: a coin sweep through `temper run` (rig processes, self-tests, a
//!    learner process per lease, journal, reports to the orchestrator) against the same runs,
//!    same seeds, called in one process: this benchmark starts the same rig actor processes and
//!    runs each run's learner as a function over them, one thread per rig. Both clocks run from
//!    the first rig process's start to the last run's end (the orchestrator's `experiment-ended`
//!    line). At full sim speed, and with episodes slowed to about 1 s by the timing model
//!    (`realtime`, `timing_scale`). Target: < 2 % extra (Ray Tune measures 14 %).
//! 3. **Learner processes per host**: 32 learner processes started at once, waiting for a rig;
//!    each one's proportional memory (Pss, shared pages split among sharers) and the host's
//!    available memory give how many one host carries. (Between leases a learner is its
//!    checkpoint, not a process: only leased learners, one per rig, are processes.)
//!
//! `TEMPER_BENCH_RUNS` sets the memory run's size (default 10,000); `TEMPER_BENCH_QUICK=1` runs
//! small sizes as a smoke check. Results go to stdout and `target/bench/orchestrator.md`.

use std::error::Error;
use std::fmt::Write as _;
use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use temper_coin::CoinLearner;
use temper_learner::coin::ProcessRig;
use temper_learner::{LearnerConfig, Timing};
use temper_orchestrator::deployment::rig_setup;
use temper_orchestrator::experiment::Experiment;
use temper_orchestrator::record::runs;
use temper_protocol::control::{ActorKind, Phase};
use temper_runtime::{Actor, ActorArgs, Domain};

mod common;

type Res<T> = Result<T, Box<dyn Error>>;

const TEMPER: &str = env!("CARGO_BIN_EXE_temper");
const LEARNERS: usize = 32;
const MEMORY_RIGS: usize = 4;

fn quick() -> bool {
    std::env::var("TEMPER_BENCH_QUICK").is_ok_and(|v| v == "1")
}

fn scratch(name: &str) -> Res<PathBuf> {
    let dir = std::env::temp_dir().join(format!("temper-bench-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir)?;
    Ok(dir)
}

/// A coin experiment: the `epsilon` list × `seeds`, `episodes` + `greedy` each, on `rigs` sim
/// rigs with the rig options `rig`.
fn coin(
    name: &str,
    epsilon: &str,
    seeds: u32,
    episodes: (u32, u32),
    rigs: usize,
    rig: &str,
) -> String {
    let (episodes, greedy) = episodes;
    let mut text = format!(
        "name = \"{name}\"\nkind = \"coin\"\nseed = 11\n\n[coin]\nepsilon = {epsilon}\n\
         seeds = {seeds}\nepisodes = {episodes}\ngreedy_episodes = {greedy}\n"
    );
    for r in 0..rigs {
        text.push_str(&format!(
            "\n[[rigs]]\nid = \"rig{r}\"\nkind = \"sim\"\n{rig}"
        ));
    }
    text
}

/// `temper run` of `text` in `dir`, its stdout and stderr discarded.
fn start_run(dir: &Path, text: &str) -> Res<(Child, PathBuf)> {
    let exp = dir.join("exp.toml");
    std::fs::write(&exp, text)?;
    let out = dir.join("out");
    let child = Command::new(TEMPER)
        .arg("run")
        .arg(&exp)
        .arg("--out")
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()?;
    Ok((child, out))
}

/// Reads what was appended to the journal since the last call.
struct Tail {
    path: PathBuf,
    offset: u64,
    partial: String,
}

impl Tail {
    fn new(out: &Path) -> Self {
        Self {
            path: out.join("journal.jsonl"),
            offset: 0,
            partial: String::new(),
        }
    }

    /// Complete lines appended since the last call.
    fn lines(&mut self) -> Vec<String> {
        let Ok(mut f) = std::fs::File::open(&self.path) else {
            return Vec::new();
        };
        let mut buf = String::new();
        if f.seek(SeekFrom::Start(self.offset)).is_err() || f.read_to_string(&mut buf).is_err() {
            return Vec::new();
        }
        self.offset += buf.len() as u64;
        self.partial.push_str(&buf);
        let mut lines: Vec<String> = self.partial.split('\n').map(String::from).collect();
        self.partial = lines.pop().unwrap_or_default();
        lines
    }
}

/// A `/proc/<pid>/status` or `smaps_rollup` field, kB.
fn proc_kb(pid: u32, file: &str, field: &str) -> Option<u64> {
    std::fs::read_to_string(format!("/proc/{pid}/{file}"))
        .ok()?
        .lines()
        .find_map(|l| {
            l.strip_prefix(field)?
                .trim()
                .strip_suffix("kB")?
                .trim()
                .parse()
                .ok()
        })
}

fn mem_available_kb() -> u64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|m| {
            m.lines().find_map(|l| {
                l.strip_prefix("MemAvailable:")?
                    .trim()
                    .strip_suffix("kB")?
                    .trim()
                    .parse()
                    .ok()
            })
        })
        .unwrap_or(0)
}

struct Memory {
    runs: usize,
    at_100_kb: u64,
    at_end_kb: u64,
    wall_s: f64,
}

fn memory(runs: usize) -> Res<Memory> {
    let dir = scratch("memory")?;
    let (mut child, out) = start_run(
        &dir,
        &coin("memory", "[1.0]", runs as u32, (1, 0), MEMORY_RIGS, ""),
    )?;
    let pid = child.id();
    let start = Instant::now();
    let mut tail = Tail::new(&out);
    let (mut finished, mut at_100, mut at_end) = (0usize, None, None);
    // The latest reading, for a run that ends between two polls.
    let mut latest = None;
    while at_end.is_none() {
        let exited = child.try_wait()?.is_some();
        for line in tail.lines() {
            if line.contains("\"event\":\"run-finished\"") {
                finished += 1;
                if finished == 100.min(runs) {
                    at_100 = proc_kb(pid, "status", "VmRSS:").or(latest);
                }
            }
            if line.contains("\"event\":\"experiment-ended\"") {
                at_end = proc_kb(pid, "status", "VmRSS:").or(latest);
            }
        }
        if exited && at_end.is_none() {
            return Err("the memory run ended before its last run".into());
        }
        latest = proc_kb(pid, "status", "VmRSS:").or(latest);
        std::thread::sleep(Duration::from_millis(20));
    }
    let wall_s = start.elapsed().as_secs_f64();
    let status = child.wait()?;
    if !status.success() {
        return Err(format!("the memory run failed: {status}").into());
    }
    std::fs::remove_dir_all(&dir)?;
    Ok(Memory {
        runs: finished,
        at_100_kb: at_100.ok_or("no RSS at 100 runs")?,
        at_end_kb: at_end.ok_or("no RSS at the end")?,
        wall_s,
    })
}

/// The sweep through the orchestrator: seconds from its start to `experiment-ended`.
fn orchestrated(text: &str) -> Res<f64> {
    let dir = scratch("orchestrated")?;
    let (mut child, out) = start_run(&dir, text)?;
    let start = Instant::now();
    let mut tail = Tail::new(&out);
    let wall = loop {
        if tail
            .lines()
            .iter()
            .any(|l| l.contains("\"event\":\"experiment-ended\""))
        {
            break start.elapsed().as_secs_f64();
        }
        if let Some(status) = child.try_wait()? {
            return Err(format!("the orchestrated sweep ended with {status}").into());
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    let status = child.wait()?;
    if !status.success() {
        return Err(format!("the orchestrated sweep failed: {status}").into());
    }
    std::fs::remove_dir_all(&dir)?;
    Ok(wall)
}

/// The same runs in this process: the rig actors as processes (started here), each run's
/// learner called as a function, one thread per rig. Seconds, and episodes run.
fn in_process(text: &str) -> Res<(f64, u32)> {
    let exp = Experiment::parse(text, "bench")?;
    let domain = Domain::for_this_process("inproc")?;
    let start = Instant::now();
    let mut actors: Vec<Child> = Vec::new();
    for rig in &exp.rigs {
        for (kind, config) in rig_setup::rig_actor_configs(rig, &exp.timeouts)? {
            actors.push(
                Command::new(TEMPER)
                    .args(["actor", kind.name(), "--domain", domain.prefix(), "--rig"])
                    .arg(rig.id())
                    .arg("--config")
                    .arg(config)
                    .env(
                        temper_runtime::shutdown::PARENT_PID_ENV,
                        std::process::id().to_string(),
                    )
                    .stdout(Stdio::null())
                    .stderr(Stdio::null())
                    .spawn()?,
            );
        }
    }
    let plan = runs::plan(&exp);
    let wait = rig_setup::camera_wait_s(&exp.rigs);
    let configs: Vec<String> = plan
        .iter()
        .map(|s| rig_setup::learner_config(s, exp.coin_settings(), &exp.timeouts, wait))
        .collect::<Result<_, _>>()?;
    let rigs: Vec<String> = exp.rigs.iter().map(|r| r.id().to_string()).collect();
    let episodes = std::thread::scope(|scope| {
        let handles: Vec<_> = rigs
            .iter()
            .enumerate()
            .map(|(k, rig)| {
                let mine: Vec<String> = configs
                    .iter()
                    .skip(k)
                    .step_by(rigs.len())
                    .cloned()
                    .collect();
                let domain = domain.prefix().to_string();
                scope.spawn(move || learn_on(&domain, rig, &mine))
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().map_err(|_| "a learner thread panicked")?)
            .sum::<Result<u32, String>>()
    })?;
    let wall = start.elapsed().as_secs_f64();
    for a in &actors {
        // SAFETY: kill() of a child we spawned and have not reaped.
        unsafe { libc::kill(a.id() as i32, libc::SIGTERM) };
    }
    for mut a in actors {
        a.wait()?;
    }
    domain.remove_leftovers()?;
    Ok((wall, episodes))
}

/// Runs the coin runs `configs` one after the other on `rig`, in this thread.
fn learn_on(domain: &str, rig: &str, configs: &[String]) -> Result<u32, String> {
    let err = |e: &dyn std::fmt::Display| e.to_string();
    let actor =
        Actor::start(ActorKind::Learner, &ActorArgs::new(domain, rig)).map_err(|e| err(&e))?;
    let timing = Timing {
        connect: Duration::from_secs(20),
        reply: Duration::from_secs(10),
        spin: Duration::ZERO,
    };
    let mut ports = ProcessRig::connect(&actor, timing).map_err(|e| err(&e))?;
    let mut episodes = 0;
    for json in configs {
        let Ok(LearnerConfig::Coin(config)) = LearnerConfig::parse(Some(json)) else {
            return Err(format!("not a coin learner configuration: {json}"));
        };
        let mut learner = CoinLearner::new(config.params()).map_err(|e| err(&e))?;
        for (phase, count) in [
            (Phase::Train, config.episodes),
            (Phase::Greedy, config.greedy_episodes),
        ] {
            for i in 0..count {
                learner.episode(&mut ports, phase, i).map_err(|e| err(&e))?;
                episodes += 1;
            }
        }
    }
    Ok(episodes)
}

struct Overhead {
    name: &'static str,
    episodes: u32,
    episode_s: f64,
    orchestrated_s: f64,
    in_process_s: f64,
}

fn overhead(name: &'static str, text: &str) -> Res<Overhead> {
    let (in_process_s, episodes) = in_process(text)?;
    let orchestrated_s = orchestrated(text)?;
    Ok(Overhead {
        name,
        episodes,
        // Both rigs work at once.
        episode_s: in_process_s * 2.0 / f64::from(episodes),
        orchestrated_s,
        in_process_s,
    })
}

struct Learners {
    count: usize,
    pss_kb: f64,
    rss_kb: f64,
    available_kb: u64,
}

fn learners(count: usize) -> Res<Learners> {
    let domain = Domain::for_this_process("learners")?;
    let available_kb = mem_available_kb();
    let config = r#"{"kind":"coin","connect_timeout_s":120}"#;
    let mut children: Vec<Child> = (0..count)
        .map(|i| {
            Command::new(TEMPER)
                .args(["actor", "learner", "--domain", domain.prefix(), "--rig"])
                .arg(format!("idle{i}"))
                .args(["--config", config])
                .env(
                    temper_runtime::shutdown::PARENT_PID_ENV,
                    std::process::id().to_string(),
                )
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
        })
        .collect::<Result<_, _>>()?;
    std::thread::sleep(Duration::from_secs(3));
    let (mut pss, mut rss) = (0u64, 0u64);
    for c in &children {
        pss += proc_kb(c.id(), "smaps_rollup", "Pss:").ok_or("no Pss")?;
        rss += proc_kb(c.id(), "status", "VmRSS:").ok_or("no RSS")?;
    }
    for c in &children {
        // SAFETY: kill() of a child we spawned and have not reaped.
        unsafe { libc::kill(c.id() as i32, libc::SIGTERM) };
    }
    for c in &mut children {
        c.wait()?;
    }
    domain.remove_leftovers()?;
    Ok(Learners {
        count,
        pss_kb: pss as f64 / count as f64,
        rss_kb: rss as f64 / count as f64,
        available_kb,
    })
}

fn main() -> Res<()> {
    let machine = common::machine();
    let runs = match std::env::var("TEMPER_BENCH_RUNS") {
        Ok(v) => v.parse()?,
        Err(_) if quick() => 200,
        Err(_) => 10_000,
    };
    let (episodes, slow_episodes) = if quick() { (5, 2) } else { (40, 10) };
    let mem = memory(runs)?;
    // Finger steps of 0.21 s and the arm's moves make an episode of about 16 s at the paper's
    // pace on this sweep (measured); 6 % of that is about 1 s.
    let full = overhead(
        "full sim speed",
        &coin("overhead", "[0.3, 1.0]", 4, (episodes, 2), 2, ""),
    )?;
    let slow = overhead(
        "episodes of ~1 s (realtime, timing_scale 0.06)",
        &coin(
            "overhead-slow",
            "[0.3, 1.0]",
            4,
            (slow_episodes, 2),
            2,
            "realtime = true\ntiming_scale = 0.06\n",
        ),
    )?;
    let host = learners(LEARNERS)?;

    let mut md = String::new();
    let _ = writeln!(
        md,
        "Machine: {} ({} logical cores, {} usable), Linux {}, load {} at start.\n",
        machine.cpu, machine.cores, machine.usable_cores, machine.kernel, machine.load
    );
    let growth = mem.at_end_kb as f64 / mem.at_100_kb as f64;
    let _ = writeln!(
        md,
        "| orchestrator memory | runs finished | RSS | |\n|---|---:|---:|---|\n\
         | at 100 runs | 100 | {:.1} MB | |\n| at the last run | {} | {:.1} MB | ×{growth:.3} ({}) |\n\n\
         {} runs of one episode on {MEMORY_RIGS} sim rigs took {:.0} s ({:.1} ms per run per rig).\n",
        mem.at_100_kb as f64 / 1024.0,
        mem.runs,
        mem.at_end_kb as f64 / 1024.0,
        if growth <= 1.1 {
            "flat: target met"
        } else {
            "grows: target not met"
        },
        mem.runs,
        mem.wall_s,
        mem.wall_s * 1e3 * MEMORY_RIGS as f64 / mem.runs as f64,
    );
    let _ = writeln!(
        md,
        "| bookkeeping overhead | episodes | s per episode | in one process | through the orchestrator | extra | target < 2 % |\n\
         |---|---:|---:|---:|---:|---:|---|"
    );
    for o in [&full, &slow] {
        let extra = o.orchestrated_s / o.in_process_s - 1.0;
        let _ = writeln!(
            md,
            "| {} | {} | {:.3} | {:.2} s | {:.2} s | {:+.1} % | {} |",
            o.name,
            o.episodes,
            o.episode_s,
            o.in_process_s,
            o.orchestrated_s,
            extra * 100.0,
            if extra < 0.02 { "met" } else { "not met" }
        );
    }
    let _ = writeln!(
        md,
        "\n| learner processes | started | Pss each | RSS each | host capacity by memory |\n\
         |---|---:|---:|---:|---:|\n| waiting for a rig | {} | {:.1} MB | {:.1} MB | {:.0} |",
        host.count,
        host.pss_kb / 1024.0,
        host.rss_kb / 1024.0,
        host.available_kb as f64 / host.pss_kb
    );
    println!("{md}");
    let dir = PathBuf::from("target/bench");
    std::fs::create_dir_all(&dir)?;
    std::fs::write(dir.join("orchestrator.md"), md)?;
    Ok(())
}
