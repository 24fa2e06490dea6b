//! Expanding an experiment into learning runs with content-addressed ids.

use serde::Serialize;
use sha2::{Digest, Sha256};
use temper_protocol::seed::{self, Stream};

use crate::experiment::Experiment;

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

/// Every run of a coin experiment, settings-major: ε₀ seeds 0..n, ε₁ seeds 0..n, …
pub fn plan(exp: &Experiment) -> Vec<RunSpec> {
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
            let json = serde_json::to_vec(&canonical).expect("canonical settings serialize");
            let digest = Sha256::digest(&json);
            let run_id: String = digest[..8].iter().map(|b| format!("{b:02x}")).collect();
            runs.push(RunSpec {
                index: runs.len(),
                run_id,
                epsilon,
                seed_index,
                run_seed: seed::derive(exp.seed, Stream::Run, u64::from(seed_index)),
            });
        }
    }
    runs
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
}
