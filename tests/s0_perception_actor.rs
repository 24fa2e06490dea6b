//! End to end: simulator → camera (sim depth source) → perception, as three processes: a
//! presented object is perceived from the zero-copy frame, and a cleared table shows nothing.

mod common;

use std::time::Duration;

use common::*;
use temper_protocol::Header;
use temper_protocol::control::ActorKind;
use temper_protocol::frame::{FrameRequest, FrameRequestTopic};
use temper_protocol::percept::{PerceptOutcome, ScenePerceptTopic};
use temper_protocol::s0_scene::{ObjectReset, ObjectResetTopic};
use temper_protocol::s0_world::{ObjectKind, PIN};
use temper_protocol::scene::SceneReadyTopic;
use temper_runtime::channel::{Receiver, Role, Sender};
use temper_runtime::{Actor, ActorArgs, SpinBudget};

const TRIAL: u64 = 99;

#[test]
fn perception_sees_the_presented_object_through_the_processes() {
    // The S0 rig's objects are small at 1 m: the pin clusters to about 1000 points, PCL's VGA
    // idiom for the minimum, so this rig's perception takes 500.
    let rig = HandRig::start(
        "percept",
        &[
            ("simulator", "{}"),
            ("camera", r#"{"depth":{}}"#),
            (
                "perception",
                r#"{"scene":{"clusters":{"min_cluster_points":500}}}"#,
            ),
        ],
    );
    let actor = Actor::with_shutdown(
        ActorKind::Learner,
        &ActorArgs::new(&rig.domain, "rig0"),
        temper_runtime::shutdown::Shutdown::never(),
    )
    .unwrap();
    let wait = Role::Connect(Duration::from_secs(30));
    let t = Duration::from_secs(30);
    let reset = Sender::<ObjectResetTopic>::open(&actor, wait).unwrap();
    let ready = Receiver::<SceneReadyTopic>::open(&actor, wait).unwrap();
    let frames = Sender::<FrameRequestTopic>::open(&actor, wait).unwrap();
    let percepts = Receiver::<ScenePerceptTopic>::open(&actor, wait).unwrap();
    reset.wait_for_receiver(&actor, t).unwrap();
    frames.wait_for_receiver(&actor, t).unwrap();
    // The perception actor subscribes to frames once it sees the camera; give it the chance.
    std::thread::sleep(Duration::from_millis(500));

    let mut seq = 0;
    let mut look = |object: u32| {
        seq += 1;
        reset
            .request(ObjectReset {
                header: Header::new(seq, TRIAL),
                trial_seed: TRIAL,
                object,
            })
            .unwrap();
        ready
            .recv_reply(&actor, seq, t, SpinBudget::default())
            .unwrap();
        seq += 1;
        frames
            .request(FrameRequest {
                header: Header::new(seq, TRIAL),
            })
            .unwrap();
        percepts
            .recv_reply(&actor, seq, t, SpinBudget::default())
            .unwrap()
    };
    let pin = look(ObjectKind::Pin.to_wire());
    assert_eq!(
        PerceptOutcome::from_wire(pin.outcome),
        Some(PerceptOutcome::Seen),
        "{:?}",
        pin.reason
    );
    assert_eq!(pin.count, 1, "{pin:?}");
    let height = pin.objects[0].max[2];
    // The pin's top is seen; its bottom centimetre is counted as table (science §1.2's 1 cm band).
    assert!((height - PIN.height()).abs() < 0.01, "pin height {height}");
    let empty = look(0);
    assert_eq!(
        PerceptOutcome::from_wire(empty.outcome),
        Some(PerceptOutcome::Seen)
    );
    assert_eq!(empty.count, 0, "a cleared table shows no object: {empty:?}");
    drop((reset, ready, frames, percepts, actor));
    rig.stop();
}
