//! An experiment run by the orchestrator in this process (`python -m temper._run`), its actors
//! as Python processes (`python -m temper._actor`, through the orchestrator's actor command).

use std::path::PathBuf;

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use temper_orchestrator::deployment::{self, Outcome};
use temper_orchestrator::experiment::Experiment;

/// Runs the experiment file `experiment` into `out` (with `resume`, goes on from `out`'s
/// journal) until it ends; returns `temper run`'s exit status: 0 complete, 1 failed (the reason
/// on stderr), 130 interrupted (SIGINT or SIGTERM).
#[pyfunction]
#[pyo3(signature = (experiment, out, resume = false))]
pub fn run_experiment(
    py: Python<'_>,
    experiment: PathBuf,
    out: PathBuf,
    resume: bool,
) -> PyResult<i32> {
    temper_runtime::logging::init();
    py.detach(|| -> anyhow::Result<i32> {
        let exp = Experiment::load(&experiment)?;
        let runtime = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()?;
        let ended = runtime.block_on(deployment::run(&exp, &out, resume))?;
        Ok(match ended.outcome {
            Outcome::Complete => 0,
            Outcome::Failed(why) => {
                eprintln!("temper: the experiment failed: {why}");
                1
            }
            Outcome::Interrupted => 130,
        })
    })
    .map_err(|e| PyRuntimeError::new_err(format!("{e:#}")))
}
