//! The S1 coin world of one rig (science §4.5): a coin on the table, the gripper's two finger
//! servos, the arm's tool and a simulated clock, as the pure [`World`]. The simulator serves
//! it on the gripper bus, the arm's sim link and the smart camera; every number is a field of
//! [`WorldConfig`] (the `gripper`, `coin` and `arm` sections of the simulator's config).
//!
//! # Our reading of science §4.5 (\[I\], every number a [`CoinConfig`] field)
//!
//! - **Scene.** [`World::reset`] seeds one `ChaCha8Rng` with the episode seed and draws, in this
//!   order, the coin's centre (uniform in ±60 mm around the camera origin), its diameter
//!   (uniform in 25.2–31.9 mm, Table IV's area filter) and a contact jitter. Fingers open; the
//!   tool goes back to its initial position, so an episode never depends on where an earlier
//!   one (or an aborted attempt) left it. Every later draw of the episode comes from the same RNG, so an
//!   episode's outcome depends only on (seed, commands).
//! - **Fingers.** Two servos (ids 1, 2) with S1 Table II counts. A write moves each finger to
//!   its goal clamped to `[closed, open]` (the tendon's travel). Load: 0 while free, the close
//!   load at the closed limit (i = 24), the close load + 20 while blocked by the coin. Time:
//!   0.21 s per 50 counts of the largest move of a write; reads cost nothing.
//! - **Contact.** The fingertips sweep in from the open pose and reach the coin's rim at the
//!   contact index `i_c = 24 − round(d / 4 mm) + jitter(−1..=1)`: a wider coin is met earlier.
//!   The fingers touch the coin only while it lies on the table and the tool is over it
//!   (within 20 mm, below 0.3 m).
//! - **Pressing.** A finger that reaches `i_c` while the other lags more than 8 steps behind pins
//!   the coin to the table: it stays at `i_c` and reports a load above its close load
//!   (science §4.5: "a finger blocked by the coin … reports a load at or above its close load")
//!   until the other comes within 8 steps.
//! - **Extraction.** The nail finger can only lever the coin up when the other finger holds the
//!   opposite rim, so the attempt is made once, when both fingers first have `i_k ≥ i_c`:
//!   success with `P = 0.9·exp(−A/4)`, A = max over the episode of |i₁ − i₂| (science §4.5: "the
//!   success rate increases as the fingers close synchronously"), drawn from the episode RNG.
//!   Success: the coin is held between the fingers, gone from the table until the next reset
//!   (opening the gripper does not put it back: it was picked). Failure: it slips a seeded
//!   2–6 mm and stays on the table; the fingers then close freely. A held coin does not stop
//!   the fingers.
//! - **Arm.** The tool moves straight to its target (base frame, m) at 0.5 m/s. The camera
//!   frame's origin is at [0.5, 0, 0] m in the base frame, with the base's x and y axes, in mm.
//! - **Camera.** The smart camera reports the coin (x, y, d in the camera frame) when it lies on
//!   the table and the tool does not hide it (within 80 mm, below 0.3 m), else all zeros: the
//!   reason S1 moves the arm away before reading the camera.
//! - **Time.** The simulated clock only advances; with `realtime` the simulator also sleeps
//!   for each simulated duration.

mod config;
mod disc;
mod finger;
mod world;

pub use config::{
    ArmConfig, CoinConfig, CoinConfigError, FingerLimits, GripperConfig, STEPS, WorldConfig,
};
pub use disc::{Coin, CoinPlace, Extraction, contact_index, extraction_probability};
pub use finger::Finger;
pub use world::{Motion, World, WorldError};
