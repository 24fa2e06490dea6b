//! temper-coin: the S1 coin Q-learner model (science §4).
//!
//! The states ([`state`]: the two fingers' step indices, 625 of them), the Q table
//! ([`qtable`], Eq. 1), the ε-greedy policy ([`policy`], Eq. 2), the rewards ([`reward`],
//! Table III), Table V's parameters ([`table_v`], defined once) and the corrected episode loop
//! ([`episode::CoinLearner`]) over any [`rig::CoinRig`]. The crate does no I/O and depends on
//! no IPC crate: the learner process (`temper-learner`) wires it to a rig's processes.

#![warn(missing_docs)]

pub mod episode;
pub mod params;
pub mod policy;
pub mod qtable;
pub mod reward;
pub mod rig;
pub mod state;
pub mod table_v;

#[cfg(test)]
mod fake_rig;

pub use episode::{CoinLearner, CoinState, GREEDY_EPISODES, RestoreError};
pub use params::{CoinParams, ParamsError};
pub use qtable::{CoinQTable, QTableError};
pub use rig::{CameraReading, CoinRig, CoinSighting, FingerState};
pub use state::{State, StateError};
pub use temper_policy_rng::PolicyRng;
