//! S1's under-actuated two-finger gripper: the finger calibration and state encoding (S1
//! Table II), the planning of one Table I step, and the service that serves them.

mod calibration;
mod plan;
mod service;

pub use calibration::{FingerCalibration, Fingers, STEP_COUNTS, STEPS};
pub use plan::StepPlan;
pub use service::GripperService;
