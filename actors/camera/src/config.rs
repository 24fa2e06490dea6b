//! The camera's configuration, validated once at load into [`UdpSettings`].

use std::fmt;
use std::net::{IpAddr, SocketAddr, ToSocketAddrs};
use std::time::Duration;

use serde::{Deserialize, Serialize};

use crate::receiver::AllowList;

/// The camera actor's configuration (JSON from `--config`).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// The S1 smart-camera UDP source.
    pub udp: UdpConfig,
    /// The S0 depth source rendered from the simulator's world (a sim rig); `None` = not this
    /// source.
    pub depth: Option<crate::depth_sim::DepthConfig>,
    /// The S0 depth source replayed from PCD files; `None` = not this source. At most one of
    /// `depth` and `pcd` is set; neither = no depth frames.
    pub pcd: Option<crate::replay_config::PcdReplayConfig>,
}

/// The S1 smart-camera link (SPEC §4 "Smart camera (UDP)"); every field is an \[I\] value.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct UdpConfig {
    /// Address to listen on, `host:port`; port 0 picks a free port.
    pub bind: String,
    /// Address of an on-request smart camera to send the trigger to; `None` = passive (the
    /// camera pushes one datagram per cycle).
    pub trigger: Option<String>,
    /// How long a request waits for a valid reading, s.
    pub answer_timeout_s: f64,
    /// Source IPs whose datagrams are accepted; empty = any.
    pub allow_from: Vec<String>,
}

impl Default for UdpConfig {
    fn default() -> Self {
        Self {
            bind: "127.0.0.1:0".into(),
            trigger: None,
            answer_timeout_s: 3.0,
            allow_from: Vec::new(),
        }
    }
}

/// How the smart camera delivers readings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// The camera pushes a datagram every cycle (the paper's 2 s); a request waits for the next.
    Passive,
    /// The camera answers the trigger datagram sent to this address.
    OnRequest {
        /// Where the trigger goes.
        trigger: SocketAddr,
    },
}

impl fmt::Display for Mode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Mode::Passive => f.write_str("passive"),
            Mode::OnRequest { trigger } => write!(f, "on request, trigger to {trigger}"),
        }
    }
}

/// A [`UdpConfig`] after validation: resolved addresses and typed values.
#[derive(Debug, Clone, PartialEq)]
pub struct UdpSettings {
    /// Address to bind.
    pub bind: SocketAddr,
    /// Passive or on request.
    pub mode: Mode,
    /// How long a request waits for a valid reading.
    pub answer_timeout: Duration,
    /// Accepted source IPs.
    pub allow: AllowList,
}

/// A configuration value that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// An address does not resolve.
    #[error("`udp.{field}` = {value:?} is not a usable `host:port` address: {detail}")]
    Address {
        /// The field.
        field: &'static str,
        /// Its value.
        value: String,
        /// Why.
        detail: String,
    },
    /// `allow_from` holds something that is not an IP address.
    #[error("`udp.allow_from` entry {0:?} is not an IP address")]
    AllowEntry(String),
    /// The answer timeout is not a positive finite number of seconds.
    #[error("`udp.answer_timeout_s` = {0} must be a positive number of seconds")]
    Timeout(f64),
}

fn resolve(field: &'static str, value: &str) -> Result<SocketAddr, ConfigError> {
    let err = |detail: String| ConfigError::Address {
        field,
        value: value.to_string(),
        detail,
    };
    value
        .to_socket_addrs()
        .map_err(|e| err(e.to_string()))?
        .next()
        .ok_or_else(|| err("resolves to no address".into()))
}

impl UdpConfig {
    /// Checks every field and resolves the addresses.
    pub fn validate(&self) -> Result<UdpSettings, ConfigError> {
        let bind = resolve("bind", &self.bind)?;
        let mode = match &self.trigger {
            None => Mode::Passive,
            Some(t) => Mode::OnRequest {
                trigger: resolve("trigger", t)?,
            },
        };
        let answer_timeout = Duration::try_from_secs_f64(self.answer_timeout_s)
            .ok()
            .filter(|d| !d.is_zero())
            .ok_or(ConfigError::Timeout(self.answer_timeout_s))?;
        let ips = self
            .allow_from
            .iter()
            .map(|s| {
                s.trim()
                    .parse::<IpAddr>()
                    .map_err(|_| ConfigError::AllowEntry(s.clone()))
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(UdpSettings {
            bind,
            mode,
            answer_timeout,
            allow: AllowList::new(ips),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_passive_on_loopback_with_3_s() {
        let s = UdpConfig::default().validate().unwrap();
        assert_eq!(s.bind, "127.0.0.1:0".parse().unwrap());
        assert_eq!(s.mode, Mode::Passive);
        assert_eq!(s.answer_timeout, Duration::from_secs(3));
        assert!(s.allow.allows("10.1.2.3".parse().unwrap()));
    }

    #[test]
    fn parses_json_and_denies_unknown_fields() {
        let c: Config = serde_json::from_str(
            r#"{"udp":{"bind":"127.0.0.1:7100","trigger":"127.0.0.1:7101","allow_from":["127.0.0.1"]}}"#,
        )
        .unwrap();
        let s = c.udp.validate().unwrap();
        assert_eq!(s.bind.port(), 7100);
        assert_eq!(
            s.mode,
            Mode::OnRequest {
                trigger: "127.0.0.1:7101".parse().unwrap()
            }
        );
        assert!(!s.allow.allows("127.0.0.2".parse().unwrap()));
        let e = serde_json::from_str::<Config>(r#"{"udp":{"port":7}}"#).unwrap_err();
        assert!(e.to_string().contains("port"), "{e}");
    }

    #[test]
    fn rejects_bad_values_naming_them() {
        fn bad(f: impl Fn(&mut UdpConfig)) -> String {
            let mut c = UdpConfig::default();
            f(&mut c);
            c.validate().unwrap_err().to_string()
        }
        assert!(bad(|c| c.bind = "nowhere".into()).contains("udp.bind"));
        assert!(bad(|c| c.trigger = Some("1.2.3.4".into())).contains("udp.trigger"));
        assert!(bad(|c| c.allow_from = vec!["camera".into()]).contains("\"camera\""));
        for t in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e300] {
            assert!(bad(move |c| c.answer_timeout_s = t).contains("answer_timeout_s"));
        }
    }
}
