//! science §4.2 Table V, the S1 learning parameters, defined once: the learner's defaults and the
//! experiment file's `[coin]` defaults both come from here.

/// Training episodes per run (Table V: 500).
pub const EPISODES: u32 = 500;
/// Max epochs (finger actions) per episode (Table V: 50).
pub const EPOCHS: u32 = 50;
/// Learning rate α of Eq. 1 (Table V: 0.3).
pub const ALPHA: f64 = 0.3;
/// Discount factor γ of Eq. 1 (Table V: 0.7).
pub const GAMMA: f64 = 0.7;
/// Exploration rate ε of Eq. 2 (Table V: 0.3; \[I\] 1.0 reproduces the paper's uniform runs,
/// Fig 10).
pub const EPSILON: f64 = 0.3;
