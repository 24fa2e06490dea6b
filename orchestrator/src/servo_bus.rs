//! Sim rigs whose drivers speak Dynamixel to the simulator (`servo_bus = "emulated-dynamixel"`
//! in a rig's section): the simulator serves its servos on a pseudo-terminal and writes the
//! terminal's path into a link file; the gripper driver, started once the link is there, gets
//! that path as its Dynamixel port. The bytes on that terminal are the ones a USB2Dynamixel
//! adapter carries to a real gripper.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use serde_json::{Value, json};

use crate::experiment::ExperimentKind;

/// The emulated bus of one rig instance.
#[derive(Debug, Clone)]
pub struct EmulatedBus {
    link: PathBuf,
    /// S0: the Cyton gripper's servo 7 (on a 1 Mbps bus); S1: the two finger servos.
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
        // A link left by an earlier start would point at a terminal that is gone.
        let _ = std::fs::remove_file(&link);
        Ok(Self {
            link,
            cyton: kind == ExperimentKind::Graspability,
        })
    }

    /// The simulator's configuration with its emulated servo bus switched on.
    pub fn simulator_config(&self, json: &str) -> anyhow::Result<String> {
        let mut v = object(json, "simulator")?;
        let bus = if self.cyton {
            json!({ "cyton_gripper": true, "cyton_pty_link": self.link })
        } else {
            json!({ "pty_link": self.link })
        };
        v["servo_bus"] = bus;
        Ok(v.to_string())
    }

    /// Waits up to `limit` for the simulator to write the terminal's path; returns it.
    pub fn wait_for_port(&self, limit: Duration) -> anyhow::Result<String> {
        let start = Instant::now();
        loop {
            if let Ok(text) = std::fs::read_to_string(&self.link)
                && text.ends_with('\n')
            {
                return Ok(text.trim().to_string());
            }
            if start.elapsed() > limit {
                anyhow::bail!(
                    "the simulator wrote no servo-bus path to {} within {limit:?}",
                    self.link.display()
                );
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    /// The gripper driver's configuration with its Dynamixel backend on `port`: Protocol 1.0
    /// at the bus's SPEC rate (S1 §4: 57,600; the Cyton §5: 1 Mbps), the emulator's clock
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
        std::fs::remove_dir_all(&out).unwrap();
    }
}
