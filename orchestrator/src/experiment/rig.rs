//! `[[rigs]]`: one rig of the pool, a sim rig (`kind = "sim"`: the simulator and the drivers'
//! sim backends) or a real one (`kind = "real"`: see [`crate::experiment::real_rig`]). Each
//! kind is a struct of its own that refuses unknown fields, so a field of the other kind is
//! refused by serde, naming it.

use std::net::SocketAddr;

use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize};
use temper_protocol::Seconds;
use temper_simulator::coin::SmartCameraMode;

use super::real_rig::{Present, RealRig};

/// One rig of the pool.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
// A handful per experiment, read at start: their size does not matter.
#[allow(clippy::large_enum_variant)]
pub enum RigSpec {
    /// `kind = "sim"`.
    Sim(SimRig),
    /// `kind = "real"` (boxed: its device sections are large).
    Real(Box<RealRig>),
}

/// A simulated rig: the simulator plus the drivers' sim backends.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimRig {
    /// Rig id (letters, digits, `-`).
    pub id: String,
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
    #[serde(default = "default_cycle", skip_serializing_if = "is_default_cycle")]
    pub smart_camera_cycle_s: Seconds,
    /// Sleep for the simulated durations (the timing model) instead of running at full speed.
    #[serde(default, skip_serializing_if = "is_default")]
    pub realtime: bool,
    /// The S1 timing model's pace: simulated finger steps and arm moves take this many times their
    /// science §4.5 durations (0.25: four times as fast). With `realtime`, the wall clock too.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub timing_scale: f64,
    /// How a sim rig's gripper driver reaches its servos: `"sim"` (the simulator's message
    /// bus) or `"emulated-dynamixel"` (its Dynamixel backend, byte for byte over the
    /// simulator's emulated servo bus on a pseudo-terminal, as it would drive a real gripper).
    #[serde(default, skip_serializing_if = "is_default")]
    pub servo_bus: ServoBusKind,
    /// How a sim S1 rig's arm driver reaches its arm: `"sim"` (the simulator's arm link) or
    /// `"emulated-egm"` (its ABB EGM backend, over UDP to the simulator's emulated IRB 140
    /// controller, as it would drive the robot).
    #[serde(default, skip_serializing_if = "is_default")]
    pub arm_bus: ArmBusKind,
    /// With `arm_bus = "emulated-egm"`: controller faults the emulator injects, each
    /// `{ kind, motion, after_cycles, cycles }` (`kind`: `"lost"`, `"late"`, `"motors-off"`,
    /// `"e-stop"`, `"collision"`, `"rapid-stop"`, `"egm-stop"`, `"silent"`; `motion`: the
    /// how-manyth motion since the simulator started, 1 the first).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub egm_faults: Vec<temper_egm::InjectedFault>,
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
    /// In a lab of several hosts (`[cluster]`): the host this rig runs on, by its agent's name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub host: Option<String>,
    /// Or the labels a host needs to run it (`["sim"]`): the orchestrator places it on a
    /// matching host with a CPU to spare. Neither: the orchestrator's own host.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub labels: Vec<String>,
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

/// How a sim S1 rig's arm driver reaches its arm.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ArmBusKind {
    /// The simulator's arm link over iceoryx2 (the driver's `sim` backend).
    #[default]
    Sim,
    /// The driver's ABB EGM backend over UDP to the simulator's emulated IRB 140 controller.
    EmulatedEgm,
}

/// Faults a sim rig can rehearse.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum RigFault {
    /// The depth camera's frames have no returns, as with its lens cap on.
    LensCap,
}

/// Rig kinds (`kind` of a `[[rigs]]` entry).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum RigKind {
    /// A simulated rig: simulator plus the drivers' sim backends.
    Sim,
    /// Real hardware: the drivers' Dynamixel backends and the camera's UDP or PCD source,
    /// no simulator.
    Real,
}

impl RigKind {
    /// The name as written in `kind`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Sim => "sim",
            Self::Real => "real",
        }
    }
}

fn one() -> f64 {
    1.0
}

// Sim fields at their default are not written back (`experiment.toml` of a run).
fn is_default<T: Default + PartialEq>(v: &T) -> bool {
    *v == T::default()
}

fn is_one(v: &f64) -> bool {
    *v == one()
}

fn default_cycle() -> Seconds {
    Seconds::lit(2.0)
}

fn is_default_cycle(v: &Seconds) -> bool {
    *v == default_cycle()
}

impl RigSpec {
    /// The rig's id.
    pub fn id(&self) -> &str {
        match self {
            Self::Sim(r) => &r.id,
            Self::Real(r) => &r.id,
        }
    }

    /// Sim or real.
    pub fn kind(&self) -> RigKind {
        match self {
            Self::Sim(_) => RigKind::Sim,
            Self::Real(_) => RigKind::Real,
        }
    }

    /// The CPUs its processes run on (empty: any).
    pub fn cpus(&self) -> &[usize] {
        match self {
            Self::Sim(r) => &r.cpus,
            Self::Real(r) => &r.cpus,
        }
    }

    /// Where it runs in a lab of several hosts: a host by name, labels a host must have, or
    /// (neither) the orchestrator's own host.
    pub fn placement(&self) -> (Option<&str>, &[String]) {
        match self {
            Self::Sim(r) => (r.host.as_deref(), &r.labels),
            Self::Real(r) => (r.host.as_deref(), &[]),
        }
    }

    /// How long its drivers spin before they block, µs.
    pub fn driver_spin_us(&self) -> u64 {
        match self {
            Self::Sim(r) => r.driver_spin_us,
            Self::Real(r) => r.driver_spin_us,
        }
    }

    /// The object this rig holds for leases: a real rig's own (S1's coin, or its S0 `object`);
    /// None for a sim rig, which swaps objects.
    pub fn own_object(&self) -> Option<String> {
        match self {
            Self::Sim(_) => None,
            Self::Real(r) => r.own_object(),
        }
    }

    /// Who presents this rig's scene (a real rig's `present`, default the operator; a sim
    /// rig's simulator presents by itself, as a fixture would).
    pub fn presenter(&self) -> Option<Present> {
        match self {
            Self::Sim(_) => None,
            Self::Real(r) => Some(r.presenter()),
        }
    }

    /// The S0 object on a real rig's table (None for a sim rig or an S1 rig).
    pub fn object(&self) -> Option<temper_protocol::s0_world::ObjectKind> {
        match self {
            Self::Sim(_) => None,
            Self::Real(r) => r.object,
        }
    }
}

impl<'de> Deserialize<'de> for RigSpec {
    /// Reads the entry as a table, then the struct its `kind` names from the rest: each
    /// refuses a field it does not have, and an error names the field's path within the rig.
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let mut table = toml::Table::deserialize(d)?;
        let kind = match table.remove("kind") {
            Some(v) => RigKind::deserialize(v).map_err(D::Error::custom)?,
            None => return Err(D::Error::missing_field("kind")),
        };
        let id = table
            .get("id")
            .and_then(toml::Value::as_str)
            .unwrap_or("?")
            .to_string();
        let named = |e: serde_path_to_error::Error<toml::de::Error>| {
            let path = e.path().to_string();
            let message = e.into_inner().to_string();
            // The field's path within the rig, unless serde's message names it already.
            let at = if path == "." || message.contains(&format!("`{path}`")) {
                String::new()
            } else {
                format!("`{path}`: ")
            };
            D::Error::custom(format!(
                "rig {id:?} (kind = \"{}\"): {at}{message}",
                kind.name()
            ))
        };
        match kind {
            RigKind::Sim => serde_path_to_error::deserialize(toml::Value::Table(table))
                .map(RigSpec::Sim)
                .map_err(named),
            RigKind::Real => {
                super::real_rig::check_buses_written(&id, &table).map_err(D::Error::custom)?;
                serde_path_to_error::deserialize(toml::Value::Table(table))
                    .map(|r| RigSpec::Real(Box::new(r)))
                    .map_err(named)
            }
        }
    }
}
