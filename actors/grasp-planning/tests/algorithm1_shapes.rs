//! Algorithm 1 (science §2.2–§2.4) on shapes with known answers.

mod common;

use std::f64::consts::{FRAC_PI_2, PI};

use common::{box_edges, centroid, same_points, sphere_edges};
use temper_grasp_planning::{
    GraspPair, Observation, PairConfig, Reference, generate_pairs, reference_heights,
};

const CUBE_HALF: [f64; 3] = [0.025, 0.025, 0.025];

fn pairs_of(h: &[nalgebra::Point3<f64>]) -> Vec<GraspPair> {
    generate_pairs(
        &Observation::in_world(h, centroid(h)),
        &PairConfig::default(),
    )
    .unwrap()
}

#[test]
fn the_references_are_the_inset_top_the_inset_bottom_and_the_centroid() {
    let h = box_edges([0.3, 0.0], CUBE_HALF, 0.0, 0.0025);
    let refs = reference_heights(
        &Observation::in_world(&h, centroid(&h)),
        &PairConfig::default(),
    )
    .unwrap();
    let expect = [
        (Reference::Top, 0.045),
        (Reference::Bottom, 0.005),
        (Reference::Centre, 0.025),
    ];
    for ((r, z), (er, ez)) in refs.iter().zip(expect) {
        assert_eq!(*r, er);
        assert!((z - ez).abs() < 1e-12, "{r:?}: {z}");
    }
}

#[test]
fn a_box_gives_face_to_face_pairs_through_its_centre() {
    let h = box_edges([0.3, 0.0], CUBE_HALF, 0.0, 0.0025);
    let pairs = pairs_of(&h);
    for reference in Reference::ALL {
        // Perpendicular to the x faces (φ = 0) and to the y faces (φ = 90°), box-wide, centred.
        for phi in [0.0, FRAC_PI_2] {
            let found: Vec<_> = pairs
                .iter()
                .filter(|p| p.reference == reference && (p.phi - phi).abs() < 1e-9)
                .collect();
            assert!(!found.is_empty(), "{reference:?} φ = {phi}");
            for p in found {
                assert!((p.width - 0.05).abs() < 1e-12, "{p:?}");
                assert!(
                    (p.midpoint.x - 0.3).abs() < 1e-12 && p.midpoint.y.abs() < 1e-12,
                    "{p:?}"
                );
            }
        }
    }
    // Every pair lies on a line through the reference axis and is level (mirror points of H).
    for p in &pairs {
        assert!(
            (p.midpoint.x - 0.3).abs() < 1e-12 && p.midpoint.y.abs() < 1e-12,
            "{p:?}"
        );
        assert_eq!(p.p1.z, p.p2.z, "{p:?}");
        assert!(
            p.width >= 0.05 - 1e-12 && p.width <= 0.05 * 2f64.sqrt() + 1e-12,
            "{p:?}"
        );
    }
}

#[test]
fn a_turned_box_turns_its_face_pairs() {
    let yaw = 30f64.to_radians();
    let h = box_edges([0.3, 0.1], CUBE_HALF, yaw, 0.0025);
    let pairs = pairs_of(&h);
    for phi in [yaw, yaw + FRAC_PI_2] {
        let face: Vec<_> = pairs
            .iter()
            .filter(|p| (p.phi - phi).abs() < 1e-9)
            .collect();
        assert!(!face.is_empty(), "φ = {phi}");
        assert!(face.iter().all(|p| (p.width - 0.05).abs() < 1e-12));
    }
}

#[test]
fn phi_is_always_in_zero_to_pi() {
    for yaw_deg in [0.0, 17.0, 45.0, 90.0, 135.0, 179.9, 180.0, 270.0, -33.0] {
        let h = box_edges(
            [0.3, 0.0],
            [0.02, 0.03, 0.025],
            f64::to_radians(yaw_deg),
            0.0025,
        );
        let pairs = pairs_of(&h);
        assert!(!pairs.is_empty());
        for p in pairs {
            assert!((0.0..PI).contains(&p.phi), "yaw {yaw_deg}: {p:?}");
            let d = p.p2 - p.p1;
            assert!(
                d.x * p.phi.cos() + d.y * p.phi.sin() > 0.0,
                "p1 → p2 runs along φ: {p:?}"
            );
        }
    }
}

#[test]
fn no_pair_appears_twice() {
    let clouds = [
        box_edges([0.3, 0.0], CUBE_HALF, 0.3, 0.0025),
        sphere_edges([0.3, 0.0], 0.04, 0.0025, 72),
    ];
    for h in clouds {
        let pairs = pairs_of(&h);
        assert!(pairs.len() > 50);
        for (i, a) in pairs.iter().enumerate() {
            assert!(
                !pairs[i + 1..].iter().any(|b| same_points(a, b)),
                "{a:?} twice"
            );
        }
    }
}

#[test]
fn a_sphere_gives_diameters_of_its_sections() {
    let radius = 0.04;
    let h = sphere_edges([0.3, 0.0], radius, 0.0025, 72);
    let pairs = pairs_of(&h);
    for p in &pairs {
        // A chord through the section's centre: its width is the section's diameter.
        let expect = 2.0 * (radius * radius - (p.p1.z - radius).powi(2)).sqrt();
        assert!((p.width - expect).abs() < 1e-12, "{p:?}");
        assert!((p.midpoint.x - 0.3).abs() < 1e-12 && p.midpoint.y.abs() < 1e-12);
    }
    // Each ring of 72 points gives its 36 diameters at each of the references' layers.
    let layers = |r: Reference| {
        let mut z: Vec<_> = pairs
            .iter()
            .filter(|p| p.reference == r)
            .map(|p| p.p1.z.to_bits())
            .collect();
        z.sort_unstable();
        z.dedup();
        z.len()
    };
    for r in Reference::ALL {
        let n = pairs.iter().filter(|p| p.reference == r).count();
        assert_eq!(n, 36 * layers(r), "{r:?}");
    }
}

#[test]
fn generation_is_deterministic() {
    let h = sphere_edges([0.3, 0.0], 0.04, 0.0025, 60);
    assert_eq!(pairs_of(&h), pairs_of(&h));
}
