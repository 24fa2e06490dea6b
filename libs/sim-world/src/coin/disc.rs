//! The coin: its seeded draw, where the fingers meet it, and the extraction probability.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use super::config::{CoinConfig, STEPS};

/// Where the coin is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CoinPlace {
    /// On the table, visible unless the tool hides it.
    OnTable,
    /// Picked: between the fingers, gone from the table until the next scene reset.
    Held,
}

/// The episode's coin, in the camera frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coin {
    /// Centre x, mm.
    pub x_mm: f64,
    /// Centre y, mm.
    pub y_mm: f64,
    /// Diameter, mm.
    pub diameter_mm: f64,
    /// The step index i_c at which the fingertips reach the coin's rim.
    pub contact_index: u8,
    /// On the table or held.
    pub place: CoinPlace,
}

impl Coin {
    /// Draws a coin from the episode RNG: x, y, diameter, then the contact jitter, in that order
    /// (the order is part of the determinism contract: changing it changes every episode).
    pub fn draw(cfg: &CoinConfig, rng: &mut ChaCha8Rng) -> Self {
        let [hx, hy] = cfg.region_half_mm;
        let x_mm = rng.random_range(-hx..=hx);
        let y_mm = rng.random_range(-hy..=hy);
        let diameter_mm = rng.random_range(cfg.diameter_mm[0]..=cfg.diameter_mm[1]);
        let j = i32::from(cfg.contact_jitter_steps);
        let jitter = rng.random_range(-j..=j);
        Self {
            x_mm,
            y_mm,
            diameter_mm,
            contact_index: contact_index(cfg, diameter_mm, jitter),
            place: CoinPlace::OnTable,
        }
    }

    /// Moves the coin by a seeded slip after a failed extraction: uniform direction, distance
    /// uniform in `slip_mm`.
    pub fn slip(&mut self, cfg: &CoinConfig, rng: &mut ChaCha8Rng) {
        let angle = rng.random_range(0.0..core::f64::consts::TAU);
        let dist = rng.random_range(cfg.slip_mm[0]..=cfg.slip_mm[1]);
        self.x_mm += dist * angle.cos();
        self.y_mm += dist * angle.sin();
    }
}

/// The contact index `i_c = 24 − round(d / contact_mm_per_step) + jitter`, within `1..=24`: the
/// fingertips sweep in from the open pose, so a wider coin meets them earlier (\[I\] science §4.5).
pub fn contact_index(cfg: &CoinConfig, diameter_mm: f64, jitter: i32) -> u8 {
    let reach = (diameter_mm / cfg.contact_mm_per_step).round() as i32;
    (i32::from(STEPS) - reach + jitter).clamp(1, i32::from(STEPS)) as u8
}

/// `P(extract) = p_success · exp(−A / asynchrony_scale)`, A = max_t |i₁ − i₂| (science §4.5).
pub fn extraction_probability(cfg: &CoinConfig, asynchrony: u8) -> f64 {
    cfg.p_success * (-f64::from(asynchrony) / cfg.asynchrony_scale).exp()
}

/// How the one extraction attempt of an episode ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extraction {
    /// True: the coin is held; false: it slipped and stays on the table.
    pub picked: bool,
    /// The asynchrony A at the attempt, steps.
    pub asynchrony: u8,
    /// The probability the attempt was drawn with.
    pub probability: f64,
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;

    #[test]
    fn contact_index_falls_with_the_diameter() {
        let cfg = CoinConfig::default();
        assert_eq!(contact_index(&cfg, 25.2, 0), 18);
        assert_eq!(contact_index(&cfg, 28.0, 0), 17);
        assert_eq!(contact_index(&cfg, 31.9, 0), 16);
        assert_eq!(contact_index(&cfg, 31.9, -1), 15);
        assert_eq!(contact_index(&cfg, 1000.0, 0), 1);
        assert_eq!(contact_index(&cfg, 0.1, 1), 24);
    }

    #[test]
    fn probability_matches_spec() {
        let cfg = CoinConfig::default();
        assert!((extraction_probability(&cfg, 0) - 0.9).abs() < 1e-12);
        assert!((extraction_probability(&cfg, 4) - 0.9 * (-1f64).exp()).abs() < 1e-12);
    }

    #[test]
    fn draws_stay_in_range() {
        let cfg = CoinConfig::default();
        for seed in 0..500 {
            let c = Coin::draw(&cfg, &mut ChaCha8Rng::seed_from_u64(seed));
            assert!((25.2..=31.9).contains(&c.diameter_mm), "{c:?}");
            assert!(c.x_mm.abs() <= 60.0 && c.y_mm.abs() <= 60.0, "{c:?}");
            assert!((15..=19).contains(&c.contact_index), "{c:?}");
            assert_eq!(c.place, CoinPlace::OnTable);
        }
    }
}
