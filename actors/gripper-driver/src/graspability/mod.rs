//! S0's gripper: the Robai Cyton Veta's one gripper servo (open, close, query).

mod cyton_gripper;

pub use cyton_gripper::{CytonGripper, CytonRequest, decode_cyton};
