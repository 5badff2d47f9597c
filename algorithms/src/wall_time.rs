//! The one place in the algorithms, engine and systems crates that reads the wall clock. Wall
//! time is a resource figure (bake, run and planning durations for reports and benchmarks): it
//! never reaches the simulation state or the replay, so it cannot change a byte of a run.

use std::time::{Duration, Instant};

/// A running wall-clock timer.
#[derive(Debug, Clone, Copy)]
pub struct Stopwatch(Instant);

impl Stopwatch {
    pub fn start() -> Self {
        Self(Instant::now())
    }

    /// Wall time since [`Stopwatch::start`].
    pub fn elapsed(&self) -> Duration {
        self.0.elapsed()
    }
}
