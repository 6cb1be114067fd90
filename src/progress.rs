//! Rate-limited progress lines of long stages (scene sampling, solver set-up, a frame's
//! stepping): a leaf that the scene, the solver and the output share.

/// Rate-limited progress lines of a long stage (set-up, a frame's stepping).
pub struct Progress {
    start: std::time::Instant,
    last: std::time::Instant,
    interval: std::time::Duration,
}

/// Wall time between progress lines.
pub const PROGRESS_INTERVAL: std::time::Duration = std::time::Duration::from_secs(2);

impl Default for Progress {
    fn default() -> Self {
        Self::new()
    }
}

impl Progress {
    pub fn new() -> Self {
        let now = std::time::Instant::now();
        Self {
            start: now,
            last: now,
            interval: PROGRESS_INTERVAL,
        }
    }

    /// Seconds since the stage began.
    pub fn elapsed(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }

    /// True (and the clock restarted) when a progress line is due.
    pub fn due(&mut self) -> bool {
        let now = std::time::Instant::now();
        if now - self.last >= self.interval {
            self.last = now;
            true
        } else {
            false
        }
    }
}
