//! The messages between the orchestrator and its agents, and their framing.
//!
//! Every message is `TMPR`, the sender's protocol version (u32, little endian), then the body
//! in the one codec of [`temper_protocol::codec`]. The version is read before the body, so a
//! peer of another build is refused with both versions named ([`WireError::Version`]) instead
//! of misreading a layout that changed. Nothing here does I/O.

use serde::{Deserialize, Serialize, de::DeserializeOwned};
use temper_protocol::PROTOCOL_VERSION;
use temper_protocol::codec::{self, CodecError};
use temper_protocol::control::{ActorKind, Report};

/// How often an agent sends the heartbeats it heard ([`HostEvent::Heartbeats`]): well within
/// any process's heartbeat timeout, and one message per host instead of one per process.
pub const HEARTBEAT_BATCH: std::time::Duration = std::time::Duration::from_millis(500);

/// The first four bytes of every cluster message.
pub const MAGIC: [u8; 4] = *b"TMPR";

/// A cluster message that cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum WireError {
    /// Fewer than eight bytes, or not starting with [`MAGIC`]: not a temper peer.
    #[error("not a temper cluster message ({0} bytes without the `TMPR` header)")]
    NotTemper(usize),
    /// A peer of another protocol version.
    #[error("the peer speaks temper protocol version {theirs}, this build {ours}")]
    Version {
        /// The peer's version.
        theirs: u32,
        /// This build's.
        ours: u32,
    },
    /// The body does not decode.
    #[error(transparent)]
    Codec(#[from] CodecError),
}

/// Frames `body` for the wire with this build's protocol version.
pub fn encode<T: Serialize>(body: &T) -> Result<Vec<u8>, WireError> {
    encode_as(PROTOCOL_VERSION, body)
}

/// Frames `body` claiming protocol `version`: how a test plays a peer of another build.
pub fn encode_as<T: Serialize>(version: u32, body: &T) -> Result<Vec<u8>, WireError> {
    let mut out = Vec::with_capacity(64);
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&version.to_le_bytes());
    out.extend_from_slice(&codec::encode(body)?);
    Ok(out)
}

/// The protocol version a framed message claims.
pub fn version_of(bytes: &[u8]) -> Result<u32, WireError> {
    match bytes {
        [m0, m1, m2, m3, v0, v1, v2, v3, ..] if [*m0, *m1, *m2, *m3] == MAGIC => {
            Ok(u32::from_le_bytes([*v0, *v1, *v2, *v3]))
        }
        _ => Err(WireError::NotTemper(bytes.len())),
    }
}

/// Reads one framed `T` of this build's protocol version.
pub fn decode<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, WireError> {
    let theirs = version_of(bytes)?;
    if theirs != PROTOCOL_VERSION {
        return Err(WireError::Version {
            theirs,
            ours: PROTOCOL_VERSION,
        });
    }
    Ok(codec::decode(&bytes[8..])?)
}

/// What an agent tells the orchestrator of its host when it registers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HostInfo {
    /// The host's name in the lab (`--name`).
    pub name: String,
    /// This start of the agent (random at its start): the same agent registering again after
    /// a partition is told from a second agent that took its name.
    pub instance: u64,
    /// What it offers (`--labels`): `sim`, `cyton`, ….
    pub labels: Vec<String>,
    /// CPUs the agent may run processes on.
    pub cpus: u32,
    /// Its memory, in bytes.
    pub memory_bytes: u64,
    /// The temper build (`CARGO_PKG_VERSION`).
    pub temper_version: String,
    /// The real rigs attached to it (`--rigs`).
    pub real_rigs: Vec<String>,
    /// The agent's pid on its host.
    pub pid: u32,
}

/// The orchestrator's answer to a registration.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub enum Registered {
    /// The host is part of the lab; `orchestrator` names the orchestrator's instance.
    Accepted {
        /// The orchestrator's instance (its host name and pid).
        orchestrator: String,
    },
    /// The host is refused, and why.
    Refused(Refusal),
}

/// Why a host is refused.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, thiserror::Error)]
pub enum Refusal {
    /// The agent was built from another protocol version.
    #[error("the agent speaks temper protocol version {agent}, the orchestrator {orchestrator}")]
    ProtocolVersion {
        /// The agent's version.
        agent: u32,
        /// The orchestrator's.
        orchestrator: u32,
    },
    /// The peer does not have the lab's credentials (zenoh refused it in its handshake).
    #[error("it does not have the lab's credentials (zenoh: {0})")]
    Credentials(String),
    /// The agent asked for another lab.
    #[error("the agent asked for lab `{agent}`; this orchestrator serves lab `{orchestrator}`")]
    WrongLab {
        /// The agent's lab.
        agent: String,
        /// The orchestrator's.
        orchestrator: String,
    },
    /// Another agent of that name is up.
    #[error("another agent named `{0}` is registered and alive")]
    NameTaken(String),
    /// The name is not one chunk of a key.
    #[error("the host name {0}")]
    BadName(String),
    /// The registration did not decode.
    #[error("a registration that does not decode: {0}")]
    Malformed(String),
}

/// A request from the orchestrator to one agent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Request {
    /// Start a process.
    Start(StartProcess),
    /// Send `signal` to process `id`, if it runs.
    Signal {
        /// The orchestrator's process id.
        id: u64,
        /// The signal number.
        signal: i32,
    },
}

/// A process the orchestrator wants on a host: `temper actor <kind>` in the agent's domain.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StartProcess {
    /// The orchestrator's id for it (its process table's key).
    pub id: u64,
    /// Which actor.
    pub kind: ActorKind,
    /// `--rig`.
    pub rig: String,
    /// `--config`, as JSON.
    pub config_json: String,
    /// `--spin-us`.
    pub spin_us: u64,
    /// The CPUs it may run on; empty: any.
    pub cpus: Vec<usize>,
    /// The orchestrator's output folder: paths under it in the config are mapped onto the
    /// agent's run folder for this orchestrator.
    pub out_dir: String,
    /// Files the process reads, relative to the output folder, with their bytes (a sim rig's
    /// pair fixtures, a learner's checkpoint).
    pub files: Vec<(String, Vec<u8>)>,
    /// A learner's checkpoint file, relative to the output folder: sent back with each of its
    /// reports.
    pub checkpoint: Option<String>,
}

/// An agent's answer to a [`Request`].
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub enum Answer {
    /// The process started with this pid on the agent's host.
    Started {
        /// Its pid.
        pid: u32,
    },
    /// The signal was sent (or the process had already exited).
    Signalled,
    /// The request could not be carried out, and why.
    Failed(String),
}

/// What an agent publishes to the orchestrator, in order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum HostEvent {
    /// Process `id` exited with this raw wait status.
    Exit {
        /// The orchestrator's process id.
        id: u64,
        /// The raw wait status (`ExitStatus::into_raw`).
        status: i32,
    },
    /// A report of a process on the host; a learner's carries its checkpoint as it stood
    /// when the report arrived (the learner writes it before it reports).
    Report {
        /// The orchestrator's id of the learner that sent it, when the agent knows it.
        from: Option<u64>,
        /// The report.
        report: Report,
        /// The learner's checkpoint file, if it has one.
        checkpoint: Option<Vec<u8>>,
    },
    /// The processes that sent a heartbeat since the agent's last such event: an agent
    /// gathers them and sends one event every [`HEARTBEAT_BATCH`], not one per process.
    Heartbeats {
        /// Their orchestrator's process ids.
        ids: Vec<u64>,
    },
    /// A control message on the host that did not decode.
    Malformed(String),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_message_round_trips_with_its_version_in_front() {
        let ev = HostEvent::Exit { id: 7, status: 9 };
        let bytes = encode(&ev).unwrap();
        assert_eq!(&bytes[..4], b"TMPR");
        assert_eq!(version_of(&bytes).unwrap(), PROTOCOL_VERSION);
        assert_eq!(decode::<HostEvent>(&bytes).unwrap(), ev);
    }

    #[test]
    fn a_peer_of_another_version_is_named_with_both_versions() {
        let bytes = encode_as(PROTOCOL_VERSION + 1, &HostEvent::Exit { id: 1, status: 0 }).unwrap();
        let err = decode::<HostEvent>(&bytes).unwrap_err();
        assert!(
            matches!(err, WireError::Version { theirs, ours } if theirs == PROTOCOL_VERSION + 1 && ours == PROTOCOL_VERSION)
        );
        let text = err.to_string();
        assert!(
            text.contains(&format!("version {}", PROTOCOL_VERSION + 1)),
            "{text}"
        );
    }

    #[test]
    fn foreign_short_and_corrupt_bytes_are_refused_by_name() {
        assert!(matches!(
            decode::<HostEvent>(b"GET / HTTP/1.1"),
            Err(WireError::NotTemper(14))
        ));
        assert!(matches!(
            decode::<HostEvent>(b"TMPR"),
            Err(WireError::NotTemper(4))
        ));
        let mut bytes = encode(&HostEvent::Malformed("x".into())).unwrap();
        bytes.push(0);
        assert!(matches!(
            decode::<HostEvent>(&bytes),
            Err(WireError::Codec(CodecError::TrailingBytes { .. }))
        ));
        let bytes = encode(&Answer::Signalled).unwrap();
        assert!(matches!(
            decode::<HostEvent>(&bytes[..9]),
            Err(WireError::Codec(_))
        ));
    }
}
