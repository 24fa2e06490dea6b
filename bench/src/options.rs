//! The harness's options, from arguments and environment variables (arguments win).

use std::path::PathBuf;
use std::time::Duration;

use crate::BenchError;
use crate::path::Counts;

/// `--quick`: a smoke run (any value but `0` or empty).
pub const QUICK_ENV: &str = "TEMPER_BENCH_QUICK";
/// `--out DIR`: where the CSV, table and plot go.
pub const OUT_ENV: &str = "TEMPER_BENCH_OUT";
/// `--pin`: pin the measuring process and each peer to one core each.
pub const PIN_ENV: &str = "TEMPER_BENCH_PIN";
/// `--spin-us N`: the spin budget of the spin-then-block mode, µs.
pub const SPIN_ENV: &str = "TEMPER_BENCH_SPIN_US";
/// `--temper PATH`: the `temper` binary whose actors temper's hops are measured through.
pub const TEMPER_ENV: &str = "TEMPER_BENCH_TEMPER";

/// Timed S0 trials per wait mode in a full run: a trial renders and perceives three or four
/// 640×480 frames (tens of ms), so 10⁵ of them would take hours; 300 keep the run within its
/// 15 minutes and still give a p99 (not a p99.9) from samples.
pub const S0_TRIALS: usize = 300;

/// The spin budget when none is given: a few round trips of the busy-poll floor.
pub const DEFAULT_SPIN: Duration = Duration::from_micros(50);

/// How one run is done.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Options {
    /// Few samples per path, for CI (seconds, not minutes).
    pub quick: bool,
    /// Output folder.
    pub out_dir: PathBuf,
    /// Pin the measuring process and its peer to the first two allowed CPUs.
    pub pin: bool,
    /// The spin budget of the spin-then-block mode.
    pub spin: Duration,
    /// Measure only the paths whose name contains this text.
    pub filter: Option<String>,
    /// The `temper` binary for temper's hops; `None` skips them.
    pub temper: Option<PathBuf>,
}

/// Help text for the options.
pub const USAGE: &str =
    "options: [--quick] [--pin] [--out DIR] [--spin-us N] [--temper PATH] [PATH-FILTER]
  env: TEMPER_BENCH_QUICK=1, TEMPER_BENCH_PIN=1, TEMPER_BENCH_OUT=DIR, TEMPER_BENCH_SPIN_US=N,
       TEMPER_BENCH_TEMPER=PATH";

fn flag(v: Option<String>) -> bool {
    v.is_some_and(|v| !v.is_empty() && v != "0")
}

fn spin_us(text: &str) -> Result<Duration, BenchError> {
    text.parse::<u64>().map(Duration::from_micros).map_err(|_| {
        BenchError::Option(format!("spin budget `{text}` is not a whole number of µs"))
    })
}

impl Options {
    /// Parses `args` (without the program name) over the environment read by `env`;
    /// `default_out` when neither names an output folder, `default_temper` when neither
    /// names a `temper` binary. `--bench` (which `cargo bench` passes) is accepted and ignored.
    pub fn parse(
        args: impl IntoIterator<Item = String>,
        env: impl Fn(&str) -> Option<String>,
        default_out: PathBuf,
        default_temper: Option<PathBuf>,
    ) -> Result<Self, BenchError> {
        let mut o = Self {
            quick: flag(env(QUICK_ENV)),
            out_dir: env(OUT_ENV).map_or(default_out, PathBuf::from),
            pin: flag(env(PIN_ENV)),
            spin: env(SPIN_ENV).map_or(Ok(DEFAULT_SPIN), |s| spin_us(&s))?,
            filter: None,
            temper: env(TEMPER_ENV).map(PathBuf::from).or(default_temper),
        };
        let mut args = args.into_iter();
        while let Some(a) = args.next() {
            let (key, inline) = match a.split_once('=') {
                Some((k, v)) if k.starts_with("--") => (k.to_string(), Some(v.to_string())),
                _ => (a.clone(), None),
            };
            let mut value = |name: &str| {
                inline
                    .clone()
                    .or_else(|| args.next())
                    .ok_or_else(|| BenchError::Option(format!("{name} needs a value\n{USAGE}")))
            };
            match key.as_str() {
                "--quick" => o.quick = true,
                "--pin" => o.pin = true,
                "--bench" => {}
                "--out" => o.out_dir = PathBuf::from(value("--out")?),
                "--spin-us" => o.spin = spin_us(&value("--spin-us")?)?,
                "--temper" => o.temper = Some(PathBuf::from(value("--temper")?)),
                k if k.starts_with('-') => {
                    return Err(BenchError::Option(format!("unknown option `{k}`\n{USAGE}")));
                }
                _ => o.filter = Some(a),
            }
        }
        Ok(o)
    }

    /// Samples per path: ≥ 10⁵ (≥ 10⁴ for large payloads; [`S0_TRIALS`] S0 trials per wait
    /// mode), or a handful when quick.
    pub fn counts(&self) -> Counts {
        if self.quick {
            Counts {
                small: 200,
                large: 20,
                trials: 3,
                epochs: 200,
            }
        } else {
            Counts {
                small: 100_000,
                large: 10_000,
                trials: S0_TRIALS,
                epochs: 20_000,
            }
        }
    }
}

/// Untimed round trips before a path's samples: a tenth of them, 5 to 1000.
pub fn warmup(samples: usize) -> usize {
    (samples / 10).clamp(5, 1000)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(args: &[&str], env: &[(&str, &str)]) -> Result<Options, BenchError> {
        let env: Vec<(String, String)> = env
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        Options::parse(
            args.iter().map(|s| s.to_string()),
            move |k| env.iter().find(|(n, _)| n == k).map(|(_, v)| v.clone()),
            PathBuf::from("target/bench-latency"),
            None,
        )
    }

    #[test]
    fn defaults_are_a_full_unpinned_run() {
        let o = parse(&["--bench"], &[]).unwrap();
        assert!(!o.quick && !o.pin);
        assert_eq!(o.out_dir, PathBuf::from("target/bench-latency"));
        assert_eq!(o.spin, DEFAULT_SPIN);
        assert_eq!(o.temper, None);
        assert_eq!(o.counts().small, 100_000);
        assert_eq!(o.counts().large, 10_000);
        assert_eq!(o.counts().trials, S0_TRIALS);
    }

    #[test]
    fn arguments_win_over_the_environment() {
        let o = parse(
            &["--quick", "--out=/tmp/x", "--spin-us", "7", "iceoryx2"],
            &[(OUT_ENV, "/tmp/env"), (SPIN_ENV, "99")],
        )
        .unwrap();
        assert!(o.quick);
        assert_eq!(o.out_dir, PathBuf::from("/tmp/x"));
        assert_eq!(o.spin, Duration::from_micros(7));
        assert_eq!(o.filter.as_deref(), Some("iceoryx2"));
        let t = parse(&["--temper", "/bin/temper"], &[(TEMPER_ENV, "/env/temper")]).unwrap();
        assert_eq!(t.temper, Some(PathBuf::from("/bin/temper")));
        let e = parse(&[], &[(QUICK_ENV, "1"), (PIN_ENV, "yes"), (OUT_ENV, "/o")]).unwrap();
        assert!(e.quick && e.pin);
        assert_eq!(e.out_dir, PathBuf::from("/o"));
        assert!(!parse(&[], &[(QUICK_ENV, "0")]).unwrap().quick);
    }

    #[test]
    fn bad_options_are_named() {
        let e = parse(&["--fast"], &[]).unwrap_err().to_string();
        assert!(e.contains("--fast"), "{e}");
        assert!(parse(&["--spin-us", "x"], &[]).is_err());
        assert!(parse(&["--out"], &[]).is_err());
        assert!(parse(&[], &[(SPIN_ENV, "-3")]).is_err());
    }

    #[test]
    fn warmup_is_a_tenth_within_bounds() {
        assert_eq!(warmup(100_000), 1000);
        assert_eq!(warmup(2000), 200);
        assert_eq!(warmup(20), 5);
    }
}
