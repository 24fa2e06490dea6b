//! The cost of recording (`cargo bench --bench record [-- --quick]`): recording against not
//! recording, in the same run, alternating, on the same rig processes an experiment starts.
//!
//! 1. **S1 step** (learner → gripper driver → simulator and back, blocking waits): p50 and
//!    p99 with a rig recorder tapping every service of the rig, against none, the loop on one
//!    CPU and the recorder on the others (as `[[rigs]] cpus` places a rig and its recorder).
//!    Target: within 10 %.
//! 2. **S0 trials/s** (the whole trial: scene, frames, perception, pairs, arm and gripper):
//!    with and without a recorder. Target: within 5 %.
//! 3. **The recorder's CPU** while recording each, in cores (its utime + stime over the wall
//!    time).
//! 4. **Bytes per S0 trial and per S1 episode**: the recordings of `temper run --record` of a
//!    short S0 experiment at the default 320×240 and of a short S1 one, over the trials and
//!    episodes journaled.
//!
//! The recorder records only inside a run, so this benchmark says `Started` on the rig's
//! report topic as a learner does before it measures, and `Finished` after. Results go to
//! stdout and `target/bench/record.md`.

use std::error::Error;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use temper_bench::actor_process::ActorProcess;
use temper_bench::measure::measure;
use temper_bench::{Context, Summary, WaitMode};
use temper_protocol::control::{ActorKind, Report, RigReport, RigReportTopic};
use temper_runtime::channel::Role;
use temper_runtime::shutdown::Shutdown;
use temper_runtime::{Actor, ActorArgs, ControlSender, Domain};

mod common;

type Res<T> = Result<T, Box<dyn Error>>;

const TEMPER: &str = env!("CARGO_BIN_EXE_temper");

/// Time for a recorder to tap a rig's services once they exist (with and without one).
const TAPPED: Duration = Duration::from_millis(300);

fn quick() -> bool {
    std::env::args().any(|a| a == "--quick")
        || std::env::var("TEMPER_BENCH_QUICK").is_ok_and(|v| v == "1")
}

fn scratch(name: &str) -> Res<PathBuf> {
    let dir = std::env::temp_dir().join(format!("temper-bench-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir)?;
    Ok(dir)
}

/// utime + stime of `pid`, s.
fn cpu_s(pid: u32) -> f64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
    // Fields after the command name (which is in parentheses and may hold spaces).
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    // SAFETY: sysconf(3) reads a constant.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) } as f64;
    (ticks(11) + ticks(12)) / hz
}

/// A rig's recorder, as an experiment starts it, writing into `dir`.
struct Recorder {
    process: ActorProcess,
    dir: PathBuf,
}

impl Recorder {
    fn start(domain: &str, rig: &str, dir: &Path, rig_cpus: &[usize]) -> Res<Self> {
        let config = serde_json::json!({ "dir": dir, "rig_cpus": rig_cpus }).to_string();
        let process = ActorProcess::spawn(
            Path::new(TEMPER),
            ActorKind::Recorder,
            domain,
            rig,
            Some(&config),
            Duration::ZERO,
            None,
        )?;
        Ok(Self {
            process,
            dir: dir.to_path_buf(),
        })
    }

    /// Stops it (its files are finished) and returns the bytes it wrote and the samples it
    /// counted as lost.
    fn stop(self) -> Res<(u64, u64)> {
        drop(self.process);
        let (mut bytes, mut lost) = (0, 0);
        for e in std::fs::read_dir(&self.dir)?.flatten() {
            bytes += e.metadata()?.len();
            let rec = temper_recording::read(&e.path())?;
            let counts = rec
                .metadata
                .get("temper.recorder")
                .cloned()
                .unwrap_or_default();
            for (k, v) in counts {
                if k.starts_with("lost.") {
                    lost += v.parse::<u64>()?;
                }
            }
        }
        Ok((bytes, lost))
    }
}

/// Says `Started` and, after `f`, `Finished` on the rig's report topic, as a learner does.
fn as_a_run<R>(domain: &str, rig: &str, f: impl FnOnce() -> Res<R>) -> Res<R> {
    let node = Actor::with_shutdown(
        ActorKind::Learner,
        &ActorArgs::new(domain, rig),
        Shutdown::never(),
    )?;
    let reports = ControlSender::<RigReportTopic>::open(&node, Role::Serve)?;
    let say = |sent: u64, report: Report| {
        reports.send(&RigReport {
            sent,
            stamp_ns: temper_runtime::now_ns(),
            report,
            config: None,
        })
    };
    // The recorder taps a service some 20 ms after it appears.
    std::thread::sleep(Duration::from_millis(300));
    say(
        1,
        Report::Started {
            run_id: "bench".into(),
            pid: std::process::id(),
        },
    )?;
    let r = f()?;
    say(
        2,
        Report::Finished {
            run_id: "bench".into(),
            episodes: 0,
        },
    )?;
    std::thread::sleep(Duration::from_millis(100));
    Ok(r)
}

/// One measurement: its result, the recorder's CPU in cores and bytes (none without one).
struct Measured<T> {
    result: T,
    cores: Option<f64>,
    bytes: Option<u64>,
    /// Samples the recorder counted as lost.
    lost: u64,
}

/// The CPU the rig's loop runs on (its recorder on the others), or anywhere.
type Pinned = Option<usize>;

fn with_rig<T>(
    index: usize,
    record: bool,
    pinned: Pinned,
    f: impl FnOnce(&Context) -> Res<T>,
) -> Res<Measured<T>> {
    let domain = Domain::for_this_process(&format!("rec{index}"))?;
    let scratch = scratch(&format!("rec{index}"))?;
    let rig = format!("bench{index}");
    let recorder = if record {
        Some(Recorder::start(
            domain.prefix(),
            &rig,
            &scratch.join("recording"),
            &pinned.map_or(Vec::new(), |cpu| vec![cpu]),
        )?)
    } else {
        None
    };
    let ctx = Context {
        domain: &domain,
        scratch: &scratch,
        peer_cpu: pinned,
        warmup: 100,
        index,
        temper: Some(Path::new(TEMPER)),
    };
    let pid = recorder.as_ref().map(|r| r.process.pid());
    let mut cpu = None;
    let result = as_a_run(domain.prefix(), &rig, || {
        // The measuring thread is the loop's learner: on the loop's CPU, then back.
        let allowed = temper_runtime::placement::allowed_cpus();
        if let Some(cpu) = pinned {
            temper_bench::placement::pin_current(cpu)?;
        }
        let (c0, t0) = (pid.map(cpu_s), Instant::now());
        let r = f(&ctx);
        if pinned.is_some() {
            let all = temper_runtime::placement::cpu_set(&allowed)
                .map_err(|c| format!("cpu {c} is out of range"))?;
            temper_runtime::placement::apply(&all)?;
        }
        let r = r?;
        cpu = c0
            .zip(pid)
            .map(|(c0, p)| (cpu_s(p) - c0) / t0.elapsed().as_secs_f64());
        Ok(r)
    })?;
    let (bytes, lost) = match recorder.map(Recorder::stop).transpose()? {
        Some((b, l)) => (Some(b), l),
        None => (None, 0),
    };
    let _ = domain.remove_leftovers();
    let _ = std::fs::remove_dir_all(&scratch);
    Ok(Measured {
        result,
        cores: cpu,
        bytes,
        lost,
    })
}

fn s1_step(index: usize, record: bool, samples: usize, pinned: Pinned) -> Res<Measured<Summary>> {
    with_rig(index, record, pinned, |ctx| {
        Ok(temper_bench::s1::with_process_epochs(
            ctx,
            Path::new(TEMPER),
            WaitMode::Blocking,
            "s1 step".into(),
            |rt| {
                // In an experiment the rig's services are there before a run (its self-test
                // comes first): the recorder has tapped them, some 2 ms each.
                std::thread::sleep(TAPPED);
                measure(rt, ctx.warmup, samples)
            },
        )?)
    })
}

fn s0_rate(index: usize, record: bool, trials: usize) -> Res<Measured<f64>> {
    with_rig(index, record, None, |ctx| {
        Ok(temper_bench::s0::with_process_trials(
            ctx,
            Path::new(TEMPER),
            WaitMode::Blocking,
            10,
            |t| {
                std::thread::sleep(TAPPED);
                measure(t, 10, 0)?;
                let start = Instant::now();
                measure(t, 0, trials)?;
                Ok(trials as f64 / start.elapsed().as_secs_f64())
            },
        )?)
    })
}

/// Recording bytes over the records journaled, of `temper run --record` of `text`.
fn bytes_per_record(name: &str, text: &str, event: &str) -> Res<(f64, usize)> {
    let dir = scratch(name)?;
    let exp = dir.join("exp.toml");
    std::fs::write(&exp, text)?;
    let out = dir.join("out");
    let status = Command::new(TEMPER)
        .arg("run")
        .arg(&exp)
        .arg("--out")
        .arg(&out)
        .arg("--record")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()?;
    if !status.success() {
        return Err(format!("temper run --record of {name} failed").into());
    }
    let journal = std::fs::read_to_string(out.join("journal.jsonl"))?;
    let records = journal
        .lines()
        .filter(|l| l.contains(&format!("\"event\":\"{event}\"")))
        .count();
    let mut bytes = 0;
    for rig in std::fs::read_dir(out.join("recordings"))?.flatten() {
        for f in std::fs::read_dir(rig.path())?.flatten() {
            bytes += f.metadata()?.len();
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok((bytes as f64 / records.max(1) as f64, records))
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> Res<()> {
    let machine = common::machine();
    let (reps, steps, trials) = if quick() {
        (1, 2_000, 30)
    } else {
        (3, 20_000, 300)
    };
    let mut md = String::new();
    // The S1 loop on one CPU and the recorder on the others, as `[[rigs]] cpus = [1]` places
    // them (the S0 trial's seven processes need both CPUs: not pinned).
    let pinned = temper_bench::placement::pair_cpus(&temper_runtime::placement::allowed_cpus())
        .map(|(_, loop_cpu)| loop_cpu);
    let _ = writeln!(md, "## Recording cost\n\nMachine: {machine}\n");
    if let Some(cpu) = pinned {
        let _ = writeln!(
            md,
            "S1: the loop (learner, gripper driver, simulator) on CPU {cpu} and the recorder on the \
             others, as `[[rigs]] cpus = [{cpu}]` places them, with and without recording; S0: not \
             pinned.\n"
        );
    }
    let _ = writeln!(
        md,
        "| measure | not recording | recording | ratio | target |\n|---|---:|---:|---:|---|"
    );
    let (mut p50, mut p99, mut rate, mut s1_cores, mut s0_cores) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut step_bytes, mut trial_bytes, mut lost) = (Vec::new(), Vec::new(), 0);
    let (mut off50, mut on50, mut off99, mut on99, mut off_rate, mut on_rate) = (
        Vec::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
    );
    for rep in 0..reps {
        let off = s1_step(rep * 4, false, steps, pinned)?;
        let on = s1_step(rep * 4 + 1, true, steps, pinned)?;
        off50.push(off.result.p50 as f64 / 1e3);
        on50.push(on.result.p50 as f64 / 1e3);
        off99.push(off.result.p99 as f64 / 1e3);
        on99.push(on.result.p99 as f64 / 1e3);
        p50.push(on.result.p50 as f64 / off.result.p50 as f64);
        p99.push(on.result.p99 as f64 / off.result.p99 as f64);
        s1_cores.extend(on.cores);
        step_bytes.extend(on.bytes.map(|b| b as f64 / (steps + 100) as f64));
        lost += on.lost;
        let off = s0_rate(rep * 4 + 2, false, trials)?;
        let on = s0_rate(rep * 4 + 3, true, trials)?;
        off_rate.push(off.result);
        on_rate.push(on.result);
        rate.push(on.result / off.result);
        s0_cores.extend(on.cores);
        trial_bytes.extend(on.bytes.map(|b| b as f64 / (trials + 20) as f64));
        lost += on.lost;
        println!(
            "rep {rep}: S1 step p50 {:.1} → {:.1} µs, p99 {:.1} → {:.1} µs; S0 {:.1} → {:.1} trials/s",
            off50[rep], on50[rep], off99[rep], on99[rep], off_rate[rep], on_rate[rep]
        );
    }
    let _ = writeln!(
        md,
        "| S1 step p50 (µs) | {:.1} | {:.1} | {:.3} | within 10 % |",
        median(off50),
        median(on50),
        median(p50)
    );
    let _ = writeln!(
        md,
        "| S1 step p99 (µs) | {:.1} | {:.1} | {:.3} | within 10 % |",
        median(off99),
        median(on99),
        median(p99)
    );
    let _ = writeln!(
        md,
        "| S0 trials/s | {:.1} | {:.1} | {:.3} | within 5 % |",
        median(off_rate),
        median(on_rate),
        median(rate)
    );
    let _ = writeln!(
        md,
        "\nRecorder CPU while recording: {:.3} cores during S1 steps, {:.3} cores during S0 trials \
         (medians of {reps} runs; {steps} steps, {trials} trials each).",
        median(s1_cores),
        median(s0_cores)
    );
    let _ = writeln!(
        md,
        "Recorded per S1 step: {:.0} bytes; per S0 trial of the bench's 640×480 rig: {:.0} KiB. \
         Samples lost by the recorder, all runs: {lost}.",
        median(step_bytes),
        median(trial_bytes) / 1024.0
    );
    let s0 = "name = \"rec-bytes-s0\"\nkind = \"graspability\"\nseed = 3\n\n[graspability]\n\
              objects = [\"cube\"]\nseeds = 2\nresolution = [320, 240]\n\n\
              [[graspability.methods]]\nmethod = \"M3\"\n\n[[rigs]]\nid = \"rig0\"\nkind = \"sim\"\n";
    let s1 = "name = \"rec-bytes-s1\"\nkind = \"coin\"\nseed = 3\n\n[coin]\nepisodes = 20\n\
              epsilon = [0.3]\nseeds = 1\ngreedy_episodes = 5\n\n[[rigs]]\nid = \"rig0\"\nkind = \"sim\"\n";
    let (per_trial, n_trials) = bytes_per_record("rec-bytes-s0", s0, "trial")?;
    let (per_episode, n_episodes) = bytes_per_record("rec-bytes-s1", s1, "episode")?;
    let _ = writeln!(
        md,
        "Bytes per S0 trial (320×240, zstd): {:.0} KiB ({n_trials} trials); per S1 episode: \
         {:.1} KiB ({n_episodes} episodes).",
        per_trial / 1024.0,
        per_episode / 1024.0
    );
    print!("\n{md}");
    let out = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench");
    std::fs::create_dir_all(&out)?;
    std::fs::write(out.join("record.md"), &md)?;
    Ok(())
}
