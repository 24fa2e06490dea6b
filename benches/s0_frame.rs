//! S0 per-frame cost at 640×480 on one thread (`cargo bench --bench s0_frame`): rendering the rig's
//! depth frame per object (science §1.9 sensor model: noise, quantisation, projector shadows),
//! perceiving it (science §1.1–§1.5), and planning grasps on the perceived H (science §2:
//! Algorithm 1 + the feasibility filter with the Cyton IK).
//!
//! Method: every iteration is timed on its own with `Instant`; the distribution is reported as
//! nearest-rank percentiles of all samples (no outlier trimming), in µs. Warm-up iterations run
//! before and are not recorded. The benchmark runs on the calling thread only (nothing in the
//! pipeline spawns threads); it is not pinned to a core, and the machine's other load shows in
//! the tail. Results go to stdout and to `target/bench/s0_frame.{csv,md}`.

use std::error::Error;
use std::fmt::Write as _;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use temper_grasp_planning::{
    CytonReach, Feasibility, FeasibilityConfig, ObjectModel, Observation, PairConfig,
    generate_pairs,
};
use temper_perception::{PerceptionConfig, Scene, perceive};
use temper_protocol::s0_world::{GRIPPER, ObjectKind};
use temper_sim_world::graspability::{
    Bodies, DepthCamera, Frame, RenderConfig, SceneObject, TABLE, presented_pose, render,
    render_into,
};

mod common;

use common::{Machine, nearest_rank};

type BenchResult<T> = Result<T, Box<dyn Error>>;

/// Iterations per measurement when it is fast enough.
const ITERATIONS: usize = 1000;
/// The floor asked for; a measurement gets fewer only when 200 would exceed [`SLOW_BUDGET`].
const MIN_ITERATIONS: usize = 200;
/// Time one measurement may take when running [`ITERATIONS`] would be longer.
const BUDGET: Duration = Duration::from_secs(6);
/// Time a slow measurement may take before it runs fewer than [`MIN_ITERATIONS`].
const SLOW_BUDGET: Duration = Duration::from_secs(20);
/// Unrecorded iterations before each measurement (caches, branch predictors, allocator).
const WARMUP: usize = 10;
/// Distinct noisy frames per object that perception and planning cycle through.
const FRAME_POOL: usize = 4;

/// science §1.10 budget for rendering one frame, µs.
const RENDER_TARGET_US: f64 = 5_000.0;
/// science §1.10 budget for perceiving one frame, µs (PCL's organized segmentation takes ≈ 33 ms).
const PERCEPTION_TARGET_US: f64 = 10_000.0;

/// One measurement's distribution, µs.
struct Row {
    stage: &'static str,
    object: &'static str,
    iterations: usize,
    p50: f64,
    p90: f64,
    p99: f64,
    p999: f64,
    max: f64,
    target_us: Option<f64>,
    note: String,
}

impl Row {
    /// Where p50 and p99 stand against the target.
    fn verdict(&self) -> String {
        let Some(t) = self.target_us else {
            return "-".to_owned();
        };
        let mark = |v: f64| if v <= t { "within" } else { "OVER" };
        format!("p50 {}, p99 {}", mark(self.p50), mark(self.p99))
    }
}

/// Runs `step` (given the iteration index) [`WARMUP`] times unrecorded, then as many times as
/// the budget allows with each call timed, and summarises.
fn measure(
    stage: &'static str,
    object: &'static str,
    target_us: Option<f64>,
    mut step: impl FnMut(usize) -> BenchResult<()>,
) -> BenchResult<Row> {
    let start = Instant::now();
    for i in 0..WARMUP {
        step(i)?;
    }
    let estimate = start.elapsed() / WARMUP as u32;
    let fits =
        |budget: Duration| (budget.as_secs_f64() / estimate.as_secs_f64().max(1e-9)) as usize;
    let (iterations, note) = if fits(SLOW_BUDGET) < MIN_ITERATIONS {
        let n = fits(SLOW_BUDGET).max(20);
        (n, format!("only {n} iterations: ≈ {estimate:.1?} each"))
    } else {
        (
            fits(BUDGET).clamp(MIN_ITERATIONS, ITERATIONS),
            String::new(),
        )
    };
    let mut samples = Vec::with_capacity(iterations);
    for i in 0..iterations {
        let t = Instant::now();
        step(WARMUP + i)?;
        samples.push(t.elapsed());
    }
    samples.sort_unstable();
    Ok(Row {
        stage,
        object,
        iterations,
        p50: nearest_rank(&samples, 0.50),
        p90: nearest_rank(&samples, 0.90),
        p99: nearest_rank(&samples, 0.99),
        p999: nearest_rank(&samples, 0.999),
        max: nearest_rank(&samples, 1.0),
        target_us,
        note,
    })
}

/// The directory the bench binary was built into (`<target>/release/deps/…`), so the results
/// land in the workspace's target directory wherever it is.
fn output_dir() -> PathBuf {
    let target = std::env::current_exe()
        .ok()
        .and_then(|exe| Some(exe.parent()?.parent()?.parent()?.to_path_buf()))
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target"));
    target.join("bench")
}

/// Perception must see exactly the one object on the table for planning to have its H.
fn one_object(scene: &Scene, kind: ObjectKind) -> BenchResult<()> {
    match scene.objects.len() {
        1 => Ok(()),
        n => Err(format!("perception found {n} objects with the {kind:?} on the table").into()),
    }
}

/// science §2 on the perceived object: Algorithm 1, then the feasibility filter (built for this
/// observation: its hull of H) on every pair. Returns (pairs, feasible pairs).
fn plan(scene: &Scene, camera: &DepthCamera) -> BenchResult<(usize, usize)> {
    let object = scene.objects.first().ok_or("no object to plan for")?;
    // Perception gives camera → table; table → world = (optical → world) ∘ (camera → table)⁻¹.
    let obs = Observation {
        edges: &object.edges,
        centroid: object.centroid,
        table_to_world: camera.pose * scene.camera_to_table.inverse(),
    };
    let pairs = generate_pairs(&obs, &PairConfig::default())?;
    let filter = Feasibility::new(
        &obs,
        &ObjectModel::EdgeHull,
        &FeasibilityConfig::default(),
        GRIPPER,
        CytonReach,
    )?;
    let verdicts = filter.check_all(&pairs)?;
    let feasible = verdicts.iter().filter(|v| v.is_feasible()).count();
    Ok((pairs.len(), feasible))
}

fn run_object(
    kind: ObjectKind,
    bodies: &Bodies,
    camera: &DepthCamera,
    rows: &mut Vec<Row>,
) -> BenchResult<()> {
    let objects = [SceneObject {
        body: bodies.get(kind),
        pose: presented_pose(),
    }];
    let cfg = RenderConfig::default();
    let name = kind.name();
    let seed = |i: usize| 0x5030_0000 + i as u64;

    // Render into a reused frame, as the simulator actor does, a new noise seed each time.
    let mut frame = Frame::default();
    rows.push(measure("render", name, Some(RENDER_TARGET_US), |i| {
        render_into(&mut frame, &objects, &TABLE, camera, &cfg, seed(i));
        black_box(&frame);
        Ok(())
    })?);

    let pool: Vec<Frame> = (0..FRAME_POOL)
        .map(|k| render(&objects, &TABLE, camera, &cfg, seed(k)))
        .collect();
    let pcfg = PerceptionConfig::default();
    let (w, h) = (frame.width as usize, frame.height as usize);
    let mut row = measure("perception", name, Some(PERCEPTION_TARGET_US), |i| {
        black_box(perceive(&pool[i % FRAME_POOL].points, w, h, &pcfg)?);
        Ok(())
    })?;
    row.note = join(&row.note, "PCL organized segmentation ≈ 33 ms");
    rows.push(row);

    let scenes = pool
        .iter()
        .map(|f| perceive(&f.points, w, h, &pcfg))
        .collect::<Result<Vec<_>, _>>()?;
    for s in &scenes {
        one_object(s, kind)?;
    }
    let (pairs, feasible) = plan(&scenes[0], camera)?;
    let mut row = measure("grasp planning", name, None, |i| {
        black_box(plan(&scenes[i % FRAME_POOL], camera)?);
        Ok(())
    })?;
    let h_size = scenes[0].objects[0].edge_count();
    row.note = join(
        &row.note,
        &format!("H {h_size} points, {pairs} pairs, {feasible} feasible (frame 0)"),
    );
    rows.push(row);
    Ok(())
}

fn join(a: &str, b: &str) -> String {
    if a.is_empty() {
        b.to_owned()
    } else {
        format!("{a}; {b}")
    }
}

fn target_text(t: Option<f64>) -> String {
    t.map_or_else(|| "-".to_owned(), |t| format!("≤ {t:.0}"))
}

fn markdown(rows: &[Row], m: &Machine, total: Duration) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# S0 per-frame cost, 640×480, one thread\n");
    let _ = writeln!(
        s,
        "Machine: {} ({} logical cores, {} usable by this process), Linux {}, load average \
         {} at the start. Build: {}. \
         Nearest-rank percentiles of every sample, no trimming; {WARMUP} unrecorded warm-up \
         iterations each; total {:.1} s.\n",
        m.cpu,
        m.cores,
        m.usable_cores,
        m.kernel,
        m.load,
        if cfg!(debug_assertions) {
            "debug"
        } else {
            "release"
        },
        total.as_secs_f64()
    );
    let _ = writeln!(
        s,
        "| stage | object | n | p50 µs | p90 µs | p99 µs | p99.9 µs | max µs | target µs | vs target | note |"
    );
    let _ = writeln!(s, "|---|---|---:|---:|---:|---:|---:|---:|---:|---|---|");
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.0} | {:.0} | {:.0} | {:.0} | {:.0} | {} | {} | {} |",
            r.stage,
            r.object,
            r.iterations,
            r.p50,
            r.p90,
            r.p99,
            r.p999,
            r.max,
            target_text(r.target_us),
            r.verdict(),
            r.note
        );
    }
    s
}

fn write_csv(path: &std::path::Path, rows: &[Row], m: &Machine) -> BenchResult<()> {
    let mut w = csv::Writer::from_path(path)?;
    w.write_record([
        "stage",
        "object",
        "iterations",
        "p50_us",
        "p90_us",
        "p99_us",
        "p999_us",
        "max_us",
        "target_us",
        "note",
        "cpu",
        "cores",
        "kernel",
        "load_average",
    ])?;
    for r in rows {
        w.write_record([
            r.stage.to_owned(),
            r.object.to_owned(),
            r.iterations.to_string(),
            format!("{:.1}", r.p50),
            format!("{:.1}", r.p90),
            format!("{:.1}", r.p99),
            format!("{:.1}", r.p999),
            format!("{:.1}", r.max),
            r.target_us.map_or_else(String::new, |t| format!("{t:.0}")),
            r.note.clone(),
            m.cpu.clone(),
            m.cores.to_string(),
            m.kernel.clone(),
            m.load.clone(),
        ])?;
    }
    w.flush()?;
    Ok(())
}

fn main() -> BenchResult<()> {
    // `cargo bench` passes `--bench` (and any filter); this harness measures everything.
    let start = Instant::now();
    let machine = common::machine();
    let bodies = Bodies::new()?;
    let camera = DepthCamera::rig();
    let mut rows = Vec::new();
    for kind in ObjectKind::ALL {
        run_object(kind, &bodies, &camera, &mut rows)?;
    }
    let md = markdown(&rows, &machine, start.elapsed());
    print!("{md}");
    let dir = output_dir();
    std::fs::create_dir_all(&dir)?;
    std::fs::write(dir.join("s0_frame.md"), &md)?;
    write_csv(&dir.join("s0_frame.csv"), &rows, &machine)?;
    println!("\nwritten: {}/s0_frame.{{csv,md}}", dir.display());
    Ok(())
}
