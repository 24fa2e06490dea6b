//! Expanding an experiment into learning runs with content-addressed ids.

use serde::Serialize;
use sha2::{Digest, Sha256};
use temper_protocol::seed::{self, Stream};

use temper_graspability::{Method, S0LearnerConfig};
use temper_protocol::s0_world::ObjectKind;

use crate::experiment::graspability::{PairSourceSetting, method_label};
use crate::experiment::{Experiment, ExperimentKind};

/// One learning run: one setting of the grid at one seed index.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    /// Position in the experiment's canonical order (settings × seeds).
    pub index: usize,
    /// Content-addressed id: a hash of the canonical settings and seed.
    pub run_id: String,
    /// ε of this run.
    pub epsilon: f64,
    /// Seed index within its setting.
    pub seed_index: u32,
    /// The run's seed. It depends on (experiment seed, seed index) only, so every setting at
    /// seed index k meets the same episode seeds (common random numbers across settings).
    pub run_seed: u64,
}

/// The canonical form hashed into a run id. Field order is fixed by this struct.
#[derive(Serialize)]
struct Canonical<'a> {
    kind: &'a str,
    experiment_seed: u64,
    seed_index: u32,
    episodes: u32,
    epochs: u32,
    alpha: f64,
    gamma: f64,
    epsilon: f64,
    greedy_episodes: u32,
}

/// The first 8 bytes of the SHA-256 of a canonical form, in hex.
fn content_id(canonical: &impl Serialize) -> String {
    let json = serde_json::to_vec(canonical).expect("canonical settings serialize");
    Sha256::digest(&json)[..8]
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The seed of every run at `seed_index`: the same for every setting, so all settings at seed
/// index k meet the same trial seeds (common random numbers).
fn run_seed(exp: &Experiment, seed_index: u32) -> u64 {
    seed::derive(exp.seed, Stream::Run, u64::from(seed_index))
}

/// Every run of a coin experiment, settings-major: ε₀ seeds 0..n, ε₁ seeds 0..n, …
/// (empty when the experiment does not run `coin`).
pub fn plan(exp: &Experiment) -> Vec<RunSpec> {
    if !exp.runs_kind(ExperimentKind::Coin) {
        return Vec::new();
    }
    let c = exp.coin_settings();
    let mut runs = Vec::new();
    for &epsilon in &c.epsilon {
        for seed_index in 0..c.seeds {
            let canonical = Canonical {
                kind: "coin",
                experiment_seed: exp.seed,
                seed_index,
                episodes: c.episodes,
                epochs: c.epochs,
                alpha: c.alpha,
                gamma: c.gamma,
                epsilon,
                greedy_episodes: c.greedy_episodes,
            };
            runs.push(RunSpec {
                index: runs.len(),
                run_id: content_id(&canonical),
                epsilon,
                seed_index,
                run_seed: run_seed(exp, seed_index),
            });
        }
    }
    runs
}

/// One S0 learning run: one object, one method, one seed.
#[derive(Debug, Clone, PartialEq)]
pub struct S0RunSpec {
    /// Position in the S0 plan (objects × methods × seeds).
    pub index: usize,
    /// Content-addressed id.
    pub run_id: String,
    /// The object presented.
    pub object: ObjectKind,
    /// The method with its parameter.
    pub method: Method,
    /// Seed index within its setting.
    pub seed_index: u32,
    /// The run's seed (see [`run_seed`]).
    pub run_seed: u64,
}

impl S0RunSpec {
    /// `cube M4 Γ=100`.
    pub fn setting(&self) -> String {
        format!("{} {}", self.object.name(), method_label(&self.method))
    }
}

#[derive(Serialize)]
struct S0Canonical<'a> {
    kind: &'a str,
    experiment_seed: u64,
    seed_index: u32,
    object: ObjectKind,
    method: Method,
    learner: &'a S0LearnerConfig,
    pair_source: PairSourceSetting,
    fixtures_dir: Option<&'a std::path::Path>,
    resolution: [u32; 2],
    min_cluster_points: u32,
}

/// Every run of the S0 grid, object-major, then method, then seed (empty when the experiment
/// does not run `graspability`).
pub fn plan_s0(exp: &Experiment) -> Vec<S0RunSpec> {
    if !exp.runs_kind(ExperimentKind::Graspability) {
        return Vec::new();
    }
    let g = exp.graspability_settings();
    let mut runs = Vec::new();
    for &object in &g.objects {
        for method in g.methods() {
            for seed_index in 0..g.seeds {
                let canonical = S0Canonical {
                    kind: "graspability",
                    experiment_seed: exp.seed,
                    seed_index,
                    object,
                    method,
                    learner: &g.learner,
                    pair_source: g.pair_source,
                    fixtures_dir: g.fixtures_dir.as_deref(),
                    resolution: g.resolution,
                    min_cluster_points: g.min_cluster_points,
                };
                runs.push(S0RunSpec {
                    index: runs.len(),
                    run_id: content_id(&canonical),
                    object,
                    method,
                    seed_index,
                    run_seed: run_seed(exp, seed_index),
                });
            }
        }
    }
    runs
}

/// A run of either kind, as the deployment schedules it.
#[derive(Debug, Clone, PartialEq)]
pub enum Planned {
    /// An S0 run.
    Graspability(S0RunSpec),
    /// An S1 run.
    Coin(RunSpec),
}

impl Planned {
    /// The run id.
    pub fn run_id(&self) -> &str {
        match self {
            Self::Graspability(s) => &s.run_id,
            Self::Coin(s) => &s.run_id,
        }
    }

    /// The seed index.
    pub fn seed_index(&self) -> u32 {
        match self {
            Self::Graspability(s) => s.seed_index,
            Self::Coin(s) => s.seed_index,
        }
    }

    /// Which kind of rig it needs.
    pub fn kind(&self) -> ExperimentKind {
        match self {
            Self::Graspability(_) => ExperimentKind::Graspability,
            Self::Coin(_) => ExperimentKind::Coin,
        }
    }

    /// Its setting as text: `cube M3`, `coin ε=0.3`.
    pub fn setting(&self) -> String {
        match self {
            Self::Graspability(s) => s.setting(),
            Self::Coin(s) => format!("coin ε={}", s.epsilon),
        }
    }
}

/// Every run of the experiment, kind by kind in the file's order.
pub fn plan_all(exp: &Experiment) -> Vec<Planned> {
    exp.kinds()
        .into_iter()
        .flat_map(|k| match k {
            ExperimentKind::Graspability => plan_s0(exp)
                .into_iter()
                .map(Planned::Graspability)
                .collect::<Vec<_>>(),
            ExperimentKind::Coin => plan(exp).into_iter().map(Planned::Coin).collect(),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn exp(extra: &str) -> Experiment {
        let text = format!(
            "name = \"t\"\nkind = \"coin\"\nseed = 9\n[coin]\nepsilon = [1.0, 0.3]\nseeds = 3\n{extra}[[rigs]]\nid = \"r\"\nkind = \"sim\"\n"
        );
        Experiment::parse(&text, "t").unwrap()
    }

    #[test]
    fn ids_are_unique_stable_and_change_with_any_setting() {
        let a = plan(&exp(""));
        assert_eq!(a.len(), 6);
        let mut ids: Vec<_> = a.iter().map(|r| r.run_id.clone()).collect();
        ids.sort();
        ids.dedup();
        assert_eq!(ids.len(), 6);
        assert_eq!(a, plan(&exp("")));
        let b = plan(&exp("alpha = 0.5\n"));
        assert!(a.iter().zip(&b).all(|(x, y)| x.run_id != y.run_id));
    }

    #[test]
    fn seeds_depend_on_the_seed_index_only() {
        let a = plan(&exp(""));
        assert_eq!(a[0].run_seed, a[3].run_seed); // ε = 1.0 and 0.3 at seed index 0
        assert_ne!(a[0].run_seed, a[1].run_seed);
        assert_eq!((a[4].epsilon, a[4].seed_index), (0.3, 1));
    }

    #[test]
    fn the_s0_grid_is_objects_by_methods_by_seeds_with_common_seeds() {
        let e = Experiment::parse(
            "name = \"t\"\nkind = [\"graspability\", \"coin\"]\nseed = 9\n[graspability]\nseeds = 2\n[coin]\n[[rigs]]\nid = \"r\"\nkind = \"sim\"\n",
            "t",
        )
        .unwrap();
        let s0 = plan_s0(&e);
        assert_eq!(s0.len(), 3 * 5 * 2);
        assert_eq!(s0[0].setting(), "cube M1 ε=0.1");
        assert_eq!(s0[29].setting(), "ball M4 Γ=100");
        assert_eq!(s0[0].run_seed, s0[29 - 1].run_seed);
        let mut ids: Vec<_> = s0.iter().map(|r| r.run_id.clone()).collect();
        ids.sort();
        ids.dedup();
        assert_eq!(ids.len(), 30);
        let all = plan_all(&e);
        assert_eq!(all.len(), 30 + 1);
        assert_eq!(all[30].kind(), ExperimentKind::Coin);
    }
}
