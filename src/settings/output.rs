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
    /// First frame rendered headless; earlier frames are simulated, not rendered (as Blender's
    /// frame range). Default 0.
    pub frame_start: u32,
    /// Last frame rendered, inclusive; left out, the last frame of the camera path (frame
    /// `frames - 1`). Default none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frame_end: Option<u32>,
    /// Render every Nth frame from `frame_start`; the frames between are simulated only.
    /// At least 1. Default 1.
    pub frame_step: u32,
    /// File name of headless frames: one run of 1 to 9 `#` stands for the zero-padded frame
    /// index (frame 60 → `frame_00060.png`); must end in `.png`, no folders.
    /// Default "frame_#####.png".
    pub pattern: String,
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
            frame_start: 0,
            frame_end: None,
            frame_step: 1,
            pattern: DEFAULT_PATTERN.into(),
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
        if self.frame_step == 0 {
            return Err(Invalid::at(
                path,
                "frame_step",
                "must be at least 1 (1 renders every frame)",
            ));
        }
        if let Some(end) = self.frame_end {
            if end < self.frame_start {
                return Err(Invalid::at(
                    path,
                    "frame_end",
                    format!(
                        "{end} lies before output.frame_start {}: the range is inclusive, \
                         frame_end ≥ frame_start",
                        self.frame_start
                    ),
                ));
            }
        }
        FramePattern::parse(&self.pattern).map_err(|m| Invalid::at(path, "pattern", m))?;
        Ok(())
    }

    /// The frames rendered out of `count` (`frame_start`, `+ frame_step`, … ≤ `frame_end`),
    /// or why the range does not fit (the message names the field and the count).
    pub fn frame_range(&self, count: u32) -> Result<FrameRange, Invalid> {
        let last = count.saturating_sub(1);
        let end = match self.frame_end {
            Some(end) if end > last => {
                return Err(Invalid::at(
                    "output",
                    "frame_end",
                    format!(
                        "{end} is past the last frame: the run has {count} frames (0..={last}); \
                         lower output.frame_end (--frame-end) or raise output.frames (--frames)"
                    ),
                ))
            }
            Some(end) => end,
            None => last,
        };
        if self.frame_start > end {
            return Err(Invalid::at(
                "output",
                "frame_start",
                format!(
                    "{} is past the last frame rendered ({end}; the run has {count} frames): \
                     lower output.frame_start (--frame-start) or raise output.frames (--frames)",
                    self.frame_start
                ),
            ));
        }
        Ok(FrameRange {
            start: self.frame_start,
            end,
            step: self.frame_step.max(1),
        })
    }
}

/// The default [`OutputSettings::pattern`]: today's `frame_00000.png`….
pub const DEFAULT_PATTERN: &str = "frame_#####.png";

/// Frames `start`, `start + step`, … ≤ `end` (inclusive).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameRange {
    pub start: u32,
    pub end: u32,
    pub step: u32,
}

impl FrameRange {
    /// Number of frames rendered.
    pub fn len(&self) -> u32 {
        (self.end - self.start) / self.step + 1
    }

    /// Never empty (validation refuses an empty range); for clippy's `len` rule.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Whether frame `index` is rendered.
    pub fn contains(&self, index: u32) -> bool {
        (self.start..=self.end).contains(&index) && (index - self.start).is_multiple_of(self.step)
    }
}

/// [`OutputSettings::pattern`] split at its run of `#`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FramePattern {
    pub prefix: String,
    pub digits: u32,
    pub suffix: String,
}

impl FramePattern {
    /// Splits `pattern`; the error says what is wrong with it.
    pub fn parse(pattern: &str) -> Result<Self, String> {
        if !pattern.ends_with(".png") {
            return Err(format!(
                "\"{pattern}\" must end in .png (frames are PNG files), e.g. \"shot_#####.png\""
            ));
        }
        if pattern.contains(['/', '\\']) {
            return Err(format!(
                "\"{pattern}\" holds a path separator: the pattern names files inside \
                 output.dir; choose the folder with output.dir (--out)"
            ));
        }
        if pattern.starts_with('.') {
            return Err(format!(
                "\"{pattern}\" starts with a dot: hidden names are sphlux's temporary files"
            ));
        }
        if pattern.chars().any(char::is_control) {
            return Err(format!("\"{pattern:?}\" holds control characters"));
        }
        let runs = pattern
            .split(|c| c != '#')
            .filter(|run| !run.is_empty())
            .count();
        if runs != 1 {
            return Err(format!(
                "\"{pattern}\" must hold exactly one run of # for the frame index (it holds \
                 {runs}), e.g. \"shot_#####.png\""
            ));
        }
        let at = pattern.find('#').expect("one run of #");
        let digits = pattern[at..].chars().take_while(|c| *c == '#').count();
        if digits > 9 {
            return Err(format!(
                "\"{pattern}\" pads the frame index to {digits} digits: at most 9 #"
            ));
        }
        Ok(Self {
            prefix: pattern[..at].to_string(),
            digits: digits as u32,
            suffix: pattern[at + digits..].to_string(),
        })
    }

    /// The file name of frame `index`.
    pub fn name(&self, index: u32) -> String {
        format!(
            "{}{index:0width$}{}",
            self.prefix,
            self.suffix,
            width = self.digits as usize
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn patterns_split_at_their_run_of_hashes() {
        let p = FramePattern::parse("frame_#####.png").unwrap();
        assert_eq!(p.name(60), "frame_00060.png");
        assert_eq!(FramePattern::parse("#.png").unwrap().name(123), "123.png");
        assert_eq!(
            FramePattern::parse("a_###_b.png").unwrap().name(7),
            "a_007_b.png"
        );
        for (bad, says) in [
            ("frame_#####.jpg", ".png"),
            ("frame.png", "exactly one run"),
            ("a_##_b_##.png", "exactly one run"),
            ("out/frame_#####.png", "path separator"),
            ("out\\f_#.png", "path separator"),
            ("##########.png", "at most 9"),
            (".f_#.png", "dot"),
        ] {
            let e = FramePattern::parse(bad).unwrap_err();
            assert!(e.contains(says), "{bad}: {e}");
        }
    }

    #[test]
    fn ranges_are_inclusive_and_checked_against_the_count() {
        let mut o = OutputSettings::default();
        assert_eq!(
            o.frame_range(10).unwrap(),
            FrameRange {
                start: 0,
                end: 9,
                step: 1
            }
        );
        o.frame_start = 2;
        o.frame_end = Some(8);
        o.frame_step = 3;
        let r = o.frame_range(10).unwrap();
        assert_eq!(r.len(), 3);
        assert!(r.contains(2) && r.contains(5) && r.contains(8) && !r.contains(3));
        o.frame_end = Some(10);
        let e = o.frame_range(10).unwrap_err();
        assert_eq!(e.path, "output.frame_end");
        assert!(e.message.contains("10 frames"), "{}", e.message);
        o.frame_end = None;
        o.frame_start = 12;
        assert_eq!(o.frame_range(10).unwrap_err().path, "output.frame_start");
        // Validation: an inverted range, a zero step, a bad pattern.
        let mut o = OutputSettings {
            frame_start: 5,
            frame_end: Some(4),
            ..Default::default()
        };
        assert_eq!(o.validate("output").unwrap_err().path, "output.frame_end");
        o.frame_end = None;
        o.frame_step = 0;
        assert_eq!(o.validate("output").unwrap_err().path, "output.frame_step");
        o.frame_step = 1;
        o.pattern = "x.png".into();
        assert_eq!(o.validate("output").unwrap_err().path, "output.pattern");
    }
}
