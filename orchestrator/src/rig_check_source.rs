//! Where `temper rig check` takes its buses from: a bus file (TOML, [`BusCheckConfig`]), or
//! (`--rig ID`) an experiment file's real rig, whose sections give each bus, its servos and
//! their limits as the drivers enforce them.

use std::path::Path;

use super::BusCheckConfig;
use crate::experiment::Experiment;

/// The buses to check, in order: the bus file `file`; or, with `rig`, the buses of that real
/// rig of the experiment `file` (only the one named `bus`, if given). `port` replaces the one
/// bus's port; it is refused for a rig with more than one bus.
pub fn checks_from(
    file: &Path,
    rig: Option<&str>,
    bus: Option<&str>,
    port: Option<String>,
) -> anyhow::Result<Vec<BusCheckConfig>> {
    let mut checks: Vec<BusCheckConfig> = match rig {
        Some(id) => {
            crate::real_rig_deploy::experiment_bus_checks(&Experiment::load(file)?, id, bus)?
                .into_iter()
                .map(|(_, c)| c)
                .collect()
        }
        None => {
            let text = std::fs::read_to_string(file)
                .map_err(|e| anyhow::anyhow!("cannot read {}: {e}", file.display()))?;
            vec![toml::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))?]
        }
    };
    if let Some(p) = port {
        let [cfg] = checks.as_mut_slice() else {
            anyhow::bail!(
                "--port names one bus, and rig {} has {}: pick one with --bus",
                rig.unwrap_or_default(),
                checks.len()
            );
        };
        cfg.bus.port = p;
    }
    Ok(checks)
}
