//! `temper fixtures`: the S0 reproduction fixtures of science §2.7 — exactly 84 (cube), 116 (pin)
//! and 92 (ball) feasible grasp pairs, generated once by the pipeline and stored in the repository
//! (`fixtures/<object>.pairs.json`, the format of [`PairFixture`]). The paper experiment uses these
//! files; live runs use whatever the pipeline finds.
//!
//! **An offline tool, not the experiment pipeline.** Here rendering, perception and planning run
//! as plain function calls in one process, so that the fixtures depend on nothing but the code
//! and the constants below. The experiment itself runs the same libraries as separate actor
//! processes over iceoryx2.
//!
//! Per object of [`temper_protocol::s0_world`] ([`build`]):
//! 1. present it upright at `PRESENT_AT` on the simulated rig ([`presented_pose`], [`TABLE`]);
//! 2. render one 640×480 frame with the rig's camera ([`DepthCamera::rig`]) and the full sensor
//!    model ([`RenderConfig::default`]: axial noise, quantisation, projector shadows), the noise
//!    seeded by [`noise_seed`] (`seed::derive(FIXTURE_SEED, Stream::Episode, k)`, k = 0, 1, 2
//!    for cube, pin, ball);
//! 3. perceive it ([`perceive`], default [`PerceptionConfig`], RANSAC seed 12345) and take the
//!    object nearest `PRESENT_AT`;
//! 4. plan in perception's table frame: H and μ as perceived, and table → world =
//!    (camera → world of the rig) · (camera → table of perception)⁻¹, so reach and the Cyton IK
//!    ([`CytonReach`]) see world poses; the finger–object test uses the hull of H
//!    ([`ObjectModel::EdgeHull`]);
//! 5. fit to [`paper_pair_count`] pairs ([`fit_to_count`], default [`PairConfig`] and
//!    [`TopUpConfig`]: thinned evenly, or topped up from relaxed Algorithm 1 runs).
//!
//! **Stored frame.** Perception's table frame has its origin under the centroid of the visible
//! table and its x along the view direction, and a fixture file has no field for a transform.
//! The pairs are therefore stored in the **world frame** of `s0_world` (itself a table frame: z
//! up, table top at z = 0, arm base at the origin), i.e. the frame a consumer gets with
//! `Observation::table_to_world` = identity, as on the simulated rig; each pair is rebuilt with
//! [`GraspPair::new`] from its mapped points and the list is put in [`sort_canonical`] order
//! (the Q-table's pair index is the position in the file).

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Point3};
use temper_grasp_planning::{
    Adjustment, CytonReach, Feasibility, FeasibilityConfig, FixtureError, GraspPair, ObjectModel,
    Observation, PairConfig, PairFixture, TopUpConfig, fit_to_count, generate_pairs,
    paper_pair_count, sort_canonical,
};
use temper_perception::{PerceptionConfig, PerceptionError, nearest_object, perceive};
use temper_protocol::s0_world::{GRIPPER, ObjectKind, PRESENT_AT};
use temper_protocol::seed::{self, Stream};
use temper_sim_world::graspability::{
    DepthCamera, ObjectBody, RenderConfig, SceneObject, ShapeError, TABLE, presented_pose, render,
};

/// The parent seed of the fixtures' sensor noise (the S0 paper's year).
pub const FIXTURE_SEED: u64 = 2014;

/// Where `temper fixtures` writes by default (relative to the working directory: run it from
/// the repository root).
pub const DEFAULT_DIR: &str = "fixtures";

/// Something that stops a fixture from being built or written. Each cause is the error's
/// source, not part of its message, so a chain (`{:#}`) names it once.
#[derive(Debug, thiserror::Error)]
pub enum FixturesError {
    /// The simulator could not build the object's shapes.
    #[error("{object}: the simulator cannot build its shape")]
    Shape {
        /// The object.
        object: &'static str,
        /// Why.
        #[source]
        source: ShapeError,
    },
    /// Perception failed on the rendered frame.
    #[error("{object}: perception failed on the rendered frame")]
    Perception {
        /// The object.
        object: &'static str,
        /// Why.
        #[source]
        source: PerceptionError,
    },
    /// Perception found the table but no object on it.
    #[error("{object}: perception found no object on the table")]
    NoObject {
        /// The object.
        object: &'static str,
    },
    /// Planning, fitting to the count, or writing the file failed.
    #[error("{object}")]
    Fixture {
        /// The object.
        object: &'static str,
        /// Why.
        #[source]
        source: FixtureError,
    },
    /// The output folder could not be created.
    #[error("cannot create {}", path.display())]
    CreateDir {
        /// The folder.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
}

/// One object's fixture and how it came about.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectFixture {
    /// The fixture, pairs in the world frame (see the module doc).
    pub fixture: PairFixture,
    /// Pairs Algorithm 1 generated with the default tolerances, before feasibility.
    pub generated: usize,
    /// Of those, the feasible ones.
    pub feasible: usize,
    /// What was done to reach the paper's count.
    pub adjustment: Adjustment,
    /// |H| of the perceived object.
    pub edge_points: usize,
}

/// The noise seed of `kind`'s frame: `seed::derive(FIXTURE_SEED, Stream::Episode, k)` with k
/// the object's position in `ObjectKind::ALL`.
pub fn noise_seed(kind: ObjectKind) -> u64 {
    let k = match kind {
        ObjectKind::Cube => 0,
        ObjectKind::Pin => 1,
        ObjectKind::Ball => 2,
    };
    seed::derive(FIXTURE_SEED, Stream::Episode, k)
}

/// The command that regenerates the fixtures, as stored in `generated_by`: `temper fixtures`,
/// plus `--out DIR` when a folder was given.
pub fn regeneration_command(out: Option<&Path>) -> String {
    match out {
        Some(dir) => format!("temper fixtures --out {}", dir.display()),
        None => "temper fixtures".to_string(),
    }
}

/// The file name of `kind`'s fixture: `<object>.pairs.json`.
pub fn file_name(kind: ObjectKind) -> String {
    format!("{}.pairs.json", kind.name())
}

/// Renders, perceives and plans `kind` on the simulated rig and fits its feasible pairs to the
/// paper's count (the module doc lists the steps).
pub fn build(kind: ObjectKind, generated_by: &str) -> Result<ObjectFixture, FixturesError> {
    let object = kind.name();
    let body = ObjectBody::new(kind).map_err(|source| FixturesError::Shape { object, source })?;
    let scene_objects = [SceneObject {
        body: body.into(),
        pose: presented_pose(),
    }];
    let camera = DepthCamera::rig();
    let frame = render(
        &scene_objects,
        &TABLE,
        &camera,
        &RenderConfig::default(),
        noise_seed(kind),
    );
    let scene = perceive(
        &frame.points,
        frame.width as usize,
        frame.height as usize,
        &PerceptionConfig::default(),
    )
    .map_err(|source| FixturesError::Perception { object, source })?;
    let camera_to_world = camera.pose;
    let present_camera =
        camera_to_world.inverse_transform_point(&Point3::new(PRESENT_AT[0], PRESENT_AT[1], 0.0));
    let percept = nearest_object(&scene.objects, &present_camera)
        .map(|i| &scene.objects[i])
        .ok_or(FixturesError::NoObject { object })?;
    // camera → world, then undo camera → table: table → world.
    let table_to_world = camera_to_world * scene.camera_to_table.inverse();
    let obs = Observation {
        edges: &percept.edges,
        centroid: percept.centroid,
        table_to_world,
    };
    let fixture_err = |source| FixturesError::Fixture { object, source };
    let pair_cfg = PairConfig::default();
    let generated = generate_pairs(&obs, &pair_cfg)
        .map_err(|e| fixture_err(e.into()))?
        .len();
    let feasibility = Feasibility::new(
        &obs,
        &ObjectModel::EdgeHull,
        &FeasibilityConfig::default(),
        GRIPPER,
        CytonReach,
    )
    .map_err(|e| fixture_err(e.into()))?;
    let fit = fit_to_count(
        &obs,
        &pair_cfg,
        &feasibility,
        &TopUpConfig::default(),
        paper_pair_count(kind),
    )
    .map_err(fixture_err)?;
    let pairs = in_world(&fit.pairs, &table_to_world);
    let fixture = PairFixture::new(kind, pairs, generated_by);
    fixture.validate().map_err(fixture_err)?;
    Ok(ObjectFixture {
        fixture,
        generated,
        feasible: fit.feasible_found,
        adjustment: fit.adjustment,
        edge_points: percept.edges.len(),
    })
}

/// The pairs mapped from the table frame into the world frame, in canonical order.
fn in_world(pairs: &[GraspPair], table_to_world: &Isometry3<f64>) -> Vec<GraspPair> {
    let mut mapped: Vec<GraspPair> = pairs
        .iter()
        .map(|p| GraspPair::new(table_to_world * p.p1, table_to_world * p.p2, p.reference))
        .collect();
    sort_canonical(&mut mapped);
    mapped
}

/// Builds every object's fixture and writes it to `dir/<object>.pairs.json`; returns each with
/// the file written.
pub fn write_all(
    dir: &Path,
    generated_by: &str,
) -> Result<Vec<(ObjectFixture, PathBuf)>, FixturesError> {
    std::fs::create_dir_all(dir).map_err(|source| FixturesError::CreateDir {
        path: dir.to_path_buf(),
        source,
    })?;
    ObjectKind::ALL
        .iter()
        .map(|&kind| {
            let built = build(kind, generated_by)?;
            let path = dir.join(file_name(kind));
            built
                .fixture
                .save(&path)
                .map_err(|source| FixturesError::Fixture {
                    object: kind.name(),
                    source,
                })?;
            Ok((built, path))
        })
        .collect()
}

/// One line for the terminal: pairs generated, feasible, the adjustment and the file.
pub fn summary_line(built: &ObjectFixture, path: &Path) -> String {
    let adjustment = match built.adjustment {
        Adjustment::Exact => "exact".to_string(),
        Adjustment::Thinned { from } => format!("thinned from {from}"),
        Adjustment::ToppedUp {
            added,
            steps,
            delta_theta_deg,
            delta_z_m,
        } => format!(
            "topped up by {added} in {steps} relaxation steps (δ_θ {delta_theta_deg}°, δ_z {:.0} mm)",
            delta_z_m * 1e3
        ),
    };
    format!(
        "{:<4}  |H| {:>4}  generated {:>4}  feasible {:>4}  → {} pairs ({adjustment})  {}",
        built.fixture.object.name(),
        built.edge_points,
        built.generated,
        built.feasible,
        built.fixture.count,
        path.display()
    )
}

#[cfg(test)]
mod tests {
    use std::f64::consts::FRAC_PI_2;

    use nalgebra::{Translation3, UnitQuaternion};
    use temper_grasp_planning::Reference;

    use super::*;

    #[test]
    fn pairs_are_mapped_into_the_world_and_resorted() {
        // Perception's table frame on the rig: turned 90° about z, origin 15 cm along world y.
        let t = Isometry3::from_parts(
            Translation3::new(0.30, 0.15, 0.0),
            UnitQuaternion::from_euler_angles(0.0, 0.0, FRAC_PI_2),
        );
        let a = GraspPair::new(
            Point3::new(-0.15, -0.02, 0.03),
            Point3::new(-0.15, 0.02, 0.03),
            Reference::Centre,
        );
        let b = GraspPair::new(
            Point3::new(-0.17, 0.0, 0.045),
            Point3::new(-0.13, 0.0, 0.045),
            Reference::Top,
        );
        let world = in_world(&[a, b], &t);
        // Canonical order puts Top first; b's axis along table x becomes world y (φ = π/2).
        assert_eq!(world[0].reference, Reference::Top);
        assert!((world[0].midpoint - Point3::new(0.30, 0.0, 0.045)).norm() < 1e-12);
        assert!((world[0].phi - FRAC_PI_2).abs() < 1e-12, "{}", world[0].phi);
        // a's axis along table y becomes world −x, i.e. φ = 0 after wrapping.
        assert!((world[1].midpoint - Point3::new(0.30, 0.0, 0.03)).norm() < 1e-12);
        assert!(world[1].phi.abs() < 1e-12 || (world[1].phi - std::f64::consts::PI).abs() < 1e-12);
        assert!((world[1].width - 0.04).abs() < 1e-12);
        PairFixture::new(ObjectKind::Cube, world, "t")
            .validate()
            .expect("mapped pairs keep their invariants");
    }

    #[test]
    fn the_command_and_the_seeds_are_fixed() {
        assert_eq!(regeneration_command(None), "temper fixtures");
        assert_eq!(
            regeneration_command(Some(Path::new("out/fx"))),
            "temper fixtures --out out/fx"
        );
        assert_eq!(file_name(ObjectKind::Pin), "pin.pairs.json");
        let seeds = ObjectKind::ALL.map(noise_seed);
        assert_eq!(seeds[0], seed::derive(2014, Stream::Episode, 0));
        assert!(seeds[0] != seeds[1] && seeds[1] != seeds[2] && seeds[0] != seeds[2]);
    }

    #[test]
    fn the_summary_names_the_adjustment() {
        let built = ObjectFixture {
            fixture: PairFixture::new(ObjectKind::Ball, Vec::new(), "temper fixtures"),
            generated: 24,
            feasible: 5,
            adjustment: Adjustment::ToppedUp {
                added: 87,
                steps: 6,
                delta_theta_deg: 4.5,
                delta_z_m: 0.008,
            },
            edge_points: 297,
        };
        let line = summary_line(&built, Path::new("fixtures/ball.pairs.json"));
        for part in [
            "ball",
            "generated   24",
            "feasible    5",
            "topped up by 87 in 6 relaxation steps (δ_θ 4.5°, δ_z 8 mm)",
            "fixtures/ball.pairs.json",
        ] {
            assert!(line.contains(part), "{line:?} lacks {part:?}");
        }
    }
}
