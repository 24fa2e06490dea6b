//! The camera actor's configuration (JSON from `--config`): one section per source, each
//! validated once at start by its own module ([`crate::coin::UdpConfig`],
//! [`crate::graspability::DepthConfig`], [`crate::graspability::PcdReplayConfig`]).

use serde::{Deserialize, Serialize};

use crate::coin::UdpConfig;
use crate::graspability::{DepthConfig, PcdReplayConfig};

/// The camera actor's configuration (JSON from `--config`).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// The S1 smart-camera UDP source.
    pub udp: UdpConfig,
    /// The S0 depth source rendered from the simulator's world (a sim rig); `None` = not this
    /// source.
    pub depth: Option<DepthConfig>,
    /// The S0 depth source replayed from PCD files; `None` = not this source. At most one of
    /// `depth` and `pcd` is set; neither = no depth frames.
    pub pcd: Option<PcdReplayConfig>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_section_parses_and_unknown_fields_are_refused() {
        let c: Config = serde_json::from_str(
            r#"{"udp":{"bind":"127.0.0.1:7100"},"depth":{"width":320,"height":240}}"#,
        )
        .unwrap();
        assert_eq!(c.udp.bind, "127.0.0.1:7100");
        assert_eq!(c.depth.map(|d| (d.width, d.height)), Some((320, 240)));
        assert_eq!(c.pcd, None);
        let e = serde_json::from_str::<Config>(r#"{"udp":{"port":7}}"#).unwrap_err();
        assert!(e.to_string().contains("port"), "{e}");
        let e = serde_json::from_str::<Config>(r#"{"dpeth":{}}"#).unwrap_err();
        assert!(e.to_string().contains("dpeth"), "{e}");
    }
}
