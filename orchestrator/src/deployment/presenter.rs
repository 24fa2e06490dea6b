//! Who presents a real rig's scene. On a sim rig the simulator serves the scene resets (S1's
//! coin before each episode, S0's object before each trial); a real rig has no simulator, so its
//! presenter, a process of the rig's own (`temper actor presenter`, started first, on the rig's
//! host), serves them in its place, as `present` says:
//!
//! - `operator`: it prints which rig needs what and how to confirm, waits until the operator
//!   creates `<out>/present/<rig>` (`touch` it), removes it and answers; the learner's reply
//!   timeout covers the wait (`[timeouts] operator_s`). An operator who does not come is a
//!   reset without a reply: the learner's attempt is aborted as for any silent device.
//! - `fixed`: it answers at once (the object is put back by a fixture, or never moves).
//!
//! Every reset is recorded, one JSON line each, in `<out>/present.jsonl` (rig, what, how, how
//! long it waited), so a run on a real rig shows every hand the operator lent it. On an agent
//! host `<out>` is the agent's run folder there: the operator confirms at the rig's own PC.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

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

/// One rig instance's presenter on a thread of the calling process (a test's; a deployment
/// runs it as its own process, [`run`]).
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

/// The configuration of `temper actor presenter` (its domain and rig instance come as any
/// actor's do): the rig, who presents, its object, and the folder of its confirmations and
/// record (on an agent host, its run folder there, where the rig's operator is).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PresenterConfig {
    /// The rig's id.
    pub rig: String,
    /// Who presents.
    #[serde(default)]
    pub present: Present,
    /// The rig's own object.
    #[serde(default)]
    pub object: Option<String>,
    /// The output folder.
    pub out: PathBuf,
}

impl PresenterConfig {
    /// The configuration that serves `spec` (less its domain and instance).
    pub fn of(spec: &PresenterSpec) -> Self {
        Self {
            rig: spec.rig.clone(),
            present: spec.present,
            object: spec.object.clone(),
            out: spec.out.clone(),
        }
    }
}

/// Runs `temper actor presenter`: serves the rig instance's scene services until SIGINT or
/// SIGTERM. As a process of its own, the presenter runs where its rig does (on an agent host,
/// beside the drivers) and is supervised as the rig's other actors are.
pub fn run(args: &ActorArgs) -> anyhow::Result<()> {
    let c: PresenterConfig = args.parse_config()?;
    if c.rig.is_empty() || c.out.as_os_str().is_empty() {
        anyhow::bail!("the presenter's configuration needs `rig` and `out`");
    }
    let spec = PresenterSpec {
        domain: args.domain.clone(),
        rig: c.rig,
        instance: args.rig.clone(),
        present: c.present,
        object: c.object,
        out: c.out,
    };
    std::fs::create_dir_all(spec.out.join("present"))?;
    let actor = Actor::start(ActorKind::Presenter, args)?;
    serve(&actor, &spec, |_| {})?;
    Ok(())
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
                let actor = match Actor::with_shutdown(ActorKind::Presenter, &args, flag) {
                    Ok(a) => a,
                    Err(e) => {
                        let _ = ready_tx.send(Err(e.to_string()));
                        return Err(e);
                    }
                };
                serve(&actor, &spec, |r| {
                    let _ = ready_tx.send(r);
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

/// Opens the scene services of `spec`'s instance, tells `ready` whether they exist, and
/// serves them until `actor` is asked to stop.
fn serve(
    actor: &Actor,
    spec: &PresenterSpec,
    ready: impl FnOnce(Result<(), String>),
) -> Result<(), RuntimeError> {
    let opened = (|| {
        let scene = Receiver::<SceneResetTopic>::open(actor, Role::Serve)?;
        let object = Receiver::<ObjectResetTopic>::open(actor, Role::Serve)?;
        let replies = Sender::<SceneReadyTopic>::open(actor, Role::Serve)?;
        Ok::<_, RuntimeError>((scene, object, replies))
    })();
    let (scene, object, replies) = match opened {
        Ok(v) => {
            ready(Ok(()));
            v
        }
        Err(e) => {
            ready(Err(e.to_string()));
            return Err(e);
        }
    };
    let started = Instant::now();
    actor.serve(&[&scene, &object], || {
        while let Some(req) = scene.try_recv()? {
            let Some(()) = present(spec, actor, "coin") else {
                return Ok(Flow::Stop);
            };
            replies.send(SceneReady {
                header: req.header.reply(),
                sim_time_ns: elapsed_ns(started),
            })?;
        }
        while let Some(req) = object.try_recv()? {
            let asked = ObjectKind::from_wire(req.object).map_or("object", |o| o.name());
            let name = spec.object.as_deref().unwrap_or(asked);
            let Some(()) = present(spec, actor, name) else {
                return Ok(Flow::Stop);
            };
            replies.send(SceneReady {
                header: req.header.reply(),
                sim_time_ns: elapsed_ns(started),
            })?;
        }
        Ok::<_, RuntimeError>(Flow::Continue)
    })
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

/// Presents `scene` on the rig as `spec.present` says; None when stopped while waiting. The
/// actor keeps sending its heartbeats while the operator is away.
fn present(spec: &PresenterSpec, actor: &Actor, scene: &str) -> Option<()> {
    let asked = Instant::now();
    if spec.present == Present::Operator {
        let confirm = confirmation_file(&spec.out, &spec.rig);
        // A file left from before the request does not confirm this reset.
        let _ = std::fs::remove_file(&confirm);
        eprintln!("{}", request_text(&spec.rig, scene, &confirm));
        while !confirm.exists() {
            if actor.shutdown_requested() {
                return None;
            }
            actor.heartbeat();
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
