//! The experiment file: typed, validated once at load, every wrong field a clear error.

use std::collections::BTreeMap;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use temper_protocol::control::ActorKind;
pub use temper_simulator::SmartCameraMode;

pub use crate::graspability::GraspabilitySettings;

/// The embedded default experiment (`temper run` with no file).
pub const DEFAULT_EXPERIMENT: &str = include_str!("../experiments/default.toml");

/// The built-in experiments by name (`temper run <name>`, `temper default-experiment <name>`).
pub const BUILT_IN: [(&str, &str); 2] = [
    ("papers", DEFAULT_EXPERIMENT),
    (
        "impulsiveness-sweep",
        include_str!("../experiments/impulsiveness-sweep.toml"),
    ),
];

/// One experiment file.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    /// Name, used for the default output folder.
    pub name: String,
    /// Which paper's problem: `graspability` (S0), `coin` (S1), or a list of both, run in
    /// that order.
    pub kind: Kinds,
    /// The experiment seed every random stream derives from.
    pub seed: u64,
    /// Output folder; default `results/<name>-<UTC time>`.
    #[serde(default)]
    pub output: Option<PathBuf>,
    /// The S0 graspability settings (defaults when absent).
    #[serde(default)]
    pub graspability: Option<GraspabilitySettings>,
    /// The S1 coin settings.
    #[serde(default)]
    pub coin: Option<CoinSettings>,
    /// The rig pool.
    pub rigs: Vec<RigSpec>,
    /// Timeouts of the deployment.
    #[serde(default)]
    pub timeouts: Timeouts,
    /// What happens when an actor process dies.
    #[serde(default)]
    pub supervision: Supervision,
    /// How rigs are leased to learners.
    #[serde(default)]
    pub leases: LeaseSettings,
}

/// How rigs are leased to learners (DESIGN "Rigs, leases and scheduling").
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields, default)]
pub struct LeaseSettings {
    /// Trials (S0) or episodes (S1) per lease; then the learner leaves the rig, its state in
    /// its checkpoint, and waits for its next turn. 0: a lease lasts the rest of the run.
    pub quantum_trials: u32,
    /// Seconds per lease (checked between trials); 0: no limit.
    pub quantum_s: f64,
    /// A lease still held this long after its grant is revoked and its trial in flight
    /// aborted; 0: no deadline.
    pub deadline_s: f64,
}

/// Whether a rig whose actor ended is restarted.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Restart {
    /// A dying actor fails the experiment with its exit status.
    Never,
    /// A failing actor (non-zero exit, a signal, a hang) is a fault: the rig's actors are
    /// restarted (with backoff) and its run's attempt is aborted and run again; a rig actor
    /// that exits cleanly on its own takes its rig out of the experiment.
    #[default]
    OnFailure,
    /// As `on-failure`, and a rig actor that exits cleanly is restarted too.
    Always,
}

/// The restart policy of rigs and runs.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Supervision {
    /// What a dying rig actor or learner leads to.
    pub restart: Restart,
    /// Restarts of one rig before it is quarantined (the experiment goes on without it).
    pub max_restarts: u32,
    /// Aborted attempts of one run before the experiment fails.
    pub max_attempts: u32,
    /// The first restart waits this long, each next one twice as long, s.
    pub backoff_s: f64,
    /// Restarts count towards `max_restarts` for this long, s.
    pub restart_window_s: f64,
    /// A process that has not sent its first heartbeat this long after its start is a fault, s.
    pub startup_s: f64,
    /// The restart policy of particular actor kinds (`camera = "always"`), over `restart`.
    pub actors: BTreeMap<String, Restart>,
}

impl Default for Supervision {
    fn default() -> Self {
        Self {
            restart: Restart::OnFailure,
            max_restarts: 10,
            max_attempts: 5,
            backoff_s: 0.1,
            restart_window_s: 300.0,
            startup_s: 30.0,
            actors: BTreeMap::new(),
        }
    }
}

impl Supervision {
    /// The restart policy of actor `kind`.
    pub fn policy(&self, kind: ActorKind) -> Restart {
        self.actors
            .get(kind.name())
            .copied()
            .unwrap_or(self.restart)
    }
}

/// The experiment kinds.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum ExperimentKind {
    /// S1: Q-learning of finger steps that pick a coin.
    Coin,
    /// S0: graspability with frustration and impulsiveness.
    Graspability,
}

/// One kind or a list of kinds.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(
    untagged,
    expecting = "`kind` to be \"graspability\", \"coin\" or a list of them"
)]
pub enum Kinds {
    /// `kind = "coin"`.
    One(ExperimentKind),
    /// `kind = ["graspability", "coin"]`.
    Many(Vec<ExperimentKind>),
}

impl Kinds {
    /// The kinds, in the order they run.
    pub fn list(&self) -> Vec<ExperimentKind> {
        match self {
            Self::One(k) => vec![*k],
            Self::Many(v) => v.clone(),
        }
    }
}

/// The S1 grid: every ε × every seed is one learning run (SPEC §4 Table V defaults).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct CoinSettings {
    /// Training episodes per run \[S\] 500.
    pub episodes: u32,
    /// Epoch limit per episode \[S\] 50.
    pub epochs: u32,
    /// Learning rate α \[S\] 0.3.
    pub alpha: f64,
    /// Discount γ \[S\] 0.7.
    pub gamma: f64,
    /// Exploration rates ε to sweep \[S\] 0.3; 1.0 = the paper's uniform random runs.
    pub epsilon: Vec<f64>,
    /// Seeds per setting.
    pub seeds: u32,
    /// Greedy evaluation episodes after training \[I\] (Fig 9).
    pub greedy_episodes: u32,
    /// Spin budget of the learner's receive, µs (0 = block at once).
    pub spin_us: u64,
}

impl Default for CoinSettings {
    fn default() -> Self {
        Self {
            episodes: 500,
            epochs: 50,
            alpha: 0.3,
            gamma: 0.7,
            epsilon: vec![0.3],
            seeds: 1,
            greedy_episodes: 10,
            spin_us: 0,
        }
    }
}

/// One rig of the pool: a sim rig (the simulator and the drivers' sim backends, the fields
/// `camera_bind` … `fault`) or a real one (`gripper`, `arm`, `camera`, `present`, `object`: see
/// [`crate::real_rig`]). A field of the other kind is an error naming it.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RigSpec {
    /// Rig id (letters, digits, `-`).
    pub id: String,
    /// Simulated or real.
    pub kind: RigKind,
    /// The camera's UDP listen address; default `127.0.0.1:0` (any free port).
    #[serde(default)]
    pub camera_bind: Option<SocketAddr>,
    /// The simulated smart camera's UDP address; default a free loopback port.
    #[serde(default)]
    pub smart_camera_bind: Option<SocketAddr>,
    /// Whether the simulated smart camera answers on request or pushes every cycle.
    #[serde(default, skip_serializing_if = "is_default")]
    pub smart_camera_mode: SmartCameraMode,
    /// The smart camera's cycle in `cycle` mode, s (the paper's 2 s).
    #[serde(default = "default_cycle_s", skip_serializing_if = "is_default_cycle")]
    pub smart_camera_cycle_s: f64,
    /// Sleep for the simulated durations (the timing model) instead of running at full speed.
    #[serde(default, skip_serializing_if = "is_default")]
    pub realtime: bool,
    /// The S1 timing model's pace: simulated finger steps and arm moves take this many times
    /// their SPEC durations (0.25: four times as fast). With `realtime`, the wall clock too.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub timing_scale: f64,
    /// How a sim rig's gripper driver reaches its servos: `"sim"` (the simulator's message
    /// bus) or `"emulated-dynamixel"` (its Dynamixel backend, byte for byte over the
    /// simulator's emulated servo bus on a pseudo-terminal, as it would drive a real gripper).
    #[serde(default, skip_serializing_if = "is_default")]
    pub servo_bus: ServoBusKind,
    /// A fault to rehearse on this sim rig: `"lens-cap"` (its depth camera sees nothing, so
    /// its self-test fails and it is quarantined).
    #[serde(default)]
    pub fault: Option<RigFault>,
    /// How long the rig's drivers spin on a command or a device's reply before they block,
    /// µs (`temper actor --spin-us`): near-floor latency for a control loop, at the price of a
    /// busy core while commands come. 0 (the default) blocks at once.
    #[serde(default)]
    pub driver_spin_us: u64,
    /// The CPUs the rig's processes run on: its actors, its self-tests and the learners that
    /// drive it (their affinity mask). Empty (the default): wherever the scheduler puts them.
    /// A blocking control loop is fastest with its chain on one core (see Benchmarks).
    #[serde(default)]
    pub cpus: Vec<usize>,
    /// A real rig's gripper and its Dynamixel bus.
    #[serde(default)]
    pub gripper: Option<crate::real_rig::RealGripper>,
    /// A real S0 rig's Cyton arm: the arm driver's `dynamixel` section.
    #[serde(default)]
    pub arm: Option<temper_arm_driver::ArmDynamixel>,
    /// A real rig's camera source: `udp` (S1) or `pcd` (S0).
    #[serde(default)]
    pub camera: Option<crate::real_rig::RealCamera>,
    /// Who resets a real rig's scene: `"operator"` (default) or `"fixed"`.
    #[serde(default)]
    pub present: Option<crate::real_rig::Present>,
    /// The object on a real S0 rig's table; its learners are the only ones it is leased to.
    #[serde(default)]
    pub object: Option<temper_protocol::s0_world::ObjectKind>,
}

/// How a sim rig's gripper driver reaches its servos.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ServoBusKind {
    /// The simulator's servo-bus messages over iceoryx2 (the driver's `sim` backend).
    #[default]
    Sim,
    /// The driver's Dynamixel backend over the simulator's emulated bus (a pseudo-terminal).
    EmulatedDynamixel,
}

/// Faults a sim rig can rehearse.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum RigFault {
    /// The depth camera's frames have no returns, as with its lens cap on.
    LensCap,
}

fn one() -> f64 {
    1.0
}

// Sim fields at their default are not written back (`experiment.toml` of a run), so a real
// rig's copy reads back without sim fields.
fn is_default<T: Default + PartialEq>(v: &T) -> bool {
    *v == T::default()
}

fn is_one(v: &f64) -> bool {
    *v == one()
}

fn is_default_cycle(v: &f64) -> bool {
    *v == default_cycle_s()
}

fn default_cycle_s() -> f64 {
    2.0
}

/// Rig kinds.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum RigKind {
    /// A simulated rig: simulator plus the drivers' sim backends.
    Sim,
    /// Real hardware: the drivers' Dynamixel backends and the camera's UDP or PCD source,
    /// no simulator.
    Real,
}

/// Timeouts of the deployment, s.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Timeouts {
    /// How long a process may take to connect to its peers.
    pub connect_s: f64,
    /// How long a request may wait for its reply.
    pub reply_s: f64,
    /// How long a stopping process may take before it is killed.
    pub stop_s: f64,
    /// How long a process may go without a heartbeat before it counts as hung.
    pub activity_s: f64,
    /// How long a learner waits for the operator to present a real rig's scene
    /// (`present = "operator"`); its reply timeout is at least this on such a pool.
    pub operator_s: f64,
}

impl Default for Timeouts {
    fn default() -> Self {
        Self {
            connect_s: 20.0,
            reply_s: 10.0,
            stop_s: 5.0,
            activity_s: 30.0,
            operator_s: 600.0,
        }
    }
}

/// A problem with an experiment file.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    /// The file cannot be read.
    #[error("cannot read experiment file {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The TOML does not match the format (unknown field, wrong type, missing field).
    #[error("experiment file {origin}: {message}")]
    Format {
        /// The file, or "the embedded default".
        origin: String,
        /// toml's message: names the field, its line and column.
        message: String,
    },
    /// A value is out of range or inconsistent.
    #[error("experiment file {origin}: {message}")]
    Invalid {
        /// The file, or "the embedded default".
        origin: String,
        /// What is wrong.
        message: String,
    },
}

impl Experiment {
    /// Loads and validates an experiment file.
    pub fn load(path: &Path) -> Result<Self, ExperimentError> {
        let text = std::fs::read_to_string(path).map_err(|source| ExperimentError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, &path.display().to_string())
    }

    /// The embedded default experiment.
    pub fn default_experiment() -> Self {
        Self::parse(DEFAULT_EXPERIMENT, "(embedded default)")
            .expect("the embedded default experiment is valid")
    }

    /// The built-in experiment called `name`, if there is one.
    pub fn built_in(name: &str) -> Option<Self> {
        BUILT_IN.iter().find(|(n, _)| *n == name).map(|(n, text)| {
            Self::parse(text, &format!("(built-in {n})")).expect("built-in experiments are valid")
        })
    }

    /// Parses and validates experiment TOML; `origin` names it in errors.
    pub fn parse(text: &str, origin: &str) -> Result<Self, ExperimentError> {
        let exp: Experiment = toml::from_str(text).map_err(|e| ExperimentError::Format {
            origin: origin.to_string(),
            message: e.to_string(),
        })?;
        crate::real_rig::check_written_fields(text)
            .and_then(|()| exp.validate())
            .map_err(|message| ExperimentError::Invalid {
                origin: origin.to_string(),
                message,
            })?;
        Ok(exp)
    }

    /// The S1 settings (present after validation of a `coin` experiment).
    pub fn coin_settings(&self) -> &CoinSettings {
        self.coin
            .as_ref()
            .expect("validated coin experiments have [coin]")
    }

    /// The kinds this experiment runs, in order.
    pub fn kinds(&self) -> Vec<ExperimentKind> {
        self.kind.list()
    }

    /// Whether the experiment runs `kind`.
    pub fn runs_kind(&self, kind: ExperimentKind) -> bool {
        self.kinds().contains(&kind)
    }

    /// The S0 settings (the defaults when the file has no `[graspability]`).
    pub fn graspability_settings(&self) -> GraspabilitySettings {
        self.graspability.clone().unwrap_or_default()
    }

    fn validate(&self) -> Result<(), String> {
        if self.name.is_empty()
            || !self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
        {
            return Err(format!(
                "`name` = {:?} must be non-empty letters, digits, `-`, `_` or `.`",
                self.name
            ));
        }
        let kinds = self.kinds();
        if kinds.is_empty() {
            return Err("`kind` needs at least one of \"graspability\", \"coin\"".into());
        }
        if kinds
            .iter()
            .enumerate()
            .any(|(i, k)| kinds[..i].contains(k))
        {
            return Err(format!("`kind` = {kinds:?} lists a kind twice"));
        }
        if self.graspability.is_some() && !kinds.contains(&ExperimentKind::Graspability) {
            return Err("a [graspability] section needs `graspability` in `kind`".into());
        }
        if self.coin.is_some() && !kinds.contains(&ExperimentKind::Coin) {
            return Err("a [coin] section needs `coin` in `kind`".into());
        }
        if kinds.contains(&ExperimentKind::Graspability) {
            self.graspability_settings().validate()?;
        }
        if kinds.contains(&ExperimentKind::Coin) {
            self.validate_coin()?;
        }
        self.validate_rigs()
    }

    fn validate_coin(&self) -> Result<(), String> {
        let coin = self
            .coin
            .as_ref()
            .ok_or("`kind = \"coin\"` needs a [coin] section")?;
        if coin.episodes == 0 {
            return Err("[coin] `episodes` must be at least 1".into());
        }
        if coin.epochs == 0 {
            return Err("[coin] `epochs` must be at least 1".into());
        }
        if !(coin.alpha > 0.0 && coin.alpha <= 1.0) {
            return Err(format!("[coin] `alpha` = {} must be in (0, 1]", coin.alpha));
        }
        if !(0.0..1.0).contains(&coin.gamma) {
            return Err(format!("[coin] `gamma` = {} must be in [0, 1)", coin.gamma));
        }
        if coin.epsilon.is_empty() {
            return Err("[coin] `epsilon` needs at least one value".into());
        }
        if let Some(e) = coin.epsilon.iter().find(|e| !(0.0..=1.0).contains(*e)) {
            return Err(format!("[coin] `epsilon` value {e} must be in [0, 1]"));
        }
        if coin.seeds == 0 {
            return Err("[coin] `seeds` must be at least 1".into());
        }
        Ok(())
    }

    fn validate_rigs(&self) -> Result<(), String> {
        if self.rigs.is_empty() {
            return Err("at least one [[rigs]] entry is needed".into());
        }
        let mut ids: Vec<&str> = Vec::new();
        for rig in &self.rigs {
            if rig.id.is_empty()
                || rig.id.len() > 32
                || !rig
                    .id
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '-')
            {
                return Err(format!(
                    "rig id {:?} must be 1-32 letters, digits or `-`",
                    rig.id
                ));
            }
            if ids.contains(&rig.id.as_str()) {
                return Err(format!("rig id {:?} appears twice", rig.id));
            }
            ids.push(&rig.id);
            if rig.kind == RigKind::Real {
                let objects = self.graspability_settings().objects;
                crate::real_rig::validate_real(rig, &self.kinds(), &objects)?;
            }
            if rig.servo_bus == ServoBusKind::EmulatedDynamixel && rig.realtime {
                return Err(format!(
                    "rig {:?}: `servo_bus = \"emulated-dynamixel\"` needs `realtime = false` (the \
                     emulated servos answer at once)",
                    rig.id
                ));
            }
            if !(rig.timing_scale > 0.0 && rig.timing_scale.is_finite()) {
                return Err(format!(
                    "rig {:?}: `timing_scale` = {} must be a positive number",
                    rig.id, rig.timing_scale
                ));
            }
            if !(rig.smart_camera_cycle_s > 0.0 && rig.smart_camera_cycle_s.is_finite()) {
                return Err(format!(
                    "rig {:?}: `smart_camera_cycle_s` must be positive",
                    rig.id
                ));
            }
        }
        let sup = &self.supervision;
        if sup.max_attempts == 0 {
            return Err("[supervision] `max_attempts` must be at least 1".into());
        }
        if !(sup.backoff_s >= 0.0 && sup.backoff_s <= 60.0) {
            return Err(format!(
                "[supervision] `backoff_s` = {} must be within 0–60 s",
                sup.backoff_s
            ));
        }
        for (name, v) in [
            ("restart_window_s", sup.restart_window_s),
            ("startup_s", sup.startup_s),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(format!(
                    "[supervision] `{name}` = {v} must be a positive number of seconds"
                ));
            }
        }
        for name in sup.actors.keys() {
            if ActorKind::from_name(name).is_none() {
                let names: Vec<&str> = ActorKind::STARTABLE.iter().map(|k| k.name()).collect();
                return Err(format!(
                    "[supervision.actors] `{name}` is not an actor kind; one of: {}",
                    names.join(", ")
                ));
            }
        }
        let l = &self.leases;
        for (name, v) in [("quantum_s", l.quantum_s), ("deadline_s", l.deadline_s)] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(format!(
                    "[leases] `{name}` = {v} must be a number of seconds ≥ 0 (0: none)"
                ));
            }
        }
        let t = &self.timeouts;
        for (name, v) in [
            ("connect_s", t.connect_s),
            ("reply_s", t.reply_s),
            ("stop_s", t.stop_s),
            ("activity_s", t.activity_s),
            ("operator_s", t.operator_s),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(format!(
                    "[timeouts] `{name}` = {v} must be a positive number of seconds"
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> String {
        Experiment::parse(text, "test.toml")
            .unwrap_err()
            .to_string()
    }

    const MINIMAL: &str = "name = \"t\"\nkind = \"coin\"\nseed = 1\n[coin]\n[[rigs]]\nid = \"rig0\"\nkind = \"sim\"\n";

    #[test]
    fn lease_and_supervision_settings_are_checked_by_name() {
        let with = |extra: &str| err(&format!("{MINIMAL}{extra}"));
        assert!(
            with("[supervision]\nactors = { cammera = \"always\" }\n")
                .contains("[supervision.actors] `cammera` is not an actor kind; one of: simulator"),
        );
        assert!(with("[supervision]\nstartup_s = 0.0\n").contains("`startup_s` = 0"));
        assert!(with("[supervision]\nrestart_window_s = -1.0\n").contains("`restart_window_s`"));
        assert!(with("[leases]\nquantum_s = -2.0\n").contains("[leases] `quantum_s` = -2"));
        assert!(with("[leases]\nquantum = 5\n").contains("unknown field `quantum`"));
        let emulated_realtime = MINIMAL.replace(
            "kind = \"sim\"\n",
            "kind = \"sim\"\nservo_bus = \"emulated-dynamixel\"\nrealtime = true\n",
        );
        assert!(err(&emulated_realtime).contains("needs `realtime = false`"));
        let ok = Experiment::parse(
            &format!(
                "{MINIMAL}[leases]\nquantum_trials = 5\n[supervision]\nrestart = \"always\"\n\
                 actors = {{ learner = \"never\" }}\n"
            ),
            "t",
        )
        .unwrap();
        assert_eq!(ok.leases.quantum_trials, 5);
        assert_eq!(ok.supervision.policy(ActorKind::Camera), Restart::Always);
        assert_eq!(ok.supervision.policy(ActorKind::Learner), Restart::Never);
    }

    #[test]
    fn the_embedded_default_runs_both_papers() {
        let e = Experiment::default_experiment();
        assert_eq!(
            e.kinds(),
            [ExperimentKind::Graspability, ExperimentKind::Coin]
        );
        let g = e.graspability_settings();
        assert_eq!(g.objects, temper_protocol::s0_world::ObjectKind::ALL);
        assert_eq!(g.methods().len(), 5);
        assert!(g.seeds >= 20);
        let c = e.coin_settings();
        assert_eq!(
            (c.episodes, c.epochs, c.alpha, c.gamma),
            (500, 50, 0.3, 0.7)
        );
        assert_eq!(c.epsilon, vec![1.0, 0.3]);
        assert_eq!(e.rigs.len(), 2);
    }

    #[test]
    fn the_impulsiveness_sweep_is_13_gammas_from_1e_3_to_1e3_on_every_object() {
        let e = Experiment::built_in("impulsiveness-sweep").unwrap();
        let g = e.graspability_settings();
        let gammas: Vec<f64> = g
            .methods()
            .iter()
            .map(|m| match m {
                temper_learner::s0::Method::M4 { gamma } => *gamma,
                other => panic!("{other:?}"),
            })
            .collect();
        assert_eq!(gammas.len(), 13);
        assert!((gammas[0] - 1e-3).abs() < 1e-15 && (gammas[12] - 1e3).abs() < 1e-9);
        assert!((gammas[6] - 1.0).abs() < 1e-12);
        assert_eq!(g.objects.len(), 3);
        assert!(g.seeds >= 20);
        assert!(Experiment::built_in("papers").is_some());
        assert!(Experiment::built_in("nope").is_none());
    }

    #[test]
    fn a_minimal_file_takes_table_v_defaults() {
        let e = Experiment::parse(MINIMAL, "t").unwrap();
        assert_eq!(e.coin_settings(), &CoinSettings::default());
    }

    #[test]
    fn an_unknown_field_is_named_with_its_place() {
        let m = err(&MINIMAL.replace("[coin]\n", "[coin]\nepsilonn = [0.1]\n"));
        assert!(m.contains("unknown field `epsilonn`"), "{m}");
        assert!(m.contains("test.toml"), "{m}");
        assert!(m.contains("line 5"), "{m}");
        let m = err(&format!("colour = 1\n{MINIMAL}"));
        assert!(m.contains("unknown field `colour`"), "{m}");
        let m = err(&MINIMAL.replace("kind = \"sim\"", "kind = \"sim\"\nport = 3"));
        assert!(m.contains("unknown field `port`"), "{m}");
    }

    #[test]
    fn wrong_types_and_values_are_named() {
        assert!(err(&MINIMAL.replace("seed = 1", "seed = \"one\"")).contains("seed"));
        assert!(
            err(&MINIMAL.replace("kind = \"coin\"", "kind = \"dice\""))
                .contains("`kind` to be \"graspability\", \"coin\" or a list of them")
        );
        assert!(
            err(&MINIMAL.replace("[coin]\n", "[coin]\nalpha = 1.5\n")).contains("`alpha` = 1.5")
        );
        assert!(
            err(&MINIMAL.replace("[coin]\n", "[coin]\nepsilon = [0.2, 2.0]\n"))
                .contains("`epsilon` value 2")
        );
        assert!(err(&MINIMAL.replace("[coin]\n", "[coin]\nepisodes = 0\n")).contains("`episodes`"));
        assert!(err(&MINIMAL.replace("[coin]\n", "")).contains("needs a [coin] section"));
        assert!(err(&MINIMAL.replace("rig0", "rig 0")).contains("rig id"));
        assert!(
            err(&format!(
                "{MINIMAL}[[rigs]]\nid = \"rig0\"\nkind = \"sim\"\n"
            ))
            .contains("appears twice")
        );
        assert!(
            err(&MINIMAL.replace(
                "kind = \"sim\"",
                "kind = \"sim\"\ncamera_bind = \"nowhere\""
            ))
            .contains("camera_bind")
        );
        assert!(err(&MINIMAL.replace("name = \"t\"\n", "")).contains("missing field `name`"));
        assert!(
            err(&MINIMAL.replace("kind = \"coin\"", "kind = \"graspability\""))
                .contains("[coin] section needs `coin`")
        );
        assert!(
            err(&MINIMAL.replace("kind = \"coin\"", "kind = [\"coin\", \"coin\"]"))
                .contains("twice")
        );
        assert!(
            err(&format!(
                "{}[graspability]\nseeds = 0\n",
                MINIMAL.replace("kind = \"coin\"", "kind = [\"graspability\", \"coin\"]")
            ))
            .contains("[graspability] `seeds`")
        );
        let s0 = |section: &str| {
            err(&format!(
                "{}{section}",
                MINIMAL.replace("kind = \"coin\"", "kind = [\"graspability\", \"coin\"]")
            ))
        };
        assert!(s0("[graspability]\nobjectz = [\"cube\"]\n").contains("unknown field `objectz`"));
        assert!(s0("[graspability]\nobjects = [\"dice\"]\n").contains("unknown variant `dice`"));
        assert!(s0("[[graspability.methods]]\nmethod = \"M5\"\n").contains("unknown variant `M5`"));
        assert!(
            s0("[[graspability.methods]]\nmethod = \"M4\"\ngamma_log_grid = { from = 1.0, to = 0.5, points = 3 }\n")
                .contains("gamma_log_grid")
        );
        assert!(s0("[graspability]\nresolution = [8, 8]\n").contains("`resolution`"));
    }
}
