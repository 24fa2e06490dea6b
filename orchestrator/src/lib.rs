//! temper-orchestrator: the `temper` command, and the control plane of a deployment.
//!
//! It reads an experiment file, starts every rig's actor processes, tests each rig, leases the
//! rigs to the runs' learners (fairly, exclusively; a learner process per lease, going on from
//! its run's checkpoint), supervises every process (a fault aborts the attempt, restarts or
//! quarantines the rig, and the run goes on elsewhere; never a hang), journals every record into
//! an append-only `journal.jsonl`, and turns the journal into `summary.csv`, SVG figures and
//! `report.md`. The control loop itself runs between each learner and its rig, without the
//! orchestrator. A real rig (`real_rig`) runs the drivers' Dynamixel backends and the camera's
//! UDP or PCD source, and its scene resets are served by a `presenter` instead of a simulator.
//!
//! Dependencies beyond the workspace's common set: **indicatif** for the progress display,
//! **temper-servo-bus** for `temper rig check`, **temper-bench** for `temper bench`.

#![warn(missing_docs)]

pub mod capture;
pub mod cli;
pub mod control_plane;
pub mod deployment;
pub mod experiment;
pub mod fixtures;
pub mod graspability;
pub mod journal;
pub mod lease;
pub mod lease_report;
pub mod plots;
pub mod presenter;
pub mod processes;
pub(crate) mod progress;
pub mod real_rig;
pub mod real_rig_deploy;
pub mod report;
pub mod resume;
pub mod rig_check;
pub mod rig_pool;
pub mod rig_setup;
pub mod runs;
pub mod s0_plots;
pub mod s0_report;
pub mod s0_summary;
pub mod servo_bus;
pub mod stats;
pub mod status;
pub mod summary;
pub(crate) mod supervisor;
