//! temper-sim-world: the physics and the renderer of one simulated rig, as plain data and
//! functions with no I/O, no clock and no IPC (the compiler keeps it so: no `temper-runtime`,
//! iceoryx2, tokio or serial port in its dependency tree).
//!
//! - [`coin`] (S1): the coin world, a [`coin::World`] of one coin on the table, two finger
//!   servos, the arm's tool and a simulated clock, with our reading of science §4.5's coin physics.
//! - [`graspability`] (S0): the table and the three objects as solids, the grasp model (contact,
//!   push, topple), the Xtion's camera model and ray-cast depth renderer with its noise, one
//!   trial's state on the rig ([`graspability::RigState`]) and the ground truth that perception
//!   is checked against.
//!
//! The simulator process (`temper-simulator`) serves these worlds over iceoryx2, emulated
//! Dynamixel buses and a UDP smart camera; the camera (`temper-camera`) renders S0 frames with
//! the same renderer. Solids and ray casts go through `temper-geometry`, the one door to
//! parry3d; kinematics through `temper-kinematics`.

#![warn(missing_docs)]

pub mod coin;
pub mod graspability;
