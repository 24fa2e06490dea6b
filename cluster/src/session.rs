//! A zenoh session opened the one way temper opens them: peer mode, explicit endpoints, no
//! multicast or gossip scouting (many lab networks and CI machines forbid multicast, and a
//! host found by chance is a host nobody configured), and a short link lease so a lost host
//! is noticed in about a second rather than zenoh's default ten.

use std::time::Duration;

use crate::credentials::Credentials;
use crate::keys::Keys;
use crate::settings::Endpoint;

/// What a session is for, and so which endpoints it opens.
#[derive(Debug, Clone, Copy)]
pub enum Role<'a> {
    /// The orchestrator: listens on these endpoints, dials nobody; with credentials, admits
    /// only peers that prove a line of the file.
    Orchestrator {
        /// Its listen endpoints.
        listen: &'a [Endpoint],
        /// The lab's credentials.
        credentials: Option<&'a Credentials>,
    },
    /// An agent: dials the orchestrator, listens nowhere (no open port on a rig PC); with
    /// credentials, proves the file's first line.
    Agent {
        /// The orchestrator's endpoints.
        connect: &'a [Endpoint],
        /// The lab's credentials.
        credentials: Option<&'a Credentials>,
    },
}

/// A session that could not be opened.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    /// zenoh refused a configuration key (a bug here, named with the key).
    #[error("zenoh refuses its configuration `{key}`: {why}")]
    Config {
        /// The key.
        key: String,
        /// zenoh's reason.
        why: String,
    },
    /// zenoh could not open the session (an endpoint in use, an address not on this host).
    #[error("cannot open the cluster session on {endpoints}: {why}")]
    Open {
        /// The endpoints it was to listen on or dial.
        endpoints: String,
        /// zenoh's reason.
        why: String,
    },
}

/// zenoh's configuration for `role` with link lease `lease`.
pub fn config(role: Role<'_>, lease: Duration) -> Result<zenoh::Config, SessionError> {
    let list = |eps: &[Endpoint]| {
        let quoted: Vec<String> = eps.iter().map(|e| format!("\"{e}\"")).collect();
        format!("[{}]", quoted.join(","))
    };
    // A JSON string literal is a JSON5 one.
    let quoted = |s: &str| serde_json::Value::from(s).to_string();
    let (listen, connect, auth) = match role {
        Role::Orchestrator {
            listen,
            credentials,
        } => (
            list(listen),
            "[]".to_string(),
            credentials.map(|c| {
                vec![(
                    "transport/auth/usrpwd/dictionary_file",
                    quoted(&c.path.display().to_string()),
                )]
            }),
        ),
        Role::Agent {
            connect,
            credentials,
        } => (
            "[]".to_string(),
            list(connect),
            credentials.map(|c| {
                vec![
                    ("transport/auth/usrpwd/user", quoted(&c.user)),
                    ("transport/auth/usrpwd/password", quoted(&c.password)),
                ]
            }),
        ),
    };
    let lease_ms = lease.as_millis().max(100).to_string();
    let keys = [
        ("mode", "\"peer\"".to_string()),
        ("scouting/multicast/enabled", "false".into()),
        ("scouting/gossip/enabled", "false".into()),
        ("listen/endpoints", listen),
        ("connect/endpoints", connect),
        // Re-dial a lost orchestrator every second, not up to every four.
        (
            "connect/retry",
            r#"{"period_init_ms": 250, "period_max_ms": 1000, "period_increase_factor": 2}"#.into(),
        ),
        ("transport/link/tx/lease", lease_ms),
        ("transport/link/tx/keep_alive", "4".into()),
    ];
    let mut c = zenoh::Config::default();
    for (key, value) in keys.into_iter().chain(auth.into_iter().flatten()) {
        c.insert_json5(key, &value)
            .map_err(|e| SessionError::Config {
                key: format!("{key} = {value}"),
                why: e.to_string(),
            })?;
    }
    Ok(c)
}

/// An open session and the keys of its lab.
pub struct Session {
    z: zenoh::Session,
    keys: Keys,
}

impl Session {
    /// Opens a session of `role` in `lab`.
    pub async fn open(role: Role<'_>, lab: &str, lease: Duration) -> Result<Self, SessionError> {
        let endpoints = match role {
            Role::Orchestrator { listen, .. } => listen,
            Role::Agent { connect, .. } => connect,
        };
        let z = zenoh::open(config(role, lease)?)
            .await
            .map_err(|e| SessionError::Open {
                endpoints: endpoints
                    .iter()
                    .map(Endpoint::to_string)
                    .collect::<Vec<_>>()
                    .join(", "),
                why: e.to_string(),
            })?;
        Ok(Self {
            z,
            keys: Keys::new(lab),
        })
    }

    /// The zenoh session.
    pub fn z(&self) -> &zenoh::Session {
        &self.z
    }

    /// The lab's keys.
    pub fn keys(&self) -> &Keys {
        &self.keys
    }

    /// Closes the session: its liveliness tokens go at once, not at the lease's end.
    pub async fn close(self) {
        if let Err(e) = self.z.close().await {
            tracing::debug!("closing the cluster session: {e}");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn get(c: &zenoh::Config, key: &str) -> String {
        c.get_json(key).unwrap()
    }

    #[test]
    fn an_agent_dials_only_the_orchestrator_and_scouts_nothing() {
        let orch: Vec<Endpoint> = vec!["tcp/10.200.0.1:7447".parse().unwrap()];
        let c = config(
            Role::Agent {
                connect: &orch,
                credentials: None,
            },
            Duration::from_secs(1),
        )
        .unwrap();
        assert_eq!(get(&c, "mode"), "\"peer\"");
        assert_eq!(get(&c, "scouting/multicast/enabled"), "false");
        assert_eq!(get(&c, "scouting/gossip/enabled"), "false");
        assert!(get(&c, "connect/endpoints").contains("tcp/10.200.0.1:7447"));
        assert!(!get(&c, "listen/endpoints").contains("tcp/"));
        assert_eq!(get(&c, "transport/link/tx/lease"), "1000");
        assert!(
            get(&c, "connect/retry").contains("\"period_max_ms\":1000"),
            "{}",
            get(&c, "connect/retry")
        );
    }

    #[test]
    fn the_orchestrator_listens_where_it_is_told_and_dials_nobody() {
        let listen: Vec<Endpoint> = vec!["tcp/127.0.0.1:7447".parse().unwrap()];
        let c = config(
            Role::Orchestrator {
                listen: &listen,
                credentials: None,
            },
            Duration::from_millis(20),
        )
        .unwrap();
        assert!(get(&c, "listen/endpoints").contains("tcp/127.0.0.1:7447"));
        assert!(!get(&c, "connect/endpoints").contains("tcp/"));
        // A lease under 100 ms would drop healthy links on a loaded machine.
        assert_eq!(get(&c, "transport/link/tx/lease"), "100");
    }

    #[test]
    fn credentials_become_zenohs_dictionary_and_an_agents_user_and_password() {
        let cred = Credentials {
            path: "/etc/temper/lab \"1\".credentials".into(),
            user: "lab".into(),
            password: "s3\"cret".into(),
        };
        let eps: Vec<Endpoint> = vec!["tcp/10.200.0.1:7447".parse().unwrap()];
        let o = config(
            Role::Orchestrator {
                listen: &eps,
                credentials: Some(&cred),
            },
            Duration::from_secs(1),
        )
        .unwrap();
        assert!(
            get(&o, "transport/auth/usrpwd/dictionary_file").contains("lab \\\"1\\\".credentials")
        );
        let a = config(
            Role::Agent {
                connect: &eps,
                credentials: Some(&cred),
            },
            Duration::from_secs(1),
        )
        .unwrap();
        assert_eq!(get(&a, "transport/auth/usrpwd/user"), "\"lab\"");
        assert_eq!(get(&a, "transport/auth/usrpwd/password"), "\"s3\\\"cret\"");
    }
}
