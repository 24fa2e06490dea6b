//! The S1 world of one rig: coin, fingers, tool and simulated clock. Pure: no I/O, no clocks.

use std::time::Duration;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use temper_protocol::smart_camera::Reading;

use super::config::{ArmConfig, CoinConfig, GripperConfig, WorldConfig};
use super::disc::{Coin, CoinPlace, Extraction, extraction_probability};
use super::finger::Finger;

/// What a command did to the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    /// Simulated time the command took.
    pub duration: Duration,
    /// The episode's extraction attempt, when this command made it.
    pub extraction: Option<Extraction>,
}

impl Motion {
    /// No motion: no time passed, no attempt made.
    pub const IDLE: Motion = Motion {
        duration: Duration::ZERO,
        extraction: None,
    };
}

/// A command the world cannot carry out.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WorldError {
    /// A tool target with a NaN or infinite coordinate.
    #[error("tool target {0:?} is not finite")]
    NotFinite([f64; 3]),
}

/// The simulated rig: one coin on a table, two finger servos, the arm's tool, and a clock.
///
/// Every random draw of an episode comes from one `ChaCha8Rng` seeded with the episode seed at
/// [`World::reset`], in the order the commands cause them, so an episode's outcome depends only
/// on (seed, commands).
#[derive(Debug, Clone)]
pub struct World {
    gripper: GripperConfig,
    coin_cfg: CoinConfig,
    arm: ArmConfig,
    rng: ChaCha8Rng,
    episode_seed: u64,
    coin: Coin,
    fingers: [Finger; 2],
    tool_m: [f64; 3],
    asynchrony: u8,
    extraction: Option<Extraction>,
    sim_time_ns: u64,
    /// Bumped by every change (each motion, each reset), so a conditional servo write can
    /// tell whether the state its goals were planned on still holds. Starts at a
    /// process-unique value ([`first_state_id`]).
    state_id: u64,
}

fn nanos(seconds: f64) -> u64 {
    if seconds.is_finite() && seconds > 0.0 {
        (seconds * 1e9).round() as u64
    } else {
        0
    }
}

impl World {
    /// A world with the scene of episode seed 0 and the tool at its initial position.
    pub fn new(cfg: &WorldConfig) -> Self {
        let g = cfg.gripper.clone();
        let fingers = [
            Finger::open(g.fingers[0], g.step_counts),
            Finger::open(g.fingers[1], g.step_counts),
        ];
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let coin = Coin::draw(&cfg.coin, &mut rng);
        Self {
            gripper: g,
            coin_cfg: cfg.coin.clone(),
            arm: cfg.arm.clone(),
            rng,
            episode_seed: 0,
            coin,
            fingers,
            tool_m: cfg.arm.initial_tool_m,
            asynchrony: 0,
            extraction: None,
            sim_time_ns: 0,
            state_id: first_state_id(),
        }
    }

    /// A fresh scene from `episode_seed`: a new coin on the table, fingers open, the tool back
    /// at its initial position (so an episode never depends on where an earlier one, or an
    /// aborted attempt, left it), the clock running on.
    pub fn reset(&mut self, episode_seed: u64) {
        self.tool_m = self.arm.initial_tool_m;
        self.rng = ChaCha8Rng::seed_from_u64(episode_seed);
        self.episode_seed = episode_seed;
        self.coin = Coin::draw(&self.coin_cfg, &mut self.rng);
        for f in &mut self.fingers {
            *f = Finger::open(f.limits, f.step_counts);
        }
        self.asynchrony = 0;
        self.extraction = None;
        self.state_id += 1;
    }

    /// Sets new goals (`None`: keep the servo's goal) and lets the fingers move to them, with
    /// the coin in the way. Time: `seconds_per_step` per step of the largest move (science §4.5).
    pub fn write_goals(&mut self, goals: [Option<u16>; 2]) -> Motion {
        for (f, g) in self.fingers.iter_mut().zip(goals) {
            if let Some(g) = g {
                f.goal = f.clamp(g);
            }
        }
        let (moved, extraction) = self.settle();
        let secs = self.gripper.seconds_per_step * f64::from(moved)
            / f64::from(self.gripper.step_counts.max(1));
        self.advance(secs, extraction)
    }

    /// Moves the tool to `target_m` (base frame) at the arm's speed, then lets the fingers
    /// settle (a finger pressing the coin is released when the tool leaves it).
    pub fn move_tool(&mut self, target_m: [f64; 3]) -> Result<Motion, WorldError> {
        if !target_m.iter().all(|v| v.is_finite()) {
            return Err(WorldError::NotFinite(target_m));
        }
        let d2: f64 = (0..3).map(|i| (target_m[i] - self.tool_m[i]).powi(2)).sum();
        self.tool_m = target_m;
        let (moved, extraction) = self.settle();
        let secs = d2.sqrt() / self.arm.speed_m_s
            + self.gripper.seconds_per_step * f64::from(moved)
                / f64::from(self.gripper.step_counts.max(1));
        Ok(self.advance(secs, extraction))
    }

    /// Lets `seconds` of simulated time pass (an S0 arm or gripper motion); a non-finite or
    /// negative duration passes none.
    pub fn elapse(&mut self, seconds: f64) -> Motion {
        self.advance(seconds, None)
    }

    fn advance(&mut self, secs: f64, extraction: Option<Extraction>) -> Motion {
        let ns = nanos(secs);
        self.state_id += 1;
        self.sim_time_ns = self.sim_time_ns.saturating_add(ns);
        Motion {
            duration: Duration::from_nanos(ns),
            extraction,
        }
    }

    /// True while the fingers can touch the coin: it lies on the table, this episode's attempt
    /// has not happened, and (if required) the tool is over it.
    fn contact_active(&self) -> bool {
        self.coin.place == CoinPlace::OnTable
            && self.extraction.is_none()
            && (!self.coin_cfg.require_tool_over_coin || self.tool_over_coin())
    }

    /// Moves both fingers toward their goals under the block rule, tracks the asynchrony and
    /// makes the extraction attempt. Returns the largest move (counts) and the attempt.
    fn settle(&mut self) -> (u16, Option<Extraction>) {
        let old_pos = self.fingers.map(|f| f.position);
        let old_idx = self.fingers.map(|f| f.index());
        let mut new_pos = self.fingers.map(|f| f.goal);
        let mut blocked = [false; 2];
        let active = self.contact_active();
        let ic = self.coin.contact_index;
        if active {
            let target = [
                self.fingers[0].index_of(new_pos[0]),
                self.fingers[1].index_of(new_pos[1]),
            ];
            let lead = i32::from(self.coin_cfg.block_lead);
            for k in 0..2 {
                let f = &self.fingers[k];
                // A finger arriving at the rim (or already pressing) while the other lags by
                // more than `block_lead` pins the coin to the table instead of lifting it.
                let arriving = target[k] >= ic && (old_idx[k] < ic || f.blocked);
                let lagging = i32::from(ic) - i32::from(target[1 - k]) > lead;
                if arriving && lagging {
                    blocked[k] = true;
                    new_pos[k] = new_pos[k].max(f.position_of(ic));
                }
            }
        }
        for k in 0..2 {
            self.fingers[k].position = new_pos[k];
            self.fingers[k].blocked = blocked[k];
        }
        let new_idx = self.fingers.map(|f| f.index());
        self.asynchrony = self.asynchrony.max(new_idx[0].abs_diff(new_idx[1]));
        let crossed = old_idx.iter().any(|i| *i < ic);
        let mut attempt = None;
        if active && crossed && new_idx.iter().all(|i| *i >= ic) {
            attempt = Some(self.attempt_extraction());
        }
        let moved = (0..2)
            .map(|k| old_pos[k].abs_diff(new_pos[k]))
            .max()
            .unwrap_or(0);
        (moved, attempt)
    }

    /// The episode's one extraction attempt, drawn from the episode RNG (science §4.5).
    fn attempt_extraction(&mut self) -> Extraction {
        let probability = extraction_probability(&self.coin_cfg, self.asynchrony);
        let picked = self.rng.random::<f64>() < probability;
        if picked {
            self.coin.place = CoinPlace::Held;
        } else {
            self.coin.slip(&self.coin_cfg, &mut self.rng);
        }
        let e = Extraction {
            picked,
            asynchrony: self.asynchrony,
            probability,
        };
        self.extraction = Some(e);
        e
    }

    /// Horizontal distance (mm) from the tool to the coin's centre, and the tool's height above
    /// the table (m). The camera frame's axes are the base's, in mm.
    fn tool_to_coin(&self) -> (f64, f64) {
        let o = self.arm.camera_origin_m;
        let dx = self.tool_m[0] - (o[0] + self.coin.x_mm / 1000.0);
        let dy = self.tool_m[1] - (o[1] + self.coin.y_mm / 1000.0);
        (dx.hypot(dy) * 1000.0, self.tool_m[2] - o[2])
    }

    /// True when the tool is over the coin, low enough for the fingers to reach it.
    pub fn tool_over_coin(&self) -> bool {
        let (d_mm, h_m) = self.tool_to_coin();
        d_mm <= self.coin_cfg.grasp_radius_mm && h_m <= self.coin_cfg.grasp_max_height_m
    }

    /// True when the tool hides the coin from the camera (why S1 moves the arm away to read).
    pub fn coin_occluded(&self) -> bool {
        let (d_mm, h_m) = self.tool_to_coin();
        d_mm < self.arm.occlusion_radius_mm && h_m < self.arm.occlusion_max_height_m
    }

    /// What the smart camera sees: the coin, or nothing when it is gone or hidden by the tool.
    pub fn camera_reading(&self) -> Reading {
        if self.coin.place == CoinPlace::Held || self.coin_occluded() {
            return Reading::NoCoin;
        }
        Reading::Coin {
            x_mm: self.coin.x_mm as f32,
            y_mm: self.coin.y_mm as f32,
            diameter_mm: self.coin.diameter_mm as f32,
        }
    }

    /// The episode's coin.
    pub fn coin(&self) -> &Coin {
        &self.coin
    }

    /// Finger `k` (0: finger 1, the nail finger).
    pub fn finger(&self, k: usize) -> &Finger {
        &self.fingers[k]
    }

    /// Present load of finger `k`, raw counts.
    pub fn load(&self, k: usize) -> u16 {
        self.fingers[k].load(self.gripper.blocked_load_extra)
    }

    /// The tool position, base frame, m.
    pub fn tool_m(&self) -> [f64; 3] {
        self.tool_m
    }

    /// A = max over the episode of |i₁ − i₂|, steps.
    pub fn asynchrony(&self) -> u8 {
        self.asynchrony
    }

    /// This episode's extraction attempt, once made.
    pub fn extraction(&self) -> Option<Extraction> {
        self.extraction
    }

    /// The seed of the current scene.
    pub fn episode_seed(&self) -> u64 {
        self.episode_seed
    }

    /// Simulated time, ns.
    pub fn sim_time_ns(&self) -> u64 {
        self.sim_time_ns
    }

    /// The state's id: it changes with every motion and reset, never repeats and is never 0.
    pub fn state_id(&self) -> u64 {
        self.state_id
    }
}

/// Where a simulator's state ids start: the wall clock's ns, so a restarted simulator never
/// reissues an id a driver still remembers from its predecessor (it would take a billion
/// motions a second to catch up). Never 0.
fn first_state_id() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(1, |d| d.as_nanos() as u64)
        .max(1)
}

#[cfg(test)]
mod tests;
