//! science §2.5's feasibility filter on shapes with known answers.

mod common;

use std::cell::RefCell;

use common::{box_edges, centroid, off_quarter_turn, sphere_edges};
use nalgebra::{Isometry3, Point3, Translation3, Vector3};
use temper_grasp_planning::*;
use temper_protocol::s0_world::{CUBE, GRIPPER};

fn cube() -> Vec<Point3<f64>> {
    box_edges([0.3, 0.0], [0.025; 3], 0.0, 0.0025)
}

fn filter<R: Reach>(obs: &Observation<'_>, reach: R) -> Feasibility<R> {
    Feasibility::new(
        obs,
        &ObjectModel::EdgeHull,
        &FeasibilityConfig::default(),
        GRIPPER,
        reach,
    )
    .unwrap()
}

/// The angle of a pair from the nearest face normal of an axis-aligned box, degrees.
fn alpha(p: &GraspPair) -> f64 {
    off_quarter_turn(p.phi).to_degrees()
}

#[test]
fn a_cube_keeps_its_face_pairs_and_drops_diagonals() {
    let h = cube();
    let obs = Observation::in_world(&h, centroid(&h));
    let f = filter(&obs, SphereReach::default());
    let pairs = generate_pairs(&obs, &PairConfig::default()).unwrap();
    let mut feasible = 0;
    for p in &pairs {
        let v = f.check(p).unwrap();
        let a = alpha(p);
        if a < 1e-6 && p.reference != Reference::Bottom {
            // Perpendicular to a face, box-wide: both approaches clear.
            assert_eq!(
                (v.top_down, v.side, v.rejection),
                (ApproachOutcome::Clear, ApproachOutcome::Clear, None),
                "{p:?}"
            );
        }
        if a <= 20.0 && p.reference != Reference::Bottom {
            assert!(v.is_feasible(), "{p:?}: {v:?}");
        }
        // The fingers, opened to 65 mm, hit the cube's corners from about 27° off the normal
        // (analytically between 25° and 30°) until the chord itself exceeds the aperture (39.7°).
        if (30.0..39.0).contains(&a) && p.reference != Reference::Bottom {
            assert_eq!(v.rejection, Some(Rejection::FingerObjectCollision), "{p:?}");
        }
        if p.width > GRIPPER.max_aperture_m {
            assert!(
                matches!(v.rejection, Some(Rejection::TooWide { .. })),
                "{p:?}"
            );
        }
        if v.is_feasible() {
            feasible += 1;
            assert!(a < 27.0 && p.width <= GRIPPER.max_aperture_m, "{p:?}");
        }
    }
    assert!(feasible > 100, "{feasible}");
    assert!(
        pairs.iter().any(|p| (44.0..=45.0).contains(&alpha(p))),
        "diagonals were generated"
    );
}

#[test]
fn the_known_box_and_the_hull_of_its_edges_agree() {
    let h = cube();
    let obs = Observation::in_world(&h, centroid(&h));
    let pairs = generate_pairs(&obs, &PairConfig::default()).unwrap();
    let hull = filter(&obs, SphereReach::default());
    let known = ObjectModel::Known {
        shape: CUBE.shape,
        base: Translation3::new(0.3, 0.0, 0.0).into(),
    };
    let exact = Feasibility::new(
        &obs,
        &known,
        &FeasibilityConfig::default(),
        GRIPPER,
        SphereReach::default(),
    )
    .unwrap();
    assert_eq!(
        hull.check_all(&pairs).unwrap(),
        exact.check_all(&pairs).unwrap()
    );
}

#[test]
fn a_sphere_wider_than_the_aperture_has_no_feasible_pair() {
    // r = 0.2 m: every section of H within 10 mm of the references is wider than 6.5 cm.
    let h = sphere_edges([0.3, 0.0], 0.2, 0.005, 72);
    let obs = Observation::in_world(&h, centroid(&h));
    let pairs = generate_pairs(&obs, &PairConfig::default()).unwrap();
    assert!(pairs.len() > 100);
    for r in Reference::ALL {
        assert!(pairs.iter().any(|p| p.reference == r), "{r:?}");
    }
    let f = filter(&obs, SphereReach::default());
    for v in f.check_all(&pairs).unwrap() {
        let Some(Rejection::TooWide {
            width_m,
            max_aperture_m,
        }) = v.rejection
        else {
            panic!("{v:?}")
        };
        assert!(width_m > max_aperture_m && max_aperture_m == GRIPPER.max_aperture_m);
        assert_eq!(
            (v.top_down, v.side),
            (ApproachOutcome::NotChecked, ApproachOutcome::NotChecked)
        );
    }
    assert!(f.feasible_pairs(&pairs).unwrap().is_empty());
}

#[test]
fn fingers_in_the_table_reject_a_pair() {
    let h = cube();
    let obs = Observation::in_world(&h, centroid(&h));
    let f = filter(&obs, SphereReach::default());
    let across = |z: f64| {
        GraspPair::new(
            Point3::new(0.275, 0.0, z),
            Point3::new(0.325, 0.0, z),
            Reference::Bottom,
        )
    };
    // Algorithm 1's bottom section reaches down to the cube's bottom edge (z = 0): there the
    // fingertips rest on the table (inside the 1 mm clearance) and the side pads sink into it.
    let pairs = generate_pairs(&obs, &PairConfig::default()).unwrap();
    let lowest: Vec<_> = pairs
        .iter()
        .filter(|p| {
            p.reference == Reference::Bottom && p.p1.z == 0.0 && p.width <= GRIPPER.max_aperture_m
        })
        .collect();
    assert!(!lowest.is_empty());
    for p in lowest {
        let v = f.check(p).unwrap();
        assert_eq!(v.rejection, Some(Rejection::FingerTableCollision), "{p:?}");
        assert_eq!(
            (v.top_down, v.side),
            (
                ApproachOutcome::TableCollision,
                ApproachOutcome::TableCollision
            )
        );
    }
    // At the inset z_min (5 mm) the tips clear the table but the side pads do not: top-down only.
    let v = f.check(&across(0.005)).unwrap();
    assert_eq!(
        (v.top_down, v.side, v.rejection),
        (
            ApproachOutcome::Clear,
            ApproachOutcome::TableCollision,
            None
        )
    );
    assert!(v.allows(Approach::TopDown) && !v.allows(Approach::Side));
    // The side pads (±9 mm) clear the 1 mm clearance from 10 mm up.
    assert_eq!(
        f.check(&across(0.0095)).unwrap().side,
        ApproachOutcome::TableCollision
    );
    assert_eq!(
        f.check(&across(0.0105)).unwrap().side,
        ApproachOutcome::Clear
    );
    // Fingertips 4 mm past the contacts, or a 5 mm clearance, reject a grasp 2 mm up.
    for cfg in [
        FeasibilityConfig {
            finger_tip_depth_m: 0.004,
            ..FeasibilityConfig::default()
        },
        FeasibilityConfig {
            table_clearance_m: 0.005,
            ..FeasibilityConfig::default()
        },
    ] {
        let f = Feasibility::new(
            &obs,
            &ObjectModel::EdgeHull,
            &cfg,
            GRIPPER,
            SphereReach::default(),
        )
        .unwrap();
        assert_eq!(
            f.check(&across(0.002)).unwrap().rejection,
            Some(Rejection::FingerTableCollision),
            "{cfg:?}"
        );
        assert_eq!(f.check(&across(0.025)).unwrap().rejection, None, "{cfg:?}");
    }
    assert_eq!(
        f.check(&across(0.002)).unwrap().top_down,
        ApproachOutcome::Clear
    );
}

#[test]
fn reach_is_measured_from_the_base_in_the_world_frame() {
    let h = cube();
    // The same cube, but the table frame sits 0.2 m further out along world x.
    let obs = Observation {
        edges: &h,
        centroid: centroid(&h),
        table_to_world: Translation3::new(0.2, 0.0, 0.0).into(),
    };
    let f = filter(&obs, SphereReach::default());
    let p = GraspPair::new(
        Point3::new(0.275, 0.0, 0.025),
        Point3::new(0.325, 0.0, 0.025),
        Reference::Centre,
    );
    let Some(Rejection::OutOfReach {
        distance_m,
        reach_m,
    }) = f.check(&p).unwrap().rejection
    else {
        panic!()
    };
    assert!((distance_m - (0.5f64.powi(2) + 0.025f64.powi(2)).sqrt()).abs() < 1e-12);
    assert_eq!(reach_m, 0.45);
}

/// IK that refuses any tool pose pointing downwards, and records what it was asked.
struct NoTopDown(RefCell<Vec<Isometry3<f64>>>);

impl Reach for NoTopDown {
    fn reachable(&self, tool_pose: &Isometry3<f64>) -> bool {
        self.0.borrow_mut().push(*tool_pose);
        (tool_pose * Vector3::z()).z > -0.5
    }
}

struct Nowhere;

impl Reach for Nowhere {
    fn reachable(&self, _: &Isometry3<f64>) -> bool {
        false
    }
}

#[test]
fn ik_decides_per_approach_on_world_frame_poses() {
    let h = cube();
    // The table frame turned 90° about z and shifted: μ lands at world (0.3, 0) again.
    let table_to_world = Isometry3::new(
        Vector3::new(0.3, -0.3, 0.0),
        Vector3::z() * std::f64::consts::FRAC_PI_2,
    );
    let obs = Observation {
        edges: &h,
        centroid: centroid(&h),
        table_to_world,
    };
    let p = GraspPair::new(
        Point3::new(0.275, 0.0, 0.025),
        Point3::new(0.325, 0.0, 0.025),
        Reference::Centre,
    );

    let ik = NoTopDown(RefCell::new(Vec::new()));
    let v = filter(&obs, &ik).check(&p).unwrap();
    assert_eq!(
        (v.top_down, v.side, v.rejection),
        (ApproachOutcome::NoIk, ApproachOutcome::Clear, None)
    );
    let asked = ik.0.borrow();
    assert_eq!(asked.len(), 2);
    for pose in asked.iter() {
        assert!(
            (pose.translation.vector - Vector3::new(0.3, 0.0, 0.025)).norm() < 1e-12,
            "{pose}"
        );
        // The closing line is table x, which is world y.
        assert!(
            ((pose * Vector3::x()) - Vector3::y()).norm() < 1e-12,
            "{pose}"
        );
    }
    assert!(((asked[0] * Vector3::z()) + Vector3::z()).norm() < 1e-12);
    // Side: horizontal, away from the base at the world origin, i.e. world +x.
    assert!(((asked[1] * Vector3::z()) - Vector3::x()).norm() < 1e-12);

    let v = filter(&obs, Nowhere).check(&p).unwrap();
    assert_eq!(
        (v.top_down, v.side, v.rejection),
        (
            ApproachOutcome::NoIk,
            ApproachOutcome::NoIk,
            Some(Rejection::NoIk)
        )
    );
}

#[test]
fn bad_input_is_named() {
    let h = cube();
    let obs = Observation::in_world(&h, centroid(&h));
    let cfg = FeasibilityConfig {
        reach_m: -1.0,
        ..FeasibilityConfig::default()
    };
    let err = Feasibility::new(
        &obs,
        &ObjectModel::EdgeHull,
        &cfg,
        GRIPPER,
        SphereReach::default(),
    )
    .err();
    assert!(
        matches!(
            err,
            Some(PlanError::BadParameter {
                name: "reach_m",
                ..
            })
        ),
        "{err:?}"
    );
    let flat: Vec<_> = h.iter().map(|p| Point3::new(p.x, p.y, 0.0)).collect();
    let obs = Observation::in_world(&flat, centroid(&flat));
    let err = Feasibility::new(
        &obs,
        &ObjectModel::EdgeHull,
        &FeasibilityConfig::default(),
        GRIPPER,
        SphereReach::default(),
    )
    .err();
    assert!(
        matches!(err, Some(PlanError::DegenerateHull { .. })),
        "{err:?}"
    );
}
