//! temper-runtime: the one actor harness every actor process uses.
//!
//! - [`Actor`]: an iceoryx2 node in the run's [`Domain`], clean shutdown on SIGINT/SIGTERM (and
//!   when the parent dies), removal of dead nodes' leftovers at start, a heartbeat, and `tracing`.
//! - [`channel`]: typed zero-copy senders and receivers for data-plane [`Topic`]s, with an event
//!   service next to each pub-sub service so receivers block instead of polling, and the
//!   version check that refuses peers of another protocol;
//!   [`control_channel`]: control-plane channels over the one codec.
//! - [`Actor::serve`]: the event loop of a serving actor (a WaitSet over its receivers and a tick);
//!   [`channel::Receiver::recv_reply`]: the spin-then-block wait of a control loop.
//! - [`placement`]: which CPUs a process may run on.
//!
//! [`Topic`]: temper_protocol::Topic

#![warn(missing_docs)]

pub mod actor;
pub mod channel;
pub mod clock;
pub mod control_channel;
pub mod domain;
pub mod error;
pub mod frame_channel;
pub mod logging;
pub mod placement;
pub mod send_count;
pub mod shutdown;
pub mod slice_channel;
pub mod tap;

pub use actor::{Actor, ActorArgs, Flow};
pub use channel::{Receiver, Sender, SpinBudget};
pub use clock::now_ns;
pub use control_channel::{ControlReceiver, ControlSender};
pub use domain::Domain;
pub use error::RuntimeError;
