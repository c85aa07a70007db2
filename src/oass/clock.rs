//! Clocks for the wall-clock budget of the online solver ([`super::Budget`]).
//!
//! The homotopy reads its clock between steps only, and only when the budget
//! carries a time limit; a test injects a [`TickClock`] so that where a call
//! stops depends on the number of steps, never on the machine's speed.

use std::time::{Duration, Instant};

/// A source of time: the time elapsed since the clock's origin, never
/// decreasing from one reading to the next.
pub trait Clock {
    fn elapsed(&mut self) -> Duration;
}

/// The machine's monotonic clock ([`Instant`]), started at construction.
#[derive(Debug, Clone, Copy)]
pub struct MonotonicClock {
    origin: Instant,
}

impl MonotonicClock {
    pub fn start() -> Self {
        Self {
            origin: Instant::now(),
        }
    }
}

impl Clock for MonotonicClock {
    fn elapsed(&mut self) -> Duration {
        self.origin.elapsed()
    }
}

/// A deterministic clock: every reading advances it by `tick` (the first
/// reading returns `tick`). With the homotopy reading once at the start of a
/// call and once between steps, a time limit of `k * tick` lets a call run
/// exactly `k` steps (at least one).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TickClock {
    now: Duration,
    tick: Duration,
    readings: usize,
}

impl TickClock {
    pub fn new(tick: Duration) -> Self {
        Self {
            now: Duration::ZERO,
            tick,
            readings: 0,
        }
    }

    /// Readings taken so far.
    pub fn readings(&self) -> usize {
        self.readings
    }
}

impl Clock for TickClock {
    fn elapsed(&mut self) -> Duration {
        self.now += self.tick;
        self.readings += 1;
        self.now
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_clock_advances_per_reading() {
        let mut c = TickClock::new(Duration::from_millis(3));
        assert_eq!(c.elapsed(), Duration::from_millis(3));
        assert_eq!(c.elapsed(), Duration::from_millis(6));
        assert_eq!(c.readings(), 2);
        let mut m = MonotonicClock::start();
        let (a, b) = (m.elapsed(), m.elapsed());
        assert!(b >= a);
    }
}
