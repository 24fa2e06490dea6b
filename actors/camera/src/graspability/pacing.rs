//! Frame pacing of the PCD replay: when a requested frame is delivered, as a pure function of
//! the replay clock (ns since the replay opened) and the previous delivery.
//!
//! At `fps > 0` the replay behaves like a camera exposing on a fixed grid of ticks
//! `k · period` (absolute deadlines, so the phase never drifts, as copper-rs's loop limiter
//! keeps it): a request is answered at the first tick at or after it that no earlier frame
//! took. Requests slower than the rate wait at most one period; a burst of requests is spread
//! one per tick, never faster than `fps`. At `fps = 0` every request is answered at once.

/// Highest accepted rate: a period below 1 ms is no camera any lab records with.
pub const MAX_FPS: f64 = 1000.0;

/// When one frame goes out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Slot {
    /// The tick (frame number on the camera's grid; counts deliveries at `fps = 0`).
    pub tick: u64,
    /// Delivery time on the replay clock, ns since the replay opened.
    pub at_ns: u64,
}

/// A replay rate that is not a number of frames per second in `0..=MAX_FPS`.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error(
    "`pcd.fps` = {0} must be 0 (as fast as asked) or a rate in (0, {MAX_FPS}] frames per second"
)]
pub struct BadRate(pub f64);

/// The replay's rate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Pacing {
    /// Tick period in ns; `None` = as fast as asked.
    period_ns: Option<u64>,
}

impl Pacing {
    /// A rate of `fps` frames per second; 0 = every request is answered at once.
    pub fn new(fps: f64) -> Result<Self, BadRate> {
        if fps == 0.0 {
            return Ok(Self { period_ns: None });
        }
        if !(fps > 0.0 && fps <= MAX_FPS) {
            return Err(BadRate(fps));
        }
        // Whole nanoseconds: the grid is exact in integers (30 fps rounds to 33_333_333 ns).
        let period_ns = (1e9 / fps).round() as u64;
        Ok(Self {
            period_ns: Some(period_ns),
        })
    }

    /// The tick period in ns, `None` at `fps = 0`.
    pub fn period_ns(&self) -> Option<u64> {
        self.period_ns
    }

    /// The slot of a frame requested at `now_ns` when the previous frame went out at `last`.
    pub fn slot(&self, now_ns: u64, last: Option<Slot>) -> Slot {
        let Some(p) = self.period_ns else {
            let tick = last.map_or(0, |s| s.tick.saturating_add(1));
            return Slot {
                tick,
                at_ns: now_ns,
            };
        };
        // The first tick at or after the request, and after the previous frame's tick.
        let due = now_ns.div_ceil(p);
        let tick = match last {
            Some(s) => due.max(s.tick.saturating_add(1)),
            None => due,
        };
        Slot {
            tick,
            at_ns: tick.saturating_mul(p),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    fn run(p: Pacing, requests: &[u64]) -> Vec<Slot> {
        let mut last = None;
        requests
            .iter()
            .map(|&t| {
                let s = p.slot(t, last);
                last = Some(s);
                s
            })
            .collect()
    }

    #[test]
    fn zero_fps_answers_every_request_at_once() {
        let p = Pacing::new(0.0).unwrap();
        assert_eq!(p.period_ns(), None);
        let slots = run(p, &[5, 5, 7 * MS, 7 * MS + 1]);
        let at: Vec<u64> = slots.iter().map(|s| s.at_ns).collect();
        assert_eq!(at, [5, 5, 7 * MS, 7 * MS + 1]);
        let ticks: Vec<u64> = slots.iter().map(|s| s.tick).collect();
        assert_eq!(ticks, [0, 1, 2, 3]);
    }

    #[test]
    fn a_request_waits_for_the_next_tick_and_one_on_a_tick_goes_at_once() {
        let p = Pacing::new(10.0).unwrap();
        assert_eq!(p.period_ns(), Some(100 * MS));
        assert_eq!(p.slot(0, None), Slot { tick: 0, at_ns: 0 });
        assert_eq!(
            p.slot(1, None),
            Slot {
                tick: 1,
                at_ns: 100 * MS
            }
        );
        assert_eq!(
            p.slot(300 * MS, None),
            Slot {
                tick: 3,
                at_ns: 300 * MS
            }
        );
        assert_eq!(
            p.slot(300 * MS + 1, None),
            Slot {
                tick: 4,
                at_ns: 400 * MS
            }
        );
    }

    #[test]
    fn a_burst_is_spread_one_frame_per_tick() {
        let p = Pacing::new(20.0).unwrap();
        let slots = run(p, &[10 * MS, 10 * MS, 11 * MS, 12 * MS]);
        let at: Vec<u64> = slots.iter().map(|s| s.at_ns).collect();
        assert_eq!(at, [50 * MS, 100 * MS, 150 * MS, 200 * MS]);
    }

    #[test]
    fn slow_requests_keep_the_phase_of_the_grid() {
        // Requests every 250 ms at 30 fps land on the grid k · 33_333_333 ns, never drifting.
        let p = Pacing::new(30.0).unwrap();
        let period = 33_333_333;
        let requests: Vec<u64> = (0..100).map(|i| i * 250 * MS + 7).collect();
        for (s, &t) in run(p, &requests).iter().zip(&requests) {
            assert_eq!(s.at_ns % period, 0);
            assert!(s.at_ns >= t && s.at_ns - t < period, "{s:?} for {t}");
        }
    }

    #[test]
    fn rates_outside_the_range_are_refused() {
        for fps in [-1.0, f64::NAN, f64::INFINITY, 1000.5, -0.0001] {
            let e = Pacing::new(fps).unwrap_err();
            assert!(e.to_string().contains("pcd.fps"), "{e}");
        }
        assert!(Pacing::new(MAX_FPS).is_ok());
        assert!(Pacing::new(0.5).is_ok());
    }

    #[test]
    fn the_clock_saturates_instead_of_overflowing() {
        let p = Pacing::new(1.0).unwrap();
        let s = p.slot(u64::MAX, None);
        assert!(s.at_ns >= u64::MAX - 1_000_000_000);
        let after = p.slot(u64::MAX, Some(s));
        assert!(after.tick > s.tick);
    }
}
