//! What the types of the experiment file cannot say, checked once after the parse: names and
//! ids, the kinds and their sections, value ranges, and each rig against the kinds it serves.

use super::{ArmBusKind, Experiment, ExperimentKind, Invalid, RigSpec, ServoBusKind};

impl Experiment {
    /// Checks the parsed file; the error names the field.
    pub(super) fn validate(&self) -> Result<(), Invalid> {
        if self.name.is_empty()
            || !self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
        {
            return Err(Invalid::File(format!(
                "`name` = {:?} must be non-empty letters, digits, `-`, `_` or `.`",
                self.name
            )));
        }
        let kinds = self.kinds();
        if kinds.is_empty() {
            return Err(Invalid::File(
                "`kind` needs at least one of \"graspability\", \"coin\"".into(),
            ));
        }
        if kinds
            .iter()
            .enumerate()
            .any(|(i, k)| kinds[..i].contains(k))
        {
            return Err(Invalid::File(format!(
                "`kind` = {kinds:?} lists a kind twice"
            )));
        }
        if self.graspability.is_some() && !kinds.contains(&ExperimentKind::Graspability) {
            return Err(Invalid::File(
                "a [graspability] section needs `graspability` in `kind`".into(),
            ));
        }
        if self.coin.is_some() && !kinds.contains(&ExperimentKind::Coin) {
            return Err(Invalid::File(
                "a [coin] section needs `coin` in `kind`".into(),
            ));
        }
        if kinds.contains(&ExperimentKind::Graspability) {
            self.graspability_settings().validate()?;
        }
        if kinds.contains(&ExperimentKind::Coin) {
            self.coin
                .as_ref()
                .ok_or_else(|| Invalid::File("`kind = \"coin\"` needs a [coin] section".into()))?
                .validate()?;
        }
        self.validate_rigs()?;
        if let Some(c) = &self.cluster {
            c.validate().map_err(|e| Invalid::File(e.to_string()))?;
        }
        if let Some(r) = &self.record {
            r.validate()?;
        }
        self.supervision.validate()
    }

    /// A rig's `host` or `labels`: only with a [cluster] section, not both, and a host's name
    /// that can be one.
    fn validate_placement(&self, rig: &RigSpec) -> Result<(), Invalid> {
        let id = rig.id();
        let (host, labels) = rig.placement();
        if (host.is_some() || !labels.is_empty()) && self.cluster.is_none() {
            let what = match rig {
                RigSpec::Sim(_) => "`host` and `labels` place a rig on another host: they need",
                RigSpec::Real(_) => "`host` places a rig on another host: it needs",
            };
            return Err(Invalid::rig(id, format!("{what} a [cluster] section")));
        }
        if host.is_some() && !labels.is_empty() {
            return Err(Invalid::rig(
                id,
                "give `host` (this host) or `labels` (any host that has them), not both",
            ));
        }
        if let Some(Err(why)) = host.map(temper_cluster::settings::check_name) {
            return Err(Invalid::rig(id, format!("`host`: {why}")));
        }
        Ok(())
    }

    fn validate_rigs(&self) -> Result<(), Invalid> {
        if self.rigs.is_empty() {
            return Err(Invalid::File(
                "at least one [[rigs]] entry is needed".into(),
            ));
        }
        let mut ids: Vec<&str> = Vec::new();
        for rig in &self.rigs {
            let id = rig.id();
            if let Err(why) = check_rig_id(id) {
                return Err(Invalid::File(why));
            }
            if ids.contains(&id) {
                return Err(Invalid::File(format!("rig id {id:?} appears twice")));
            }
            ids.push(id);
            self.validate_placement(rig)?;
            match rig {
                RigSpec::Real(real) => {
                    let objects = self.graspability_settings().objects;
                    super::real_rig::validate_real(real, &self.kinds(), &objects)?;
                }
                RigSpec::Sim(sim) => {
                    if sim.servo_bus == ServoBusKind::EmulatedDynamixel && sim.realtime {
                        return Err(Invalid::rig(
                            id,
                            "`servo_bus = \"emulated-dynamixel\"` needs `realtime = false` (the \
                             emulated servos answer at once)",
                        ));
                    }
                    let remote = sim.host.is_some() || !sim.labels.is_empty();
                    if remote && sim.servo_bus == ServoBusKind::EmulatedDynamixel {
                        return Err(Invalid::rig(
                            id,
                            "an emulated Dynamixel bus runs on the orchestrator's host only: \
                             drop `host`/`labels` or use `servo_bus = \"sim\"`",
                        ));
                    }
                    if sim.arm_bus == ArmBusKind::EmulatedEgm
                        && self.kinds().contains(&ExperimentKind::Graspability)
                    {
                        return Err(Invalid::rig(
                            id,
                            "`arm_bus = \"emulated-egm\"` is S1's ABB IRB 140; S0's Cyton is on \
                             a Dynamixel bus (`servo_bus = \"emulated-dynamixel\"`)",
                        ));
                    }
                    if sim.arm_bus != ArmBusKind::EmulatedEgm && !sim.egm_faults.is_empty() {
                        return Err(Invalid::rig(
                            id,
                            "`egm_faults` are injected by the emulated EGM controller: they need \
                             `arm_bus = \"emulated-egm\"`",
                        ));
                    }
                    let controller = temper_egm::ControllerConfig {
                        faults: sim.egm_faults.clone(),
                        ..Default::default()
                    };
                    if let Some(p) = controller.problem() {
                        return Err(Invalid::rig(id, format!("`egm_faults`: {p}")));
                    }
                    if !(sim.timing_scale > 0.0 && sim.timing_scale.is_finite()) {
                        return Err(Invalid::rig(
                            id,
                            format!(
                                "`timing_scale` = {} must be a positive number",
                                sim.timing_scale
                            ),
                        ));
                    }
                }
            }
        }
        Ok(())
    }
}

/// A rig id is 1–32 letters, digits or `-` (it names files, services and keys).
pub fn check_rig_id(id: &str) -> Result<(), String> {
    if id.is_empty() || id.len() > 32 || !id.chars().all(|c| c.is_ascii_alphanumeric() || c == '-')
    {
        return Err(format!("rig id {id:?} must be 1-32 letters, digits or `-`"));
    }
    Ok(())
}
