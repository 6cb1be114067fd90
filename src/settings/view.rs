//! `view`: the interactive window.

use serde::{Deserialize, Serialize};

use super::Invalid;

/// The interactive window (and headless `--ui` frames, which draw its panels). The solver runs
/// decoupled from drawing: each drawn frame records at most `steps_per_frame` solver steps
/// towards a target time that moves at `speed` × wall-clock time, in whole output frames
/// (1/`output.fps`), so the states it shows are the ones headless output renders.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ViewSettings {
    /// Simulation starts running (false: paused until play). Default true.
    pub playing: bool,
    /// Most solver steps recorded per drawn frame. Default 4.
    pub steps_per_frame: u32,
    /// Target simulation speed: scene seconds per wall-clock second; 0 = as fast as
    /// `steps_per_frame` allows. Default 1.
    pub speed: f32,
    /// Wait for the display's vertical sync. Default true.
    pub vsync: bool,
    /// Show the panels (F1 toggles). Default true.
    pub panels: bool,
    /// Follow the camera keyframes while playing (false: the mouse steers). Default false.
    pub follow_path: bool,
    /// Where screenshots, recordings and saved scenes go. Default "captures".
    pub capture_dir: String,
    /// Recording format: "png" (a numbered sequence) or "mp4" (needs ffmpeg). Default "png".
    pub record: RecordFormat,
    /// The window renders the scene at this fraction of its size and scales it up (panels
    /// stay sharp): for slow GPUs. Below 1 screenshots are the scaled image, not the headless
    /// frame. Default 1.
    pub render_scale: f32,
}

/// How the window records.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum RecordFormat {
    #[default]
    Png,
    Mp4,
}

impl Default for ViewSettings {
    fn default() -> Self {
        Self {
            playing: true,
            steps_per_frame: 4,
            speed: 1.0,
            vsync: true,
            panels: true,
            follow_path: false,
            capture_dir: "captures".into(),
            record: RecordFormat::Png,
            render_scale: 1.0,
        }
    }
}

impl ViewSettings {
    /// Checks the window's settings at `path` (`view`).
    pub fn validate(&self, path: &str) -> Result<(), Invalid> {
        if !(1..=256).contains(&self.steps_per_frame) {
            return Err(Invalid::at(path, "steps_per_frame", "must lie in [1, 256]"));
        }
        if !(self.render_scale >= 0.1 && self.render_scale <= 1.0) {
            return Err(Invalid::at(path, "render_scale", "must lie in [0.1, 1]"));
        }
        if !(self.speed.is_finite() && self.speed >= 0.0) {
            return Err(Invalid::at(
                path,
                "speed",
                "must be 0 (unlimited) or a positive factor of real time",
            ));
        }
        Ok(())
    }
}
