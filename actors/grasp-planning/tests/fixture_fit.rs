//! Fitting feasible pair sets to the paper's exact counts (science §2.7) and storing them.

mod common;

use std::collections::HashSet;

use common::{box_edges, centroid, lathe_edges, same_points, sphere_edges};
use nalgebra::Point3;
use temper_grasp_planning::*;
use temper_protocol::s0_world::{GRIPPER, ObjectKind, PIN_PROFILE};

fn cloud(kind: ObjectKind) -> Vec<Point3<f64>> {
    match kind {
        ObjectKind::Cube => box_edges([0.3, 0.0], [0.025; 3], 0.0, 0.0025),
        ObjectKind::Pin => lathe_edges([0.3, 0.0], PIN_PROFILE, 0.0025, 72),
        ObjectKind::Ball => sphere_edges([0.3, 0.0], 0.04, 0.0025, 72),
    }
}

fn fit(h: &[Point3<f64>], n: usize) -> Result<FitReport, FixtureError> {
    fit_about(h, centroid(h), n)
}

fn fit_about(h: &[Point3<f64>], mu: Point3<f64>, n: usize) -> Result<FitReport, FixtureError> {
    fit_with(h, mu, &TopUpConfig::default(), n)
}

fn fit_with(
    h: &[Point3<f64>],
    mu: Point3<f64>,
    topup: &TopUpConfig,
    n: usize,
) -> Result<FitReport, FixtureError> {
    let obs = Observation::in_world(h, mu);
    let f = Feasibility::new(
        &obs,
        &ObjectModel::EdgeHull,
        &FeasibilityConfig::default(),
        GRIPPER,
        SphereReach::default(),
    )?;
    fit_to_count(&obs, &PairConfig::default(), &f, topup, n)
}

fn feasible(h: &[Point3<f64>], cfg: &PairConfig) -> Vec<GraspPair> {
    let obs = Observation::in_world(h, centroid(h));
    let f = Feasibility::new(
        &obs,
        &ObjectModel::EdgeHull,
        &FeasibilityConfig::default(),
        GRIPPER,
        SphereReach::default(),
    )
    .unwrap();
    f.feasible_pairs(&generate_pairs(&obs, cfg).unwrap())
        .unwrap()
}

fn assert_distinct(pairs: &[GraspPair]) {
    for (i, a) in pairs.iter().enumerate() {
        assert!(
            !pairs[i + 1..].iter().any(|b| same_points(a, b)),
            "{a:?} twice"
        );
    }
}

#[test]
fn the_paper_counts_are_met_exactly_and_deterministically() {
    for kind in ObjectKind::ALL {
        let n = paper_pair_count(kind);
        let h = cloud(kind);
        let a = fit(&h, n).unwrap();
        assert_eq!(a.pairs.len(), n, "{kind:?}");
        assert!(fit(&h, n).unwrap() == a, "{kind:?} twice");
        // The order of H does not matter (given the same μ: summing H in another order moves μ
        // by an ulp, which moves section boundaries that these grids hit exactly).
        let reversed: Vec<_> = h.iter().rev().copied().collect();
        assert!(
            fit_about(&reversed, centroid(&h), n).unwrap().pairs == a.pairs,
            "{kind:?} reversed"
        );
        assert_distinct(&a.pairs);
        let all = feasible(&h, &PairConfig::default());
        assert!(
            a.pairs.iter().all(|p| all.contains(p)),
            "{kind:?}: thinned pairs come from the feasible set"
        );
        println!(
            "{kind:?}: {} feasible → {n}: {:?}",
            a.feasible_found, a.adjustment
        );
    }
}

#[test]
fn thinning_spreads_over_references_and_orientations() {
    let h = cloud(ObjectKind::Cube);
    let report = fit(&h, 84).unwrap();
    assert_eq!(
        report.adjustment,
        Adjustment::Thinned {
            from: report.feasible_found
        }
    );
    assert!(report.feasible_found > 84);
    for r in Reference::ALL {
        let phis: Vec<_> = report
            .pairs
            .iter()
            .filter(|p| p.reference == r)
            .map(|p| p.phi)
            .collect();
        assert!(phis.len() >= 20, "{r:?}: {}", phis.len());
        assert!(
            phis.iter().any(|&f| f < 0.3) && phis.iter().any(|&f| f > 2.8),
            "{r:?} spans φ"
        );
    }
    let mut sorted = report.pairs.clone();
    sort_canonical(&mut sorted);
    assert!(sorted == report.pairs, "the fixture order is canonical");
}

#[test]
fn topping_up_keeps_every_found_pair_and_adds_relaxed_ones() {
    let h = cloud(ObjectKind::Cube);
    let base = feasible(&h, &PairConfig::default());
    let n = base.len() + 40;
    let report = fit(&h, n).unwrap();
    assert_eq!(report.pairs.len(), n);
    assert_eq!(report.feasible_found, base.len());
    let Adjustment::ToppedUp {
        added,
        steps,
        delta_theta_deg,
        delta_z_m,
    } = report.adjustment
    else {
        panic!("{:?}", report.adjustment)
    };
    assert_eq!(added, 40);
    let relaxed_cfg = relaxed(&PairConfig::default(), &TopUpConfig::default(), steps);
    assert_eq!(
        (delta_theta_deg, delta_z_m),
        (relaxed_cfg.delta_theta_deg, relaxed_cfg.delta_z_m)
    );
    assert!(base.iter().all(|p| report.pairs.contains(p)));
    assert_distinct(&report.pairs);
    // Every added pair is feasible under the relaxed tolerances of its step or an earlier one.
    let pool: HashSet<_> = (1..=steps)
        .flat_map(|k| {
            feasible(
                &h,
                &relaxed(&PairConfig::default(), &TopUpConfig::default(), k),
            )
        })
        .map(|p| format!("{p:?}"))
        .collect();
    assert!(
        report
            .pairs
            .iter()
            .filter(|p| !base.contains(p))
            .all(|p| pool.contains(&format!("{p:?}")))
    );
    assert!(fit(&h, n).unwrap() == report, "topping up is deterministic");
}

#[test]
fn an_unreachable_count_is_reported() {
    let h = cloud(ObjectKind::Ball);
    let topup = TopUpConfig {
        max_steps: 4,
        ..TopUpConfig::default()
    };
    let err = fit_with(&h, centroid(&h), &topup, 100_000).unwrap_err();
    let FixtureError::CannotReachCount {
        wanted,
        found,
        steps,
        delta_theta_deg,
        delta_z_m,
    } = err
    else {
        panic!("{err}")
    };
    assert_eq!((wanted, steps), (100_000, 4));
    // Step 4: δ_θ = 3° + 2·0.5°, δ_z = 5 mm + 2·1 mm.
    assert!((delta_theta_deg - 4.0).abs() < 1e-12 && (delta_z_m - 0.007).abs() < 1e-12);
    assert!(found > 0 && found < wanted);
    assert!(matches!(fit(&h, 0), Err(FixtureError::ZeroCount)));
}

#[test]
fn a_fitted_set_round_trips_as_a_fixture_file() {
    let h = cloud(ObjectKind::Pin);
    let report = fit(&h, 116).unwrap();
    let fixture = PairFixture::new(
        ObjectKind::Pin,
        report.pairs,
        "cargo test -p temper-grasp-planning --test fixture_fit",
    );
    let path = std::env::temp_dir().join(format!("temper-grasp-pin-{}.json", std::process::id()));
    fixture.save(&path).unwrap();
    let back = PairFixture::load(&path);
    let _ = std::fs::remove_file(&path);
    let back = back.unwrap();
    assert_eq!(
        (back.object, back.count, back.pairs.len()),
        (ObjectKind::Pin, 116, 116)
    );
    for (a, b) in back.pairs.iter().zip(&fixture.pairs) {
        assert!(
            (a.p1 - b.p1).norm() < 1e-15
                && (a.p2 - b.p2).norm() < 1e-15
                && a.reference == b.reference
        );
    }
}
