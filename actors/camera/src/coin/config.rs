//! The S1 smart-camera link's configuration (`"udp"` in the camera's JSON), validated once at
//! load into [`UdpSettings`].

use std::fmt;
use std::net::{IpAddr, SocketAddr, ToSocketAddrs};
use std::time::Duration;

use serde::{Deserialize, Serialize};
use temper_protocol::Seconds;

use super::receiver::AllowList;

/// The S1 smart-camera link (science §4.4); every field is an \[I\] value.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct UdpConfig {
    /// Address to listen on, `host:port`; port 0 picks a free port.
    pub bind: String,
    /// Address of an on-request smart camera to send the trigger to; `None` = passive (the
    /// camera pushes one datagram per cycle).
    pub trigger: Option<String>,
    /// How long a request waits for a valid reading.
    pub answer_timeout_s: Seconds,
    /// Source IPs whose datagrams are accepted; empty = any.
    pub allow_from: Vec<String>,
}

impl Default for UdpConfig {
    fn default() -> Self {
        Self {
            bind: "127.0.0.1:0".into(),
            trigger: None,
            answer_timeout_s: Seconds::lit(3.0),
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
pub enum UdpConfigError {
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
}

fn resolve(field: &'static str, value: &str) -> Result<SocketAddr, UdpConfigError> {
    let err = |detail: String| UdpConfigError::Address {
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
    pub fn validate(&self) -> Result<UdpSettings, UdpConfigError> {
        let bind = resolve("bind", &self.bind)?;
        let mode = match &self.trigger {
            None => Mode::Passive,
            Some(t) => Mode::OnRequest {
                trigger: resolve("trigger", t)?,
            },
        };
        let answer_timeout = self.answer_timeout_s.duration();
        let ips = self
            .allow_from
            .iter()
            .map(|s| {
                s.trim()
                    .parse::<IpAddr>()
                    .map_err(|_| UdpConfigError::AllowEntry(s.clone()))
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
        let c: UdpConfig = serde_json::from_str(
            r#"{"bind":"127.0.0.1:7100","trigger":"127.0.0.1:7101","allow_from":["127.0.0.1"]}"#,
        )
        .unwrap();
        let s = c.validate().unwrap();
        assert_eq!(s.bind.port(), 7100);
        assert_eq!(
            s.mode,
            Mode::OnRequest {
                trigger: "127.0.0.1:7101".parse().unwrap()
            }
        );
        assert!(!s.allow.allows("127.0.0.2".parse().unwrap()));
        let e = serde_json::from_str::<UdpConfig>(r#"{"port":7}"#).unwrap_err();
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
    }

    #[test]
    fn a_bad_answer_timeout_is_refused_at_parse_naming_the_bound() {
        assert_eq!(
            temper_protocol::seconds::out_of_bounds_accepted::<UdpConfig>(&["answer_timeout_s"]),
            Vec::<String>::new()
        );
        let c: UdpConfig = serde_json::from_str(r#"{"answer_timeout_s":0.25}"#).unwrap();
        assert_eq!(
            c.validate().unwrap().answer_timeout,
            Duration::from_millis(250)
        );
    }
}
