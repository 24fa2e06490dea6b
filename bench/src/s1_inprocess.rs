//! The S1 epoch in one process, the throughput baseline: the gripper driver's own
//! `GripperService` (decode, plan the step, drive the backend, build the status) over a servo
//! bus that is a plain call into the simulator's world (`temper_simulator::serve_gripper_bus`
//! on a `World`), with the same bus messages the two processes exchange. What it leaves out is
//! exactly the transport: no channels, no wake-ups, no second or third process.

use temper_gripper_driver::{
    BackendFault, FingerReadings, GripperBackend, GripperService, readings_from,
};
use temper_protocol::Header;
use temper_protocol::gripper::{GripperCommand, GripperStatus};
use temper_protocol::servo::ServoBusWrite;
use temper_simulator::{World, serve_gripper_bus};

use crate::BenchError;
use crate::s1::Epochs;

/// The simulator's gripper bus as a function call: one `ServoBusWrite` in, its
/// `ServoBusState` out, as the driver's sim backend and the simulator exchange them.
pub struct WorldBus {
    world: World,
    ids: [u8; 2],
    seq: u64,
    trace_id: u64,
}

impl WorldBus {
    /// A bus over a fresh world of `cfg` (the simulator process's own start).
    pub fn new(cfg: &temper_simulator::Config) -> Self {
        Self {
            world: World::new(cfg),
            ids: cfg.gripper.servo_ids,
            seq: 0,
            trace_id: 0,
        }
    }

    fn exchange(&mut self, goals: Option<[u16; 2]>) -> Result<FingerReadings, BackendFault> {
        self.seq += 1;
        let msg = ServoBusWrite::new(
            Header::new(self.seq, self.trace_id),
            &self.ids,
            goals.as_ref().map(|g| g.as_slice()),
        );
        let (reply, _motion) = serve_gripper_bus(&mut self.world, self.ids, &msg);
        readings_from(&reply, self.ids)
    }
}

impl GripperBackend for WorldBus {
    fn read(&mut self) -> Result<FingerReadings, BackendFault> {
        self.exchange(None)
    }

    fn write_goals(&mut self, goals: [u16; 2]) -> Result<FingerReadings, BackendFault> {
        self.exchange(Some(goals))
    }

    fn set_trace(&mut self, trace_id: u64) {
        self.trace_id = trace_id;
    }
}

/// The default gripper driver over a default, non-realtime simulator world, both as the
/// bench's processes start them.
pub fn service() -> GripperService<WorldBus> {
    let sim = temper_simulator::Config {
        realtime: false,
        ..Default::default()
    };
    let driver = temper_gripper_driver::Config::default();
    GripperService::new(driver.fingers(), WorldBus::new(&sim))
}

/// S1 epochs through `service` in this process.
pub fn epochs(
    service: &mut GripperService<WorldBus>,
) -> Epochs<impl FnMut(GripperCommand) -> Result<GripperStatus, BenchError> + '_> {
    Epochs::new("S1 epochs in one process".into(), move |cmd| {
        Ok(service.handle(&cmd))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measure::RoundTrip;

    #[test]
    fn the_world_bus_moves_the_fingers_it_is_written() {
        let mut bus = WorldBus::new(&temper_simulator::Config::default());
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
    }
}
