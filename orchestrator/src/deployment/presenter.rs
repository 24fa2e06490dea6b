//! Who presents a real rig's scene. On a sim rig the simulator serves the scene resets (S1's
//! coin before each episode, S0's object before each trial); a real rig has no simulator, so a
//! thread of the orchestrator serves them in its place, as `present` says:
//!
//! - `operator`: it prints which rig needs what and how to confirm, waits until the operator
//!   creates `<out>/present/<rig>` (`touch` it), removes it and answers; the learner's reply
//!   timeout covers the wait (`[timeouts] operator_s`). An operator who does not come is a
//!   reset without a reply: the learner's attempt is aborted as for any silent device.
//! - `fixed`: it answers at once (the object is put back by a fixture, or never moves).
//!
//! Every reset is recorded, one JSON line each, in `<out>/present.jsonl` (rig, what, how, how
//! long it waited), so a run on a real rig shows every hand the operator lent it.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use temper_protocol::control::ActorKind;
use temper_protocol::s0_scene::ObjectResetTopic;
use temper_protocol::s0_world::ObjectKind;
use temper_protocol::scene::{SceneReady, SceneReadyTopic, SceneResetTopic};
use temper_runtime::channel::{Receiver, Role, Sender};
use temper_runtime::shutdown::Shutdown;
use temper_runtime::{Actor, ActorArgs, Flow, RuntimeError};

use crate::experiment::real_rig::Present;

/// The file the operator creates to say `rig`'s scene is ready.
pub fn confirmation_file(out: &Path, rig: &str) -> PathBuf {
    out.join("present").join(rig)
}

/// The record of presentations.
pub const RECORD_FILE: &str = "present.jsonl";

/// What the operator is asked to do for a reset of `scene` (`coin` or an S0 object's name).
pub fn request_text(rig: &str, scene: &str, confirm: &Path) -> String {
    let what = if scene == "coin" {
        "put the coin back on the table, under the open fingers and in the smart camera's view"
            .to_string()
    } else {
        format!("set the {scene} back upright on the table, in the depth camera's view")
    };
    format!(
        "temper: rig {rig} waits for the operator: {what}; then `touch {}`",
        confirm.display()
    )
}

/// One rig instance's presenter thread.
pub struct Presenter {
    shutdown: Shutdown,
    handle: Option<JoinHandle<Result<(), RuntimeError>>>,
}

/// Where and how a presenter serves.
#[derive(Debug, Clone)]
pub struct PresenterSpec {
    /// The deployment's iceoryx2 domain.
    pub domain: String,
    /// The rig's id (the confirmation file's name).
    pub rig: String,
    /// The rig instance whose scene services it serves.
    pub instance: String,
    /// Who presents.
    pub present: Present,
    /// The rig's own object (`coin`, or its S0 object): what is put back, whatever a request
    /// names (the self-test asks for this one too).
    pub object: Option<String>,
    /// The output folder (`present/`, `present.jsonl`).
    pub out: PathBuf,
}

impl Presenter {
    /// Creates the instance's scene services and starts serving them; returns once they exist,
    /// so the rig's self-test finds them.
    pub fn start(spec: PresenterSpec) -> anyhow::Result<Self> {
        std::fs::create_dir_all(spec.out.join("present"))?;
        let shutdown = Shutdown::never();
        let flag = shutdown.clone();
        let (ready_tx, ready_rx) = std::sync::mpsc::channel();
        let handle = std::thread::Builder::new()
            .name(format!("present-{}", spec.instance))
            .spawn(move || {
                let args = ActorArgs::new(&spec.domain, &spec.instance);
                let setup = (|| {
                    let actor = Actor::with_shutdown(ActorKind::Orchestrator, &args, flag.clone())?;
                    let scene = Receiver::<SceneResetTopic>::open(&actor, Role::Serve)?;
                    let object = Receiver::<ObjectResetTopic>::open(&actor, Role::Serve)?;
                    let ready = Sender::<SceneReadyTopic>::open(&actor, Role::Serve)?;
                    Ok::<_, RuntimeError>((actor, scene, object, ready))
                })();
                let (actor, scene, object, ready) = match setup {
                    Ok(v) => {
                        let _ = ready_tx.send(Ok(()));
                        v
                    }
                    Err(e) => {
                        let _ = ready_tx.send(Err(e.to_string()));
                        return Err(e);
                    }
                };
                let started = Instant::now();
                actor.serve(&[&scene, &object], || {
                    while let Some(req) = scene.try_recv()? {
                        let Some(()) = present(&spec, &flag, "coin") else {
                            return Ok(Flow::Stop);
                        };
                        ready.send(SceneReady {
                            header: req.header.reply(),
                            sim_time_ns: elapsed_ns(started),
                        })?;
                    }
                    while let Some(req) = object.try_recv()? {
                        let asked =
                            ObjectKind::from_wire(req.object).map_or("object", |o| o.name());
                        let name = spec.object.as_deref().unwrap_or(asked);
                        let Some(()) = present(&spec, &flag, name) else {
                            return Ok(Flow::Stop);
                        };
                        ready.send(SceneReady {
                            header: req.header.reply(),
                            sim_time_ns: elapsed_ns(started),
                        })?;
                    }
                    Ok::<_, RuntimeError>(Flow::Continue)
                })
            })?;
        match ready_rx.recv() {
            Ok(Ok(())) => Ok(Self {
                shutdown,
                handle: Some(handle),
            }),
            Ok(Err(e)) => anyhow::bail!("cannot serve the scene of a real rig: {e}"),
            Err(_) => anyhow::bail!("the presenter thread died while starting"),
        }
    }
}

impl Drop for Presenter {
    fn drop(&mut self) {
        self.shutdown.request();
        if let Some(h) = self.handle.take() {
            match h.join() {
                Ok(Err(e)) => tracing::warn!("a real rig's presenter failed: {e}"),
                Err(_) => tracing::warn!("a real rig's presenter panicked"),
                Ok(Ok(())) => {}
            }
        }
    }
}

fn elapsed_ns(since: Instant) -> u64 {
    u64::try_from(since.elapsed().as_nanos()).unwrap_or(u64::MAX)
}

/// Presents `scene` on the rig as `spec.present` says; None when stopped while waiting.
fn present(spec: &PresenterSpec, stop: &Shutdown, scene: &str) -> Option<()> {
    let asked = Instant::now();
    if spec.present == Present::Operator {
        let confirm = confirmation_file(&spec.out, &spec.rig);
        // A file left from before the request does not confirm this reset.
        let _ = std::fs::remove_file(&confirm);
        eprintln!("{}", request_text(&spec.rig, scene, &confirm));
        while !confirm.exists() {
            if stop.requested() {
                return None;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let _ = std::fs::remove_file(&confirm);
    }
    record(spec, scene, asked.elapsed());
    Some(())
}

/// Appends one reset to `present.jsonl`; a failed write is logged, never fatal.
fn record(spec: &PresenterSpec, scene: &str, waited: Duration) {
    let line = serde_json::json!({
        "rig": spec.rig,
        "instance": spec.instance,
        "scene": scene,
        "present": match spec.present {
            Present::Operator => "operator",
            Present::Fixed => "fixed",
        },
        "waited_s": waited.as_secs_f64(),
        "unix_ms": std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_millis()),
    });
    let path = spec.out.join(RECORD_FILE);
    let written = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&path)
        .and_then(|mut f| writeln!(f, "{line}"));
    if let Err(e) = written {
        tracing::warn!("cannot record a presentation in {}: {e}", path.display());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_operator_is_told_what_to_put_back_and_how_to_confirm() {
        let out = Path::new("results/x");
        let f = confirmation_file(out, "real0");
        assert_eq!(f, Path::new("results/x/present/real0"));
        let coin = request_text("real0", "coin", &f);
        assert!(
            coin.contains("rig real0") && coin.contains("coin back"),
            "{coin}"
        );
        assert!(coin.ends_with("`touch results/x/present/real0`"), "{coin}");
        let pin = request_text("real0", "pin", &f);
        assert!(pin.contains("set the pin back upright"), "{pin}");
    }
}
