//! Every key expression of the control plane, under `temper/<lab>/`.
//!
//! | key | who declares it | what |
//! |---|---|---|
//! | `temper/*/register` | orchestrator, queryable | an agent registers ([`crate::wire::HostInfo`]); one of another lab is refused |
//! | `temper/<lab>/alive/orchestrator` | orchestrator, liveliness token | agents see it go |
//! | `temper/<lab>/alive/host/<host>` | agent, liveliness token | the orchestrator sees a host go |
//! | `temper/<lab>/host/<host>/ctl` | agent, queryable | start and signal processes ([`crate::wire::Request`]) |
//! | `temper/<lab>/host/<host>/events` | agent, reliable blocking publisher | exits, reports, checkpoints, heartbeats |

/// The keys of one lab.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Keys {
    root: String,
}

impl Keys {
    /// The keys under `temper/<lab>/` (`lab` checked by [`crate::settings::check_name`]).
    pub fn new(lab: &str) -> Self {
        Self {
            root: format!("temper/{lab}"),
        }
    }

    /// Where agents register.
    pub fn register(&self) -> String {
        format!("{}/register", self.root)
    }

    /// Where agents of any lab register: the orchestrator answers an agent of another lab
    /// too, with a refusal that names both labs, instead of leaving it to wait in silence.
    pub fn any_register() -> &'static str {
        "temper/*/register"
    }

    /// The lab a key of [`Keys::any_register`] names.
    pub fn lab_of_register(key: &str) -> Option<&str> {
        key.strip_prefix("temper/")?.strip_suffix("/register")
    }

    /// The orchestrator's liveliness token.
    pub fn orchestrator_alive(&self) -> String {
        format!("{}/alive/orchestrator", self.root)
    }

    /// A host's liveliness token.
    pub fn host_alive(&self, host: &str) -> String {
        format!("{}/alive/host/{host}", self.root)
    }

    /// Every host's liveliness token.
    pub fn hosts_alive(&self) -> String {
        format!("{}/alive/host/*", self.root)
    }

    /// The host named by a liveliness key of [`Keys::hosts_alive`].
    pub fn host_of_alive<'k>(&self, key: &'k str) -> Option<&'k str> {
        key.strip_prefix(&self.root)?.strip_prefix("/alive/host/")
    }

    /// A host's request queryable.
    pub fn host_ctl(&self, host: &str) -> String {
        format!("{}/host/{host}/ctl", self.root)
    }

    /// A host's event stream.
    pub fn host_events(&self, host: &str) -> String {
        format!("{}/host/{host}/events", self.root)
    }

    /// Every host's event stream.
    pub fn all_events(&self) -> String {
        format!("{}/host/*/events", self.root)
    }

    /// The host whose events a key of [`Keys::all_events`] carries.
    pub fn host_of_events<'k>(&self, key: &'k str) -> Option<&'k str> {
        key.strip_prefix(&self.root)?
            .strip_prefix("/host/")?
            .strip_suffix("/events")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_live_under_the_lab_and_name_their_host_back() {
        let k = Keys::new("grasp-lab");
        assert_eq!(k.register(), "temper/grasp-lab/register");
        assert_eq!(k.host_alive("A"), "temper/grasp-lab/alive/host/A");
        assert_eq!(k.host_of_alive(&k.host_alive("pc-2")), Some("pc-2"));
        assert_eq!(
            k.host_of_alive(&Keys::new("other").host_alive("pc-2")),
            None
        );
        assert_eq!(k.host_of_events(&k.host_events("B")), Some("B"));
        assert_eq!(k.host_of_events(&k.host_ctl("B")), None);
        assert_eq!(k.all_events(), "temper/grasp-lab/host/*/events");
        assert_eq!(Keys::lab_of_register(&k.register()), Some("grasp-lab"));
        assert_eq!(Keys::lab_of_register("temper/x/alive/orchestrator"), None);
    }
}
