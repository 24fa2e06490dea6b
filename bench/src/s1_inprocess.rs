//! The S1 epoch in one process, the throughput baseline: the gripper driver's own
//! `GripperService` (decode, plan the step, drive the backend, build the status) over a servo
//! bus that is a plain call into the simulator's world
//! (`temper_simulator::coin::serve_gripper_bus` on a `World`), with the same bus messages the
//! two processes exchange. What it leaves out is exactly the transport: no channels, no
//! wake-ups, no second or third process.

use temper_gripper_driver::{BackendFault, BusLink, GripperService, SimBackend};
use temper_protocol::gripper::{GripperCommand, GripperStatus};
use temper_protocol::servo::{ServoBusState, ServoBusWrite};
use temper_sim_world::coin::World;
use temper_simulator::coin::serve_gripper_bus;

use crate::BenchError;
use crate::s1::Epochs;

/// The simulator's gripper bus as a function call: one `ServoBusWrite` in, its
/// `ServoBusState` out, as the driver's sim backend and the simulator exchange them.
pub struct WorldBus {
    world: World,
    ids: [u8; 2],
}

impl WorldBus {
    /// A bus over a fresh world of `cfg` (the simulator process's own start).
    pub fn new(cfg: &temper_simulator::Config) -> Self {
        Self {
            world: World::new(&cfg.world()),
            ids: cfg.gripper.servo_ids,
        }
    }
}

impl BusLink for WorldBus {
    fn exchange(&mut self, msg: &ServoBusWrite) -> Result<ServoBusState, BackendFault> {
        Ok(serve_gripper_bus(&mut self.world, self.ids, msg).0)
    }
}

/// The default gripper driver over a default, non-realtime simulator world, both as the
/// bench's processes start them.
pub fn service() -> GripperService<SimBackend<WorldBus>> {
    let sim = temper_simulator::Config {
        realtime: false,
        ..Default::default()
    };
    let driver = temper_gripper_driver::Config::default();
    let bus = SimBackend::new(WorldBus::new(&sim), sim.gripper.servo_ids);
    GripperService::new(driver.fingers(), bus)
}

/// S1 epochs through `service` in this process.
pub fn epochs(
    service: &mut GripperService<SimBackend<WorldBus>>,
) -> Epochs<impl FnMut(GripperCommand) -> Result<GripperStatus, BenchError> + '_> {
    Epochs::new("S1 epochs in one process".into(), move |cmd| {
        Ok(service.handle(&cmd))
    })
}

#[cfg(test)]
mod tests {
    use temper_gripper_driver::GripperBackend;

    use super::*;
    use crate::measure::RoundTrip;

    #[test]
    fn the_world_bus_moves_the_fingers_it_is_written() {
        let cfg = temper_simulator::Config::default();
        let mut bus = SimBackend::new(WorldBus::new(&cfg), cfg.gripper.servo_ids);
        let r0 = bus.read().unwrap();
        let goals = r0.position.map(|p| p.saturating_sub(50));
        let r1 = bus.write_goals(goals).unwrap();
        assert_ne!(r1.position, r0.position);
        assert_eq!(bus.read().unwrap().position, r1.position);
    }

    #[test]
    fn in_process_epochs_run_through_several_resets() {
        let mut s = service();
        let mut e = epochs(&mut s);
        // 24 steps close a finger (S1 Table II): 100 epochs reset it several times, and
        // every status must be Done for the loop to go on.
        for seq in 1..=100 {
            e.prepare(seq).unwrap();
            e.round_trip(seq).unwrap();
        }
        let resets = e.opens() - 1;
        assert!(
            resets >= 3,
            "100 epochs reset the fingers only {resets} times"
        );
        assert!(
            resets <= 100 / 2,
            "a reset after nearly every epoch: {resets}"
        );
    }
}
