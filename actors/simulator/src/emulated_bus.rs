//! Emulator mode: the simulated rig's servos as Dynamixel servos on pseudo-terminals, so a
//! driver's Dynamixel backend drives the simulated rig byte for byte as it would drive a
//! USB2Dynamixel adapter.
//!
//! The wire protocol, the control tables and the fault injection are `temper-servo-bus`'s
//! ([`Device`], [`EmulatedBus`]); what a goal does and what a servo reports is the gripper
//! bus's own handler, [`serve_rig_bus`], fed one message per instruction packet: a WRITE or
//! SYNC_WRITE of goals is a write message (one motion of the world, the same physics and
//! simulated time), a READ of present position or load is a read message (costs nothing), and
//! the clock register (`Addresses::clock`) holds the world's simulated ns.

use std::path::{Path, PathBuf};

use temper_protocol::Header;
use temper_protocol::servo::{MAX_SERVOS, ServoBusWrite};
use temper_servo_bus::{Device, EmulatedBus, EmulatorError, LayoutError, Present, ServoModel};

use crate::ServoBusConfig;
use crate::s0_link::serve_rig_bus;
use crate::serve::report;
use crate::shared_rig::SharedRig;

/// Servos of the simulated rig on one emulated bus.
pub struct RigServos {
    rig: SharedRig,
    ids: Vec<u8>,
    finger_ids: [u8; 2],
    seq: u64,
}

impl RigServos {
    /// The servos `ids` of `rig` (S1's fingers `finger_ids`, or the Cyton gripper's servo).
    pub fn new(rig: SharedRig, ids: &[u8], finger_ids: [u8; 2]) -> Self {
        Self {
            rig,
            ids: ids.to_vec(),
            finger_ids,
            seq: 0,
        }
    }

    /// The gripper-bus message of `goals` (`write` 1) or of a read of their ids (`write` 0).
    fn message(&mut self, goals: &[(u8, u16)], write: u8) -> ServoBusWrite {
        self.seq += 1;
        let mut m = ServoBusWrite {
            header: Header::new(self.seq, 0),
            count: 0,
            write,
            ids: [0; MAX_SERVOS],
            goal_position: [0; MAX_SERVOS],
        };
        for (slot, (id, goal)) in goals.iter().take(MAX_SERVOS).enumerate() {
            m.ids[slot] = *id;
            m.goal_position[slot] = *goal;
            m.count += 1;
        }
        m
    }
}

impl ServoModel for RigServos {
    fn has(&self, id: u8) -> bool {
        self.ids.contains(&id)
    }

    fn move_to(&mut self, goals: &[(u8, u16)]) {
        // A SYNC_WRITE may name a servo twice; its last goal stands, as on a real bus. What is
        // left has at most one entry per servo of this bus (≤ MAX_SERVOS).
        let mut unique: Vec<(u8, u16)> = Vec::with_capacity(goals.len());
        for &(id, goal) in goals {
            match unique.iter_mut().find(|(i, _)| *i == id) {
                Some(e) => e.1 = goal,
                None => unique.push((id, goal)),
            }
        }
        let req = self.message(&unique, 1);
        let (state, motion) = {
            let mut g = self.rig.lock_anyway();
            serve_rig_bus(&mut g.world, &mut g.s0, self.finger_ids, &req)
        };
        report(&motion);
        let count = usize::from(state.count).min(MAX_SERVOS);
        if state.error[..count].iter().any(|e| *e != 0) {
            // The device has checked ids and ranges already: this names a disagreement.
            tracing::warn!(
                "emulated bus: the world refused goals {unique:?}: errors {:?}",
                &state.error[..count]
            );
        }
    }

    fn present(&mut self, id: u8) -> Present {
        let req = self.message(&[(id, 0)], 0);
        let (state, _) = {
            let mut g = self.rig.lock_anyway();
            serve_rig_bus(&mut g.world, &mut g.s0, self.finger_ids, &req)
        };
        Present {
            position: state.position[0],
            load: state.load[0],
            error: state.error[0],
        }
    }

    fn clock_ns(&self) -> u64 {
        self.rig.lock_anyway().world.sim_time_ns()
    }
}

/// Why the emulated buses could not start.
#[derive(Debug, thiserror::Error)]
pub enum EmulatedBusError {
    /// The control-table layout does not fit.
    #[error(transparent)]
    Layout(#[from] LayoutError),
    /// The pseudo-terminal or its thread could not be set up.
    #[error(transparent)]
    Emulator(#[from] EmulatorError),
    /// A fault of the configuration is not one.
    #[error("servo_bus.faults: {0}")]
    Fault(String),
    /// The path file could not be written.
    #[error("cannot write the pty path to `{path}`: {source}")]
    Link {
        /// The configured file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
}

/// One running bus and the file its path went to.
struct Served {
    bus: EmulatedBus<RigServos>,
    link: Option<PathBuf>,
}

/// The rig's emulated buses: the fingers', and the Cyton gripper's when configured. Each is
/// stopped, and its path file removed, on drop.
pub struct EmulatedBuses {
    fingers: Served,
    cyton: Option<Served>,
}

impl EmulatedBuses {
    /// Starts the buses of `cfg` over `rig` with its faults in force, and writes each pty
    /// path to its link file.
    pub fn spawn(
        cfg: &ServoBusConfig,
        finger_ids: [u8; 2],
        rig: &SharedRig,
    ) -> Result<Self, EmulatedBusError> {
        let (finger_bus, cyton_bus) = cfg.buses(finger_ids);
        let fingers = serve(cfg, rig, &finger_bus, finger_ids, cfg.pty_link.as_deref())?;
        let cyton = match cyton_bus {
            Some(ids) => Some(serve(
                cfg,
                rig,
                &ids,
                finger_ids,
                cfg.cyton_pty_link.as_deref(),
            )?),
            None => None,
        };
        Ok(Self { fingers, cyton })
    }

    /// The fingers' pseudo-terminal (`/dev/pts/N`).
    pub fn fingers_path(&self) -> &str {
        self.fingers.bus.path()
    }

    /// The Cyton gripper's pseudo-terminal, when presented.
    pub fn cyton_path(&self) -> Option<&str> {
        self.cyton.as_ref().map(|s| s.bus.path())
    }

    /// The fingers' bus, to inject faults or look at what it heard.
    pub fn fingers(&self) -> &EmulatedBus<RigServos> {
        &self.fingers.bus
    }

    /// The Cyton gripper's bus, when presented.
    pub fn cyton(&self) -> Option<&EmulatedBus<RigServos>> {
        self.cyton.as_ref().map(|s| &s.bus)
    }

    /// Whether every bus still serves.
    pub fn are_running(&self) -> bool {
        self.fingers.bus.is_running() && self.cyton.as_ref().is_none_or(|s| s.bus.is_running())
    }
}

impl Drop for Served {
    fn drop(&mut self) {
        self.bus.stop();
        if let Some(link) = &self.link
            && let Err(e) = std::fs::remove_file(link)
            && e.kind() != std::io::ErrorKind::NotFound
        {
            tracing::warn!("emulated bus: removing `{}`: {e}", link.display());
        }
    }
}

/// Starts one bus of the servos `ids`, injects the configured faults that concern them and
/// publishes its path.
fn serve(
    cfg: &ServoBusConfig,
    rig: &SharedRig,
    ids: &[u8],
    finger_ids: [u8; 2],
    link: Option<&Path>,
) -> Result<Served, EmulatedBusError> {
    let model = RigServos::new(rig.clone(), ids, finger_ids);
    let mut device = Device::new(cfg.protocol, cfg.addresses(), model)?;
    for f in &cfg.faults {
        let injection = f.injection().map_err(EmulatedBusError::Fault)?;
        if injection.id.is_none_or(|id| ids.contains(&id)) {
            device.faults_mut().inject(injection);
            let (kind, servo, times) = (injection.kind, injection.id, injection.times);
            tracing::info!(?ids, ?kind, ?servo, ?times, "emulated bus: fault injected");
        }
    }
    let bus = EmulatedBus::spawn(device)?;
    tracing::info!(
        pty = bus.path(),
        ?ids,
        protocol = u8::from(cfg.protocol),
        baud = cfg.baud,
        "emulated servo bus up"
    );
    // Owned from here: a failure below stops the bus again.
    let mut served = Served { bus, link: None };
    if let Some(link) = link {
        write_link(link, served.bus.path()).map_err(|source| EmulatedBusError::Link {
            path: link.to_path_buf(),
            source,
        })?;
        served.link = Some(link.to_path_buf());
    }
    Ok(served)
}

/// Writes `path` and a newline to `link` atomically (a temporary file renamed over it), so a
/// reader sees either no file or the whole path.
fn write_link(link: &Path, path: &str) -> std::io::Result<()> {
    if let Some(dir) = link.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let mut tmp = link.as_os_str().to_owned();
    tmp.push(".tmp");
    std::fs::write(&tmp, format!("{path}\n"))?;
    std::fs::rename(&tmp, link)
}

#[cfg(test)]
#[path = "emulated_bus_tests.rs"]
mod tests;
