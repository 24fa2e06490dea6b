//! `temper._native`: what the `temper` Python package takes from temper's Rust crates.
//!
//! - [`PolicyRng`]: temper's seeded, portable random stream (`temper-policy-rng`, ChaCha8),
//!   with the draws temper's learners make from it, so a Python learner given the same seed
//!   draws the same numbers as the built-in one.
//! - The seeds ([`run_seed`], [`coin_policy_seed`], [`coin_episode_seed`]) and S1's Table V
//!   parameters, as the orchestrator and the built-in S1 learner derive them.
//! - [`PROTOCOL_VERSION`](temper_protocol::PROTOCOL_VERSION): the wire version this build
//!   speaks.
//!
//! Dependencies: `pyo3` (abi3 from CPython 3.9, one wheel for every later version).

mod experiment;
mod rig;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use rand::RngExt;
use temper_protocol::control::Phase;

/// temper's seeded random stream: the one every built-in learner draws its policy from.
#[pyclass(module = "temper._native")]
struct PolicyRng(temper_policy_rng::PolicyRng);

#[pymethods]
impl PolicyRng {
    /// The stream of `seed`, at its start.
    #[new]
    fn new(seed: u64) -> Self {
        Self(temper_policy_rng::PolicyRng::new(seed))
    }

    /// The seed the stream started from.
    #[getter]
    fn seed(&self) -> u64 {
        self.0.seed()
    }

    /// 32-bit words drawn so far.
    #[getter]
    fn word_pos(&self) -> u128 {
        self.0.word_pos()
    }

    /// A float uniform in [0, 1), as the learners' ε test draws it.
    fn random(&mut self) -> f64 {
        self.0.rng().random::<f64>()
    }

    /// An integer uniform in [0, n), as the learners' uniform action and tie-break draw it.
    fn below(&mut self, n: usize) -> PyResult<usize> {
        if n == 0 {
            return Err(PyValueError::new_err("below(n) needs n >= 1"));
        }
        Ok(self.0.rng().random_range(0..n))
    }

    fn __repr__(&self) -> String {
        format!(
            "PolicyRng(seed={}, word_pos={})",
            self.0.seed(),
            self.0.word_pos()
        )
    }
}

fn phase(name: &str) -> PyResult<Phase> {
    match name {
        "train" => Ok(Phase::Train),
        "greedy" => Ok(Phase::Greedy),
        other => Err(PyValueError::new_err(format!(
            "phase {other:?} is not \"train\" or \"greedy\""
        ))),
    }
}

fn coin_params(run_seed: u64) -> temper_coin::CoinParams {
    temper_coin::CoinParams {
        run_seed,
        ..Default::default()
    }
}

/// The seed of every learning run at `seed_index` of an experiment of seed `experiment_seed`
/// (the same for every setting at that index, as the orchestrator derives it).
#[pyfunction]
fn run_seed(experiment_seed: u64, seed_index: u32) -> u64 {
    temper_protocol::seed::derive(
        experiment_seed,
        temper_protocol::seed::Stream::Run,
        u64::from(seed_index),
    )
}

/// The seed of an S1 run's policy stream, from the run's seed (as the built-in learner's).
#[pyfunction]
fn coin_policy_seed(run_seed: u64) -> u64 {
    coin_params(run_seed).policy_seed()
}

/// The scene seed of S1 episode `index` of `phase` ("train" or "greedy"), from the run's seed.
#[pyfunction]
fn coin_episode_seed(run_seed: u64, phase_name: &str, index: u32) -> PyResult<u64> {
    Ok(coin_params(run_seed).episode_seed(phase(phase_name)?, index))
}

/// Table III's reward of one action: −1, and −10 per finger it pushed past its closed limit.
#[pyfunction]
fn coin_step_reward(clamped: [bool; 2]) -> f64 {
    temper_coin::reward::step_reward(clamped)
}

/// How an S1 episode ended and Table III's terminal reward, from whether both fingers are
/// closed and whether the camera still sees the coin.
#[pyfunction]
fn coin_terminal(closed: bool, coin_detected: bool) -> (String, f64) {
    let (ending, reward) = temper_coin::reward::terminal(closed, coin_detected);
    // Its journal name (`closed-coin-there`, …).
    let name = serde_json::to_value(ending)
        .ok()
        .and_then(|v| v.as_str().map(String::from))
        .unwrap_or_default();
    (name, reward)
}

/// The `temper._native` module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PolicyRng>()?;
    m.add_class::<rig::CoinRig>()?;
    m.add("RigFault", m.py().get_type::<rig::RigFault>())?;
    m.add_function(wrap_pyfunction!(rig::run_actor, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::run_experiment, m)?)?;
    m.add_function(wrap_pyfunction!(rig::remove_domain_files, m)?)?;
    m.add_function(wrap_pyfunction!(rig::domain_files, m)?)?;
    m.add_function(wrap_pyfunction!(coin_step_reward, m)?)?;
    m.add_function(wrap_pyfunction!(coin_terminal, m)?)?;
    m.add_function(wrap_pyfunction!(run_seed, m)?)?;
    m.add_function(wrap_pyfunction!(coin_policy_seed, m)?)?;
    m.add_function(wrap_pyfunction!(coin_episode_seed, m)?)?;
    m.add("PROTOCOL_VERSION", temper_protocol::PROTOCOL_VERSION)?;
    m.add("TABLE_V_EPISODES", temper_coin::table_v::EPISODES)?;
    m.add("TABLE_V_EPOCHS", temper_coin::table_v::EPOCHS)?;
    m.add("TABLE_V_ALPHA", temper_coin::table_v::ALPHA)?;
    m.add("TABLE_V_GAMMA", temper_coin::table_v::GAMMA)?;
    m.add("TABLE_V_EPSILON", temper_coin::table_v::EPSILON)?;
    Ok(())
}
