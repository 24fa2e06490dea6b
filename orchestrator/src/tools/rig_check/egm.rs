//! `temper rig check` of S1's IRB 140 over EGM: the controller's feedback arrives and says it
//! follows, a goal outside the joint ranges is refused before any setpoint of it leaves, and a
//! small move of axis 6 is followed within tolerance and back. It stops at the first failure.

use std::time::{Duration, Instant};

use temper_arm_driver::EgmArm;
use temper_egm::JointsDeg;

use super::CheckReport;
use crate::experiment::real_rig::AbbEgmArm;

/// How long the check waits for the controller's first feedback.
const FEEDBACK_WAIT: Duration = Duration::from_secs(3);

/// How far axis 6 moves and back, °: small, and the wrist's last axis turns the tool in place.
const PROBE_DEG: f64 = 2.0;

/// The check of the arm of rig `rig`; the report says PASS or FAIL, never panics.
pub fn check_egm(rig: &str, arm: &AbbEgmArm) -> CheckReport {
    let egm = arm.egm();
    let mut report = CheckReport::new(
        &egm.bind,
        format!(
            "rig check of {rig}'s IRB 140 over EGM (listening on {}, controller {})",
            egm.bind, egm.controller
        ),
    );
    if let Some(p) = egm.problem() {
        report.fail("configuration", None, p);
        return report;
    }
    let mut a = match EgmArm::open(
        &egm,
        arm.tool.tcp_m,
        Duration::from_secs(20),
        Box::new(|| false),
    ) {
        Ok(a) => a,
        Err(e) => {
            report.fail(format!("open the EGM port {}", egm.bind), None, e);
            return report;
        }
    };
    let Some(first) = a.wait_for_feedback(FEEDBACK_WAIT) else {
        report.fail(
            "feedback from the controller",
            None,
            format!(
                "no feedback from the controller: nothing came from {} to {} within {} s; is the \
                 RAPID module running EGMRunJoint, and does its UDPUC device send to this \
                 host's port?",
                egm.controller,
                egm.bind,
                FEEDBACK_WAIT.as_secs()
            ),
        );
        return report;
    };
    report.pass(
        "feedback from the controller",
        None,
        format!("axes {}", shown(&first.joints_deg)),
    );
    if let Some(f) = first.state.fault() {
        report.fail("the controller follows", None, f);
        return report;
    }
    report.pass(
        "the controller follows",
        None,
        "motors on, RAPID and EGM running",
    );

    let mut outside = first.joints_deg;
    outside[0] = 190.0;
    let before = a.motions();
    match a.move_joints(outside) {
        Err(e) if a.motions() == before => report.pass(
            "a goal outside the joint ranges is refused",
            None,
            e.to_string(),
        ),
        other => {
            report.fail(
                "a goal outside the joint ranges is refused",
                None,
                format!("it was not refused before streaming: {other:?}"),
            );
            return report;
        }
    }

    let home = first.joints_deg;
    let mut probe = home;
    let [_, hi] = temper_kinematics::irb140::JOINT_LIMITS[5];
    probe[5] += if home[5] + PROBE_DEG < hi.to_degrees() {
        PROBE_DEG
    } else {
        -PROBE_DEG
    };
    let start = Instant::now();
    for (what, goal) in [("axis 6 moves 2°", probe), ("and back", home)] {
        match a.move_joints(goal) {
            Ok(at) => report.pass(
                what,
                None,
                format!(
                    "within {:.3}° after {:.2} s",
                    at.iter()
                        .zip(goal)
                        .map(|(q, g)| (q - g).abs())
                        .fold(0.0, f64::max),
                    start.elapsed().as_secs_f64()
                ),
            ),
            Err(e) => {
                report.fail(what, None, e);
                return report;
            }
        }
    }
    report
}

fn shown(q: &JointsDeg) -> String {
    let parts: Vec<String> = q.iter().map(|v| format!("{v:.2}")).collect();
    format!("[{}]°", parts.join(", "))
}
