//! The `[graspability]` section of an experiment file: S0's grid (objects × methods with their
//! own parameters × seeds) and the rig settings its runs need.

use std::collections::BTreeMap;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};
use temper_graspability::{Method, S0LearnerConfig};
use temper_protocol::s0_world::ObjectKind;

use super::Invalid;

/// Where each run's grasp pairs come from.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum PairSourceSetting {
    /// The stored reproduction fixtures (84 / 116 / 92 pairs): the paper experiment.
    #[default]
    Fixture,
    /// Algorithm 1 on what perception sees at the run's start.
    Live,
}

/// Γ values on a log scale: `points` values from `from` to `to`, both included.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LogGrid {
    /// The first value (> 0).
    pub from: f64,
    /// The last value (> from).
    pub to: f64,
    /// How many values (≥ 2).
    pub points: u32,
}

impl LogGrid {
    /// The grid's values, ascending.
    pub fn values(&self) -> Vec<f64> {
        let (a, b) = (self.from.ln(), self.to.ln());
        let last = f64::from(self.points - 1);
        // Rounded to 12 significant digits: 10⁻³ is 0.001, not 0.0010000000000000002, in run
        // ids, labels and tables.
        (0..self.points)
            .map(|i| {
                let v = (a + (b - a) * f64::from(i) / last).exp();
                format!("{v:.11e}").parse().unwrap_or(v)
            })
            .collect()
    }
}

/// One method of the grid with the values of its own parameter (science §3.2).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(tag = "method", deny_unknown_fields)]
pub enum MethodSpec {
    /// ε-greedy, one run per ε.
    M1 {
        /// ε values (\[I\] 0.1).
        #[serde(default = "default_epsilon")]
        epsilon: Vec<f64>,
    },
    /// Softmax with a fixed τ, one run per τ.
    M2 {
        /// τ values (\[I\] 1.0).
        #[serde(default = "default_tau")]
        tau: Vec<f64>,
    },
    /// Softmax with τ(f) and leak 1.
    M3,
    /// Softmax with τ(f) and the impulsiveness leak (Eq. 6), one run per Γ.
    M4 {
        /// Γ values (\[S\] 0.01 and 100).
        #[serde(default)]
        gamma: Vec<f64>,
        /// More Γ values on a log grid (the Γ sweep).
        #[serde(default)]
        gamma_log_grid: Option<LogGrid>,
    },
}

fn default_epsilon() -> Vec<f64> {
    vec![0.1]
}

fn default_tau() -> Vec<f64> {
    vec![1.0]
}

impl MethodSpec {
    /// The learner methods this entry expands to, in file order.
    pub fn expand(&self) -> Vec<Method> {
        match self {
            Self::M1 { epsilon } => epsilon.iter().map(|&e| Method::M1 { epsilon: e }).collect(),
            Self::M2 { tau } => tau.iter().map(|&t| Method::M2 { tau: t }).collect(),
            Self::M3 => vec![Method::M3],
            Self::M4 {
                gamma,
                gamma_log_grid,
            } => gamma
                .iter()
                .copied()
                .chain(gamma_log_grid.iter().flat_map(LogGrid::values))
                .map(|g| Method::M4 { gamma: g })
                .collect(),
        }
    }
}

/// A method with its parameter as a short label: `M1 ε=0.1`, `M3`, `M4 Γ=100`.
pub fn method_label(m: &Method) -> String {
    match *m {
        Method::M1 { epsilon } => format!("M1 ε={epsilon}"),
        Method::M2 { tau } => format!("M2 τ={tau}"),
        Method::M3 => "M3".into(),
        Method::M4 { gamma } => format!("M4 Γ={gamma}"),
    }
}

/// The S0 grid: every object × method × seed is one learning run.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct GraspabilitySettings {
    /// Objects presented, one per run (default the paper's three).
    pub objects: Vec<ObjectKind>,
    /// Methods with their parameters.
    pub methods: Vec<MethodSpec>,
    /// Seeds per object × method (the paper's figures: ≥ 20).
    pub seeds: u32,
    /// Where the grasp pairs come from.
    pub pair_source: PairSourceSetting,
    /// A folder of `<object>.pairs.json` to use instead of the fixtures built into temper.
    pub fixtures_dir: Option<PathBuf>,
    /// The depth camera's resolution, pixels (the Xtion runs 640×480 and 320×240).
    pub resolution: [u32; 2],
    /// Perception's smallest object cluster, points (PCL's 1000 is for 640×480).
    pub min_cluster_points: u32,
    /// Whether each object is graspable in truth: a verdict against it is a wrong decision.
    pub graspable: BTreeMap<ObjectKind, bool>,
    /// The learner's parameters; `method` and `run_seed` are set per run and must stay unset.
    pub learner: S0LearnerConfig,
    /// A run that takes more trials than this fails (a safety cap, not a stopping rule).
    pub max_trials: u32,
}

impl Default for GraspabilitySettings {
    fn default() -> Self {
        Self {
            objects: ObjectKind::ALL.to_vec(),
            methods: vec![
                MethodSpec::M1 {
                    epsilon: default_epsilon(),
                },
                MethodSpec::M2 { tau: default_tau() },
                MethodSpec::M3,
                MethodSpec::M4 {
                    gamma: vec![0.01, 100.0],
                    gamma_log_grid: None,
                },
            ],
            seeds: 20,
            pair_source: PairSourceSetting::Fixture,
            fixtures_dir: None,
            resolution: [640, 480],
            min_cluster_points: 250,
            // science §3.10: the cube and the pin can be grasped, the ball not.
            graspable: BTreeMap::from([
                (ObjectKind::Cube, true),
                (ObjectKind::Pin, true),
                (ObjectKind::Ball, false),
            ]),
            learner: S0LearnerConfig::default(),
            max_trials: 5000,
        }
    }
}

impl GraspabilitySettings {
    /// Every method of the grid, expanded, in file order.
    pub fn methods(&self) -> Vec<Method> {
        self.methods.iter().flat_map(MethodSpec::expand).collect()
    }

    /// Whether `object` is graspable in truth (None: the file does not say).
    pub fn truth(&self, object: ObjectKind) -> Option<bool> {
        self.graspable.get(&object).copied()
    }

    /// Checks the section; the message names the field.
    pub fn validate(&self) -> Result<(), Invalid> {
        let bad = |problem: String| Err(Invalid::section("graspability", problem));
        if self.objects.is_empty() {
            return bad("`objects` needs at least one object".into());
        }
        if self.seeds == 0 {
            return bad("`seeds` must be at least 1".into());
        }
        for spec in &self.methods {
            if let MethodSpec::M4 {
                gamma_log_grid: Some(g),
                ..
            } = spec
                && !(g.from > 0.0 && g.to > g.from && g.to.is_finite() && g.points >= 2)
            {
                return bad(format!(
                    "M4 `gamma_log_grid` = {{ from = {}, to = {}, points = {} }} needs 0 < from < to and points ≥ 2",
                    g.from, g.to, g.points
                ));
            }
        }
        let methods = self.methods();
        if methods.is_empty() {
            return bad(
                "`methods` needs at least one method (M4 needs `gamma` or `gamma_log_grid`)".into(),
            );
        }
        let defaults = S0LearnerConfig::default();
        if self.learner.method != defaults.method || self.learner.run_seed != defaults.run_seed {
            return Err(Invalid::section(
                "graspability.learner",
                "`method` and `run_seed` are set per run: use `methods` and `seeds`",
            ));
        }
        for m in methods {
            let cfg = S0LearnerConfig {
                method: m,
                ..self.learner.clone()
            };
            cfg.validate().map_err(|e| {
                Invalid::section("graspability", format!("{}: {e}", method_label(&m)))
            })?;
        }
        let [w, h] = self.resolution;
        if !(32..=1280).contains(&w) || !(24..=960).contains(&h) {
            return bad(format!(
                "`resolution` = [{w}, {h}] must be within [32..1280, 24..960] pixels"
            ));
        }
        if self.min_cluster_points == 0 {
            return bad("`min_cluster_points` must be at least 1".into());
        }
        if self.max_trials == 0 {
            return bad("`max_trials` must be at least 1".into());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_grid_is_the_papers_five_methods() {
        let s = GraspabilitySettings::default();
        let labels: Vec<_> = s.methods().iter().map(method_label).collect();
        assert_eq!(
            labels,
            ["M1 ε=0.1", "M2 τ=1", "M3", "M4 Γ=0.01", "M4 Γ=100"]
        );
        assert_eq!(s.truth(ObjectKind::Ball), Some(false));
        assert!(s.validate().is_ok());
    }

    #[test]
    fn a_log_grid_includes_both_ends() {
        let g = LogGrid {
            from: 0.01,
            to: 100.0,
            points: 5,
        };
        let v = g.values();
        assert_eq!(v.len(), 5);
        assert_eq!(v, [0.01, 0.1, 1.0, 10.0, 100.0]);
    }

    #[test]
    fn bad_values_are_named() {
        let mut s = GraspabilitySettings {
            methods: vec![MethodSpec::M4 {
                gamma: vec![],
                gamma_log_grid: None,
            }],
            ..Default::default()
        };
        assert!(
            s.validate()
                .unwrap_err()
                .to_string()
                .contains("gamma_log_grid")
        );
        s.methods = vec![MethodSpec::M1 { epsilon: vec![1.5] }];
        assert!(s.validate().unwrap_err().to_string().contains("M1 ε=1.5"));
        s.methods = vec![MethodSpec::M3];
        s.learner.run_seed = 4;
        assert!(s.validate().unwrap_err().to_string().contains("run_seed"));
    }
}
