//! Real rigs in the experiment file: validation errors by name, and what each actor of a real
//! rig is configured with (no processes).

use temper_protocol::control::ActorKind;

use crate::deployment::real_rig::{bus_checks, experiment_bus_checks};
use crate::deployment::rig_setup;
use crate::experiment::real_rig::Present;
use crate::experiment::{Experiment, RigKind, RigSpec};

/// S1's gripper rig: two MX-28s on a USB2Dynamixel, a smart camera pushing datagrams.
pub(crate) const S1_REAL: &str = r#"
name = "lab"
kind = "coin"
seed = 1
[coin]
episodes = 2
[[rigs]]
id = "hand0"
kind = "real"
[rigs.gripper]
servo_ids = [3, 4]
[rigs.gripper.bus]
port = "/dev/ttyUSB0"
baud = 57600
protocol = 1
[rigs.camera.udp]
bind = "0.0.0.0:47000"
allow_from = ["192.168.1.20"]
"#;

/// S0's Cyton rig: the joints on one adapter, the gripper's servo 7 on another, PCD replay.
pub(crate) const S0_REAL: &str = r#"
name = "lab-s0"
kind = "graspability"
seed = 1
[graspability]
objects = ["cube", "pin"]
[[rigs]]
id = "cyton0"
kind = "real"
object = "pin"
present = "fixed"
[rigs.arm]
joint_ids = [0, 1, 2, 3, 4, 5, 6]
[rigs.arm.bus]
port = "/dev/ttyUSB0"
baud = 1000000
[rigs.gripper.bus]
port = "/dev/ttyUSB1"
baud = 1000000
[rigs.camera.pcd]
dir = "recordings/pin"
fps = 5.0
width = 320
height = 240
"#;

/// S1's whole rig: the gripper rig above with its ABB IRB 140 over EGM.
fn s1_with_arm() -> String {
    format!(
        "{S1_REAL}[rigs.arm]\nkind = \"abb-egm\"\nbind = \"0.0.0.0:6510\"\n\
         controller = \"192.168.125.1\"\n[rigs.arm.stream]\ntolerance_deg = 0.02\n"
    )
}

fn err(text: &str) -> String {
    Experiment::parse(text, "lab.toml").unwrap_err().to_string()
}

#[test]
fn a_real_s1_and_a_real_s0_rig_load_and_read_back_from_their_run_copy() {
    for text in [S1_REAL, S0_REAL] {
        let e = Experiment::parse(text, "lab.toml").unwrap();
        assert_eq!(e.rigs[0].kind(), RigKind::Real);
        // What `temper run` writes to experiment.toml loads again (no sim field comes back).
        let copy = toml::to_string(&e).unwrap();
        assert_eq!(Experiment::parse(&copy, "copy").unwrap(), e, "{copy}");
    }
    let s1 = Experiment::parse(S1_REAL, "t").unwrap();
    assert_eq!(s1.rigs[0].own_object().as_deref(), Some("coin"));
    assert_eq!(
        s1.rigs[0].presenter(),
        Some(Present::Operator),
        "the default"
    );
    let why = crate::experiment::real_rig::undrivable(&s1.rigs).unwrap();
    assert!(
        why.contains("rig \"hand0\" is a real S1 rig without its arm")
            && why.contains("kind = \"abb-egm\""),
        "{why}"
    );
    let s0 = Experiment::parse(S0_REAL, "t").unwrap();
    assert_eq!(crate::experiment::real_rig::undrivable(&s0.rigs), None);
    assert_eq!(s0.rigs[0].own_object().as_deref(), Some("pin"));
    assert_eq!(s0.rigs[0].presenter(), Some(Present::Fixed));
    let sim = Experiment::default_experiment();
    assert_eq!(sim.rigs[0].own_object(), None, "a sim rig swaps objects");
}

#[test]
fn a_real_rig_needs_its_sections_and_names_what_is_missing() {
    let no_gripper = S1_REAL.replace(
        "[rigs.gripper]\nservo_ids = [3, 4]\n[rigs.gripper.bus]\nport = \"/dev/ttyUSB0\"\nbaud = 57600\nprotocol = 1\n",
        "",
    );
    assert!(
        err(&no_gripper).contains("rig \"hand0\" (kind = \"real\"): missing field `gripper`"),
        "{}",
        err(&no_gripper)
    );
    let no_camera = S1_REAL.replace(
        "[rigs.camera.udp]\nbind = \"0.0.0.0:47000\"\nallow_from = [\"192.168.1.20\"]\n",
        "",
    );
    assert!(err(&no_camera).contains("missing field `camera`"));
    let no_object = S0_REAL.replace("object = \"pin\"\n", "");
    assert!(err(&no_object).contains("S0's Cyton rig needs `object`"));
    let pcd_for_s1 = S1_REAL.replace(
        "[rigs.camera.udp]\nbind = \"0.0.0.0:47000\"\nallow_from = [\"192.168.1.20\"]\n",
        "[rigs.camera.pcd]\ndir = \"r\"\n",
    );
    assert!(err(&pcd_for_s1).contains("`camera.pcd` is S0's depth replay"));
    let udp_for_s0 = S0_REAL.replace(
        "[rigs.camera.pcd]",
        "[rigs.camera.udp]\nbind = \"0.0.0.0:1\"\n[rigs.camera.pcd]",
    );
    assert!(err(&udp_for_s0).contains("`camera.udp` is S1's smart camera"));
}

#[test]
fn sim_fields_on_a_real_rig_and_real_fields_on_a_sim_rig_are_refused_by_name() {
    for (field, line) in [
        ("timing_scale", "timing_scale = 0.5"),
        ("servo_bus", "servo_bus = \"emulated-dynamixel\""),
        ("fault", "fault = \"lens-cap\""),
        ("realtime", "realtime = false"),
        ("smart_camera_mode", "smart_camera_mode = \"cycle\""),
    ] {
        let m = err(&S1_REAL.replace("kind = \"real\"\n", &format!("kind = \"real\"\n{line}\n")));
        assert!(
            m.contains(&format!(
                "rig \"hand0\" (kind = \"real\"): unknown field `{field}`, expected one of `id`"
            )),
            "{field}: {m}"
        );
        assert!(m.contains("`rigs[0]`") && m.contains("line 7"), "{m}");
        assert!(m.contains("lab.toml"), "{m}");
    }
    let sim = "name = \"t\"\nkind = \"coin\"\nseed = 1\n[coin]\n[[rigs]]\nid = \"rig0\"\nkind = \"sim\"\n";
    let m = err(&format!("{sim}present = \"fixed\"\n"));
    assert!(
        m.contains("rig \"rig0\" (kind = \"sim\"): unknown field `present`"),
        "{m}"
    );
    let m = err(&format!(
        "{sim}[rigs.gripper.bus]\nport = \"/dev/ttyUSB0\"\n"
    ));
    assert!(m.contains("unknown field `gripper`"), "{m}");
}

#[test]
fn wrong_values_in_a_real_rig_are_named() {
    let m = err(&S1_REAL.replace("\"/dev/ttyUSB0\"", "\"COM3\""));
    assert!(
        m.contains("`gripper.bus.port` = \"COM3\" is not a device path"),
        "{m}"
    );
    let m = err(&S1_REAL.replace("protocol = 1", "prot = 1"));
    assert!(
        m.contains("unknown field `prot`") && m.contains("line"),
        "{m}"
    );
    let m = err(&S1_REAL.replace("servo_ids = [3, 4]", "servo_ids = [3, 3]"));
    assert!(m.contains("`gripper`: servo ids must differ"), "{m}");
    let m = err(&S1_REAL.replace(
        "servo_ids = [3, 4]",
        "fingers = [{ open = 800, closed = 2000, close_load = 140 }, { open = 1850, closed = 650, close_load = 380 }]",
    ));
    assert!(m.contains("finger 1: open (800) must be greater"), "{m}");
    let m = err(&S1_REAL.replace("protocol = 1", "protocol = 1\nretries = 3"));
    assert!(m.contains("`gripper.bus`") && m.contains("retries"), "{m}");
    let m = err(&S1_REAL.replace("0.0.0.0:47000", "0.0.0.0:0"));
    assert!(
        m.contains("`camera.udp.bind`") && m.contains("give one"),
        "{m}"
    );
    let m = err(&S1_REAL.replace("\"192.168.1.20\"", "\"camera\""));
    assert!(m.contains("`udp.allow_from` entry \"camera\""), "{m}");

    let m = err(&S0_REAL.replace("baud = 1000000\n[rigs.gripper.bus]", "[rigs.gripper.bus]"));
    assert!(
        m.contains("write `arm.bus.baud`: the Cyton's bus runs at 1,000,000"),
        "{m}"
    );
    let m = err(&S0_REAL.replace("port = \"/dev/ttyUSB1\"\n", ""));
    assert!(m.contains("write `gripper.bus.port`"), "{m}");
    let m = err(&S1_REAL.replace("port = \"/dev/ttyUSB0\"\n", ""));
    assert!(m.contains("rig \"hand0\": write `gripper.bus.port`"), "{m}");
    assert!(
        Experiment::parse(&S1_REAL.replace("baud = 57600\n", ""), "t").is_ok(),
        "S1's bus may take the MX-28 default baud"
    );
    let m = err(&S0_REAL.replace("/dev/ttyUSB1", "/dev/ttyUSB0"));
    assert!(
        m.contains("both \"/dev/ttyUSB0\": a serial port has one opener"),
        "{m}"
    );
    let m = err(&S0_REAL.replace("object = \"pin\"", "object = \"ball\""));
    assert!(
        m.contains("`object` = \"ball\" is not among [graspability] `objects`"),
        "{m}"
    );
    let m = err(&S0_REAL.replace(
        "joint_ids = [0, 1, 2, 3, 4, 5, 6]",
        "joint_ids = [0, 1, 2, 3, 4, 5, 5]",
    ));
    assert!(m.contains("`arm`: joint_ids"), "{m}");
    let m = err(&S0_REAL.replace(
        "[rigs.gripper.bus]",
        "[rigs.gripper]\nservo_ids = [1, 2]\n[rigs.gripper.bus]",
    ));
    assert!(
        m.contains("`gripper.servo_ids` is for S1's two-finger gripper"),
        "{m}"
    );
    let m = err(&S0_REAL.replace(
        "dir = \"recordings/pin\"",
        "dir = \"r\"\nfiles = [\"a.pcd\"]",
    ));
    assert!(m.contains("exactly one of `files`"), "{m}");
    let m = err(&S0_REAL.replace("width = 320", "width = 0"));
    assert!(m.contains("`pcd.width`"), "{m}");
    let m = err(&S0_REAL
        .replace(
            "kind = \"graspability\"",
            "kind = [\"graspability\", \"coin\"]",
        )
        .replace("[graspability]", "[coin]\n[graspability]"));
    assert!(
        m.contains("is S0's Cyton rig (it has a [rigs.arm]) and cannot run `coin`"),
        "{m}"
    );
    let m = err(&format!("{S1_REAL}[timeouts]\noperator_s = 0.0\n"));
    assert!(
        m.contains("`timeouts.operator_s`") && m.contains("0 s must be more than 0 s"),
        "{m}"
    );
}

fn json(text: &str) -> serde_json::Value {
    serde_json::from_str(text).unwrap()
}

#[test]
fn a_real_s1_rig_deploys_its_gripper_on_dynamixel_and_its_smart_camera_without_a_simulator() {
    let e = Experiment::parse(S1_REAL, "t").unwrap();
    let actors = rig_setup::rig_actor_configs(&e.rigs[0], &e.timeouts).unwrap();
    let kinds: Vec<ActorKind> = actors.iter().map(|(k, _)| *k).collect();
    assert_eq!(kinds, [ActorKind::GripperDriver, ActorKind::Camera]);
    let g: temper_gripper_driver::Config = serde_json::from_str(&actors[0].1).unwrap();
    assert_eq!(g.backend, temper_gripper_driver::BackendKind::Dynamixel);
    assert_eq!(g.model, temper_gripper_driver::GripperModel::TwoFinger);
    assert_eq!(
        (g.dynamixel.port.as_str(), g.dynamixel.baud),
        ("/dev/ttyUSB0", 57_600)
    );
    assert_eq!(g.servo_ids, [3, 4]);
    assert_eq!(
        g.fingers[0].closed, 800,
        "Table II by default: the hard limits"
    );
    assert_eq!(g.reply_timeout_s, e.timeouts.reply_s);
    assert_eq!(g.validate(), Ok(()));
    let c: temper_camera::Config = serde_json::from_str(&actors[1].1).unwrap();
    assert_eq!(c.udp.bind, "0.0.0.0:47000");
    assert_eq!(c.udp.allow_from, ["192.168.1.20"]);
    assert!(c.depth.is_none() && c.pcd.is_none());
}

#[test]
fn a_real_s0_rig_deploys_the_cyton_on_two_buses_and_pcd_replay_without_a_simulator() {
    let e = Experiment::parse(S0_REAL, "t").unwrap();
    let g = e.graspability_settings();
    let actors =
        rig_setup::s0_rig_actor_configs(&e.rigs[0], &e.timeouts, &g, "fixtures".as_ref()).unwrap();
    let kinds: Vec<ActorKind> = actors.iter().map(|(k, _)| *k).collect();
    assert_eq!(
        kinds,
        [
            ActorKind::GripperDriver,
            ActorKind::ArmDriver,
            ActorKind::Camera,
            ActorKind::Perception,
            ActorKind::GraspPlanning
        ]
    );
    let gripper: temper_gripper_driver::Config = serde_json::from_str(&actors[0].1).unwrap();
    assert_eq!(gripper.model, temper_gripper_driver::GripperModel::Cyton);
    assert_eq!(
        gripper.backend,
        temper_gripper_driver::BackendKind::Dynamixel
    );
    assert_eq!(
        (gripper.dynamixel.port.as_str(), gripper.dynamixel.baud),
        ("/dev/ttyUSB1", 1_000_000)
    );
    let arm: temper_arm_driver::Config = serde_json::from_str(&actors[1].1).unwrap();
    let s = arm.validate().unwrap();
    assert_eq!(
        (s.mode, s.backend),
        (
            temper_arm_driver::Mode::Graspability,
            temper_arm_driver::Backend::Dynamixel
        )
    );
    assert_eq!(s.dynamixel.bus.port, "/dev/ttyUSB0");
    assert_eq!(s.dynamixel.joint_ids, [0, 1, 2, 3, 4, 5, 6]);
    let cam = json(&actors[2].1);
    assert_eq!(cam["pcd"]["dir"], "recordings/pin");
    assert_eq!(cam["pcd"]["width"], 320);
    assert!(cam["depth"].is_null());
    let cam: temper_camera::Config = serde_json::from_str(&actors[2].1).unwrap();
    assert_eq!(cam.pcd.unwrap().fps, 5.0);
}

#[test]
fn an_operator_rig_gives_learners_and_self_tests_time_to_wait_for_the_operator() {
    let e = Experiment::parse(S1_REAL, "t").unwrap();
    assert_eq!(rig_setup::operator_wait_s(&e), 600.0);
    assert_eq!(crate::deployment::self_test_reply_s(&e), 600.0);
    let fixed = Experiment::parse(
        &S1_REAL.replace("kind = \"real\"", "kind = \"real\"\npresent = \"fixed\""),
        "t",
    )
    .unwrap();
    assert_eq!(rig_setup::operator_wait_s(&fixed), 0.0);
    assert_eq!(
        crate::deployment::self_test_reply_s(&fixed),
        fixed.timeouts.reply_s.get()
    );
}

#[test]
fn rig_check_takes_each_bus_of_a_real_rig_with_the_drivers_limits() {
    let s1 = Experiment::parse(S1_REAL, "t").unwrap();
    let RigSpec::Real(hand) = &s1.rigs[0] else {
        panic!("a real rig")
    };
    let checks = bus_checks(hand).unwrap();
    assert_eq!(checks.len(), 1);
    let (name, c) = &checks[0];
    assert_eq!((*name, c.bus.port.as_str()), ("gripper", "/dev/ttyUSB0"));
    let servos: Vec<(u8, [u16; 2])> = c.servos.iter().map(|s| (s.id, s.limits)).collect();
    assert_eq!(servos, [(3, [800, 2000]), (4, [650, 1850])]);
    assert_eq!(c.validate(), Ok(()));

    let s0 = Experiment::parse(S0_REAL, "t").unwrap();
    let checks = experiment_bus_checks(&s0, "cyton0", None).unwrap();
    let names: Vec<&str> = checks.iter().map(|(n, _)| *n).collect();
    assert_eq!(names, ["arm", "gripper"]);
    let arm: Vec<u8> = checks[0].1.servos.iter().map(|s| s.id).collect();
    assert_eq!(
        arm,
        [0, 1, 2, 3, 4, 5, 6],
        "servo 7 is on the gripper's bus"
    );
    assert_eq!(checks[0].1.bus.port, "/dev/ttyUSB0");
    let gripper: Vec<u8> = checks[1].1.servos.iter().map(|s| s.id).collect();
    assert_eq!(
        (gripper, checks[1].1.bus.port.as_str()),
        (vec![7], "/dev/ttyUSB1")
    );
    let only = experiment_bus_checks(&s0, "cyton0", Some("gripper")).unwrap();
    assert_eq!(only.len(), 1);
    let e = |r: anyhow::Result<_>| r.map(|_: Vec<_>| ()).unwrap_err().to_string();
    assert!(
        e(experiment_bus_checks(&s0, "cyton0", Some("camera")))
            .contains("no bus \"camera\"; its buses: arm, gripper")
    );
    assert!(
        e(experiment_bus_checks(&s0, "cyton9", None))
            .contains("no rig \"cyton9\"; its rigs: cyton0")
    );
    let sim = Experiment::default_experiment();
    assert!(e(experiment_bus_checks(&sim, "rig0", None)).contains("is a sim rig"));
}

#[test]
fn the_readme_example_of_a_real_s0_and_a_real_s1_rig_is_valid() {
    let readme = include_str!("../../../../README.md");
    let from = readme
        .find("**A real rig in the experiment file.**")
        .expect("the README section");
    let block = &readme[from..];
    let start = block.find("```toml\n").expect("its example") + "```toml\n".len();
    let block = &block[start..];
    let block = &block[..block.find("```").expect("the example's end")];
    let split = block[1..].find("[[rigs]]").expect("two rigs") + 1;
    let (s0, s1) = block.split_at(split);
    let head = |kind: &str, section: &str| {
        format!("name = \"lab\"\nkind = \"{kind}\"\nseed = 1\n{section}\n")
    };
    let s0 = format!(
        "{}{s0}",
        head("graspability", "[graspability]\nobjects = [\"pin\"]")
    );
    let e = Experiment::parse(&s0, "README (S0)").unwrap();
    assert_eq!(e.rigs[0].id(), "cyton0");
    let s1 = format!("{}{s1}", head("coin", "[coin]"));
    let e = Experiment::parse(&s1, "README (S1)").unwrap();
    assert_eq!(e.rigs[0].id(), "hand0");
}

#[test]
fn a_real_rig_is_placed_on_its_host_only_in_a_lab_and_its_presenter_comes_first() {
    let on_a = S0_REAL.replace(
        "present = \"fixed\"\n",
        "present = \"fixed\"\nhost = \"A\"\n",
    );
    let m = err(&on_a);
    assert!(
        m.contains("`host` places a rig on another host: it needs a [cluster] section"),
        "{m}"
    );
    let lab = format!("{on_a}[cluster]\n");
    let exp = Experiment::parse(&lab, "lab.toml").unwrap();
    assert_eq!(exp.rigs[0].placement(), (Some("A"), &[][..]));
    let m = err(&format!(
        "{}[cluster]\n",
        S0_REAL.replace(
            "present = \"fixed\"\n",
            "present = \"fixed\"\nhost = \"lab pc\"\n"
        )
    ));
    assert!(m.contains("`host`: `lab pc`"), "{m}");
    // A real rig has no labels: it is wired to one PC.
    let m = err(&format!(
        "{}[cluster]\n",
        S0_REAL.replace(
            "present = \"fixed\"\n",
            "present = \"fixed\"\nlabels = [\"cyton\"]\n"
        )
    ));
    assert!(m.contains("unknown field `labels`"), "{m}");
    // Its presenter runs first, writing under the output folder of wherever it runs.
    let out = std::path::Path::new("/res/lab");
    let actors = crate::deployment::rig_actors(
        &exp,
        crate::experiment::ExperimentKind::Graspability,
        &exp.rigs[0],
        out,
    )
    .unwrap();
    assert_eq!(actors[0].0, ActorKind::Presenter);
    let c: crate::deployment::presenter::PresenterConfig =
        serde_json::from_str(&actors[0].1).unwrap();
    assert_eq!(
        (
            c.rig.as_str(),
            c.present,
            c.object.as_deref(),
            c.out.as_path()
        ),
        ("cyton0", Present::Fixed, Some("pin"), out)
    );
}

#[test]
fn a_real_s1_rig_with_its_irb_140_over_egm_loads_reads_back_and_drives_its_arm() {
    let text = s1_with_arm();
    let e = Experiment::parse(&text, "lab.toml").unwrap();
    let copy = toml::to_string(&e).unwrap();
    assert!(copy.contains("kind = \"abb-egm\""), "{copy}");
    assert_eq!(Experiment::parse(&copy, "copy").unwrap(), e, "{copy}");
    assert_eq!(crate::experiment::real_rig::undrivable(&e.rigs), None);
    let RigSpec::Real(real) = &e.rigs[0] else {
        panic!("a real rig")
    };
    assert_eq!(real.own_object().as_deref(), Some("coin"));
    let actors = rig_setup::rig_actor_configs(&e.rigs[0], &e.timeouts).unwrap();
    let kinds: Vec<ActorKind> = actors.iter().map(|(k, _)| *k).collect();
    assert_eq!(
        kinds,
        [
            ActorKind::GripperDriver,
            ActorKind::ArmDriver,
            ActorKind::Camera
        ]
    );
    let arm: temper_arm_driver::Config = serde_json::from_str(&actors[1].1).unwrap();
    let s = arm.validate().unwrap();
    assert_eq!(s.backend, temper_arm_driver::Backend::AbbEgm);
    assert_eq!(
        (
            s.egm.bind.as_str(),
            s.egm.controller.as_str(),
            s.egm.stream.tolerance_deg
        ),
        ("0.0.0.0:6510", "192.168.125.1", 0.02)
    );
}

#[test]
fn a_bad_egm_arm_section_is_named() {
    let text = s1_with_arm();
    let m = err(&text.replace("kind = \"abb-egm\"", "kind = \"ur5\""));
    assert!(
        m.contains("`arm.kind` = \"ur5\" is not an arm temper drives"),
        "{m}"
    );
    let m = err(&text.replace("192.168.125.1", "the-robot"));
    assert!(m.contains("`egm.controller` = \"the-robot\""), "{m}");
    let m = err(&text.replace("bind = \"0.0.0.0:6510\"\n", ""));
    assert!(m.contains("abb-egm") && m.contains("`bind`"), "{m}");
    let m = err(&text.replace("tolerance_deg = 0.02", "tolerance_deg = 0.02\nspeed = 1"));
    assert!(m.contains("unknown field `speed`"), "{m}");
    let m = err(&text.replace(
        "tolerance_deg = 0.02",
        "max_speed_deg_s = [500.0, 50.0, 50.0, 50.0, 50.0, 50.0]",
    ));
    assert!(
        m.contains("axis 1 = 500 must be positive and at most ABB's 200"),
        "{m}"
    );
    // An EGM arm serves S1 only.
    let m = err(&text
        .replace("kind = \"coin\"", "kind = [\"coin\", \"graspability\"]")
        .replace("[coin]", "[graspability]\nobjects = [\"pin\"]\n[coin]"));
    assert!(m.contains("cannot run `graspability`"), "{m}");
}
