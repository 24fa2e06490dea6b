//! temper-orchestrator: the control plane of a deployment, behind `temper run` and the lab's
//! tools. (The `temper` binary's command line is the root package's: it composes this crate,
//! the bench and the actors.)
//!
//! It reads an experiment file, starts every rig's actor processes, tests each rig, leases the
//! rigs to the runs' learners (fairly, exclusively; a learner process per lease, going on from
//! its run's checkpoint), supervises every process (a fault aborts the attempt, restarts or
//! quarantines the rig, and the run goes on elsewhere; never a hang), journals every record into
//! an append-only `journal.jsonl`, and turns the journal into `summary.csv`, SVG figures and
//! `report.md`. The control loop itself runs between each learner and its rig, without the
//! orchestrator.
//!
//! Its folders, in the order a run goes through them:
//!
//! - [`experiment`]: the experiment file: its sections' types (every duration a bounded
//!   `Seconds`), the rig specs (sim or real), validation, and the built-in experiments.
//! - [`deployment`]: the run from start to end, the processes, each actor's configuration, real
//!   rigs' devices and scene presenters, sim rigs' emulated servo buses, the control plane.
//! - [`supervision`]: the event loop of one stage, leasing, faults, the rig pool and its
//!   lifecycle, the lease scheduler, and the restart policy (pure, on an injected clock).
//! - [`record`]: the runs and their ids, the journal, resuming, `temper status`, progress.
//! - [`reports`]: shared statistics, then one module per paper (`graspability` for S0, `coin`
//!   for S1), the leases' and the faults' sections; figures take temper-plot's font and palette.
//! - [`tools`]: `temper rig check`, `temper fixtures` and `temper capture`.
//! - [`cluster`]: a lab of several hosts: `temper agent`, the orchestrator's side of it, and
//!   the placement of rigs on hosts.
//!
//! Dependencies beyond the workspace's common set: **indicatif** for the progress display,
//! **temper-servo-bus** for `temper rig check`, **serde_path_to_error** for the field an error
//! of the experiment file names, **temper-cluster** (zenoh) for the hosts of a lab.

#![warn(missing_docs)]

pub mod cluster;
pub mod deployment;
pub mod experiment;
pub mod record;
pub mod reports;
pub mod supervision;
pub mod tools;
