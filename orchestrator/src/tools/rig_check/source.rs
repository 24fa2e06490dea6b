//! Where `temper rig check` takes its buses from: a bus file (TOML, [`BusCheckConfig`]), or
//! (`--rig ID`) an experiment file's real rig, whose sections give each bus, its servos and
//! their limits as the drivers enforce them.

use std::path::Path;

use super::BusCheckConfig;
use crate::experiment::Experiment;

/// A bus file that does not match the format.
#[derive(Debug, thiserror::Error)]
#[error("{at}{toml}")]
pub struct BusFileError {
    /// The field's path and a colon (`` `move_timeout_s`: ``), empty for the file as a whole.
    at: String,
    /// toml's message, with the line and column.
    toml: toml::de::Error,
}

/// Parses a bus file; an error names the field's path (`move_timeout_s`, `bus.port`), then
/// toml's line, column and message.
pub fn parse_bus_file(text: &str) -> Result<BusCheckConfig, BusFileError> {
    let de = toml::Deserializer::parse(text).map_err(|toml| BusFileError {
        at: String::new(),
        toml,
    })?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let at = match e.path().to_string() {
            path if path == "." => String::new(),
            path => format!("`{path}`: "),
        };
        BusFileError {
            at,
            toml: e.into_inner(),
        }
    })
}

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
            crate::deployment::real_rig::experiment_bus_checks(&Experiment::load(file)?, id, bus)?
                .into_iter()
                .map(|(_, c)| c)
                .collect()
        }
        None => {
            let text = std::fs::read_to_string(file)
                .map_err(|e| anyhow::anyhow!("cannot read {}: {e}", file.display()))?;
            vec![parse_bus_file(&text).map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))?]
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

/// The IRB 140 of rig `rig` of the experiment `file` to check over EGM, if it has one and
/// `bus` is none or `arm`.
pub fn arm_check_from(
    file: &Path,
    rig: Option<&str>,
    bus: Option<&str>,
) -> anyhow::Result<Option<crate::experiment::real_rig::AbbEgmArm>> {
    let Some(id) = rig else {
        return Ok(None);
    };
    if bus.is_some_and(|b| b != "arm") {
        return Ok(None);
    }
    let exp = Experiment::load(file)?;
    Ok(exp.rigs.iter().find_map(|r| match r {
        crate::experiment::RigSpec::Real(real) if real.id == id => real.abb_egm().cloned(),
        _ => None,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bus_file_move_timeout_out_of_bounds_is_refused_naming_the_field_and_the_bound() {
        let file = |t: &str| {
            format!(
                "move_timeout_s = {t}\n[bus]\nport = \"/dev/ttyUSB0\"\n[[servos]]\nid = 1\nlimits = [800, 2000]\n"
            )
        };
        let ok = parse_bus_file(&file("0.5")).unwrap();
        assert_eq!(ok.move_timeout_s.get(), 0.5);
        for (t, bound) in [
            ("1e20", "beyond the bound of 1000000 s"),
            ("0", "must be more than 0 s"),
            ("-1", "must be more than 0 s"),
            ("nan", "is not a finite number of seconds"),
            ("inf", "is not a finite number of seconds"),
        ] {
            let m = parse_bus_file(&file(t)).unwrap_err().to_string();
            assert!(m.starts_with("`move_timeout_s`: "), "{t}: {m}");
            assert!(m.contains(bound) && m.contains("line 1"), "{t}: {m}");
        }
        // Within the type's bounds but beyond a move's: refused before any byte is sent.
        let slow = parse_bus_file(&file("61")).unwrap();
        let e = slow.validate().unwrap_err();
        assert_eq!(e.field, "move_timeout_s");
        assert!(e.to_string().contains("at most 60 s, is 61"), "{e}");
    }
}
