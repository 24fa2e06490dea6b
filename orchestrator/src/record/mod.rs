//! The record of an experiment: its runs and their ids, the append-only journal, taking a run
//! up again (resume), and what a reader sees of it (`temper status`, the progress display).

pub mod journal;
pub(crate) mod progress;
pub mod resume;
pub mod runs;
pub mod status;
