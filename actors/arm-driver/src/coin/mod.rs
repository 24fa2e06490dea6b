//! S1, coin grasping: the arm motions of the episode loop (home, over the coin, away; science §4.8)
//! turned into tool goals in the arm's base frame, every goal checked against the safety envelope
//! (a box cut by the ABB IRB 140's 810 mm reach, science §5.5) before the backend moves.

pub mod backend;
pub mod driver;
pub mod egm;
pub mod envelope;
pub mod geometry;
pub mod planner;
pub mod sim;

pub use backend::{ArmBackend, ToolGoal};
pub use driver::Driver;
pub use egm::{EgmArm, EgmArmConfig};
pub use envelope::{Envelope, EnvelopeError};
pub use geometry::RigGeometry;
pub use planner::{GoalError, Irb140Tool, Planner, Poses};
pub use sim::SimArm;
