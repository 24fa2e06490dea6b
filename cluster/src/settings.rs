//! The `[cluster]` section of an experiment file, and the endpoints hosts listen and dial on.
//!
//! ```toml
//! [cluster]
//! lab = "grasp-lab"                 # the namespace of every key; two labs on one network never mix
//! listen = ["tcp/10.0.0.1:7447"]    # the orchestrator's endpoints (default: loopback only)
//! lease_s = 1.0                     # a host unheard of this long is lost (zenoh's link lease)
//! hosts_s = 30.0                    # how long the start waits for the hosts its rigs need
//! credentials = "lab.credentials"   # `user:password` lines: agents must prove they are the lab's
//! plain_tcp = true                  # or: listening beyond loopback without credentials, said so
//! ```

use std::fmt;
use std::net::SocketAddr;
use std::str::FromStr;

use std::path::PathBuf;

use serde::{Deserialize, Serialize};
use temper_protocol::Seconds;

use crate::credentials::Credentials;

/// The orchestrator's default listen endpoint: loopback only, so nothing is reachable from
/// another host unless the experiment file says so.
pub const DEFAULT_LISTEN: &str = "tcp/127.0.0.1:7447";

/// A zenoh endpoint temper accepts: `tcp/<ip>:<port>`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct Endpoint {
    addr: SocketAddr,
}

/// An endpoint that is not `tcp/<ip>:<port>`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum EndpointError {
    /// Another transport than `tcp/` (this build links only zenoh's TCP transport).
    #[error("endpoint `{0}` is not `tcp/<ip>:<port>` (this build speaks TCP only)")]
    Transport(String),
    /// The address after `tcp/` is not `<ip>:<port>`.
    #[error(
        "endpoint `{0}`: `{1}` is not `<ip>:<port>` (a host name is not resolved: give its address)"
    )]
    Address(String, String),
}

impl Endpoint {
    /// The socket address.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// Whether only this host can reach it.
    pub fn is_loopback(&self) -> bool {
        self.addr.ip().is_loopback()
    }

    /// Whether it names every interface (`0.0.0.0`, `[::]`): fine to listen on, never to dial.
    pub fn is_unspecified(&self) -> bool {
        self.addr.ip().is_unspecified()
    }
}

impl FromStr for Endpoint {
    type Err = EndpointError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let rest = s
            .strip_prefix("tcp/")
            .ok_or_else(|| EndpointError::Transport(s.to_string()))?;
        let addr = rest
            .parse()
            .map_err(|_| EndpointError::Address(s.to_string(), rest.to_string()))?;
        Ok(Self { addr })
    }
}

impl TryFrom<String> for Endpoint {
    type Error = EndpointError;

    fn try_from(s: String) -> Result<Self, Self::Error> {
        s.parse()
    }
}

impl From<Endpoint> for String {
    fn from(e: Endpoint) -> Self {
        e.to_string()
    }
}

impl fmt::Display for Endpoint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "tcp/{}", self.addr)
    }
}

/// The `[cluster]` section: where the orchestrator listens and how fast a lost host is found.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ClusterSettings {
    /// The lab's name: every key lives under `temper/<lab>/`.
    pub lab: String,
    /// The orchestrator's listen endpoints.
    pub listen: Vec<Endpoint>,
    /// zenoh's link lease: a host unheard of this long is lost, and an agent that lost the
    /// orchestrator this long stops what it started.
    pub lease_s: Seconds,
    /// How long the start waits for the hosts the rigs' placement needs.
    pub hosts_s: Seconds,
    /// The lab's credentials file (see [`crate::credentials`]): an agent without them cannot
    /// open a session with the orchestrator.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub credentials: Option<PathBuf>,
    /// Listening beyond loopback with no credentials must be asked for by name.
    pub plain_tcp: bool,
}

impl Default for ClusterSettings {
    fn default() -> Self {
        Self {
            lab: "temper".into(),
            listen: vec![DEFAULT_LISTEN.parse().expect("the default endpoint parses")],
            lease_s: Seconds::lit(1.0),
            hosts_s: Seconds::lit(30.0),
            credentials: None,
            plain_tcp: false,
        }
    }
}

/// A `[cluster]` section that cannot be used; each names its field.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SettingsError {
    /// `lab` is not a key-expression chunk.
    #[error("cluster.lab `{0}` must be 1-32 characters of letters, digits, `-` and `_`")]
    Lab(String),
    /// `listen` is empty.
    #[error("cluster.listen is empty: the orchestrator needs an endpoint agents can dial")]
    NoListen,
    /// A non-loopback endpoint with no credentials and no `plain_tcp = true`.
    #[error(
        "cluster.listen `{0}` is reachable from other hosts, and this lab has no credentials: \
         give [cluster] `credentials`, or set `plain_tcp = true` to accept any peer"
    )]
    PlainTcp(Endpoint),
    /// The credentials file cannot be used.
    #[error("cluster.credentials: {0}")]
    Credentials(#[from] crate::credentials::CredentialsError),
}

impl ClusterSettings {
    /// Checks what serde cannot: the lab's name, and that plain TCP beyond loopback is asked for.
    pub fn validate(&self) -> Result<(), SettingsError> {
        check_name(&self.lab).map_err(|_| SettingsError::Lab(self.lab.clone()))?;
        if self.listen.is_empty() {
            return Err(SettingsError::NoListen);
        }
        if let Some(e) = self.listen.iter().find(|e| !e.is_loopback())
            && !self.plain_tcp
            && self.credentials.is_none()
        {
            return Err(SettingsError::PlainTcp(*e));
        }
        self.credentials()?;
        Ok(())
    }

    /// The lab's credentials, read and checked, if it has any.
    pub fn credentials(&self) -> Result<Option<Credentials>, SettingsError> {
        Ok(self
            .credentials
            .as_deref()
            .map(Credentials::read)
            .transpose()?)
    }
}

/// A name that can stand as one chunk of a key expression (a lab, a host): 1-32 characters
/// of letters, digits, `-` and `_`.
pub fn check_name(name: &str) -> Result<(), String> {
    let ok = !name.is_empty()
        && name.len() <= 32
        && name
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_');
    if ok {
        Ok(())
    } else {
        Err(format!(
            "`{name}` must be 1-32 characters of letters, digits, `-` and `_`"
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endpoints_parse_tcp_addresses_and_name_what_is_wrong() {
        let e: Endpoint = "tcp/10.200.0.1:7447".parse().unwrap();
        assert_eq!(e.to_string(), "tcp/10.200.0.1:7447");
        assert!(!e.is_loopback());
        assert!("tcp/[::1]:7447".parse::<Endpoint>().unwrap().is_loopback());
        assert!(
            "tcp/0.0.0.0:1"
                .parse::<Endpoint>()
                .unwrap()
                .is_unspecified()
        );
        let quic = "quic/10.0.0.1:7447".parse::<Endpoint>().unwrap_err();
        assert!(quic.to_string().contains("TCP only"), "{quic}");
        let host = "tcp/lab-pc:7447".parse::<Endpoint>().unwrap_err();
        assert!(host.to_string().contains("give its address"), "{host}");
    }

    #[test]
    fn the_default_listens_on_loopback_only_and_validates() {
        let s = ClusterSettings::default();
        assert_eq!(s.listen.len(), 1);
        assert!(s.listen[0].is_loopback());
        assert_eq!(s.lease_s.get(), 1.0);
        s.validate().unwrap();
    }

    #[test]
    fn plain_tcp_beyond_loopback_must_be_asked_for() {
        let mut s = ClusterSettings {
            listen: vec!["tcp/10.200.0.1:7447".parse().unwrap()],
            ..ClusterSettings::default()
        };
        let err = s.validate().unwrap_err().to_string();
        assert!(err.contains("plain_tcp = true"), "{err}");
        s.plain_tcp = true;
        s.validate().unwrap();
        // Credentials do instead, once their file reads.
        s.plain_tcp = false;
        s.credentials = Some(PathBuf::from("/nonexistent/lab.credentials"));
        let err = s.validate().unwrap_err().to_string();
        assert!(
            err.starts_with("cluster.credentials: credentials file /nonexistent"),
            "{err}"
        );
        let file =
            std::env::temp_dir().join(format!("temper-lab-{}.credentials", std::process::id()));
        std::fs::write(&file, "lab:s3cret\n").unwrap();
        s.credentials = Some(file.clone());
        s.validate().unwrap();
        std::fs::remove_file(file).unwrap();
    }

    #[test]
    fn bad_names_and_empty_listens_are_named() {
        let s = ClusterSettings {
            lab: "a/b".into(),
            ..ClusterSettings::default()
        };
        assert!(
            s.validate()
                .unwrap_err()
                .to_string()
                .contains("cluster.lab")
        );
        let s = ClusterSettings {
            listen: vec![],
            ..ClusterSettings::default()
        };
        assert_eq!(s.validate().unwrap_err(), SettingsError::NoListen);
        assert!(check_name("lab-pc-2").is_ok());
        assert!(check_name("").is_err() && check_name("x*").is_err());
        assert!(check_name(&"a".repeat(33)).is_err());
    }
}
