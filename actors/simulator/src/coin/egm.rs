//! S1's arm as an emulated ABB IRB 140 controller running EGM ([`temper_egm::emulator`]): the
//! arm driver's EGM backend streams joint setpoints to it over UDP as it would to the robot,
//! and each time the axes come into position at a new setpoint, the world's tool moves to
//! where they put it ([`temper_egm::tool::tool_position`], the same function the driver's goal
//! comes from, so the world gets the same tool positions as over the sim arm link).
//!
//! The world's clock counts the motion as it does for the sim link (the tool's path at the
//! arm's speed): the world's timing model is the world's, whatever carries the arm.

use std::net::SocketAddr;

use serde::{Deserialize, Serialize};
use temper_egm::tool::{joint_goal, tool_position};
use temper_egm::{ControllerConfig, EmulatedController, EmulatorLink};
use temper_sim_world::coin::ArmConfig;

use crate::shared_rig::SharedRig;

/// The emulated controller (the simulator's `egm` section).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct EgmEmulatorConfig {
    /// Where the controller listens (port 0: any free one).
    #[serde(default = "any_port")]
    pub bind: String,
    /// Where it streams to: the arm driver's EGM port.
    pub sensor: String,
    /// The tool point on the flange, m (the arm driver's `tool.tcp_m`).
    #[serde(default = "default_tcp")]
    pub tcp_m: [f64; 3],
    /// The controller's dynamics and injected faults. Its axes start where the world's tool
    /// starts (`arm.initial_tool_m`, on the driver's default branch).
    #[serde(default)]
    pub controller: ControllerConfig,
}

fn any_port() -> String {
    "127.0.0.1:0".into()
}

fn default_tcp() -> [f64; 3] {
    [0.0, 0.0, 0.15]
}

/// A section the emulated controller cannot run with.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("`egm.{field}`: {problem}")]
pub struct EgmEmulatorError {
    /// The field.
    pub field: &'static str,
    /// What is wrong.
    pub problem: String,
}

fn bad(field: &'static str, problem: impl Into<String>) -> EgmEmulatorError {
    EgmEmulatorError {
        field,
        problem: problem.into(),
    }
}

impl EgmEmulatorConfig {
    fn addresses(&self) -> Result<(SocketAddr, SocketAddr), EgmEmulatorError> {
        let addr = |field, v: &str| {
            v.parse::<SocketAddr>()
                .map_err(|_| bad(field, format!("{v:?} is not an address and port")))
        };
        Ok((addr("bind", &self.bind)?, addr("sensor", &self.sensor)?))
    }

    /// The controller's settings with its axes where the world's tool starts.
    fn controller(&self, arm: &ArmConfig) -> Result<ControllerConfig, EgmEmulatorError> {
        let seed = ControllerConfig::default().initial_joints_deg;
        let initial = joint_goal(arm.initial_tool_m, self.tcp_m, &seed)
            .map_err(|e| bad("tcp_m", format!("the world's initial tool position: {e}")))?;
        let cfg = ControllerConfig {
            initial_joints_deg: initial,
            ..self.controller.clone()
        };
        if let Some(p) = cfg.problem() {
            return Err(bad("controller", p));
        }
        Ok(cfg)
    }

    /// Checks the section against the world's arm.
    pub fn validate(&self, arm: &ArmConfig) -> Result<(), EgmEmulatorError> {
        self.addresses()?;
        self.controller(arm).map(|_| ())
    }

    /// Starts the controller: `lockstep` unless the simulator paces in wall time.
    pub fn spawn(
        &self,
        arm: &ArmConfig,
        lockstep: bool,
        rig: &SharedRig,
    ) -> anyhow::Result<EmulatedController> {
        let (bind, sensor) = self.addresses()?;
        let cfg = self.controller(arm)?;
        let world = std::sync::Arc::clone(rig.world());
        let tcp = self.tcp_m;
        let c = EmulatedController::spawn(
            cfg,
            EmulatorLink {
                bind,
                sensor,
                lockstep,
                timing: false,
            },
            move |q| {
                let at = tool_position(q, tcp).map(f64::from);
                let mut w = world
                    .lock()
                    .unwrap_or_else(std::sync::PoisonError::into_inner);
                match w.move_tool(at) {
                    Ok(m) => crate::serve::report(&m),
                    Err(e) => tracing::warn!("EGM arrival not applied to the world: {e}"),
                }
                tracing::debug!(?at, "EGM axes in position");
            },
        )?;
        tracing::info!(addr = %c.local_addr(), %sensor, "emulated IRB 140 controller streaming");
        Ok(c)
    }
}
