//! `output.video`: how MP4 files are encoded (headless `--video` and window recordings).

use serde::{Deserialize, Serialize};

use super::Invalid;

/// The encoder ffmpeg runs and its quality; the clock that stamps window recordings.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct VideoSettings {
    /// Encoder: "libx264" (H.264, plays everywhere), "libx265" (HEVC, smaller files) or
    /// "lossless" (H.264 at -qp 0 in 4:4:4, keeps thin feather lines exact). Default "libx264".
    pub codec: VideoCodec,
    /// Constant rate factor of libx264/libx265, 0 (best) ..= 51 (worst); ignored by
    /// "lossless". Default 18.
    pub crf: u32,
    /// Full-resolution colour (yuv444p, H.264 "high444" profile) instead of 4:2:0, which halves
    /// the colour resolution and smears one-pixel coloured lines; fewer players take it.
    /// Default false.
    pub yuv444: bool,
    /// What time a window recording's frames stand for: "simulated" (frame n shows scene time
    /// n / output.fps, so playback runs at scene speed) or "real" (wall-clock time since the
    /// recording started, as the screen showed it). Default "simulated".
    pub clock: VideoClock,
}

/// The H.264/HEVC encoder (`output.video.codec`).
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum VideoCodec {
    #[default]
    Libx264,
    Libx265,
    Lossless,
}

impl VideoCodec {
    pub const ALL: [VideoCodec; 3] = [Self::Libx264, Self::Libx265, Self::Lossless];

    /// The spelling in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Libx264 => "libx264",
            Self::Libx265 => "libx265",
            Self::Lossless => "lossless",
        }
    }

    /// The ffmpeg encoder that must be compiled in (`ffmpeg -encoders`).
    pub fn encoder(self) -> &'static str {
        match self {
            Self::Libx264 | Self::Lossless => "libx264",
            Self::Libx265 => "libx265",
        }
    }
}

/// The clock of window recordings (`output.video.clock`).
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum VideoClock {
    #[default]
    Simulated,
    Real,
}

impl Default for VideoSettings {
    fn default() -> Self {
        Self {
            codec: VideoCodec::Libx264,
            crf: 18,
            yuv444: false,
            clock: VideoClock::Simulated,
        }
    }
}

impl VideoSettings {
    /// Checks the video settings at `path` (`output.video`).
    pub fn validate(&self, path: &str) -> Result<(), Invalid> {
        if self.crf > 51 {
            return Err(Invalid::at(
                path,
                "crf",
                "must lie in 0..=51 (0 best, 18 visually lossless, 23 ffmpeg's default)",
            ));
        }
        Ok(())
    }
}
