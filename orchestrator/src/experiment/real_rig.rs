//! A real rig in the experiment file (`[[rigs]] kind = "real"`): its gripper, arm and camera
//! sections, the object it presents and who presents it.
//!
//! Each section *is* the configuration its actor already reads, so a lab learns one format:
//! `gripper.bus` is the gripper driver's `dynamixel` bus, `arm` the arm driver's `dynamixel`
//! section (the Cyton's bus, joint ids and count mapping) or, with `kind = "abb-egm"`, its
//! `egm` link and `tool` (S1's IRB 140), `camera.udp` and `camera.pcd` the camera actor's `udp`
//! and `pcd` sources. What the rig serves follows from its sections: a rig with the Cyton's
//! `arm` is S0's Cyton rig (`graspability`); one with the IRB 140's, or none, is S1's rig
//! (`coin`), and `temper run` drives it only with its arm.
//!
//! A real rig runs no simulator. Its scene is reset by whoever `present` names (see
//! [`Present`] and `crate::deployment::presenter`): the operator, whom temper asks and waits
//! for, or nobody (`fixed`). Its hard limits stay where the drivers enforce them: the fingers' `[closed, open]`
//! counts, and the Cyton's science §5.1 joint and gripper limits, mapped to counts by `arm`.

use serde::{Deserialize, Deserializer, Serialize, Serializer};
use temper_arm_driver::{ArmDynamixel, EgmArmConfig, Irb140Tool};
use temper_camera::{PcdReplayConfig, UdpConfig};
use temper_egm::StreamConfig;
use temper_gripper_driver::FingerCalibration;
use temper_protocol::s0_world::ObjectKind;
use temper_servo_bus::BusConfig;

use crate::experiment::{ExperimentKind, Invalid, RigSpec};

/// A real rig (`kind = "real"`): its gripper, arm and camera sections, and who presents its
/// scene.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RealRig {
    /// Rig id (letters, digits, `-`).
    pub id: String,
    /// Its gripper and the gripper's Dynamixel bus.
    pub gripper: RealGripper,
    /// Its arm: S0's Cyton on a Dynamixel bus (the arm driver's `dynamixel` section), or S1's
    /// IRB 140 over EGM (`kind = "abb-egm"`).
    #[serde(default)]
    pub arm: Option<RealArm>,
    /// Its camera source: `udp` (S1) or `pcd` (S0).
    pub camera: RealCamera,
    /// Who resets its scene: `"operator"` (default) or `"fixed"`.
    #[serde(default)]
    pub present: Option<Present>,
    /// The object on an S0 rig's table; its learners are the only ones it is leased to.
    #[serde(default)]
    pub object: Option<ObjectKind>,
    /// How long its drivers spin on a command before they block, µs (as on a sim rig).
    #[serde(default)]
    pub driver_spin_us: u64,
    /// The CPUs its processes run on (as on a sim rig).
    #[serde(default)]
    pub cpus: Vec<usize>,
    /// In a lab of several hosts (`[cluster]`): the host its devices are wired to, by its
    /// agent's name; its ports and recordings are paths on that host. None: this host.
    #[serde(default)]
    pub host: Option<String>,
}

/// A real rig's arm.
#[derive(Debug, Clone, PartialEq)]
pub enum RealArm {
    /// S0's Cyton on its Dynamixel bus: a `[rigs.arm]` without `kind`.
    Cyton(ArmDynamixel),
    /// S1's ABB IRB 140 over Externally Guided Motion: `kind = "abb-egm"`.
    AbbEgm(AbbEgmArm),
}

/// S1's IRB 140 over EGM (`[rigs.arm] kind = "abb-egm"`): the link, and the tool it carries.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct AbbEgmArm {
    /// Where temper listens for the controller: the address and port its UDPUC device sends
    /// to (README "Running on your robot": the RAPID side).
    pub bind: String,
    /// The controller's IP (or IP:port): only its datagrams are read.
    pub controller: String,
    /// How motions are streamed: `cycle_s` must be the RAPID module's `\SampleRate`, and
    /// `max_speed_deg_s`, `tolerance_deg`, `settle_s`, `no_feedback_cycles`, `ready_s` as the
    /// arm driver's defaults unless given.
    #[serde(default)]
    pub stream: StreamConfig,
    /// The tool point on the flange and the branch of every goal's axes.
    #[serde(default)]
    pub tool: Irb140Tool,
}

impl AbbEgmArm {
    /// The arm driver's `egm` section.
    pub fn egm(&self) -> EgmArmConfig {
        EgmArmConfig {
            bind: self.bind.clone(),
            controller: self.controller.clone(),
            stream: self.stream.clone(),
        }
    }
}

impl Serialize for RealArm {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            RealArm::Cyton(c) => c.serialize(s),
            RealArm::AbbEgm(a) => {
                #[derive(Serialize)]
                struct Tagged<'a> {
                    kind: &'static str,
                    #[serde(flatten)]
                    arm: &'a AbbEgmArm,
                }
                Tagged {
                    kind: "abb-egm",
                    arm: a,
                }
                .serialize(s)
            }
        }
    }
}

impl<'de> Deserialize<'de> for RealArm {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error as _;
        let mut table = toml::Table::deserialize(d)?;
        let kind = match table.remove("kind") {
            None => None,
            Some(toml::Value::String(k)) => Some(k),
            Some(other) => {
                return Err(D::Error::custom(format!(
                    "`arm.kind` = {other} is not a name: \"abb-egm\" for S1's IRB 140, none for S0's Cyton"
                )));
            }
        };
        match kind.as_deref() {
            None => ArmDynamixel::deserialize(table)
                .map(RealArm::Cyton)
                .map_err(D::Error::custom),
            Some("abb-egm") => AbbEgmArm::deserialize(table)
                .map(RealArm::AbbEgm)
                .map_err(|e| D::Error::custom(format!("`arm` (abb-egm): {e}"))),
            Some(other) => Err(D::Error::custom(format!(
                "`arm.kind` = {other:?} is not an arm temper drives: \"abb-egm\" (S1's ABB IRB 140 \
                 over EGM), or no `kind` for S0's Cyton on its Dynamixel bus"
            ))),
        }
    }
}

/// A real rig's gripper on its own Dynamixel bus.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RealGripper {
    /// The gripper driver's `dynamixel` bus: port, baud, protocol, control-table addresses,
    /// reply timeout, retries, settle. Fields left out take the driver's defaults (S1's MX-28
    /// bus, science §4.1: Protocol 1.0, 57,600 baud); S0's Cyton bus needs `baud = 1000000`.
    pub bus: BusConfig,
    /// S1 only: the ids of finger 1 (the nail finger) and finger 2; default `[1, 2]`.
    #[serde(default)]
    pub servo_ids: Option<[u8; 2]>,
    /// S1 only: each finger's `open`, `closed` (its hard limits, counts) and `close_load`;
    /// default science §4.1 Table II.
    #[serde(default)]
    pub fingers: Option<[FingerCalibration; 2]>,
    /// S1 only: counts per step; default 50 (science §4.2 Table I).
    #[serde(default)]
    pub step_counts: Option<u16>,
}

/// A real rig's camera: the camera actor's source for the rig's problem.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct RealCamera {
    /// S1: the smart camera's UDP link, the camera actor's `udp` section (`bind`, `trigger`,
    /// `answer_timeout_s`, `allow_from`).
    #[serde(default)]
    pub udp: Option<UdpConfig>,
    /// S0: recorded organized clouds replayed as depth frames, the camera actor's `pcd` section
    /// (`dir` or `files`, `fps`, `width`, `height`, `intrinsics`, `camera_pose`, `loop`).
    #[serde(default)]
    pub pcd: Option<PcdReplayConfig>,
}

/// Who puts a real rig's scene back before an S1 episode or an S0 trial.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Present {
    /// The operator: temper prints which rig needs what (the coin back under the fingers, the
    /// object back on the table), records the wait in `present.jsonl`, and goes on once the
    /// operator confirms (`touch <out>/present/<rig>`).
    #[default]
    Operator,
    /// Nobody: the scene is ready at once (a fixture puts the object back, or a bench test
    /// where the object stays put).
    Fixed,
}

/// Whether `path` (`["arm", "bus", "baud"]`) is written in `rig`.
fn written(rig: &toml::Table, path: &[&str]) -> bool {
    let mut at = rig;
    for (k, key) in path.iter().enumerate() {
        match at.get(*key) {
            Some(toml::Value::Table(t)) => at = t,
            Some(_) => return k + 1 == path.len(),
            None => return false,
        }
    }
    true
}

/// A real rig's bus settings that must be written, not defaulted: each port (a default
/// `/dev/ttyUSB0` may be another device), and the Cyton's baud rate (a bus section without it
/// takes S1's 57,600, and the Cyton's bus runs at 1,000,000, science §5.1). Checked on the rig's
/// table while it is read (see [`RigSpec`]'s `Deserialize`), where a field left out can still
/// be told from one written with its default value.
pub(crate) fn check_buses_written(id: &str, rig: &toml::Table) -> Result<(), Invalid> {
    let cyton = rig
        .get("arm")
        .and_then(toml::Value::as_table)
        .is_some_and(|a| !a.contains_key("kind"));
    let sections: &[&str] = if cyton {
        &["gripper", "arm"]
    } else {
        &["gripper"]
    };
    for section in sections.iter().copied().filter(|s| rig.contains_key(*s)) {
        if !written(rig, &[section, "bus", "port"]) {
            return Err(Invalid::rig(
                id,
                format!(
                    "write `{section}.bus.port`, the device of its adapter (e.g. \"/dev/ttyUSB0\")"
                ),
            ));
        }
        if cyton && !written(rig, &[section, "bus", "baud"]) {
            return Err(Invalid::rig(
                id,
                format!(
                    "write `{section}.bus.baud`: the Cyton's bus runs at 1,000,000 baud \
                     (science §5.1), and a bus section without `baud` would take S1's 57,600"
                ),
            ));
        }
    }
    Ok(())
}

/// What a real rig serves, from its sections.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RealProblem {
    /// S1: the two-finger gripper and the smart camera.
    Coin,
    /// S0: the Cyton arm, its gripper and a depth source.
    Graspability(ObjectKind),
}

impl RealRig {
    /// Its Cyton arm, if it is S0's Cyton rig.
    pub fn cyton(&self) -> Option<&ArmDynamixel> {
        match &self.arm {
            Some(RealArm::Cyton(c)) => Some(c),
            _ => None,
        }
    }

    /// Its IRB 140 over EGM, if it is S1's rig with its arm.
    pub fn abb_egm(&self) -> Option<&AbbEgmArm> {
        match &self.arm {
            Some(RealArm::AbbEgm(a)) => Some(a),
            _ => None,
        }
    }

    /// The object this rig holds for leases: S1's coin, or its S0 `object`.
    pub fn own_object(&self) -> Option<String> {
        match (self.cyton(), self.object) {
            (None, _) => Some("coin".into()),
            (Some(_), object) => object.map(|o| o.name().to_string()),
        }
    }

    /// Who presents this rig's scene (its `present`, default the operator).
    pub fn presenter(&self) -> Present {
        self.present.unwrap_or_default()
    }
}

fn port_is_a_path(id: &str, field: &str, port: &str) -> Result<(), Invalid> {
    if port.starts_with('/') && !port.ends_with('/') && !port.contains(char::is_whitespace) {
        Ok(())
    } else {
        Err(Invalid::rig(
            id,
            format!("`{field}` = {port:?} is not a device path (e.g. \"/dev/ttyUSB0\")"),
        ))
    }
}

/// Checks a real rig's sections for an experiment of `kinds` over S0 `objects`; returns what
/// it serves.
pub fn validate_real(
    rig: &RealRig,
    kinds: &[ExperimentKind],
    objects: &[ObjectKind],
) -> Result<RealProblem, Invalid> {
    let id = rig.id.as_str();
    let bus = |field: &str, b: &BusConfig| -> Result<(), Invalid> {
        b.validate()
            .map_err(|e| Invalid::rig(id, format!("`{field}`: {e}")))?;
        port_is_a_path(id, &format!("{field}.port"), &b.port)
    };
    bus("gripper.bus", &rig.gripper.bus)?;
    let problem = match rig.cyton() {
        None => {
            if let Some(egm) = rig.abb_egm() {
                validate_egm_arm(id, egm)?;
            }
            validate_coin_rig(rig)?
        }
        Some(arm) => {
            if let Some(p) = arm.problem() {
                return Err(Invalid::rig(id, format!("`arm`: {p}")));
            }
            port_is_a_path(id, "arm.bus.port", &arm.bus.port)?;
            if arm.bus.port == rig.gripper.bus.port {
                return Err(Invalid::rig(
                    id,
                    format!(
                        "`arm.bus.port` and `gripper.bus.port` are both {:?}: a serial port has \
                         one opener, so the arm and the gripper driver each need their own \
                         adapter (the gripper's servo 7 on a second bus)",
                        arm.bus.port
                    ),
                ));
            }
            validate_cyton_rig(rig, objects)?
        }
    };
    let serves = match problem {
        RealProblem::Coin => ExperimentKind::Coin,
        RealProblem::Graspability(_) => ExperimentKind::Graspability,
    };
    if let Some(other) = kinds.iter().find(|k| **k != serves) {
        let what = match serves {
            ExperimentKind::Coin => "S1's rig (it has no Cyton [rigs.arm])",
            ExperimentKind::Graspability => "S0's Cyton rig (it has a [rigs.arm])",
        };
        return Err(Invalid::rig_as_a_whole(
            id,
            format!(
                " is {what} and cannot run `{}`: a real rig is one robot; run the other kind on \
                 sim rigs in another experiment",
                kind_name(*other)
            ),
        ));
    }
    Ok(problem)
}

/// Why `temper run` cannot drive a rig of `rigs`, if one cannot be driven: a real S1 rig
/// without its arm (the ABB IRB 140, science §5.5) would have learners finding no arm driver,
/// so it is refused before anything starts (`temper rig check` still checks its gripper).
pub fn undrivable(rigs: &[RigSpec]) -> Option<String> {
    let rig = rigs.iter().find_map(|r| match r {
        RigSpec::Real(real) if real.arm.is_none() => Some(real),
        _ => None,
    })?;
    Some(format!(
        "rig {:?} is a real S1 rig without its arm: give it `[rigs.arm] kind = \"abb-egm\"` \
         (the IRB 140 over EGM, README \"Running on your robot\"). `temper rig check <file> \
         --rig {}` checks its gripper's bus",
        rig.id, rig.id
    ))
}

fn validate_egm_arm(id: &str, arm: &AbbEgmArm) -> Result<(), Invalid> {
    if let Some(p) = arm.egm().problem() {
        return Err(Invalid::rig(id, format!("`arm`: {p}")));
    }
    if let Some(p) = arm.tool.problem() {
        return Err(Invalid::rig(id, format!("`arm.tool`: {p}")));
    }
    Ok(())
}

fn kind_name(k: ExperimentKind) -> &'static str {
    match k {
        ExperimentKind::Coin => "coin",
        ExperimentKind::Graspability => "graspability",
    }
}

fn validate_coin_rig(rig: &RealRig) -> Result<RealProblem, Invalid> {
    let id = rig.id.as_str();
    let bad = |problem: &str| Err(Invalid::rig(id, problem));
    if rig.object.is_some() {
        return bad(
            "`object` names an S0 object; S1's rig (no Cyton [rigs.arm]) presents the coin",
        );
    }
    let driver = crate::deployment::real_rig::gripper_config(&rig.gripper, false);
    driver
        .validate()
        .map_err(|e| Invalid::rig(id, format!("`gripper`: {e}")))?;
    if rig.camera.pcd.is_some() {
        return bad(
            "`camera.pcd` is S0's depth replay; S1's gripper rig reads its smart camera \
             (`camera.udp`)",
        );
    }
    let Some(udp) = rig.camera.udp.as_ref() else {
        return bad("S1's gripper rig needs `camera.udp`: the smart camera's link");
    };
    let s = udp
        .validate()
        .map_err(|e| Invalid::rig(id, format!("`camera`: {e}")))?;
    if s.bind.port() == 0 && udp.trigger.is_none() {
        return Err(Invalid::rig(
            id,
            format!(
                "`camera.udp.bind` = {:?} picks a free port, but a pushing smart camera (no \
                 `trigger`) sends to a port it knows: give one",
                udp.bind
            ),
        ));
    }
    Ok(RealProblem::Coin)
}

fn validate_cyton_rig(rig: &RealRig, objects: &[ObjectKind]) -> Result<RealProblem, Invalid> {
    let id = rig.id.as_str();
    let gripper = &rig.gripper;
    for (set, field) in [
        (gripper.servo_ids.is_some(), "servo_ids"),
        (gripper.fingers.is_some(), "fingers"),
        (gripper.step_counts.is_some(), "step_counts"),
    ] {
        if set {
            return Err(Invalid::rig(
                id,
                format!(
                    "`gripper.{field}` is for S1's two-finger gripper; the Cyton's gripper is \
                     servo 7 within science §5.3's limits"
                ),
            ));
        }
    }
    let object = rig.object.ok_or_else(|| {
        Invalid::rig(
            id,
            "S0's Cyton rig needs `object` (\"cube\", \"pin\" or \"ball\"): the one on its \
             table, the only one its learners are leased for",
        )
    })?;
    if !objects.contains(&object) {
        return Err(Invalid::rig(
            id,
            format!(
                "`object` = {:?} is not among [graspability] `objects`: no run would ever lease \
                 this rig",
                object.name()
            ),
        ));
    }
    if rig.camera.udp.is_some() {
        return Err(Invalid::rig(
            id,
            "`camera.udp` is S1's smart camera; S0's Cyton rig replays depth frames \
             (`camera.pcd`)",
        ));
    }
    let pcd = rig.camera.pcd.as_ref().ok_or_else(|| {
        Invalid::rig(
            id,
            "S0's Cyton rig needs `camera.pcd`: the depth frames it replays",
        )
    })?;
    // Everything but the folder listing, which waits for the start (a report of a finished
    // run must not need the recordings): one stand-in file for the one source given.
    let mut shape = pcd.clone();
    match (&pcd.dir, pcd.files.is_empty()) {
        (Some(_), true) | (None, false) => {
            shape.dir = None;
            shape.files = vec!["(listed at start)".into()];
        }
        _ => {
            return Err(Invalid::rig(
                id,
                "`camera.pcd` needs exactly one of `files` (a list) and `dir` (a folder)",
            ));
        }
    }
    shape
        .validate()
        .map_err(|e| Invalid::rig(id, format!("`camera`: {e}")))?;
    Ok(RealProblem::Graspability(object))
}

#[cfg(test)]
mod tests;
