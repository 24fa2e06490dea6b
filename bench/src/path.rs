//! What is measured: a path is a transport × wait mode × payload size, and [`plan`] lists the
//! paths of one run.
//!
//! **Extension point**: temper's own hops (the S1 epoch step learner → gripper-driver →
//! simulator and back, the S0 trial and its stages) are [`Transport`] variants. A variant
//! needs a [`Transport::name`], a line in [`crate::connect`] that builds its
//! [`crate::RoundTrip`] (which may start `temper actor …` processes instead of a self peer)
//! and returns its rows ([`PathSpec::rows`]: one, or one per S0 stage), and entries in
//! [`plan`]; the measuring loop, statistics, CSV, table and plot take it from there.

use std::time::Duration;

use crate::BenchError;
pub use crate::s0_stages::S0Stage;
pub use crate::wait_mode::WaitMode;

/// How the bytes travel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Transport {
    /// The same exchange as a plain function call in one process: the lower bound.
    InProcess,
    /// iceoryx2 publish-subscribe ping-pong between two processes: `[u8]` slices loaned and
    /// written in place, with an event service beside each for the blocking modes.
    Iceoryx2,
    /// A Unix domain stream socket, bincode-framed (length prefix, bincode header, raw bytes).
    UnixSocket,
    /// UDP datagrams on loopback, bincode-framed (S1's own architecture).
    Udp,
    /// temper's S1 epoch step: learner → gripper-driver → simulator and back, through
    /// temper_runtime channels, against `temper actor` processes.
    TemperS1,
    /// iceoryx2 as [`Transport::Iceoryx2`], but the sender writes the header and the first
    /// byte of each 4 KiB page only, and the receiver reads just those: the hand-off alone.
    Iceoryx2Handoff,
    /// One S0 trial through the rig's `temper actor` processes, or one stage of it
    /// ([`S0Stage`]), from the message headers' timestamps.
    TemperS0(S0Stage),
}

impl Transport {
    /// The name used in tables, CSV and peer roles.
    pub fn name(&self) -> &'static str {
        match self {
            Self::InProcess => "in-process call",
            Self::Iceoryx2 => "iceoryx2",
            Self::UnixSocket => "unix socket + bincode",
            Self::Udp => "udp loopback + bincode",
            Self::TemperS1 => "temper S1 step",
            Self::Iceoryx2Handoff => "iceoryx2 hand-off",
            Self::TemperS0(S0Stage::Trial) => "temper S0 trial",
            Self::TemperS0(S0Stage::Scene) => "temper S0: scene (simulator)",
            Self::TemperS0(S0Stage::Arm) => "temper S0: arm",
            Self::TemperS0(S0Stage::Gripper) => "temper S0: gripper",
            Self::TemperS0(S0Stage::Frame) => "temper S0: frame (camera)",
            Self::TemperS0(S0Stage::Perception) => "temper S0: perception",
            Self::TemperS0(S0Stage::Learner) => "temper S0: learner",
        }
    }

    /// The short form a peer role carries.
    pub fn code(&self) -> &'static str {
        match self {
            Self::InProcess => "inproc",
            Self::Iceoryx2 => "iox2",
            Self::UnixSocket => "uds",
            Self::Udp => "udp",
            Self::TemperS1 => "s1",
            Self::Iceoryx2Handoff => "iox2-handoff",
            Self::TemperS0(S0Stage::Trial) => "s0",
            Self::TemperS0(S0Stage::Scene) => "s0-scene",
            Self::TemperS0(S0Stage::Arm) => "s0-arm",
            Self::TemperS0(S0Stage::Gripper) => "s0-gripper",
            Self::TemperS0(S0Stage::Frame) => "s0-frame",
            Self::TemperS0(S0Stage::Perception) => "s0-perception",
            Self::TemperS0(S0Stage::Learner) => "s0-learner",
        }
    }

    /// Every transport.
    pub fn all() -> impl Iterator<Item = Self> {
        [
            Self::InProcess,
            Self::Iceoryx2,
            Self::UnixSocket,
            Self::Udp,
            Self::TemperS1,
            Self::Iceoryx2Handoff,
        ]
        .into_iter()
        .chain(S0Stage::ALL.map(Self::TemperS0))
    }

    /// Parses [`Transport::code`]'s form.
    pub fn from_code(s: &str) -> Result<Self, BenchError> {
        Self::all()
            .find(|t| t.code() == s)
            .ok_or_else(|| BenchError::Option(format!("unknown transport `{s}`")))
    }

    /// The largest request this transport carries, bytes.
    pub fn max_payload(&self) -> usize {
        match self {
            // One datagram, minus the frame header's room.
            Self::Udp => 65_000,
            _ => usize::MAX,
        }
    }
}

/// Which comparison a path belongs to (rows are grouped by it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Group {
    /// The raw iceoryx2 floor between two processes.
    Floor,
    /// temper's own hops, through its runtime and actor processes.
    TemperHop,
    /// What a lab would otherwise use, and the one-process lower bound.
    Baseline,
    /// 64 B … 4 MB and a depth frame: loaned in place against copied through a socket.
    LargePayload,
    /// One S0 trial through the rig's processes, and its stages.
    S0Trial,
}

impl Group {
    /// The group's name in tables and CSV.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Floor => "floor",
            Self::TemperHop => "temper hop",
            Self::Baseline => "baseline",
            Self::LargePayload => "large payload",
            Self::S0Trial => "temper S0 trial",
        }
    }
}

/// One measured path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PathSpec {
    /// The comparison it belongs to.
    pub group: Group,
    /// How the bytes travel.
    pub transport: Transport,
    /// How both ends wait.
    pub mode: WaitMode,
    /// Request payload, bytes (the reply is [`crate::payload::REPLY_BYTES`]); 0 for an S0
    /// trial, whose requests differ.
    pub size: usize,
    /// Timed round trips.
    pub samples: usize,
}

impl PathSpec {
    /// A one-line name: `iceoryx2, busy-poll, 64 B`.
    pub fn name(&self) -> String {
        format!(
            "{}, {}, {}",
            self.transport.name(),
            self.mode_label(),
            self.size_label()
        )
    }

    /// The payload's label; an S0 trial's is `per trial`.
    pub fn size_label(&self) -> String {
        match self.transport {
            Transport::TemperS0(_) => "per trial".into(),
            _ => size_label(self.size),
        }
    }

    /// The rows measuring this path gives: one, or an S0 trial and each of its stages.
    pub fn rows(&self) -> Vec<PathSpec> {
        match self.transport {
            Transport::TemperS0(_) => S0Stage::ALL
                .map(|s| PathSpec {
                    transport: Transport::TemperS0(s),
                    ..self.clone()
                })
                .to_vec(),
            _ => vec![self.clone()],
        }
    }

    /// The wait mode's label; a function call waits for nothing (`none`).
    pub fn mode_label(&self) -> String {
        match self.transport {
            Transport::InProcess => "none".into(),
            _ => self.mode.label(),
        }
    }
}

/// The 640×480 organised depth frame of `[f32; 3]` points, bytes.
pub const DEPTH_FRAME_BYTES: usize = 640 * 480 * 12;

/// The small-message size, bytes.
pub const SMALL_BYTES: usize = 64;

/// The large-payload sizes: 64 B to 4 MiB by factors of 16, and the depth frame.
pub const LARGE_SIZES: [usize; 7] = [
    64,
    1 << 10,
    16 << 10,
    256 << 10,
    1 << 20,
    DEPTH_FRAME_BYTES,
    4 << 20,
];

/// `64 B`, `16 KiB`, `4 MiB`, `depth frame 3686400 B`.
pub fn size_label(size: usize) -> String {
    match size {
        DEPTH_FRAME_BYTES => format!("depth frame {size} B"),
        s if s >= 1 << 20 && s.is_multiple_of(1 << 20) => format!("{} MiB", s >> 20),
        s if s >= 1 << 10 && s.is_multiple_of(1 << 10) => format!("{} KiB", s >> 10),
        s => format!("{s} B"),
    }
}

/// Sample counts of one run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Counts {
    /// Timed round trips per small-message path.
    pub small: usize,
    /// Timed round trips per large-payload path.
    pub large: usize,
    /// Timed S0 trials per wait mode (and trials of each S0 throughput measurement).
    pub trials: usize,
    /// S1 epochs of each throughput measurement.
    pub epochs: usize,
}

/// The paths of one run, in the order they are measured; temper's hops only `with_temper`
/// (they need the `temper` binary).
pub fn plan(counts: Counts, spin: Duration, with_temper: bool) -> Vec<PathSpec> {
    let small = |group, transport, mode| PathSpec {
        group,
        transport,
        mode,
        size: SMALL_BYTES,
        samples: counts.small,
    };
    let spin = WaitMode::SpinThenBlock(spin);
    let mut paths = vec![
        small(Group::Floor, Transport::Iceoryx2, WaitMode::BusyPoll),
        small(Group::Floor, Transport::Iceoryx2, spin),
        small(Group::Floor, Transport::Iceoryx2, WaitMode::Blocking),
    ];
    if with_temper {
        for mode in [WaitMode::BusyPoll, spin, WaitMode::Blocking] {
            paths.push(PathSpec {
                size: size_of::<temper_protocol::gripper::GripperCommand>(),
                ..small(Group::TemperHop, Transport::TemperS1, mode)
            });
        }
        for mode in [WaitMode::BusyPoll, spin, WaitMode::Blocking] {
            paths.push(PathSpec {
                group: Group::S0Trial,
                transport: Transport::TemperS0(S0Stage::Trial),
                mode,
                size: 0,
                samples: counts.trials,
            });
        }
    }
    paths.extend([
        small(Group::Baseline, Transport::InProcess, WaitMode::BusyPoll),
        small(Group::Baseline, Transport::UnixSocket, WaitMode::Blocking),
        small(Group::Baseline, Transport::UnixSocket, WaitMode::BusyPoll),
        small(Group::Baseline, Transport::Udp, WaitMode::Blocking),
        small(Group::Baseline, Transport::Udp, WaitMode::BusyPoll),
    ]);
    for transport in [
        Transport::Iceoryx2,
        Transport::Iceoryx2Handoff,
        Transport::UnixSocket,
        Transport::InProcess,
    ] {
        for size in LARGE_SIZES {
            // Both processes block: the comparison is the copy, not the wake-up.
            let mode = match transport {
                Transport::InProcess => WaitMode::BusyPoll,
                _ => WaitMode::Blocking,
            };
            paths.push(PathSpec {
                group: Group::LargePayload,
                transport,
                mode,
                size,
                samples: counts.large,
            });
        }
    }
    // The hand-off without the blocking wake-up: 64 B and the depth frame, both ends polling.
    for size in [SMALL_BYTES, DEPTH_FRAME_BYTES] {
        paths.push(PathSpec {
            group: Group::LargePayload,
            transport: Transport::Iceoryx2Handoff,
            mode: WaitMode::BusyPoll,
            size,
            samples: counts.large,
        });
    }
    paths
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wait_modes_and_transports_round_trip_through_their_codes() {
        for m in [
            WaitMode::BusyPoll,
            WaitMode::Blocking,
            WaitMode::SpinThenBlock(Duration::from_micros(37)),
        ] {
            assert_eq!(WaitMode::decode(&m.encode()).unwrap(), m);
        }
        assert!(WaitMode::decode("spin:x").is_err());
        for t in Transport::all() {
            assert_eq!(Transport::from_code(t.code()).unwrap(), t);
        }
        assert_eq!(Transport::all().count(), 6 + S0Stage::ALL.len());
        assert!(Transport::from_code("tcp").is_err());
    }

    #[test]
    fn the_plan_has_the_floor_in_three_modes_and_every_large_size() {
        let counts = Counts {
            small: 100_000,
            large: 10_000,
            trials: 300,
            epochs: 1000,
        };
        let p = plan(counts, Duration::from_micros(50), false);
        assert!(p.iter().all(|s| s.transport != Transport::TemperS1));
        let with = plan(counts, Duration::from_micros(50), true);
        assert_eq!(
            with.iter().filter(|s| s.group == Group::TemperHop).count(),
            3
        );
        let s0: Vec<_> = with.iter().filter(|s| s.group == Group::S0Trial).collect();
        assert_eq!(s0.len(), 3, "one S0 trial path per wait mode");
        assert!(s0.iter().all(|s| s.samples == 300 && s.rows().len() == 7));
        assert!(p.iter().all(|s| s.group != Group::S0Trial));
        let floor: Vec<_> = p.iter().filter(|s| s.group == Group::Floor).collect();
        assert_eq!(floor.len(), 3);
        assert!(floor.iter().all(|s| s.samples == 100_000));
        for size in LARGE_SIZES {
            for t in [
                Transport::Iceoryx2,
                Transport::Iceoryx2Handoff,
                Transport::UnixSocket,
            ] {
                assert!(p.iter().any(|s| s.transport == t && s.size == size));
            }
        }
        assert!(p.iter().all(|s| s.size <= s.transport.max_payload()));
        assert!(LARGE_SIZES.contains(&DEPTH_FRAME_BYTES));
    }

    #[test]
    fn sizes_have_readable_labels() {
        assert_eq!(size_label(64), "64 B");
        assert_eq!(size_label(16 << 10), "16 KiB");
        assert_eq!(size_label(4 << 20), "4 MiB");
        assert_eq!(size_label(3_686_400), "depth frame 3686400 B");
    }
}
