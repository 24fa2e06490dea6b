//! What a real rig's sections become: each device actor's configuration (the drivers on their
//! Dynamixel backends with the rig's buses, the camera on the rig's source, no simulator), and
//! the buses `temper rig check` checks. Pure functions of the experiment: no I/O.

use temper_arm_driver::ArmDynamixel;
use temper_gripper_driver::{BackendKind, GripperModel};
use temper_protocol::control::ActorKind;

use crate::experiment::real_rig::{RealGripper, RealRig};
use crate::experiment::{RigSpec, Timeouts};
use crate::tools::rig_check::BusCheckConfig;

/// The gripper driver's configuration for a real rig's `gripper`: its Dynamixel backend on the
/// rig's bus; S1's two fingers with their ids, calibration (the hard limits) and step, or
/// (`cyton`) S0's Cyton gripper. Timeouts are the driver's defaults.
pub fn gripper_config(g: &RealGripper, cyton: bool) -> temper_gripper_driver::Config {
    let d = temper_gripper_driver::Config::default();
    temper_gripper_driver::Config {
        model: if cyton {
            GripperModel::Cyton
        } else {
            GripperModel::TwoFinger
        },
        backend: BackendKind::Dynamixel,
        dynamixel: g.bus.clone(),
        fingers: g.fingers.unwrap_or(d.fingers),
        servo_ids: g.servo_ids.unwrap_or(d.servo_ids),
        step_counts: g.step_counts.unwrap_or(d.step_counts),
        ..d
    }
}

/// The arm driver's configuration for a real S0 rig's `arm`: the Cyton on its Dynamixel bus,
/// within science §5.1's joint limits (the driver refuses a goal outside them before any byte).
pub fn arm_config(arm: &ArmDynamixel) -> temper_arm_driver::Config {
    temper_arm_driver::Config {
        mode: temper_arm_driver::Mode::Graspability,
        backend: temper_arm_driver::Backend::Dynamixel,
        dynamixel: arm.clone(),
        ..Default::default()
    }
}

/// A real S1 rig's device actors: the gripper driver, the arm driver on its IRB 140 over EGM
/// (README "Running on your robot"; a rig without its arm starts none, and `temper run`
/// refuses it), and the smart camera's link.
pub fn coin_device_configs(
    rig: &RealRig,
    t: &Timeouts,
) -> anyhow::Result<Vec<(ActorKind, String)>> {
    let gripper = temper_gripper_driver::Config {
        connect_timeout_s: t.connect_s,
        reply_timeout_s: t.reply_s,
        ..gripper_config(&rig.gripper, false)
    };
    let camera = temper_camera::Config {
        udp: rig.camera.udp.clone().unwrap_or_default(),
        depth: None,
        pcd: None,
    };
    let mut actors = vec![(ActorKind::GripperDriver, serde_json::to_string(&gripper)?)];
    if let Some(egm) = rig.abb_egm() {
        let arm = temper_arm_driver::Config {
            backend: temper_arm_driver::Backend::AbbEgm,
            egm: egm.egm(),
            tool: egm.tool,
            connect_timeout_s: t.connect_s,
            reply_timeout_s: t.reply_s,
            ..Default::default()
        };
        actors.push((ActorKind::ArmDriver, serde_json::to_string(&arm)?));
    }
    actors.push((ActorKind::Camera, serde_json::to_string(&camera)?));
    Ok(actors)
}

/// A real S0 rig's device actors: the Cyton's gripper and arm drivers on their Dynamixel
/// buses, and the camera replaying the rig's PCD recordings (perception and grasp planning
/// follow, as on a sim rig).
pub fn s0_device_configs(rig: &RealRig, t: &Timeouts) -> anyhow::Result<Vec<(ActorKind, String)>> {
    let Some(arm) = rig.cyton() else {
        anyhow::bail!(
            "rig {:?} has no Cyton [rigs.arm]: it is not an S0 rig",
            rig.id
        );
    };
    let gripper = temper_gripper_driver::Config {
        connect_timeout_s: t.connect_s,
        reply_timeout_s: t.reply_s,
        ..gripper_config(&rig.gripper, true)
    };
    let arm = temper_arm_driver::Config {
        connect_timeout_s: t.connect_s,
        reply_timeout_s: t.reply_s,
        ..arm_config(arm)
    };
    let camera = temper_camera::Config {
        udp: Default::default(),
        depth: None,
        pcd: rig.camera.pcd.clone(),
    };
    Ok(vec![
        (ActorKind::GripperDriver, serde_json::to_string(&gripper)?),
        (ActorKind::ArmDriver, serde_json::to_string(&arm)?),
        (ActorKind::Camera, serde_json::to_string(&camera)?),
    ])
}

/// The buses of a real rig, each with what `temper rig check` checks on it: S1's gripper bus
/// (both fingers within `[closed, open]`); S0's arm bus (joints within science §5.1's limits) and
/// the gripper's bus (servo 7). Named `gripper` and `arm`.
pub fn bus_checks(rig: &RealRig) -> anyhow::Result<Vec<(&'static str, BusCheckConfig)>> {
    let gripper = BusCheckConfig::gripper(&gripper_config(&rig.gripper, rig.cyton().is_some()));
    let Some(arm) = rig.cyton() else {
        return Ok(vec![("gripper", gripper)]);
    };
    let mut joints =
        BusCheckConfig::cyton(arm).map_err(|e| anyhow::anyhow!("rig {:?}: {e}", rig.id))?;
    // The gripper's servo is on its own bus (see `real_rig::validate_real`).
    joints
        .servos
        .retain(|s| !gripper.servos.iter().any(|g| g.id == s.id));
    Ok(vec![("arm", joints), ("gripper", gripper)])
}

/// The buses `temper rig check EXPERIMENT --rig ID [--bus NAME]` checks: those of the real rig
/// `id` of `exp`, or only the one named `bus` (`gripper` or `arm`).
pub fn experiment_bus_checks(
    exp: &crate::experiment::Experiment,
    id: &str,
    bus: Option<&str>,
) -> anyhow::Result<Vec<(&'static str, BusCheckConfig)>> {
    let Some(rig) = exp.rigs.iter().find(|r| r.id() == id) else {
        let ids: Vec<&str> = exp.rigs.iter().map(RigSpec::id).collect();
        anyhow::bail!(
            "experiment {:?} has no rig {id:?}; its rigs: {}",
            exp.name,
            ids.join(", ")
        );
    };
    let RigSpec::Real(rig) = rig else {
        anyhow::bail!(
            "rig {id:?} is a sim rig: it has no bus of its own (check an emulated bus with a bus \
             file and --port)"
        );
    };
    let all = bus_checks(rig)?;
    let Some(name) = bus else {
        return Ok(all);
    };
    let names: Vec<&str> = all.iter().map(|(n, _)| *n).collect();
    let picked: Vec<_> = all.into_iter().filter(|(n, _)| *n == name).collect();
    // S1's arm is no bus: `--bus arm` checks it over EGM (`rig_check::arm_check_from`).
    if picked.is_empty() && !(name == "arm" && rig.abb_egm().is_some()) {
        anyhow::bail!(
            "rig {id:?} has no bus {name:?}; its buses: {}",
            names.join(", ")
        );
    }
    Ok(picked)
}
