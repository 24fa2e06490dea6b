//! A real rig in the experiment file (`[[rigs]] kind = "real"`, issue 6): its gripper, arm and
//! camera sections, the object it presents and who presents it.
//!
//! Each section *is* the configuration its actor already reads, so a lab learns one format:
//! `gripper.bus` is the gripper driver's `dynamixel` bus, `arm` the arm driver's `dynamixel`
//! section (the Cyton's bus, joint ids and count mapping), `camera.udp` and `camera.pcd` the
//! camera actor's `udp` and `pcd` sources. What the rig serves follows from its sections: a rig
//! with an `arm` is S0's Cyton rig (`graspability`), one without is S1's gripper rig (`coin`).
//!
//! A real rig runs no simulator. Its scene is reset by whoever `present` names (see
//! [`Present`] and `crate::presenter`): the operator, whom temper asks and waits for, or nobody
//! (`fixed`). Its hard limits stay where the drivers enforce them: the fingers' `[closed, open]`
//! counts, and the Cyton's SPEC §5 joint and gripper limits, mapped to counts by `arm`.

use serde::{Deserialize, Serialize};
use temper_camera::{PcdReplayConfig, UdpConfig};
use temper_gripper_driver::FingerCalibration;
use temper_protocol::s0_world::ObjectKind;
use temper_servo_bus::BusConfig;

use crate::experiment::{ExperimentKind, RigSpec};

/// A real rig's gripper on its own Dynamixel bus.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RealGripper {
    /// The gripper driver's `dynamixel` bus: port, baud, protocol, control-table addresses,
    /// reply timeout, retries, settle. Fields left out take the driver's defaults (S1's MX-28
    /// bus, SPEC §4: Protocol 1.0, 57,600 baud); S0's Cyton bus needs `baud = 1000000`.
    pub bus: BusConfig,
    /// S1 only: the ids of finger 1 (the nail finger) and finger 2; default `[1, 2]`.
    #[serde(default)]
    pub servo_ids: Option<[u8; 2]>,
    /// S1 only: each finger's `open`, `closed` (its hard limits, counts) and `close_load`;
    /// default SPEC §4 Table II.
    #[serde(default)]
    pub fingers: Option<[FingerCalibration; 2]>,
    /// S1 only: counts per step; default 50 (SPEC §4 Table I).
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

/// The fields only a sim rig has: on a real rig each is an error naming it.
pub const SIM_ONLY: [&str; 8] = [
    "camera_bind",
    "smart_camera_bind",
    "smart_camera_mode",
    "smart_camera_cycle_s",
    "realtime",
    "timing_scale",
    "servo_bus",
    "fault",
];

/// The fields only a real rig has: on a sim rig each is an error naming it.
pub const REAL_ONLY: [&str; 5] = ["gripper", "arm", "camera", "present", "object"];

/// Why `key`, written on a rig of the other kind, does not belong there.
fn misplaced(id: &str, key: &str, real: bool) -> String {
    if real {
        let why = match key {
            "servo_bus" => {
                "a real rig's drivers always use their Dynamixel backend on `gripper.bus`"
            }
            "realtime" | "timing_scale" => "a real rig runs at the robot's own pace",
            "camera_bind" | "smart_camera_bind" | "smart_camera_mode" | "smart_camera_cycle_s" => {
                "a real rig's smart camera is set in its [rigs.camera.udp] section"
            }
            _ => "it rehearses a fault on the simulator",
        };
        format!("rig {id:?}: `{key}` is a sim rig's field and a real rig has no simulator: {why}")
    } else {
        format!(
            "rig {id:?}: `{key}` is a real rig's field; a sim rig (`kind = \"sim\"`) takes its \
             devices from the simulator"
        )
    }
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
/// takes S1's 57,600, and the Cyton's bus runs at 1,000,000, SPEC §5).
fn check_buses_written(id: &str, rig: &toml::Table) -> Result<(), String> {
    let cyton = rig.contains_key("arm");
    for section in ["gripper", "arm"]
        .into_iter()
        .filter(|s| rig.contains_key(*s))
    {
        if !written(rig, &[section, "bus", "port"]) {
            return Err(format!(
                "rig {id:?}: write `{section}.bus.port`, the device of its adapter (e.g. \
                 \"/dev/ttyUSB0\")"
            ));
        }
        if cyton && !written(rig, &[section, "bus", "baud"]) {
            return Err(format!(
                "rig {id:?}: write `{section}.bus.baud`: the Cyton's bus runs at 1,000,000 baud \
                 (SPEC §5), and a bus section without `baud` would take S1's 57,600"
            ));
        }
    }
    Ok(())
}

/// Checks the written keys of each `[[rigs]]` entry of `text` (already parsed once, so it is
/// valid TOML): a field of the other kind of rig is an error naming it, and so is a real rig's
/// port or Cyton baud rate left to its default. Done on the text because a field at its
/// default cannot be told from a missing one after parsing.
pub fn check_written_fields(text: &str) -> Result<(), String> {
    let Ok(table) = text.parse::<toml::Table>() else {
        return Ok(()); // the typed parse reports it
    };
    let Some(rigs) = table.get("rigs").and_then(toml::Value::as_array) else {
        return Ok(());
    };
    for rig in rigs.iter().filter_map(toml::Value::as_table) {
        let id = rig.get("id").and_then(toml::Value::as_str).unwrap_or("?");
        let real = rig.get("kind").and_then(toml::Value::as_str) == Some("real");
        let wrong: &[&str] = if real { &SIM_ONLY } else { &REAL_ONLY };
        if let Some(key) = wrong.iter().find(|k| rig.contains_key(**k)) {
            return Err(misplaced(id, key, real));
        }
        if real {
            check_buses_written(id, rig)?;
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

impl RigSpec {
    /// The object this rig holds for leases: a real rig's own (S1's coin, or its S0 `object`);
    /// None for a sim rig, which swaps objects.
    pub fn own_object(&self) -> Option<String> {
        match (self.kind, self.arm.is_some(), self.object) {
            (crate::experiment::RigKind::Sim, ..) => None,
            (_, false, _) => Some("coin".into()),
            (_, true, object) => object.map(|o| o.name().to_string()),
        }
    }

    /// Who presents this rig's scene (a real rig's `present`, default the operator).
    pub fn presenter(&self) -> Present {
        self.present.unwrap_or_default()
    }
}

fn port_is_a_path(id: &str, field: &str, port: &str) -> Result<(), String> {
    if port.starts_with('/') && !port.ends_with('/') && !port.contains(char::is_whitespace) {
        Ok(())
    } else {
        Err(format!(
            "rig {id:?}: `{field}` = {port:?} is not a device path (e.g. \"/dev/ttyUSB0\")"
        ))
    }
}

/// Checks a real rig's sections for an experiment of `kinds` over S0 `objects`; returns what
/// it serves.
pub fn validate_real(
    rig: &RigSpec,
    kinds: &[ExperimentKind],
    objects: &[ObjectKind],
) -> Result<RealProblem, String> {
    let id = rig.id.as_str();
    let gripper = rig.gripper.as_ref().ok_or_else(|| {
        format!("rig {id:?}: a real rig needs a [rigs.gripper] section with its Dynamixel `bus`")
    })?;
    let bus = |field: &str, b: &BusConfig| -> Result<(), String> {
        b.validate()
            .map_err(|e| format!("rig {id:?}: `{field}`: {e}"))?;
        port_is_a_path(id, &format!("{field}.port"), &b.port)
    };
    bus("gripper.bus", &gripper.bus)?;
    let camera = rig.camera.as_ref().ok_or_else(|| {
        format!(
            "rig {id:?}: a real rig needs a [rigs.camera] section: `udp` (S1's smart camera) or \
             `pcd` (S0's depth replay)"
        )
    })?;
    let problem = match &rig.arm {
        None => validate_coin_rig(rig, gripper, camera)?,
        Some(arm) => {
            if let Some(p) = arm.problem() {
                return Err(format!("rig {id:?}: `arm`: {p}"));
            }
            port_is_a_path(id, "arm.bus.port", &arm.bus.port)?;
            if arm.bus.port == gripper.bus.port {
                return Err(format!(
                    "rig {id:?}: `arm.bus.port` and `gripper.bus.port` are both {:?}: a serial \
                     port has one opener, so the arm and the gripper driver each need their own \
                     adapter (the gripper's servo 7 on a second bus)",
                    arm.bus.port
                ));
            }
            validate_cyton_rig(rig, gripper, camera, objects)?
        }
    };
    let serves = match problem {
        RealProblem::Coin => ExperimentKind::Coin,
        RealProblem::Graspability(_) => ExperimentKind::Graspability,
    };
    if let Some(other) = kinds.iter().find(|k| **k != serves) {
        let what = match serves {
            ExperimentKind::Coin => "S1's gripper rig (it has no [rigs.arm])",
            ExperimentKind::Graspability => "S0's Cyton rig (it has a [rigs.arm])",
        };
        return Err(format!(
            "rig {id:?} is {what} and cannot run `{}`: a real rig is one robot; run the other \
             kind on sim rigs in another experiment",
            kind_name(*other)
        ));
    }
    Ok(problem)
}

/// Why `temper run` cannot drive a rig of `rigs`, if one cannot be driven: S1's arm (the ABB
/// IRB 140, SPEC §5) has no backend in temper, so a real S1 rig is refused before anything
/// starts, not left to fail its self-test (`temper rig check` still checks its gripper).
pub fn undrivable(rigs: &[RigSpec]) -> Option<String> {
    let rig = rigs
        .iter()
        .find(|r| r.kind == crate::experiment::RigKind::Real && r.arm.is_none())?;
    Some(format!(
        "rig {:?} is a real S1 rig, and temper has no backend for S1's arm (the ABB IRB 140): \
         its learners would find no arm driver. `temper rig check <file> --rig {}` checks its \
         gripper's bus; run the coin experiment on sim rigs",
        rig.id, rig.id
    ))
}

fn kind_name(k: ExperimentKind) -> &'static str {
    match k {
        ExperimentKind::Coin => "coin",
        ExperimentKind::Graspability => "graspability",
    }
}

fn validate_coin_rig(
    rig: &RigSpec,
    gripper: &RealGripper,
    camera: &RealCamera,
) -> Result<RealProblem, String> {
    let id = rig.id.as_str();
    if rig.object.is_some() {
        return Err(format!(
            "rig {id:?}: `object` names an S0 object; S1's gripper rig (no [rigs.arm]) presents \
             the coin"
        ));
    }
    let driver = crate::real_rig_deploy::gripper_config(gripper, false);
    driver
        .validate()
        .map_err(|e| format!("rig {id:?}: `gripper`: {e}"))?;
    if camera.pcd.is_some() {
        return Err(format!(
            "rig {id:?}: `camera.pcd` is S0's depth replay; S1's gripper rig reads its smart \
             camera (`camera.udp`)"
        ));
    }
    let udp = camera.udp.as_ref().ok_or_else(|| {
        format!("rig {id:?}: S1's gripper rig needs `camera.udp`: the smart camera's link")
    })?;
    let s = udp
        .validate()
        .map_err(|e| format!("rig {id:?}: `camera`: {e}"))?;
    if s.bind.port() == 0 && udp.trigger.is_none() {
        return Err(format!(
            "rig {id:?}: `camera.udp.bind` = {:?} picks a free port, but a pushing smart camera \
             (no `trigger`) sends to a port it knows: give one",
            udp.bind
        ));
    }
    Ok(RealProblem::Coin)
}

fn validate_cyton_rig(
    rig: &RigSpec,
    gripper: &RealGripper,
    camera: &RealCamera,
    objects: &[ObjectKind],
) -> Result<RealProblem, String> {
    let id = rig.id.as_str();
    for (set, field) in [
        (gripper.servo_ids.is_some(), "servo_ids"),
        (gripper.fingers.is_some(), "fingers"),
        (gripper.step_counts.is_some(), "step_counts"),
    ] {
        if set {
            return Err(format!(
                "rig {id:?}: `gripper.{field}` is for S1's two-finger gripper; the Cyton's \
                 gripper is servo 7 within SPEC §5's limits"
            ));
        }
    }
    let object = rig.object.ok_or_else(|| {
        format!(
            "rig {id:?}: S0's Cyton rig needs `object` (\"cube\", \"pin\" or \"ball\"): the one \
             on its table, the only one its learners are leased for"
        )
    })?;
    if !objects.contains(&object) {
        return Err(format!(
            "rig {id:?}: `object` = {:?} is not among [graspability] `objects`: no run would \
             ever lease this rig",
            object.name()
        ));
    }
    if camera.udp.is_some() {
        return Err(format!(
            "rig {id:?}: `camera.udp` is S1's smart camera; S0's Cyton rig replays depth frames \
             (`camera.pcd`)"
        ));
    }
    let pcd = camera.pcd.as_ref().ok_or_else(|| {
        format!("rig {id:?}: S0's Cyton rig needs `camera.pcd`: the depth frames it replays")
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
            return Err(format!(
                "rig {id:?}: `camera.pcd` needs exactly one of `files` (a list) and `dir` (a \
                 folder)"
            ));
        }
    }
    shape
        .validate()
        .map_err(|e| format!("rig {id:?}: `camera`: {e}"))?;
    Ok(RealProblem::Graspability(object))
}

#[cfg(test)]
#[path = "real_rig_tests.rs"]
mod tests;
