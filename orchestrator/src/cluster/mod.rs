//! A lab of several hosts: `temper agent` on each rig PC and compute box, this orchestrator
//! leasing rigs across them over zenoh (see [`temper_cluster`] for the transport and the
//! messages).
//!
//! - A rig lives whole on one host: its actors talk over that host's iceoryx2, zero-copy, and
//!   the control loop never crosses the network.
//! - A run's learner runs on the host of the rig it is leased to. Between leases a learner is
//!   its checkpoint, which the orchestrator holds: its agent sends it back with every report,
//!   and it travels with the next lease, to whichever host that is.
//! - Only the control plane crosses hosts. The orchestrator stays the only writer of the
//!   journal and the only scheduler.
//!
//! The parts: [`agent`] (the agent process), [`hosts`] (the orchestrator's side: registration,
//! presence, events, requests), [`placement`] (which host runs which rig), [`stand_in`] (the
//! benchmarks' stand-in rigs).

pub mod agent;
pub mod hosts;
pub mod placement;
pub mod stand_in;

pub use hosts::{Cluster, ClusterEvent, Requests, Sinks};
