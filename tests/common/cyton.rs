//! An emulated Cyton as a real S0 rig's robot: the simulator serves the Cyton's servos as
//! Dynamixel servos on two pseudo-terminals (the arm driver's port and the gripper driver's,
//! as two USB2Dynamixel adapters on one chain), and a recorded depth frame of the pin is the
//! rig's camera. The test's own process reads the servos back over the gripper's port.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use super::{HandRig, run, temper};

/// The robot: its simulator (and the camera a recording was made with), its two ports and
/// the folder of its recording.
pub struct Cyton {
    /// The simulator and camera, in a domain of their own.
    pub robot: HandRig,
    /// The arm driver's port.
    pub arm: String,
    /// The gripper driver's port.
    pub gripper: String,
    /// The recorded frame's folder.
    pub recordings: PathBuf,
}

/// Waits for a link file the simulator writes once its bus serves; returns the pty path.
fn pty(link: &Path) -> String {
    let start = Instant::now();
    loop {
        if let Ok(text) = std::fs::read_to_string(link)
            && text.ends_with('\n')
        {
            return text.trim().to_string();
        }
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "no pty link at {}",
            link.display()
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

impl Cyton {
    /// Starts the robot (domain tag `tag`), and records a frame of the pin into
    /// `recordings`.
    pub fn start(dir: &Path, tag: &str, recordings: &Path) -> Self {
        let (arm_link, gripper_link) = (dir.join("arm.pty"), dir.join("gripper.pty"));
        let sim = serde_json::json!({ "servo_bus": {
            "cyton_gripper": true,
            "cyton_pty_link": gripper_link,
            "cyton_arm": { "pty_link": arm_link },
        }})
        .to_string();
        let robot = HandRig::start(
            tag,
            &[
                ("simulator", &sim),
                ("camera", r#"{"depth":{"width":320,"height":240}}"#),
            ],
        );
        std::fs::create_dir_all(recordings).unwrap();
        let mut cmd = temper();
        cmd.args([
            "capture",
            "--domain",
            &robot.domain,
            "--present",
            "pin",
            "--pcd",
        ])
        .arg(recordings.join("pin.pcd"));
        let (status, out, err) = run(cmd, Duration::from_secs(60));
        assert!(status.success(), "{out}\n{err}");
        Self {
            arm: pty(&arm_link),
            gripper: pty(&gripper_link),
            robot,
            recordings: recordings.to_path_buf(),
        }
    }

    /// The `[[rigs]]` table of real rig `cyton0` on this robot, its recordings at `pcd_dir`
    /// (a path on the rig's host), with `extra` lines (`host = "A"`).
    pub fn rig_table(&self, pcd_dir: &Path, extra: &str) -> String {
        format!(
            "[[rigs]]\nid = \"cyton0\"\nkind = \"real\"\nobject = \"pin\"\npresent = \"fixed\"\n\
             {extra}\n[rigs.arm.bus]\nport = \"{}\"\nbaud = 1000000\n\
             [rigs.gripper.bus]\nport = \"{}\"\nbaud = 1000000\n\
             [rigs.camera.pcd]\ndir = {:?}\nfps = 0.0\nwidth = 320\nheight = 240\n",
            self.arm,
            self.gripper,
            pcd_dir.display().to_string()
        )
    }

    /// Reads every servo of the Cyton (joints 0–6, gripper 7) over the gripper's port, once
    /// no driver holds it: each one's torque, and the gripper's position (counts).
    pub fn read_back(&self) -> (Vec<bool>, u16) {
        let cfg = temper_servo_bus::BusConfig {
            port: self.gripper.clone(),
            baud: 1_000_000,
            ..Default::default()
        };
        let mut bus = temper_servo_bus::BusClient::open(&cfg)
            .unwrap_or_else(|e| panic!("cannot open the gripper's port: {e}"));
        let torque = (0..=7)
            .map(|id| {
                bus.read_torque(id)
                    .unwrap_or_else(|e| panic!("servo {id}: {e}"))
            })
            .collect();
        let gripper = bus
            .read_state(7)
            .unwrap_or_else(|e| panic!("servo 7: {e}"))
            .position;
        (torque, gripper)
    }

    /// Asserts the rig was left safe: every servo's torque off, the gripper open (within the
    /// bus's settle tolerance of its open goal, science §5.3).
    pub fn assert_left_safe(&self) {
        use temper_kinematics::cyton::{GRIPPER_OPEN_RAD, gripper_counts};
        let (torque, gripper) = self.read_back();
        assert_eq!(torque, vec![false; 8], "a servo's torque is still on");
        let open = gripper_counts(GRIPPER_OPEN_RAD);
        let tolerance = temper_servo_bus::BusConfig::default()
            .settle
            .tolerance_counts;
        assert!(
            gripper.abs_diff(open) <= tolerance,
            "the gripper stands at {gripper}, not open ({open})"
        );
    }
}
