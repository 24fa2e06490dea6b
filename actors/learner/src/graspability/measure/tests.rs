use temper_protocol::percept::{MAX_OBJECTS, ObjectSummary, PerceptOutcome, ScenePercept};
use temper_protocol::{Header, Reason};

use super::*;

const MAX: f64 = 0.02;

/// An object at `camera` (camera frame) whose lowest point is `bottom` m above the table.
pub(crate) fn object(camera: [f64; 3], bottom: f64) -> ObjectSummary {
    ObjectSummary {
        centroid: [camera[0], camera[1], bottom + 0.03],
        centroid_camera: camera,
        min: [camera[0] - 0.02, camera[1] - 0.02, bottom],
        max: [camera[0] + 0.02, camera[1] + 0.02, bottom + 0.05],
        points: 1200,
        edges: 300,
    }
}

/// A seen frame with these objects.
pub(crate) fn seen(objects: &[ObjectSummary]) -> ScenePercept {
    let mut slots = [ObjectSummary::default(); MAX_OBJECTS];
    slots[..objects.len()].copy_from_slice(objects);
    ScenePercept {
        header: Header::new(1, 2),
        outcome: PerceptOutcome::Seen as u32,
        table: [0.0, 0.0, 1.0, 1.0],
        camera_to_table: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
        count: objects.len() as u32,
        objects_total: objects.len() as u32,
        objects: slots,
        reason: Reason::EMPTY,
    }
}

const AT: [f64; 3] = [0.1, 0.0, 1.0];

fn begin() -> TrialMeasure {
    TrialMeasure::before(&seen(&[object(AT, 0.0)]), MAX).unwrap()
}

#[test]
fn the_before_frame_must_show_exactly_one_object_on_the_table() {
    assert_eq!(begin().before_centroid(), AT);
    // A second object above the table (not standing on it) does not count.
    let m = TrialMeasure::before(&seen(&[object(AT, 0.001), object(AT, 0.3)]), MAX).unwrap();
    assert_eq!(m.before_centroid(), AT);
    let none = TrialMeasure::before(&seen(&[]), MAX)
        .unwrap_err()
        .to_string();
    assert!(
        none.contains("exactly one object") && none.contains("0 object(s) on the table"),
        "{none}"
    );
    let two = TrialMeasure::before(
        &seen(&[object(AT, 0.0), object([0.2, 0.0, 1.0], 0.01)]),
        MAX,
    )
    .unwrap_err()
    .to_string();
    assert!(
        two.contains("2 object(s) on the table and 0 above"),
        "{two}"
    );
    assert!(two.contains("0.000, 0.010"), "{two}");
    let above = TrialMeasure::before(&seen(&[object(AT, 0.05)]), MAX)
        .unwrap_err()
        .to_string();
    assert!(
        above.contains("0 object(s) on the table and 1 above it"),
        "{above}"
    );
}

#[test]
fn bad_percepts_are_named() {
    let mut failed = seen(&[]);
    failed.outcome = PerceptOutcome::Failed as u32;
    failed.reason = Reason::new("no table plane found");
    let e = TrialMeasure::before(&failed, MAX).unwrap_err().to_string();
    assert_eq!(
        e,
        "perception failed on the before frame: no table plane found"
    );
    failed.reason = Reason::EMPTY;
    let e = begin().after_lift(&failed).unwrap_err().to_string();
    assert!(e.contains("after-lift frame: (no reason given)"), "{e}");

    let mut unknown = seen(&[object(AT, 0.0)]);
    unknown.outcome = 7;
    assert!(
        TrialMeasure::before(&unknown, MAX)
            .unwrap_err()
            .to_string()
            .contains("unknown outcome 7")
    );

    let mut too_many = seen(&[object(AT, 0.0)]);
    too_many.count = 9;
    too_many.objects_total = 9;
    assert!(
        TrialMeasure::before(&too_many, MAX)
            .unwrap_err()
            .to_string()
            .contains("malformed")
    );

    let mut inconsistent = seen(&[object(AT, 0.0), object(AT, 0.1)]);
    inconsistent.objects_total = 1;
    let e = TrialMeasure::before(&inconsistent, MAX)
        .unwrap_err()
        .to_string();
    assert!(e.contains("2 objects carried of 1 found"), "{e}");

    let mut nan = seen(&[object(AT, 0.0)]);
    nan.objects[0].min[2] = f64::NAN;
    let e = TrialMeasure::before(&nan, MAX).unwrap_err().to_string();
    assert!(e.contains("object 0 has a non-finite"), "{e}");
}

#[test]
fn nothing_left_on_the_table_after_the_lift_is_a_success_measured_after_the_release() {
    let m = begin();
    // The held object hangs above the table; or is out of view entirely.
    assert_eq!(
        m.after_lift(&seen(&[object(AT, 0.08)])),
        Ok(AfterLift::Lifted)
    );
    assert_eq!(m.after_lift(&seen(&[])), Ok(AfterLift::Lifted));
    let put_back = seen(&[object([0.1, 0.004, 1.003], 0.0)]);
    let o = m.after_release(&put_back).unwrap();
    assert!(o.success);
    assert!((o.ov_cm - 0.5).abs() < 1e-9, "{}", o.ov_cm);
    let gone = m
        .after_release(&seen(&[object(AT, 0.3)]))
        .unwrap_err()
        .to_string();
    assert!(
        gone.contains("not on the table after the release") && gone.contains("1 above it"),
        "{gone}"
    );
}

#[test]
fn an_object_still_on_the_table_is_a_failure_with_its_displacement_in_cm() {
    let m = begin();
    // The pin toppled 4 cm away; a second, lifted thing is ignored.
    let after = seen(&[object([0.1, 0.04, 1.0], 0.0), object(AT, 0.1)]);
    let AfterLift::Failed(o) = m.after_lift(&after).unwrap() else {
        panic!("not a failure")
    };
    assert!(!o.success);
    assert!((o.ov_cm - 4.0).abs() < 1e-9, "{}", o.ov_cm);
    // Untouched: ‖O_v‖ = 0 exactly.
    assert_eq!(
        m.after_lift(&seen(&[object(AT, 0.0)])),
        Ok(AfterLift::Failed(TrialOutcome {
            success: false,
            ov_cm: 0.0
        }))
    );
}

#[test]
fn the_displacement_is_taken_to_the_on_table_object_nearest_the_before_centroid() {
    let objects = [
        object([0.5, 0.0, 1.0], 0.0),
        object([0.11, 0.0, 1.0], 0.0),
        object(AT, 0.2),
        object([0.3, 0.0, 1.0], 0.01),
    ];
    let near = nearest_on_table(&objects, MAX, &AT).unwrap();
    assert_eq!(near.centroid_camera, [0.11, 0.0, 1.0]);
    assert_eq!(on_table(&objects, MAX).count(), 3);
    assert!(nearest_on_table(&objects[2..3], MAX, &AT).is_none());
    let AfterLift::Failed(o) = begin().after_lift(&seen(&objects)).unwrap() else {
        panic!()
    };
    assert!((o.ov_cm - 1.0).abs() < 1e-9, "{}", o.ov_cm);
}

#[test]
fn a_refused_reach_is_a_failure_measured_from_the_frames() {
    let m = begin();
    let o = m.after_refusal(&seen(&[object(AT, 0.0)])).unwrap();
    assert_eq!(
        o,
        TrialOutcome {
            success: false,
            ov_cm: 0.0
        }
    );
    let e = m.after_refusal(&seen(&[])).unwrap_err().to_string();
    assert!(
        e.contains("refused the reach") && e.contains("0 object(s) on the table"),
        "{e}"
    );
}

#[test]
fn past_max_objects_the_largest_carried_ones_decide() {
    // Perception at low resolution splits a few top-face fragments off the object.
    let fragment = |x: f64| ObjectSummary {
        points: 6,
        ..object([x, 0.0, 0.95], 0.05)
    };
    let mut before = seen(&[
        object(AT, 0.01),
        fragment(0.12),
        fragment(0.13),
        fragment(0.14),
    ]);
    before.objects_total = 6;
    let m = TrialMeasure::before(&before, MAX).unwrap();
    before.objects[0].min[2] = 0.07;
    let e = TrialMeasure::before(&before, MAX).unwrap_err().to_string();
    assert!(e.contains("and 2 smaller one(s) not carried"), "{e}");
    let mut lifted = seen(&[
        object(AT, 0.08),
        fragment(0.12),
        fragment(0.13),
        fragment(0.14),
    ]);
    lifted.objects_total = 5;
    assert_eq!(m.after_lift(&lifted), Ok(AfterLift::Lifted));
}

#[test]
fn the_on_table_limit_is_inclusive_and_configurable() {
    let o = [object(AT, 0.02)];
    assert_eq!(on_table(&o, 0.02).count(), 1);
    assert_eq!(on_table(&o, 0.019).count(), 0);
}
