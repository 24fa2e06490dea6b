//! Cluster benchmarks across network namespaces (`cargo bench --bench cluster`; needs root,
//! as `tests/hosts.rs` does): the orchestrator (`temper run`) in host O's namespace, `temper
//! agent`s in host A's, talking over zenoh on a veth pair and a bridge, as two PCs on a switch.
//! The agents are stand-ins (`--stand-in-record-ms`): they start no actor processes, and their
//! coin learners send synthetic episodes (with checkpoints) at a set pace, so what is measured
//! is the orchestrator's control plane: registration, leases, records, checkpoints,
//! heartbeats and the journal.
//!
//! 1. **Records from remote learners**: 10 agents × 4 rigs, each learner sending an episode
//!    every 1 ms (40,000/s offered: flat out), quantum 100 episodes. Records/s is the
//!    journal's episode lines over the wall time from 10 % to 90 % of them. Target ≥ 10,000/s,
//!    as on one host. Then paced, an episode every 10 ms each (4,000/s), quantum 20.
//! 2. **Record → journal**: each synthetic episode carries its send time (Unix ns) in its
//!    `seed`; the bench reads the journal as it grows (every 1 ms) and takes, per line, the
//!    time it saw the line minus that stamp. Percentiles are nearest-rank over all lines.
//!    Paced is the latency; flat out, it is mostly the time a record waits in the queue.
//! 3. **Lease grant latency**: each stand-in rig logs how long it stood idle between a
//!    learner's exit and the start of its next lease's learner (lease ended, next lease
//!    granted, its learner asked for, across the network both ways).
//! 4. **Orchestrator CPU and memory against the number of agents**: 10, 30 and 100 agents ×
//!    4 rigs, each learner sending one episode a second (a fast S1 rig's pace) and every
//!    stand-in process a heartbeat a second. CPU is the orchestrator's user + system time over
//!    a 10 s window once every rig is leased (from `/proc/<pid>/stat`), memory its VmRSS.
//!    Target: 100 hosts × 4 rigs under half a core.
//!
//! `TEMPER_BENCH_QUICK=1` runs small sizes as a smoke check. Results go to stdout and
//! `target/bench/cluster.md`.

use std::error::Error;
use std::fmt::Write as _;
use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod common;
#[allow(unused_imports)]
#[path = "../tests/common/mod.rs"]
mod lab;

use common::nearest_rank;
use lab::hosts::{Lab, SUBNET};

type Res<T> = Result<T, Box<dyn Error>>;

const RIGS_PER_AGENT: usize = 4;

fn quick() -> bool {
    std::env::var("TEMPER_BENCH_QUICK").is_ok_and(|v| v == "1")
}

/// A coin experiment of `runs` runs × `episodes` on `agents` × 4 rigs, each rig on its host.
fn experiment(dir: &Path, agents: usize, runs: u32, episodes: u32, quantum: u32) -> Res<PathBuf> {
    let mut text = format!(
        "name = \"cluster-bench\"\nkind = \"coin\"\nseed = 5\n\n[coin]\nepsilon = [0.1]\n\
         seeds = {runs}\nepisodes = {episodes}\ngreedy_episodes = 0\n\n\
         [cluster]\nlisten = [\"tcp/{SUBNET}.1:7447\"]\nplain_tcp = true\nhosts_s = 300.0\n"
    );
    if quantum > 0 {
        text.push_str(&format!("\n[leases]\nquantum_trials = {quantum}\n"));
    }
    for a in 0..agents {
        for r in 0..RIGS_PER_AGENT {
            text.push_str(&format!(
                "\n[[rigs]]\nid = \"s{a}r{r}\"\nkind = \"sim\"\nhost = \"s{a}\"\n"
            ));
        }
    }
    let path = dir.join("cluster.toml");
    std::fs::write(&path, text)?;
    Ok(path)
}

/// One sized run: the lab, its agents up, the orchestrator started.
struct Trial {
    lab: Lab,
    orchestrator: usize,
    out: PathBuf,
    agents_dir: PathBuf,
}

impl Trial {
    fn start(dir: &Path, agents: usize, record_ms: f64, exp: &Path) -> Res<Self> {
        let mut lab = Lab::new(&["O", "A"]).ok_or("this machine cannot make namespaces")?;
        let agents_dir = dir.join("agents");
        for a in 0..agents {
            let mut cmd = lab.temper_on("A");
            cmd.args(["agent", "--connect", &format!("tcp/{SUBNET}.1:7447")])
                .args(["--name", &format!("s{a}")])
                .arg("--work-dir")
                .arg(agents_dir.join(format!("s{a}")))
                .args(["--stand-in-record-ms", &record_ms.to_string()]);
            lab.spawn(cmd, Stdio::null());
        }
        let out = dir.join("out");
        let mut cmd = lab.temper_on("O");
        cmd.arg("run").arg(exp).arg("--out").arg(&out);
        let orchestrator = lab.spawn(cmd, Stdio::null());
        Ok(Self {
            lab,
            orchestrator,
            out,
            agents_dir,
        })
    }

    fn pid(&mut self) -> u32 {
        self.lab.proc(self.orchestrator).pid()
    }

    /// Waits for the orchestrator to end; Err unless it succeeded.
    fn finish(&mut self, limit: Duration) -> Res<()> {
        let status = self.lab.proc(self.orchestrator).wait_for(limit);
        if !status.success() {
            return Err(format!("the orchestrator ended with {status}").into());
        }
        Ok(())
    }

    /// The rigs' idle times between leases, µs.
    fn lease_gaps(&self) -> Vec<Duration> {
        let mut gaps = Vec::new();
        for entry in std::fs::read_dir(&self.agents_dir)
            .into_iter()
            .flatten()
            .flatten()
        {
            let text =
                std::fs::read_to_string(entry.path().join("stand-in.jsonl")).unwrap_or_default();
            for line in text.lines() {
                if let Ok(v) = serde_json::from_str::<serde_json::Value>(line)
                    && let Some(us) = v["idle_us"].as_f64()
                {
                    gaps.push(Duration::from_secs_f64(us / 1e6));
                }
            }
        }
        gaps.sort();
        gaps
    }
}

/// Follows a journal as it grows.
struct Tail {
    path: PathBuf,
    at: u64,
    partial: String,
}

impl Tail {
    fn new(path: PathBuf) -> Self {
        Self {
            path,
            at: 0,
            partial: String::new(),
        }
    }

    /// The whole lines added since the last call.
    fn lines(&mut self) -> Vec<String> {
        let Ok(mut f) = std::fs::File::open(&self.path) else {
            return Vec::new();
        };
        let mut buf = String::new();
        if f.seek(SeekFrom::Start(self.at)).is_err() || f.read_to_string(&mut buf).is_err() {
            return Vec::new();
        }
        self.at += buf.len() as u64;
        self.partial.push_str(&buf);
        let Some(end) = self.partial.rfind('\n') else {
            return Vec::new();
        };
        let rest = self.partial.split_off(end + 1);
        let lines = std::mem::replace(&mut self.partial, rest);
        lines.lines().map(str::to_string).collect()
    }
}

fn unix_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// The orchestrator's CPU time so far (user + system).
fn cpu_time(pid: u32) -> Res<Duration> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat"))?;
    let fields: Vec<&str> = stat
        .rsplit_once(')')
        .ok_or("no stat")?
        .1
        .split_whitespace()
        .collect();
    // utime and stime are fields 14 and 15 of stat; after the comm, 12 and 13 (0-based 11, 12).
    let ticks: u64 = fields[11].parse::<u64>()? + fields[12].parse::<u64>()?;
    // SAFETY: sysconf has no preconditions.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) } as f64;
    Ok(Duration::from_secs_f64(ticks as f64 / hz))
}

/// Its resident memory, MiB.
fn rss_mib(pid: u32) -> Res<f64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status"))?;
    let kib: f64 = status
        .lines()
        .find(|l| l.starts_with("VmRSS:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .ok_or("no VmRSS")?
        .parse()?;
    Ok(kib / 1024.0)
}

/// What the throughput run measured.
struct Throughput {
    records: usize,
    per_s: f64,
    to_journal: Vec<Duration>,
    lease_gaps: Vec<Duration>,
}

/// `agents` × 4 rigs of remote learners, each sending an episode every `record_ms`: `runs`
/// runs of `episodes`, leased `quantum` episodes at a time.
fn remote_learners(
    dir: &Path,
    agents: usize,
    record_ms: f64,
    (runs, episodes, quantum): (u32, u32, u32),
) -> Res<Throughput> {
    let exp = experiment(dir, agents, runs, episodes, quantum)?;
    let mut t = Trial::start(dir, agents, record_ms, &exp)?;
    let total = (runs * episodes) as usize;
    let mut tail = Tail::new(t.out.join("journal.jsonl"));
    let mut seen_at: Vec<Instant> = Vec::with_capacity(total);
    let mut to_journal = Vec::with_capacity(total);
    let limit = Instant::now() + Duration::from_secs(900);
    while seen_at.len() < total && Instant::now() < limit {
        for line in tail.lines() {
            if !line.starts_with("{\"event\":\"episode\"") {
                continue;
            }
            let now = unix_ns();
            let v: serde_json::Value = serde_json::from_str(&line)?;
            let sent = v["seed"].as_u64().ok_or("an episode without its stamp")?;
            to_journal.push(Duration::from_nanos(now.saturating_sub(sent)));
            seen_at.push(Instant::now());
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    t.finish(Duration::from_secs(120))?;
    if seen_at.len() != total {
        return Err(format!("{} of {total} episodes journaled", seen_at.len()).into());
    }
    let (a, b) = (total / 10, total * 9 / 10);
    let per_s = (b - a) as f64 / (seen_at[b] - seen_at[a]).as_secs_f64();
    to_journal.sort();
    Ok(Throughput {
        records: total,
        per_s,
        to_journal,
        lease_gaps: t.lease_gaps(),
    })
}

/// The orchestrator's cost with `agents` agents.
struct Cost {
    agents: usize,
    cpu_share: f64,
    rss_mib: f64,
    records_per_s: f64,
}

fn cost(dir: &Path, agents: usize) -> Res<Cost> {
    let rigs = agents * RIGS_PER_AGENT;
    let window = if quick() {
        Duration::from_secs(3)
    } else {
        Duration::from_secs(10)
    };
    let episodes = if quick() { 12 } else { 30 };
    let exp = experiment(dir, agents, rigs as u32, episodes, 0)?;
    let mut t = Trial::start(dir, agents, 1000.0, &exp)?;
    let pid = t.pid();
    let mut tail = Tail::new(t.out.join("journal.jsonl"));
    let (mut leased, mut records) = (0usize, 0usize);
    let limit = Instant::now() + Duration::from_secs(600);
    let count = |tail: &mut Tail, leased: &mut usize, records: &mut usize| {
        for line in tail.lines() {
            if line.starts_with("{\"event\":\"lease-granted\"") {
                *leased += 1;
            } else if line.starts_with("{\"event\":\"episode\"") {
                *records += 1;
            }
        }
    };
    while leased < rigs {
        if Instant::now() > limit {
            return Err(format!("{leased} of {rigs} rigs leased").into());
        }
        count(&mut tail, &mut leased, &mut records);
        std::thread::sleep(Duration::from_millis(20));
    }
    // Settle past the leases' start, then measure.
    std::thread::sleep(Duration::from_secs(2));
    count(&mut tail, &mut leased, &mut records);
    let (cpu0, records0, start) = (cpu_time(pid)?, records, Instant::now());
    std::thread::sleep(window);
    let cpu1 = cpu_time(pid)?;
    let elapsed = start.elapsed();
    let rss = rss_mib(pid)?;
    count(&mut tail, &mut leased, &mut records);
    let records_per_s = (records - records0) as f64 / elapsed.as_secs_f64();
    t.finish(Duration::from_secs(300))?;
    Ok(Cost {
        agents,
        cpu_share: (cpu1 - cpu0).as_secs_f64() / elapsed.as_secs_f64(),
        rss_mib: rss,
        records_per_s,
    })
}

fn scratch(name: &str) -> Res<PathBuf> {
    let dir = std::env::temp_dir().join(format!("temper-bench-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir)?;
    Ok(dir)
}

fn percentiles(sorted: &[Duration]) -> String {
    if sorted.is_empty() {
        return "| – | – | – | – | 0 |".into();
    }
    format!(
        "| {:.0} | {:.0} | {:.0} | {:.0} | {} |",
        nearest_rank(sorted, 0.5),
        nearest_rank(sorted, 0.99),
        nearest_rank(sorted, 0.999),
        nearest_rank(sorted, 1.0),
        sorted.len()
    )
}

fn main() -> Res<()> {
    if std::env::args().any(|a| a == "--list") {
        println!("cluster: bench");
        return Ok(());
    }
    if !Command::new("ip")
        .arg("netns")
        .output()
        .is_ok_and(|o| o.status.success())
    {
        return Err("the cluster benchmarks need root and iproute2 (network namespaces)".into());
    }
    let machine = common::machine();
    let mut md = String::new();
    writeln!(
        md,
        "# Cluster benchmarks\n\nMachine: {} ({} logical cores, {} usable), Linux {}, load {} at \
         start. Orchestrator and agents in two network namespaces on one bridge.\n",
        machine.cpu, machine.cores, machine.usable_cores, machine.kernel, machine.load
    )?;

    let agents = if quick() { 2 } else { 10 };
    let dir = scratch("cluster-throughput")?;
    let sizes = if quick() {
        (8, 200, 100)
    } else {
        (40, 2_000, 100)
    };
    let flat_out = remote_learners(&dir, agents, 1.0, sizes)?;
    let _ = std::fs::remove_dir_all(&dir);
    let dir = scratch("cluster-latency")?;
    let sizes = if quick() { (8, 40, 20) } else { (40, 200, 20) };
    let paced = remote_learners(&dir, agents, 10.0, sizes)?;
    let _ = std::fs::remove_dir_all(&dir);
    writeln!(
        md,
        "## Remote learners: {agents} agents × 4 rigs in another namespace\n\n\
         | learners send | records | records/s journaled | target |\n|---|---|---|---|\n\
         | flat out (an episode every 1 ms each: {} /s offered) | {} | {:.0} | ≥ 10,000 |\n\
         | paced (an episode every 10 ms each: {} /s offered) | {} | {:.0} | |\n",
        agents * RIGS_PER_AGENT * 1000,
        flat_out.records,
        flat_out.per_s,
        agents * RIGS_PER_AGENT * 100,
        paced.records,
        paced.per_s
    )?;
    writeln!(
        md,
        "| µs | p50 | p99 | p99.9 | max | samples |\n|---|---|---|---|---|---|\n\
         | record sent → in the journal, paced {}\n\
         | lease grant (a rig idle between leases), paced {}\n\
         | record sent → in the journal, flat out (queued) {}\n\
         | lease grant, flat out {}\n",
        percentiles(&paced.to_journal),
        percentiles(&paced.lease_gaps),
        percentiles(&flat_out.to_journal),
        percentiles(&flat_out.lease_gaps)
    )?;

    writeln!(
        md,
        "## The orchestrator's cost against the number of agents (4 rigs each, 1 episode/s per rig)\n\n\
         | agents | rigs | orchestrator CPU (cores) | RSS (MiB) | records/s |\n|---|---|---|---|---|"
    )?;
    let sizes: &[usize] = if quick() { &[2, 4] } else { &[10, 30, 100] };
    let mut costs = Vec::new();
    for &agents in sizes {
        let dir = scratch(&format!("cluster-cost-{agents}"))?;
        let c = cost(&dir, agents)?;
        writeln!(
            md,
            "| {} | {} | {:.3} | {:.1} | {:.0} |",
            c.agents,
            c.agents * RIGS_PER_AGENT,
            c.cpu_share,
            c.rss_mib,
            c.records_per_s
        )?;
        let _ = std::fs::remove_dir_all(&dir);
        costs.push(c);
    }
    let largest = costs.last().ok_or("no cost measured")?;
    writeln!(
        md,
        "\nTarget: {} agents × 4 rigs under half a core: {:.3} cores, {}.",
        largest.agents,
        largest.cpu_share,
        if largest.cpu_share < 0.5 {
            "met"
        } else {
            "NOT met"
        }
    )?;
    print!("{md}");
    let out = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench");
    std::fs::create_dir_all(&out)?;
    std::fs::write(out.join("cluster.md"), &md)?;
    Ok(())
}
