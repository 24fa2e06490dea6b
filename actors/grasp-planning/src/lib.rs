//! temper-grasp-planning: S0's candidate grasp pairs (Algorithm 1), the feasibility filter, and
//! the fixed-size fixture pair sets of the paper-reproduction experiments (science §2.7).
//!
//! The planning is pure: an [`Observation`] (the edge cloud H and centroid μ from perception,
//! in the table frame, plus the table→world isometry) goes in; [`GraspPair`]s, their
//! [`PairFeasibility`] and tool poses come out. [`run`] is the actor shell around it (see "The
//! actor" below).
//!
//! - [`generate_pairs`]: Algorithm 1 over the cross-sections at z_max, z_min and μ_z.
//! - [`Feasibility`]: width ≤ [`GRIPPER`]`.max_aperture_m`, midpoint within reach of the base,
//!   IK for at least one approach ([`Reach`]: [`CytonReach`] asks the Cyton Veta's IK of
//!   `temper_kinematics::cyton`; [`SphereReach`] is a geometric stand-in for tests), fingers
//!   clear of the table and the object (`collision_scene.rs`, over `temper-geometry`).
//! - [`fit_to_count`], [`thin_evenly`], [`PairFixture`]: exactly 84 / 116 / 92 pairs, stored as JSON.
//!
//! # The actor
//!
//! [`run`] (or [`serve_pairs`] on an actor started by the caller) serves `GraspPairsRequest` → `GraspPairs` (`temper_protocol::s0_trial`) on its rig,
//! configured by [`Config`]; the per-message logic is [`PairsService`], testable without IPC:
//! - source `Fixture`: the object's stored pairs ([`FixtureSource`], `<fixtures_dir>/<object>.pairs.json`,
//!   world frame = the trial's table frame), cut at `MAX_PAIRS` with `total` the full count;
//! - source `Live`: Algorithm 1 and feasibility ([`plan_live`]) on perception's newest edge
//!   cloud ([`LiveScene`]) of the request's trial (trace id), waiting up to `reply_timeout_s`;
//! - anything unknown or unreadable: `Failed` with a reason naming it.
//!
//! # Frames
//!
//! H, μ, pairs, and the collision scene live in the **table frame**: z along the table normal
//! (up), the table top at z = 0. Tool poses handed to IK, and the reach check, are in the
//! **world frame** of [`temper_protocol::s0_world`] (arm base at the origin); the two are linked
//! by [`Observation::table_to_world`] (identity on the simulated S0 rig).
//!
//! # The tool-pose convention (shared with the arm driver)
//!
//! The **tool frame** of a grasp ([`tool_pose`], [`tool_pose_in_table`]):
//! - origin at the pair's midpoint: the contact points lie on the tool x axis at ±width/2;
//! - **x** along the closing line, p1 → p2 = (cos φ, sin φ, 0) of the table frame, φ ∈ [0, π);
//! - **z** the approach direction, from the palm out through the fingertips:
//!   - [`Approach::TopDown`]: z = −z of the table (straight down);
//!   - [`Approach::Side`]: z horizontal and perpendicular to the pair axis, ±(−sin φ, cos φ, 0),
//!     the sign chosen to point away from the arm base, so the tool arrives from the side nearer
//!     the base (for an axis that points straight at the base, +(−sin φ, cos φ, 0));
//! - **y** = z × x (right-handed; for the side approach y points down).
//!
//! The fingers are the [`GRIPPER`] cuboids: in the tool frame each spans
//! x ∈ ±[A/2, A/2 + thickness], y ∈ ±width/2 and z ∈ [d − length, d], with A the aperture and
//! d = [`FeasibilityConfig::finger_tip_depth_m`] (default 0: the contacts lie in the fingertips'
//! plane). The collision test uses the pose at the grasp with the fingers open to the max
//! aperture (the pre-grasp configuration); a finger within
//! [`FeasibilityConfig::table_clearance_m`] (default 1 mm) of the table top collides with it.
//! Palm and wrist are not modelled.
//!
//! # Readings of science §2.3, §2.5 taken here
//!
//! - An approach is usable only if it passes IK **and** both collision tests; a pair is feasible
//!   if some approach is usable. A rejected pair is named by the furthest check any approach
//!   reached: object collision, then table collision, then no IK.
//! - The object's solid for the finger–object test is the convex hull of H by default
//!   ([`ObjectModel::EdgeHull`]), or a known shape ([`ObjectModel::Known`]).
//! - Duplicates are dropped across all three references (a pair is kept with the first reference
//!   that found it), so no pair appears twice.
//!
//! [`GRIPPER`]: temper_protocol::s0_world::GRIPPER

#![warn(missing_docs)]

mod actor;
mod algorithm1;
mod collision_scene;
mod config;
mod error;
mod feasibility;
mod fixture_file;
mod fixture_source;
mod fixtures;
mod live_plan;
mod live_scene;
mod observation;
mod pair;
mod pairs_reply;
mod pairs_service;
mod reach;
mod tool_pose;

pub use actor::{run, serve_pairs};
pub use config::{Config, LiveConfig};
pub use fixture_source::{FixtureSource, FixtureSourceError, fixture_file_name};
pub use live_plan::{LivePlan, LivePlanError, plan_live};
pub use live_scene::{EdgeCloud, LiveScene};
pub use pairs_reply::{failed, pair_to_wire, planned};
pub use pairs_service::{MAX_PENDING, PairsService};

pub use algorithm1::{PairConfig, cross_section, generate_pairs, reference_heights};
pub use error::PlanError;
pub use feasibility::{
    ApproachOutcome, Feasibility, FeasibilityConfig, ObjectModel, PairFeasibility, Rejection,
};
pub use fixture_file::{PairDefect, PairFixture};
pub use fixtures::{
    Adjustment, FitReport, FixtureError, TopUpConfig, fit_to_count, paper_pair_count, relaxed,
    sort_canonical, thin_evenly,
};
pub use observation::Observation;
pub use pair::{GraspPair, Reference, orientation, wrap_half_turn};
pub use reach::{CytonReach, Reach, SphereReach};
pub use tool_pose::{Approach, tool_pose, tool_pose_in_table};
