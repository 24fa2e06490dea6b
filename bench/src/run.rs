//! One run: every path of the plan in turn, each against its own peer process, in one
//! iceoryx2 domain that is removed at the end (and on error) with the scratch folder.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Instant, SystemTime};

use temper_runtime::Domain;

use crate::machine::Machine;
use crate::measure::Summary;
use crate::options::{Options, warmup};
use crate::path::{PathSpec, Transport, plan};
use crate::report::{Report, Row, utc_date};
use crate::throughput::{self, ThroughputSpec};
use crate::{BenchError, inprocess, iox, placement, plot, s0, s1, socket};

/// What a path's measurement gets from the run.
pub struct Context<'a> {
    /// The run's iceoryx2 domain.
    pub domain: &'a Domain,
    /// A folder for socket files, removed at the end of the run.
    pub scratch: &'a Path,
    /// The CPU to pin the peer to, when pinning.
    pub peer_cpu: Option<usize>,
    /// Untimed round trips before the samples.
    pub warmup: usize,
    /// The path's index in the run (unique service and socket names).
    pub index: usize,
    /// The `temper` binary, for temper's hops.
    pub temper: Option<&'a Path>,
}

/// Measures one path: **the extension point** where a new [`Transport`] gets its measuring
/// function (open its ends, start its peers, then [`crate::measure::measure`] a
/// [`crate::RoundTrip`]). Most paths give one row; an S0 trial gives one per stage
/// ([`PathSpec::rows`]).
pub fn connect(spec: &PathSpec, ctx: &Context) -> Result<Vec<Row>, BenchError> {
    let one = |summary: Result<Summary, BenchError>| {
        summary.map(|summary| {
            vec![Row {
                spec: spec.clone(),
                summary,
            }]
        })
    };
    let temper = || {
        ctx.temper.ok_or_else(|| {
            BenchError::Option("temper's hops need the temper binary (--temper PATH)".into())
        })
    };
    match spec.transport {
        Transport::InProcess => one(inprocess::measure_path(spec, ctx)),
        Transport::Iceoryx2 | Transport::Iceoryx2Handoff => one(iox::measure_path(spec, ctx)),
        Transport::UnixSocket => one(socket::measure_unix(spec, ctx)),
        Transport::Udp => one(socket::measure_udp(spec, ctx)),
        Transport::TemperS1 => one(s1::measure_step(spec, ctx, temper()?)),
        Transport::TemperS0(_) => s0::measure_trial(spec, ctx, temper()?),
    }
}

/// The run's domain and scratch folder; dropping removes both (the domain through
/// iceoryx2's dead-node cleanup, then by name).
struct Scratch {
    domain: Domain,
    dir: PathBuf,
}

impl Scratch {
    fn create() -> Result<Self, BenchError> {
        let domain = Domain::for_this_process("bench")?;
        let dir = std::env::temp_dir().join(format!("temper-bench-{}", std::process::id()));
        std::fs::create_dir_all(&dir)
            .map_err(BenchError::io(format!("creating {}", dir.display())))?;
        Ok(Self { domain, dir })
    }

    /// Removes everything and checks that no shared memory of the run is left.
    fn finish(self) -> Result<(), BenchError> {
        self.domain.remove_leftovers()?;
        let left = self.domain.shm_segments();
        if !left.is_empty() {
            return Err(BenchError::Peer(format!(
                "shared memory left after the run: {}",
                left.join(", ")
            )));
        }
        Ok(())
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        // Every peer is reaped and every port dropped by now, so the domain has no live node.
        let _ = self.domain.remove_leftovers();
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// The paths `options` selects from the default [`plan`].
pub fn selected(options: &Options) -> Vec<PathSpec> {
    plan(options.counts(), options.spin, options.temper.is_some())
        .into_iter()
        .filter(|p| {
            options
                .filter
                .as_ref()
                .is_none_or(|f| p.name().contains(f.as_str()))
        })
        .collect()
}

/// The throughput measurements `options` selects (none when a path filter is given).
pub fn selected_throughput(options: &Options) -> Vec<ThroughputSpec> {
    if options.filter.is_some() {
        return Vec::new();
    }
    throughput::plan(options.counts(), options.spin, options.temper.is_some())
}

/// Measures `paths`, then the `throughputs` (progress on stderr), and returns the report.
pub fn run_paths(
    paths: &[PathSpec],
    throughputs: &[ThroughputSpec],
    options: &Options,
) -> Result<Report, BenchError> {
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
    let date = utc_date(SystemTime::now());
    let start = Instant::now();
    let pinned = if options.pin {
        let pair = placement::pair_cpus(&placement::allowed_cpus()).ok_or_else(|| {
            BenchError::Option("--pin needs two CPUs in this process's affinity mask".into())
        })?;
        Some(pair)
    } else {
        None
    };
    // Probed before pinning: the usable cores are the run's, not the measuring process's one.
    let machine = Machine::probe(pinned);
    if let Some((cpu, _)) = pinned {
        placement::pin_current(cpu)?;
    }
    let scratch = Scratch::create()?;
    let ctx = |index, samples| Context {
        domain: &scratch.domain,
        scratch: &scratch.dir,
        peer_cpu: pinned.map(|p| p.1),
        warmup: warmup(samples),
        index,
        temper: options.temper.as_deref(),
    };
    let total = paths.len() + throughputs.len();
    let mut rows = Vec::with_capacity(paths.len());
    for (index, spec) in paths.iter().enumerate() {
        eprintln!("[{}/{total}] {}", index + 1, spec.name());
        rows.extend(connect(spec, &ctx(index, spec.samples))?);
    }
    let mut rates = Vec::with_capacity(throughputs.len());
    for (j, spec) in throughputs.iter().enumerate() {
        let index = paths.len() + j;
        eprintln!(
            "[{}/{total}] throughput: {}, {}",
            index + 1,
            spec.work.name(),
            spec.through.label()
        );
        rates.push(throughput::measure(
            spec,
            &ctx(index, spec.count),
            options.temper.as_deref(),
        )?);
    }
    scratch.finish()?;
    Ok(Report {
        machine,
        date,
        quick: options.quick,
        warmup: warmup(usize::MAX),
        rows,
        throughput: rates,
        wall: start.elapsed(),
    })
}

/// Measures the selected paths and throughputs of the default plan.
pub fn run(options: &Options) -> Result<Report, BenchError> {
    run_paths(&selected(options), &selected_throughput(options), options)
}

/// The files a run wrote.
#[derive(Debug, Clone)]
pub struct Written {
    /// `latency.csv`.
    pub csv: PathBuf,
    /// `latency.md`.
    pub markdown: PathBuf,
    /// `latency.svg`.
    pub plot: PathBuf,
    /// `throughput.csv`.
    pub throughput: PathBuf,
}

/// Writes the CSV, the markdown table and the SVG plot into `dir`.
pub fn write(report: &Report, dir: &Path) -> Result<Written, BenchError> {
    std::fs::create_dir_all(dir).map_err(BenchError::io(format!("creating {}", dir.display())))?;
    let w = Written {
        csv: dir.join("latency.csv"),
        markdown: dir.join("latency.md"),
        plot: dir.join("latency.svg"),
        throughput: dir.join("throughput.csv"),
    };
    let save = |p: &Path, text: String| {
        std::fs::write(p, text).map_err(BenchError::io(format!("writing {}", p.display())))
    };
    save(&w.csv, report.csv())?;
    save(&w.markdown, report.markdown())?;
    save(&w.throughput, report.throughput_csv())?;
    plot::draw(report, &w.plot)?;
    Ok(w)
}

/// The whole program for `cargo bench --bench latency` and a `temper bench` subcommand:
/// serves a peer role if this process is one, else parses `args` (and the environment),
/// runs, writes the outputs and prints the table. `temper` is the binary whose actors
/// temper's hops run through (`None`: those paths are skipped unless `--temper` names one).
pub fn main_with(
    args: impl IntoIterator<Item = String>,
    default_out: PathBuf,
    temper: Option<PathBuf>,
) -> ExitCode {
    if let Some(code) = crate::serve_if_peer() {
        return code;
    }
    let env = |k: &str| std::env::var(k).ok();
    let result = Options::parse(args, env, default_out, temper).and_then(|o| {
        let report = run(&o)?;
        let written = write(&report, &o.out_dir)?;
        Ok((report, written))
    });
    match result {
        Ok((report, w)) => {
            print!("{}", report.markdown());
            println!(
                "written: {}, {}, {}, {}",
                w.csv.display(),
                w.markdown.display(),
                w.plot.display(),
                w.throughput.display()
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("temper-bench: {e}");
            ExitCode::FAILURE
        }
    }
}
