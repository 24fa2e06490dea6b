//! How a receiver waits for the next message: the three wait modes every path is measured in.

use std::time::Duration;

use crate::BenchError;

/// How a receiver waits for the next message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WaitMode {
    /// Poll without ever blocking (burns a core per waiting process).
    BusyPoll,
    /// Poll for at most this long, then block (the runtime's `SpinBudget`).
    SpinThenBlock(Duration),
    /// Block at once: on an iceoryx2 WaitSet, or in a blocking socket read.
    Blocking,
}

impl WaitMode {
    /// A short label for tables: `busy-poll`, `spin 50 µs`, `blocking`.
    pub fn label(&self) -> String {
        match self {
            Self::BusyPoll => "busy-poll".into(),
            Self::SpinThenBlock(d) => format!("spin {} µs, then block", d.as_micros()),
            Self::Blocking => "blocking".into(),
        }
    }

    /// The spin budget in µs (0 unless spin-then-block), for the CSV.
    pub fn spin_us(&self) -> u128 {
        match self {
            Self::SpinThenBlock(d) => d.as_micros(),
            _ => 0,
        }
    }

    /// The form a peer role carries: `busy`, `spin:<ns>`, `block`.
    pub fn encode(&self) -> String {
        match self {
            Self::BusyPoll => "busy".into(),
            Self::SpinThenBlock(d) => format!("spin:{}", d.as_nanos()),
            Self::Blocking => "block".into(),
        }
    }

    /// Parses [`WaitMode::encode`]'s form.
    pub fn decode(s: &str) -> Result<Self, BenchError> {
        match s {
            "busy" => Ok(Self::BusyPoll),
            "block" => Ok(Self::Blocking),
            _ => s
                .strip_prefix("spin:")
                .and_then(|ns| ns.parse::<u64>().ok())
                .map(|ns| Self::SpinThenBlock(Duration::from_nanos(ns)))
                .ok_or_else(|| BenchError::Option(format!("unknown wait mode `{s}`"))),
        }
    }
}
