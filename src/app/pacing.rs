//! Frame pacing of the window: frame times, and how far the GPU may fall behind.

use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// Frames the window lets the GPU fall behind by.
pub const MAX_FRAMES_IN_FLIGHT: u32 = 2;

pub struct FramePacing {
    last_frame: Instant,
    pub started: Instant,
    /// Smoothed wall time per drawn frame.
    pub frame_ms: f32,
    /// Frames drawn so far.
    pub frames: u32,
    /// Frames submitted and not yet finished by the GPU: at most [`MAX_FRAMES_IN_FLIGHT`], so
    /// a slow GPU shows fewer frames instead of queueing seconds of them.
    in_flight: Arc<AtomicU32>,
}

impl FramePacing {
    pub fn new() -> Self {
        Self {
            last_frame: Instant::now(),
            started: Instant::now(),
            frame_ms: 0.0,
            frames: 0,
            in_flight: Default::default(),
        }
    }

    /// Starts a frame: `None` while the GPU is [`MAX_FRAMES_IN_FLIGHT`] frames behind (there is
    /// nothing new to show), else the wall time since the last frame (at most 0.25 s).
    pub fn begin(&mut self, device: &wgpu::Device) -> Option<f32> {
        let _ = device.poll(wgpu::PollType::Poll);
        if self.in_flight.load(Ordering::Acquire) >= MAX_FRAMES_IN_FLIGHT {
            return None;
        }
        let now = Instant::now();
        let wall_dt = (now - self.last_frame).as_secs_f32().min(0.25);
        self.frame_ms = if self.frame_ms == 0.0 {
            wall_dt * 1e3
        } else {
            0.9 * self.frame_ms + 0.1 * wall_dt * 1e3
        };
        self.last_frame = now;
        Some(wall_dt)
    }

    /// Counts a submitted frame until the GPU has finished it.
    pub fn submitted(&mut self, queue: &wgpu::Queue) {
        self.in_flight.fetch_add(1, Ordering::AcqRel);
        let in_flight = self.in_flight.clone();
        queue.on_submitted_work_done(move || {
            in_flight.fetch_sub(1, Ordering::AcqRel);
        });
    }
}
