//! `output`: headless frames and particle export.

use serde::{Deserialize, Serialize};

use super::{Invalid, VideoSettings};

#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct OutputSettings {
    /// Number of frames rendered headless; 0 means: the camera path's duration × fps.
    /// Default 0.
    pub frames: u32,
    /// Frames per second of simulated and camera time. Default 30.
    pub fps: f32,
    /// Image width in pixels. Default 960.
    pub width: u32,
    /// Image height in pixels. Default 540.
    pub height: u32,
    /// Output directory for headless frames. Default "out".
    pub dir: String,
    /// Where to write the particle state of every rendered frame as VTK files
    /// (`particles_NNNNN.vtk`, ParaView opens them); empty = no export. Default "".
    pub export_dir: String,
    /// MP4 encoding (`--video` and window recordings).
    pub video: VideoSettings,
}

impl Default for OutputSettings {
    fn default() -> Self {
        Self {
            frames: 0,
            fps: 30.0,
            width: 960,
            height: 540,
            dir: "out".into(),
            export_dir: String::new(),
            video: VideoSettings::default(),
        }
    }
}

impl OutputSettings {
    /// Checks the headless output at `path` (`output`).
    pub fn validate(&self, path: &str) -> Result<(), Invalid> {
        if !(self.fps.is_finite() && self.fps > 0.0 && self.fps <= 1000.0) {
            return Err(Invalid::at(path, "fps", "must lie in (0, 1000]"));
        }
        for (field, v) in [("width", self.width), ("height", self.height)] {
            if !(8..=8192).contains(&v) {
                return Err(Invalid::at(path, field, "must lie in 8..=8192 pixels"));
            }
        }
        if self.frames > 100_000 {
            return Err(Invalid::at(path, "frames", "at most 100000 frames"));
        }
        self.video.validate(&format!("{path}.video"))?;
        Ok(())
    }
}
