//! Emulator mode: the simulated rig's servos as Dynamixel servos on pseudo-terminals, so a
//! driver's Dynamixel backend drives the simulated rig byte for byte as it would drive a
//! USB2Dynamixel adapter.
//!
//! The wire protocol, the control tables and the fault injection are `temper-servo-bus`'s
//! ([`Device`], [`EmulatedBus`]). What a finger or gripper goal does and what those servos
//! report is the gripper bus's own handler, [`serve_rig_bus`], fed one message per
//! instruction packet: a WRITE or SYNC_WRITE of goals is a write message (one motion of the
//! world, the same physics and simulated time), a READ of present position or load is a read
//! message (costs nothing). A write of the Cyton's joint goals is one arm motion
//! ([`CytonArmBus::written`]) and a joint reports its count. The clock register
//! (`Addresses::clock`) holds the world's simulated ns.

use std::path::{Path, PathBuf};

use temper_protocol::Header;
use temper_protocol::servo::{MAX_SERVOS, ServoBusWrite};
use temper_servo_bus::{Device, EmulatedBus, EmulatorError, LayoutError, Present, ServoModel};

use crate::graspability::{CytonArmBus, is_joint};
use crate::rig_bus::serve_rig_bus;
use crate::serve::report;
use crate::shared_rig::SharedRig;

mod config;

pub use config::{FaultConfig, FaultError, FaultName, ServoBusConfig, ServoBusError};

/// Servos of the simulated rig on one emulated bus.
pub struct RigServos {
    rig: SharedRig,
    ids: Vec<u8>,
    finger_ids: [u8; 2],
    /// The Cyton's joints, when they are on this bus (their ids then are joints, not fingers).
    arm: Option<CytonArmBus>,
    seq: u64,
}

impl RigServos {
    /// The servos `ids` of `rig` (S1's fingers `finger_ids`, or the Cyton's gripper servo and,
    /// with `arm`, its joints).
    pub fn new(rig: SharedRig, ids: &[u8], finger_ids: [u8; 2], arm: Option<CytonArmBus>) -> Self {
        Self {
            rig,
            ids: ids.to_vec(),
            finger_ids,
            arm,
            seq: 0,
        }
    }

    /// The joint config when `id` is a joint of this bus.
    fn joint(&self, id: u8) -> Option<&CytonArmBus> {
        self.arm.as_ref().filter(|_| is_joint(id))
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
            if_state: 0,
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
        let (joints, others): (Vec<_>, Vec<_>) = unique
            .into_iter()
            .partition(|(id, _)| self.joint(*id).is_some());
        let req = (!others.is_empty()).then(|| self.message(&others, 1));
        // One lock for the whole write. [I] Joints and gripper in one SYNC_WRITE: the arm
        // moves first, then the fingers close or open where it stopped.
        let mut guard = self.rig.lock_anyway();
        let g = &mut guard;
        if let Some(arm) = self.arm.as_ref().filter(|_| !joints.is_empty()) {
            let motion = arm.written(&mut g.world, &mut g.s0, &joints);
            tracing::debug!(?joints, ?motion, "emulated bus: the arm moved");
        }
        let Some(req) = req else { return };
        let (state, motion) = serve_rig_bus(&mut g.world, &mut g.s0, self.finger_ids, &req);
        report(&motion);
        let count = usize::from(state.count).min(MAX_SERVOS);
        if state.error[..count].iter().any(|e| *e != 0) {
            // The device has checked ids and ranges already: this names a disagreement.
            tracing::warn!(
                "emulated bus: the world refused goals {others:?}: errors {:?}",
                &state.error[..count]
            );
        }
    }

    fn present(&mut self, id: u8) -> Present {
        if let Some(arm) = self.joint(id) {
            let g = self.rig.lock_anyway();
            return arm.present(&g.s0, id).unwrap_or_default();
        }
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
    Fault(#[from] FaultError),
    /// The path file could not be written.
    #[error("cannot write the pty path to `{path}`: {source}")]
    Link {
        /// The configured file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
}

/// One running bus and the files its ports' paths went to.
struct Served {
    bus: EmulatedBus<RigServos>,
    links: Vec<PathBuf>,
}

/// The Cyton's bus and which of its ports is whose.
struct Cyton {
    served: Served,
    gripper_port: Option<usize>,
    arm_port: Option<usize>,
}

/// The rig's emulated buses: the fingers', and the Cyton's when configured. Each is stopped,
/// and its path files removed, on drop.
pub struct EmulatedBuses {
    fingers: Served,
    cyton: Option<Cyton>,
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
        let fingers = serve(
            cfg,
            rig,
            &finger_bus,
            finger_ids,
            None,
            &[cfg.pty_link.as_deref()],
        )?;
        let cyton = match cyton_bus {
            Some(ids) => {
                // One port per driver of the bus: the gripper's first, then the arm's.
                let arm_link = cfg.cyton_arm.as_ref().map(|a| a.pty_link.as_deref());
                let gripper_link = cfg.cyton_gripper.then_some(cfg.cyton_pty_link.as_deref());
                let links: Vec<Option<&Path>> = gripper_link.into_iter().chain(arm_link).collect();
                Some(Cyton {
                    served: serve(cfg, rig, &ids, finger_ids, cfg.cyton_arm.clone(), &links)?,
                    gripper_port: cfg.cyton_gripper.then_some(0),
                    arm_port: cfg
                        .cyton_arm
                        .as_ref()
                        .map(|_| usize::from(cfg.cyton_gripper)),
                })
            }
            None => None,
        };
        Ok(Self { fingers, cyton })
    }

    /// The fingers' pseudo-terminal (`/dev/pts/N`).
    pub fn fingers_path(&self) -> &str {
        self.fingers.bus.path()
    }

    /// The gripper driver's port onto the Cyton bus, when the gripper is presented.
    pub fn cyton_path(&self) -> Option<&str> {
        let c = self.cyton.as_ref()?;
        c.served.bus.port_path(c.gripper_port?)
    }

    /// The arm driver's port onto the Cyton bus, when the joints are presented.
    pub fn cyton_arm_path(&self) -> Option<&str> {
        let c = self.cyton.as_ref()?;
        c.served.bus.port_path(c.arm_port?)
    }

    /// The fingers' bus, to inject faults or look at what it heard.
    pub fn fingers(&self) -> &EmulatedBus<RigServos> {
        &self.fingers.bus
    }

    /// The Cyton bus (joints and gripper, as presented), when presented.
    pub fn cyton(&self) -> Option<&EmulatedBus<RigServos>> {
        self.cyton.as_ref().map(|c| &c.served.bus)
    }

    /// Whether every bus still serves.
    pub fn are_running(&self) -> bool {
        self.fingers.bus.is_running()
            && self
                .cyton
                .as_ref()
                .is_none_or(|c| c.served.bus.is_running())
    }
}

impl Drop for Served {
    fn drop(&mut self) {
        self.bus.stop();
        for link in &self.links {
            if let Err(e) = std::fs::remove_file(link)
                && e.kind() != std::io::ErrorKind::NotFound
            {
                tracing::warn!("emulated bus: removing `{}`: {e}", link.display());
            }
        }
    }
}

/// Starts one bus of the servos `ids` (the Cyton's joints among them with `arm`) with one port
/// per entry of `links` (at least one), injects the configured faults that concern them and
/// publishes each port's path.
fn serve(
    cfg: &ServoBusConfig,
    rig: &SharedRig,
    ids: &[u8],
    finger_ids: [u8; 2],
    arm: Option<CytonArmBus>,
    links: &[Option<&Path>],
) -> Result<Served, EmulatedBusError> {
    let model = RigServos::new(rig.clone(), ids, finger_ids, arm);
    let mut device = Device::new(cfg.protocol, cfg.addresses(), model)?;
    for f in &cfg.faults {
        let injection = f.injection()?;
        if injection.id.is_none_or(|id| ids.contains(&id)) {
            device.faults_mut().inject(injection);
            let (kind, servo, times) = (injection.kind, injection.id, injection.times);
            tracing::info!(?ids, ?kind, ?servo, ?times, "emulated bus: fault injected");
        }
    }
    // Owned from here: a failure below stops the bus again.
    let mut served = Served {
        bus: EmulatedBus::spawn(device)?,
        links: Vec::new(),
    };
    for (port, link) in links.iter().enumerate() {
        let path = match served.bus.port_path(port) {
            Some(p) => p.to_string(),
            None => served.bus.add_port()?,
        };
        tracing::info!(
            pty = path,
            port,
            ?ids,
            protocol = u8::from(cfg.protocol),
            baud = cfg.baud,
            "emulated servo bus up"
        );
        if let Some(link) = link {
            write_link(link, &path).map_err(|source| EmulatedBusError::Link {
                path: link.to_path_buf(),
                source,
            })?;
            served.links.push(link.to_path_buf());
        }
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
mod tests;
