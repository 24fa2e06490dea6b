//! The lab's tools beside `temper run`: `temper rig check` (a real rig's Dynamixel buses),
//! `temper fixtures` (S0's reproduction fixtures) and `temper capture` (one depth frame of a
//! running rig as a PCD file).

pub mod capture;
pub mod fixtures;
pub mod rig_check;
