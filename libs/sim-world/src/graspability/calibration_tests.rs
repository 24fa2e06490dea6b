//! science §3.10 (the simulated objects) from the geometry: over the [`super::calibration`]
//! sampler's pairs and many trial seeds, the rates and displacements fall in bands around the
//! science notes' figures.

use nalgebra::{Point3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use temper_protocol::s0_world::ObjectKind;

use super::calibration::{self, DIRECTIONS, SEEDS, Stats, antipodal_pairs};
use super::config::GraspConfig;
use super::grasp::{Approach, Grasp, GraspOutcome, GraspReason, simulate_grasp};
use super::push::ObjectMotion;
use super::scene::{Bodies, SceneObject, presented_pose};

fn run(kind: ObjectKind, approach: Approach) -> Stats {
    calibration::run(&Bodies::new().expect("shapes"), kind, approach).expect("pairs")
}

#[test]
fn the_cube_is_grasped_on_most_pairs_from_both_approaches_and_a_failure_nudges_it() {
    for approach in [Approach::TopDown, Approach::Side] {
        let s = run(ObjectKind::Cube, approach);
        // science §3.10: p ≈ 0.7–0.9 for both approaches.
        assert!(
            (0.7..=0.92).contains(&s.rate()),
            "{approach:?}: p = {}",
            s.rate()
        );
        assert_eq!(
            s.share(ObjectMotion::Toppled) + s.share(ObjectMotion::Rolled),
            0.0,
            "a cube never topples or rolls"
        );
        // The failures left are mostly a pad landing on the top face (blocked: no push) and
        // side pads pushing the cube: millimetres to a centimetre or two.
        let nudge = s.mean_failure_cm(None);
        assert!(
            (0.0..=2.5).contains(&nudge),
            "{approach:?}: mean failure displacement {nudge} cm"
        );
    }
    let top = run(ObjectKind::Cube, Approach::TopDown).mean_failure_cm(None);
    assert!(
        top <= 1.0,
        "top-down failures nudge the cube by millimetres: {top} cm"
    );
}

#[test]
fn the_pin_is_graspable_from_the_top_on_some_pairs_and_its_failures_mostly_topple_it() {
    let top = run(ObjectKind::Pin, Approach::TopDown);
    let side = run(ObjectKind::Pin, Approach::Side);
    assert!(
        (0.3..=0.65).contains(&top.rate()),
        "top-down p = {}",
        top.rate()
    );
    assert!(
        side.rate() <= 0.35 && side.rate() < top.rate() - 0.2,
        "side p = {} vs top {}",
        side.rate(),
        top.rate()
    );
    for s in [&top, &side] {
        let toppled = s.mean_failure_cm(Some(ObjectMotion::Toppled));
        assert!(
            (4.0..=8.0).contains(&toppled),
            "a toppled pin's centre of mass moves {toppled} cm"
        );
    }
    assert!(
        side.share(ObjectMotion::Toppled) >= 0.45,
        "side failures topple it: {}",
        side.share(ObjectMotion::Toppled)
    );
    assert!(
        top.share(ObjectMotion::Toppled) >= 0.1,
        "{}",
        top.share(ObjectMotion::Toppled)
    );
}

#[test]
fn the_ball_is_never_grasped_and_every_contact_rolls_it() {
    for approach in [Approach::TopDown, Approach::Side] {
        let s = run(ObjectKind::Ball, approach);
        assert_eq!(s.successes, 0, "{approach:?}");
        let touched: Vec<&GraspOutcome> = s
            .failures
            .iter()
            .filter(|o| o.reason != GraspReason::Miss)
            .collect();
        assert!(
            touched.iter().all(|o| o.motion == ObjectMotion::Rolled),
            "{approach:?}: every contact rolls it"
        );
        assert!(
            touched.len() * 10 >= s.trials * 9,
            "{approach:?}: almost every trial touches it"
        );
    }
    let all: Vec<f64> = [Approach::TopDown, Approach::Side]
        .into_iter()
        .flat_map(|a| run(ObjectKind::Ball, a).failures)
        .filter(|o| o.motion == ObjectMotion::Rolled)
        .map(|o| o.displacement_m.norm() * 100.0)
        .collect();
    let mean = all.iter().sum::<f64>() / all.len() as f64;
    assert!(
        (9.0..=15.0).contains(&mean),
        "the ball rolls ≈ 12 cm: {mean} cm"
    );
}

#[test]
fn a_trial_depends_only_on_its_seed() {
    let cfg = GraspConfig::default();
    let o = SceneObject {
        body: Bodies::new().expect("shapes").get(ObjectKind::Pin),
        pose: presented_pose(),
    };
    let (p1, p2) = antipodal_pairs(&o)[DIRECTIONS + 3];
    let g = Grasp::from_pair(&p1, &p2, Approach::Side).expect("pair");
    let outcomes: Vec<GraspOutcome> = (0..3)
        .map(|_| simulate_grasp(&o, &g, &cfg, &mut ChaCha8Rng::seed_from_u64(42)))
        .collect();
    assert!(outcomes.windows(2).all(|w| w[0] == w[1]));
    let varied = (0..40u64)
        .map(|s| simulate_grasp(&o, &g, &cfg, &mut ChaCha8Rng::seed_from_u64(s)).success)
        .collect::<Vec<_>>();
    assert!(
        varied.contains(&true) && varied.contains(&false),
        "the seed's errors matter on a marginal pair"
    );
}

#[test]
fn perception_sees_a_toppled_pin_move_by_centimetres() {
    use super::camera::DepthCamera;
    use super::ground_truth::ground_truth;
    use super::push::resolve_pop;
    use super::render::RenderConfig;
    use super::scene::TABLE;
    let cfg = GraspConfig::default();
    let cam = DepthCamera::rig();
    let o = SceneObject {
        body: Bodies::new().expect("shapes").get(ObjectKind::Pin),
        pose: presented_pose(),
    };
    let before = ground_truth(
        std::slice::from_ref(&o),
        &TABLE,
        &cam,
        &RenderConfig::default(),
    )
    .objects[0];
    for dir in [Vector3::x(), Vector3::y(), -Vector3::y(), -Vector3::x()] {
        let r = resolve_pop(&o, &dir, &cfg);
        assert_eq!(r.motion, ObjectMotion::Toppled);
        let fallen = SceneObject {
            pose: r.pose,
            ..o.clone()
        };
        let after = ground_truth(
            std::slice::from_ref(&fallen),
            &TABLE,
            &cam,
            &RenderConfig::default(),
        )
        .objects[0];
        let (Some(a), Some(b)) = (after.visible_centroid, before.visible_centroid) else {
            panic!("the pin is visible")
        };
        // science §1.6 measures ‖O_v‖ between visible centroids: a fall moves it 6–8 cm.
        let seen = (a - b).norm() * 100.0;
        assert!(
            (4.0..=9.0).contains(&seen),
            "{dir:?}: visible centroid moved {seen} cm"
        );
        assert!(
            fallen.pose.translation.z < 0.03,
            "it lies on the table: {}",
            fallen.pose.translation
        );
    }
}

#[test]
fn jaws_squeezing_a_cube_off_its_faces_turn_it_square_and_lift_it() {
    // A chord across two adjacent faces of the cube (as Algorithm 1 finds near its corners):
    // one contact is outside its friction cone until the squeeze turns the cube square.
    let o = SceneObject {
        body: Bodies::new().expect("shapes").get(ObjectKind::Cube),
        pose: presented_pose(),
    };
    let c = o.pose.translation.vector;
    // Enters through the −y face 5 mm from the −x corner at 23°, leaves through the +x face.
    let a = 23f64.to_radians();
    let u = Vector3::new(a.cos(), a.sin(), 0.0);
    let entry = Point3::new(c.x - 0.02, c.y - 0.025, 0.025);
    let mid = entry + u * (0.045 / a.cos() / 2.0);
    let g = Grasp::from_pair(&(mid - u * 0.03), &(mid + u * 0.03), Approach::TopDown).unwrap();
    let contacts = super::contact::line_contacts(&o, &g.tool).expect("on the cube");
    assert!(
        (0..2).any(|k| !super::contact::in_friction_cone(&contacts, k, o.body.spec.friction)),
        "the chord starts outside the friction cone"
    );
    let off_cfg = GraspConfig {
        squeeze_align: false,
        ..GraspConfig::default()
    };
    let (mut aligned, mut plain) = (0, 0);
    for seed in 0..SEEDS {
        let run = |cfg: &GraspConfig| {
            simulate_grasp(&o, &g, cfg, &mut ChaCha8Rng::seed_from_u64(seed)).success
        };
        aligned += usize::from(run(&GraspConfig::default()));
        plain += usize::from(run(&off_cfg));
    }
    assert!(
        aligned >= 10,
        "turned square, the cube is held: {aligned}/{SEEDS}"
    );
    assert!(
        plain + 4 <= aligned,
        "without the turn the pads slip more often: {plain} vs {aligned} of {SEEDS}"
    );
}
