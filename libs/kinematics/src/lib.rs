//! temper-kinematics: the kinematics of the rigs' arms, as plain functions with no I/O.
//!
//! - [`cyton`]: S0's Robai Cyton Veta: its joints and limits, forward kinematics, the Jacobian,
//!   damped-least-squares inverse kinematics, and the servo-count grid its joints stand on.
//!
//! - [`irb140`]: S1's ABB IRB 140: its joints and ranges, forward kinematics over its
//!   Denavit–Hartenberg chain, and closed-form inverse kinematics (spherical wrist).
//!
//! Each arm is a module of its own. The simulator, grasp planning and the arm driver all move
//! an arm through the same module, so they agree on every pose bit for bit.

#![warn(missing_docs)]

pub mod cyton;
pub mod irb140;
