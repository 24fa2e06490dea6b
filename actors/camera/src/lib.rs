//! temper-camera: the camera actor. Today it is the S1 smart-camera UDP source (SPEC §4);
//! depth frames (sim renderer, PCD replay) come later.
//!
//! # The smart-camera datagram
//!
//! The smart camera (SPEC §4 "Smart camera (UDP)") runs a Read → OK / Nothing state machine
//! and reports each reading as one UDP datagram of ASCII text:
//!
//! | datagram | meaning |
//! |---|---|
//! | `x,y,d\n`, e.g. `12.5,-3.0,28.4\n` | OK: a coin centred at (x, y) mm in the camera frame, diameter d mm |
//! | `0,0,0\n` | Nothing: no coin on the table (after a grasp: the coin was picked) |
//! | `READ\n` | the trigger this camera sends to an on-request smart camera |
//!
//! Numbers are decimal; spaces around them and a trailing `\r\n` are accepted. Anything else
//! (wrong field count, a non-number, NaN or infinity, a non-positive diameter with a position,
//! non-text, more than 128 bytes) is **malformed**: it is counted, logged (the first 5, then one
//! line per 1000) and otherwise ignored, never fatal. Datagrams from a source not listed in
//! `udp.allow_from` are counted the same way. Every reply carries the count so far in
//! `malformed_datagrams`. The one parser is `temper_protocol::smart_camera::parse`.
//!
//! # Modes
//!
//! - **Passive** (`udp.trigger` unset, the paper's camera): the smart camera pushes a datagram
//!   every cycle (2 s in the paper) to `udp.bind`. A coin request waits for the next valid
//!   reading that arrives after the request.
//! - **On request** (`udp.trigger = "host:port"`): a coin request sends `READ\n` from the
//!   bound socket to that address and waits for a valid reading that arrives after it.
//!
//! Either way a request waits at most `udp.answer_timeout_s` (3 s, longer than the 2 s cycle)
//! and is answered `Coin`, `NoCoin`, or `NoAnswer` with a reason naming the timeout. A
//! receiver thread drains the socket continuously and only valid readings wake a waiting
//! request, so a flood of garbage cannot starve a real answer.
//!
//! # Configuration (JSON, all fields optional)
//!
//! ```json
//! { "udp": { "bind": "127.0.0.1:0", "trigger": null, "answer_timeout_s": 3.0, "allow_from": [] } }
//! ```
//!
//! `bind` port 0 picks a free port (logged at info on start); a passive camera needs a fixed
//! port, since the smart camera must know where to push.

#![warn(missing_docs)]

pub mod actor;
pub mod board;
pub mod config;
pub mod depth_sim;
pub mod detection;
pub mod link;
pub mod receiver;

pub use actor::run;
pub use config::{Config, Mode, UdpConfig, UdpSettings};
pub use link::{NoAnswer, SmartCameraLink};
