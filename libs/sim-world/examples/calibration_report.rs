//! Prints the calibration table of the S0 grasp model (the graspability module's docs): for
//! each object and approach, p over the antipodal sampler's pairs × seeds, the failures'
//! displacement and how they moved the object. Run with
//! `cargo run -p temper-sim-world --release --example calibration_report`.

use temper_protocol::s0_world::ObjectKind;
use temper_sim_world::graspability::calibration::{report, run};
use temper_sim_world::graspability::{Approach, Bodies};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let bodies = Bodies::new()?;
    for kind in ObjectKind::ALL {
        for approach in [Approach::TopDown, Approach::Side] {
            println!("{}", report(kind, approach, &run(&bodies, kind, approach)?));
        }
    }
    Ok(())
}
