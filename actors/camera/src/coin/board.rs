//! The latest valid reading and its arrival number, shared by the receiver thread and requests.

use std::sync::{Condvar, Mutex, MutexGuard, PoisonError};
use std::time::Duration;

use temper_protocol::smart_camera::Reading;

/// One valid reading and when it arrived.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arrival {
    /// What the camera saw.
    pub reading: Reading,
    /// Arrival number: 1 for the first valid reading since start, counting up.
    pub seq: u64,
}

#[derive(Debug, Default)]
struct State {
    latest: Option<Arrival>,
    seq: u64,
}

/// "Latest reading + its arrival number" behind a mutex; a condvar wakes waiting requests.
///
/// Only valid readings are posted, so a flood of garbage never wakes (or delays) a waiter.
#[derive(Debug, Default)]
pub struct ReadingBoard {
    state: Mutex<State>,
    arrived: Condvar,
}

impl ReadingBoard {
    /// An empty board.
    pub fn new() -> Self {
        Self::default()
    }

    fn lock(&self) -> MutexGuard<'_, State> {
        // The state is two plain values, always consistent: a panic elsewhere cannot tear it.
        self.state.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Posts a valid reading and wakes every waiter; returns its arrival number.
    pub fn publish(&self, reading: Reading) -> u64 {
        let mut s = self.lock();
        s.seq += 1;
        s.latest = Some(Arrival {
            reading,
            seq: s.seq,
        });
        let seq = s.seq;
        drop(s);
        self.arrived.notify_all();
        seq
    }

    /// The arrival number of the latest reading (0 = none yet). A request takes it first and
    /// then accepts only readings with a larger number.
    pub fn seq(&self) -> u64 {
        self.lock().seq
    }

    /// The latest reading, if any.
    pub fn latest(&self) -> Option<Arrival> {
        self.lock().latest
    }

    /// Waits up to `timeout` for a reading that arrived after number `after`.
    pub fn wait_newer(&self, after: u64, timeout: Duration) -> Option<Arrival> {
        let (s, _) = self
            .arrived
            .wait_timeout_while(self.lock(), timeout, |s| s.seq <= after)
            .unwrap_or_else(PoisonError::into_inner);
        s.latest.filter(|a| a.seq > after)
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;
    use std::time::Instant;

    use super::*;

    const COIN: Reading = Reading::Coin {
        x_mm: 3.0,
        y_mm: 4.0,
        diameter_mm: 28.0,
    };

    #[test]
    fn a_reading_from_before_the_snapshot_is_not_an_answer() {
        let b = ReadingBoard::new();
        assert_eq!(b.seq(), 0);
        assert_eq!(b.publish(Reading::NoCoin), 1);
        let after = b.seq();
        let t = Instant::now();
        assert_eq!(b.wait_newer(after, Duration::from_millis(30)), None);
        assert!(t.elapsed() >= Duration::from_millis(30));
        assert_eq!(
            b.wait_newer(0, Duration::ZERO),
            Some(Arrival {
                reading: Reading::NoCoin,
                seq: 1
            })
        );
    }

    #[test]
    fn a_new_reading_wakes_the_waiter() {
        let b = Arc::new(ReadingBoard::new());
        let after = b.seq();
        let poster = {
            let b = Arc::clone(&b);
            std::thread::spawn(move || {
                std::thread::sleep(Duration::from_millis(20));
                b.publish(COIN)
            })
        };
        let got = b.wait_newer(after, Duration::from_secs(5));
        assert_eq!(poster.join().unwrap(), 1);
        assert_eq!(
            got,
            Some(Arrival {
                reading: COIN,
                seq: 1
            })
        );
        assert_eq!(b.latest().map(|a| a.reading), Some(COIN));
    }
}
