//! An S1 rig as a Python object: the learner's links to a rig's processes (scene, gripper,
//! arm, camera), each call one request and its reply, and the actor processes themselves
//! (`python -m temper._actor`, [`run_actor`]).

use std::time::Duration;

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use temper_coin::{CoinRig as _, FingerState};
use temper_learner::coin::ProcessRig;
use temper_learner::link::Timing;
use temper_protocol::arm::ArmMotion;
use temper_protocol::control::ActorKind;
use temper_protocol::gripper::FingerAction;
use temper_runtime::shutdown::Shutdown;
use temper_runtime::{Actor, ActorArgs};

create_exception!(
    _native,
    RigFault,
    PyRuntimeError,
    "A rig's device faulted, declined or went silent: the message names the device and why."
);

type Links<'a> = ProcessRig<'a>;

/// A coin the camera saw: x, y and diameter, mm.
type Sighting = (f32, f32, f32);

self_cell::self_cell!(
    /// A learner's node on the rig's domain and its links, which borrow it.
    struct Connected {
        owner: Actor,
        #[not_covariant]
        dependent: Links,
    }
);

/// The links of a learner to the S1 rig `rig` of domain `domain`.
#[pyclass(module = "temper._native", unsendable)]
pub struct CoinRig {
    rig: Option<Connected>,
}

fn fault(e: impl std::fmt::Display) -> PyErr {
    RigFault::new_err(e.to_string())
}

fn finger_dict<'py>(py: Python<'py>, f: &FingerState) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
    let d = pyo3::types::PyDict::new(py);
    // Integers, not bytes (a Vec<u8> would convert to bytes).
    d.set_item("step", f.step.map(u32::from).to_vec())?;
    d.set_item("closed", f.closed.to_vec())?;
    d.set_item("clamped", f.clamped.to_vec())?;
    d.set_item("device_time_ns", f.device_time_ns)?;
    Ok(d)
}

impl CoinRig {
    fn with<T>(&mut self, f: impl FnOnce(&mut Links<'_>) -> T) -> PyResult<T> {
        let rig = self
            .rig
            .as_mut()
            .ok_or_else(|| PyValueError::new_err("the rig's links are closed"))?;
        Ok(rig.with_dependent_mut(|_, links| f(links)))
    }
}

#[pymethods]
impl CoinRig {
    /// Connects to the rig's services, waiting up to `connect_s` for each; each reply may take
    /// `reply_s`. A rig of another protocol version is refused, naming both.
    #[new]
    #[pyo3(signature = (domain, rig, connect_s = 20.0, reply_s = 10.0))]
    fn new(domain: String, rig: String, connect_s: f64, reply_s: f64) -> PyResult<Self> {
        let timing = Timing {
            connect: Duration::try_from_secs_f64(connect_s)
                .map_err(|e| PyValueError::new_err(format!("connect_s: {e}")))?,
            reply: Duration::try_from_secs_f64(reply_s)
                .map_err(|e| PyValueError::new_err(format!("reply_s: {e}")))?,
            spin: Duration::ZERO,
        };
        let args = ActorArgs::new(&domain, &rig);
        // Quiets iceoryx2's own logger (and prints temper's warnings) as in every actor.
        temper_runtime::logging::init();
        // The GIL stays held during rig calls: the iceoryx2 ports are bound to this thread.
        let connected = Actor::with_shutdown(ActorKind::Learner, &args, Shutdown::never())
            .map_err(|e| e.to_string())
            .and_then(|actor| {
                Connected::try_new(actor, |a| {
                    ProcessRig::connect(a, timing).map_err(|e| e.to_string())
                })
            });
        let rig = connected
            .map_err(|e| fault(format!("connecting to rig {rig:?} of {domain:?}: {e}")))?;
        Ok(Self { rig: Some(rig) })
    }

    /// Puts a fresh coin on the table; its physics is seeded by `episode_seed`.
    fn reset_scene(&mut self, episode_seed: u64) -> PyResult<()> {
        self.with(|r| r.reset_scene(episode_seed))?.map_err(fault)
    }

    /// Reads the smart camera: `(x_mm, y_mm, diameter_mm)` of the coin, or None (no coin),
    /// and the malformed datagrams it has counted.
    fn read_camera(&mut self) -> PyResult<(Option<Sighting>, u64)> {
        let r = self.with(|r| r.read_camera())?.map_err(fault)?;
        Ok((
            r.coin
                .map(|c| (c.position_mm[0], c.position_mm[1], c.diameter_mm)),
            r.malformed_datagrams,
        ))
    }

    /// Moves the arm: `"home"`, `"over-target"` (over `target_mm`, camera frame) or `"away"`.
    #[pyo3(signature = (motion, target_mm = (0.0, 0.0)))]
    fn arm(&mut self, motion: &str, target_mm: (f32, f32)) -> PyResult<()> {
        let motion = match motion {
            "home" => ArmMotion::Home,
            "over-target" => ArmMotion::OverTarget,
            "away" => ArmMotion::Away,
            other => {
                return Err(PyValueError::new_err(format!(
                    "arm motion {other:?} is not \"home\", \"over-target\" or \"away\""
                )));
            }
        };
        self.with(|r| r.arm(motion, [target_mm.0, target_mm.1]))?
            .map_err(fault)
    }

    /// Opens both fingers; returns their state (`step`, `closed`, `clamped`, `device_time_ns`).
    fn open_gripper<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        let f = self.with(|r| r.open_gripper())?.map_err(fault)?;
        finger_dict(py, &f)
    }

    /// Applies Table I's action `action` (0 close finger 1, 1 close finger 2, 2 close both);
    /// returns the fingers' state.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: usize,
    ) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        let a = *FingerAction::ALL.get(action).ok_or_else(|| {
            PyValueError::new_err(format!("action {action} is not one of Table I's 0, 1, 2"))
        })?;
        let f = self.with(|r| r.step(a))?.map_err(fault)?;
        finger_dict(py, &f)
    }

    /// Times `n` steps of `action` made from Rust, as the built-in learner makes them, ns each:
    /// the baseline of a benchmark of the same steps made from Python.
    fn time_steps(&mut self, n: usize, action: usize) -> PyResult<Vec<u64>> {
        let a = *FingerAction::ALL.get(action).ok_or_else(|| {
            PyValueError::new_err(format!("action {action} is not one of Table I's 0, 1, 2"))
        })?;
        self.with(|r| {
            (0..n)
                .map(|_| {
                    let t = std::time::Instant::now();
                    r.step(a).map(|_| t.elapsed().as_nanos() as u64)
                })
                .collect::<Result<Vec<u64>, _>>()
        })?
        .map_err(fault)
    }

    /// Closes the links (and the learner's node on the domain).
    fn close(&mut self) {
        self.rig = None;
    }
}

/// Runs one actor of `kind` in this process until it stops (`python -m temper._actor`).
#[pyfunction]
#[pyo3(signature = (kind, domain, rig, config = None, spin_us = 0))]
pub fn run_actor(
    py: Python<'_>,
    kind: &str,
    domain: String,
    rig: String,
    config: Option<String>,
    spin_us: u64,
) -> PyResult<()> {
    let kind = ActorKind::from_name(kind)
        .ok_or_else(|| PyValueError::new_err(format!("{kind:?} is not an actor kind")))?;
    let args = ActorArgs {
        config,
        spin: Duration::from_micros(spin_us),
        ..ActorArgs::new(&domain, &rig)
    };
    temper_runtime::logging::init();
    py.detach(|| temper_orchestrator::deployment::actor::serve_actor(kind, &args))
        .map_err(|e| PyRuntimeError::new_err(format!("{e:#}")))
}

/// Removes what a stopped domain leaves in /dev/shm (iceoryx2 keeps a domain's management file
/// by design); returns how many files.
#[pyfunction]
pub fn remove_domain_files(prefix: &str) -> PyResult<usize> {
    if prefix.len() < 8 || !prefix.starts_with("temper_") {
        return Err(PyValueError::new_err(format!(
            "{prefix:?} is not a temper domain prefix (temper_…)"
        )));
    }
    let mut n = 0;
    for e in std::fs::read_dir("/dev/shm")?.flatten() {
        if e.file_name().to_string_lossy().starts_with(prefix)
            && std::fs::remove_file(e.path()).is_ok()
        {
            n += 1;
        }
    }
    Ok(n)
}

/// Files of domain `prefix` in /dev/shm.
#[pyfunction]
pub fn domain_files(prefix: &str) -> PyResult<Vec<String>> {
    Ok(std::fs::read_dir("/dev/shm")?
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|f| f.starts_with(prefix))
        .collect())
}
