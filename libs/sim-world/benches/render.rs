//! The S0 depth renderer's time per 640×480 frame of the rig's camera (the table alone and each
//! object, with the sensor effects on and off), and the cost of its noise source against
//! rand_distr's normals. Run with `cargo bench -p temper-sim-world --bench render`.

use std::hint::black_box;
use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use temper_protocol::s0_world::ObjectKind;
use temper_sim_world::graspability::{
    Bodies, DepthCamera, Frame, RenderConfig, SceneObject, ShapeError, TABLE, presented_pose,
    render_into,
};

/// The fastest of 40 frames, ms: other processes on a shared machine only ever slow a frame down.
fn fastest(objects: &[SceneObject], cfg: &RenderConfig) -> f64 {
    let mut frame = Frame::default();
    (0..40u64)
        .map(|seed| {
            let t = Instant::now();
            render_into(&mut frame, objects, &TABLE, &DepthCamera::rig(), cfg, seed);
            t.elapsed().as_secs_f64() * 1e3
        })
        .fold(f64::INFINITY, f64::min)
}

fn render_speed() -> Result<(), ShapeError> {
    let bodies = Bodies::new()?;
    let bare = RenderConfig {
        projector_shadows: false,
        ..RenderConfig::default().noiseless()
    };
    println!(
        "table only: {:.2} ms (bare {:.2} ms)",
        fastest(&[], &RenderConfig::default()),
        fastest(&[], &bare)
    );
    for kind in ObjectKind::ALL {
        let objects = [SceneObject {
            body: bodies.get(kind),
            pose: presented_pose(),
        }];
        let no_noise = RenderConfig {
            axial_noise: false,
            ..RenderConfig::default()
        };
        let no_shadows = RenderConfig {
            projector_shadows: false,
            ..RenderConfig::default()
        };
        println!(
            "{kind:?}: {:.2} ms per 640×480 frame (no noise {:.2}, no shadows {:.2}, bare {:.2})",
            fastest(&objects, &RenderConfig::default()),
            fastest(&objects, &no_noise),
            fastest(&objects, &no_shadows),
            fastest(&objects, &bare)
        );
    }
    Ok(())
}

fn noise_speed() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let t = Instant::now();
    let mut s = 0.0;
    for _ in 0..307_200 {
        let g: f64 = StandardNormal.sample(&mut rng);
        s += g;
    }
    println!(
        "normals: {:.2} ms ({})",
        t.elapsed().as_secs_f64() * 1e3,
        black_box(s)
    );
    let t = Instant::now();
    let mut x = 0u64;
    for _ in 0..307_200 {
        x ^= rng.next_u64();
    }
    println!(
        "u64s: {:.2} ms ({})",
        t.elapsed().as_secs_f64() * 1e3,
        black_box(x)
    );
}

fn main() -> Result<(), ShapeError> {
    render_speed()?;
    noise_speed();
    Ok(())
}
