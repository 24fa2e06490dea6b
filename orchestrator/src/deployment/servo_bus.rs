//! Sim rigs whose drivers speak Dynamixel to the simulator (`servo_bus = "emulated-dynamixel"`
//! in a rig's section): the simulator serves its servos on a pseudo-terminal and writes the
//! terminal's path into a link file; the gripper driver, started once the link is there, gets
//! that path as its Dynamixel port. The bytes on that terminal are the ones a USB2Dynamixel
//! adapter carries to a real gripper.
//!
//! S0: the Cyton's joints 0–6 and gripper 7 are one 1 Mbps bus (science §5.1), driven by two
//! processes, the arm driver and the gripper driver. A pseudo-terminal has one opener, so the
//! simulator gives the bus one port per driver, each with its own link file, as a lab would
//! wire two USB2Dynamixel adapters onto the one chain: `<instance>.pty` for the gripper driver,
//! `<instance>-arm.pty` for the arm driver. Both sides get the same joint mapping (counts at
//! 0 rad, counts per radian) from here.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use serde_json::{Value, json};

use crate::experiment::ExperimentKind;

/// \[I\] The Cyton's joint mapping on both ends of the emulated bus: the count at 0 rad.
const JOINT_ZERO_COUNT: u16 = 2048;
/// \[I\] Counts per radian (MX series: 4096 per turn).
const JOINT_COUNTS_PER_RAD: f64 = 4096.0 / std::f64::consts::TAU;

/// The emulated bus of one rig instance.
#[derive(Debug, Clone)]
pub struct EmulatedBus {
    link: PathBuf,
    /// S0: the arm driver's port onto the Cyton bus.
    arm_link: Option<PathBuf>,
    /// S0: the Cyton's bus (joints 0–6, gripper 7; 1 Mbps); S1: the two finger servos.
    cyton: bool,
}

fn object(json: &str, what: &str) -> anyhow::Result<Value> {
    let v: Value = serde_json::from_str(json)?;
    if !v.is_object() {
        anyhow::bail!("the {what} configuration is not a JSON object");
    }
    Ok(v)
}

impl EmulatedBus {
    /// The bus of rig instance `instance` of a `kind` stage, its link file in `out/buses/`.
    pub fn new(out: &Path, instance: &str, kind: ExperimentKind) -> anyhow::Result<Self> {
        let dir = std::path::absolute(out.join("buses"))?;
        std::fs::create_dir_all(&dir)?;
        let link = dir.join(format!("{instance}.pty"));
        let cyton = kind == ExperimentKind::Graspability;
        let arm_link = cyton.then(|| dir.join(format!("{instance}-arm.pty")));
        // A link left by an earlier start would point at a terminal that is gone.
        for l in std::iter::once(&link).chain(&arm_link) {
            let _ = std::fs::remove_file(l);
        }
        Ok(Self {
            link,
            arm_link,
            cyton,
        })
    }

    /// The simulator's configuration with its emulated servo bus switched on.
    pub fn simulator_config(&self, json: &str) -> anyhow::Result<String> {
        let mut v = object(json, "simulator")?;
        let bus = if self.cyton {
            json!({
                "cyton_gripper": true,
                "cyton_pty_link": self.link,
                "cyton_arm": {
                    "pty_link": self.arm_link,
                    "zero_count": JOINT_ZERO_COUNT,
                    "counts_per_rad": JOINT_COUNTS_PER_RAD,
                },
            })
        } else {
            json!({ "pty_link": self.link })
        };
        v["servo_bus"] = bus;
        Ok(v.to_string())
    }

    /// Waits up to `limit` for the simulator to write the (gripper driver's) terminal's
    /// path; returns it.
    pub fn wait_for_port(&self, limit: Duration) -> anyhow::Result<String> {
        wait_for(&self.link, limit)
    }

    /// The gripper driver's configuration with its Dynamixel backend on `port`: Protocol 1.0 at the
    /// bus's rate (S1: 57,600, science §4.1; the Cyton: 1 Mbps, science §5.1), the emulator's clock
    /// register for device time.
    pub fn gripper_config(&self, json: &str, port: &str) -> anyhow::Result<String> {
        let mut v = object(json, "gripper driver")?;
        v["backend"] = json!("dynamixel");
        v["dynamixel"] = json!({
            "port": port,
            "baud": if self.cyton { 1_000_000 } else { 57_600 },
            "protocol": 1,
            "addresses": { "clock": 248 },
            "reply_timeout_ms": 50,
            "retries": 1,
        });
        Ok(v.to_string())
    }

    /// The arm driver's configuration: for S0, its Dynamixel backend on its own port onto
    /// the Cyton bus (waiting up to `limit` for the simulator to write it); S1's arm has no
    /// Dynamixel bus and keeps its configuration.
    pub fn arm_config(&self, json: &str, limit: Duration) -> anyhow::Result<String> {
        let Some(link) = &self.arm_link else {
            return Ok(json.to_string());
        };
        let port = wait_for(link, limit)?;
        let mut v = object(json, "arm driver")?;
        v["backend"] = json!("dynamixel");
        v["dynamixel"] = json!({
            "bus": {
                "port": port,
                "baud": 1_000_000,
                "protocol": 1,
                "addresses": { "clock": 248 },
                "reply_timeout_ms": 50,
                "retries": 1,
            },
            "zero_count": JOINT_ZERO_COUNT,
            "counts_per_rad": JOINT_COUNTS_PER_RAD,
        });
        Ok(v.to_string())
    }
}

/// Waits up to `limit` for `link` to hold a whole line; returns it.
fn wait_for(link: &Path, limit: Duration) -> anyhow::Result<String> {
    let start = Instant::now();
    loop {
        if let Ok(text) = std::fs::read_to_string(link)
            && text.ends_with('\n')
        {
            return Ok(text.trim().to_string());
        }
        if start.elapsed() > limit {
            anyhow::bail!(
                "the simulator wrote no servo-bus path to {} within {limit:?}",
                link.display()
            );
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_simulator_serves_the_bus_and_the_driver_gets_its_port() {
        let out = std::env::temp_dir().join(format!("temper-bus-{}", std::process::id()));
        let bus = EmulatedBus::new(&out, "rig0-r1", ExperimentKind::Coin).unwrap();
        let sim: Value =
            serde_json::from_str(&bus.simulator_config(r#"{"realtime":false}"#).unwrap()).unwrap();
        assert!(
            sim["servo_bus"]["pty_link"]
                .as_str()
                .unwrap()
                .ends_with("rig0-r1.pty")
        );
        assert!(bus.wait_for_port(Duration::from_millis(20)).is_err());
        std::fs::write(out.join("buses/rig0-r1.pty"), "/dev/pts/9\n").unwrap();
        let port = bus.wait_for_port(Duration::from_secs(1)).unwrap();
        let g: Value = serde_json::from_str(
            &bus.gripper_config(r#"{"model":"two-finger"}"#, &port)
                .unwrap(),
        )
        .unwrap();
        assert_eq!(g["backend"], "dynamixel");
        assert_eq!(g["dynamixel"]["port"], "/dev/pts/9");
        assert_eq!(g["dynamixel"]["baud"], 57_600);
        assert!(bus.gripper_config("[1]", &port).is_err());
        // S1's arm has no Dynamixel bus.
        let arm = r#"{"mode":"coin"}"#;
        assert_eq!(bus.arm_config(arm, Duration::ZERO).unwrap(), arm);
        std::fs::remove_dir_all(&out).unwrap();
    }

    #[test]
    fn an_s0_rig_gives_each_driver_its_port_onto_the_cyton_bus() {
        let out = std::env::temp_dir().join(format!("temper-bus-s0-{}", std::process::id()));
        let bus = EmulatedBus::new(&out, "rig0", ExperimentKind::Graspability).unwrap();
        let limit = Duration::from_secs(1);
        let sim: temper_simulator::Config =
            serde_json::from_str(&bus.simulator_config(r#"{"realtime":false}"#).unwrap()).unwrap();
        assert_eq!(sim.validate(), Ok(()));
        let sb = sim.servo_bus.unwrap();
        let arm_sim = sb.cyton_arm.clone().unwrap();
        assert!(sb.cyton_gripper);
        assert!(sb.cyton_pty_link.unwrap().ends_with("rig0.pty"));
        assert!(arm_sim.pty_link.clone().unwrap().ends_with("rig0-arm.pty"));
        assert!(
            bus.arm_config("{}", Duration::from_millis(20)).is_err(),
            "no arm port yet"
        );
        std::fs::write(out.join("buses/rig0.pty"), "/dev/pts/8\n").unwrap();
        std::fs::write(out.join("buses/rig0-arm.pty"), "/dev/pts/9\n").unwrap();
        let arm: temper_arm_driver::Config =
            serde_json::from_str(&bus.arm_config(r#"{"mode":"graspability"}"#, limit).unwrap())
                .unwrap();
        let s = arm.validate().unwrap();
        assert_eq!(s.backend, temper_arm_driver::Backend::Dynamixel);
        assert_eq!(
            (s.dynamixel.bus.port.as_str(), s.dynamixel.bus.baud),
            ("/dev/pts/9", 1_000_000)
        );
        // Both ends map joints to counts alike.
        assert_eq!(
            (s.dynamixel.zero_count, s.dynamixel.counts_per_rad),
            (arm_sim.zero_count, arm_sim.counts_per_rad)
        );
        let port = bus.wait_for_port(limit).unwrap();
        let g: Value =
            serde_json::from_str(&bus.gripper_config(r#"{"model":"cyton"}"#, &port).unwrap())
                .unwrap();
        assert_eq!(g["dynamixel"]["port"], "/dev/pts/8");
        assert_eq!(g["dynamixel"]["baud"], 1_000_000);
        std::fs::remove_dir_all(&out).unwrap();
    }
}
