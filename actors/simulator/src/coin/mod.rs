//! S1 (the coin paper) in the simulator: the coin world ([`temper_sim_world::coin::World`])
//! served on the gripper's servo bus and the arm's sim link ([`serve_gripper_bus`],
//! [`serve_arm`]) or an emulated ABB controller running EGM ([`EgmEmulatorConfig`]), and seen by a UDP [`SmartCamera`] that answers like S1's camera.

mod bus;
mod egm;
mod smart_camera;

pub use bus::{serve_arm, serve_gripper_bus};
pub use egm::{EgmEmulatorConfig, EgmEmulatorError};
pub use smart_camera::{SmartCamera, SmartCameraConfig, SmartCameraError, SmartCameraMode};
