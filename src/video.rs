//! MP4 output through `ffmpeg` (when it is on PATH): raw RGBA frames piped into its stdin,
//! H.264 or HEVC out (`output.video`). The file appears under its name only when ffmpeg
//! finished it (atomic, like every other output). Frames pushed with a time stamp
//! ([`VideoEncoder::push_at`]) are repeated or dropped so that frame n of the file shows the
//! state at time n / fps.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};

use crate::settings::{VideoCodec, VideoSettings};

/// Whether `ffmpeg` can be run.
pub fn ffmpeg_available() -> bool {
    check_ffmpeg().is_ok()
}

/// Runs `ffmpeg -version`: a missing ffmpeg and one that is there but broken are told apart.
pub fn check_ffmpeg() -> Result<(), VideoError> {
    match Command::new("ffmpeg")
        .arg("-version")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .output()
    {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Err(VideoError::NoFfmpeg),
        Err(e) => Err(VideoError::Start(e)),
        Ok(out) if out.status.success() => Ok(()),
        Ok(out) => Err(VideoError::Broken {
            status: out.status,
            message: String::from_utf8_lossy(&out.stderr).trim().to_string(),
        }),
    }
}

/// Whether the local ffmpeg has `codec`'s encoder compiled in (`ffmpeg -encoders`).
pub fn check_encoder(codec: VideoCodec) -> Result<(), VideoError> {
    check_ffmpeg()?;
    let out = Command::new("ffmpeg")
        .args(["-hide_banner", "-encoders"])
        .stdin(Stdio::null())
        .stderr(Stdio::null())
        .output()
        .map_err(VideoError::Start)?;
    let listed = String::from_utf8_lossy(&out.stdout)
        .lines()
        .any(|l| l.split_whitespace().nth(1) == Some(codec.encoder()));
    if listed {
        Ok(())
    } else {
        Err(VideoError::NoEncoder {
            codec: codec.name(),
            encoder: codec.encoder(),
        })
    }
}

/// The ffmpeg arguments that encode `settings` (after the input, before the file).
pub fn encoder_args(settings: &VideoSettings) -> Vec<String> {
    let crf = settings.crf.to_string();
    let mut args: Vec<&str> = match settings.codec {
        VideoCodec::Libx264 => vec!["-c:v", "libx264", "-crf", &crf],
        // hvc1 (not ffmpeg's hev1): QuickTime and Safari play only that tag.
        VideoCodec::Libx265 => vec![
            "-c:v",
            "libx265",
            "-crf",
            &crf,
            "-tag:v",
            "hvc1",
            "-x265-params",
            "log-level=error",
        ],
        // Stream feathers are one-pixel coloured lines: 4:2:0 halves the colour resolution and
        // any quantisation smears them, so lossless is -qp 0 in full 4:4:4.
        VideoCodec::Lossless => vec!["-c:v", "libx264", "-qp", "0"],
    };
    let full_colour = settings.yuv444 || settings.codec == VideoCodec::Lossless;
    if full_colour {
        args.extend(["-pix_fmt", "yuv444p"]);
        if settings.codec != VideoCodec::Libx265 {
            args.extend(["-profile:v", "high444"]);
        }
    } else {
        // 4:2:0 (what every player takes) needs even sizes.
        args.extend([
            "-vf",
            "pad=ceil(iw/2)*2:ceil(ih/2)*2",
            "-pix_fmt",
            "yuv420p",
        ]);
    }
    args.extend(["-movflags", "+faststart"]);
    args.into_iter().map(String::from).collect()
}

/// Maps time-stamped frames onto a video's fixed frame rate: frame n of the file shows the
/// newest frame stamped at or before n / fps (after the first frame's stamp), so frames come
/// repeated when they arrive slower than fps and dropped when faster.
#[derive(Clone, Debug)]
pub struct FrameClock {
    fps: f64,
    start: Option<f64>,
    /// The next frame of the file to write.
    next: u64,
}

/// Stamps this close (in frames) to a frame's time count as that time (f32 stamps).
const STAMP_SLACK: f64 = 1e-3;

impl FrameClock {
    pub fn new(fps: f32) -> Self {
        Self {
            fps: fps as f64,
            start: None,
            next: 0,
        }
    }

    /// A frame stamped `t` arrived: how many times the frame before it is written (the file's
    /// frames timed before `t`).
    pub fn before(&mut self, t: f64) -> u64 {
        let start = *self.start.get_or_insert(t);
        let upto = ((t - start) * self.fps - STAMP_SLACK).ceil().max(0.0) as u64;
        self.advance_to(upto)
    }

    /// The end: how many times the last frame (stamped `t`) is written, at least once unless
    /// its time slot was filled already.
    pub fn last(&mut self, t: f64) -> u64 {
        let start = *self.start.get_or_insert(t);
        let through = ((t - start) * self.fps + STAMP_SLACK).floor().max(0.0) as u64 + 1;
        self.advance_to(through)
    }

    fn advance_to(&mut self, end: u64) -> u64 {
        let n = end.saturating_sub(self.next);
        self.next = self.next.max(end);
        n
    }

    /// Frames of the file so far.
    pub fn written(&self) -> u64 {
        self.next
    }
}

/// What to tell a user who asked for MP4 without ffmpeg.
pub const NO_FFMPEG: &str = "ffmpeg is not on PATH, so no MP4 can be written: install it \
     (e.g. `apt-get install ffmpeg`) or record a PNG sequence instead";

/// Why a video could not be written.
#[derive(Debug, thiserror::Error)]
pub enum VideoError {
    #[error("{}", NO_FFMPEG)]
    NoFfmpeg,
    #[error("creating {}: {error}", dir.display())]
    CreateDir { dir: PathBuf, error: std::io::Error },
    #[error("starting ffmpeg: {0}")]
    Start(std::io::Error),
    #[error("ffmpeg is on PATH but does not run (`ffmpeg -version`: {status}): {message}")]
    Broken {
        status: std::process::ExitStatus,
        message: String,
    },
    #[error(
        "output.video.codec = \"{codec}\" needs ffmpeg's {encoder} encoder, which this ffmpeg \
         lacks (`ffmpeg -encoders` does not list it): install an ffmpeg built with it or \
         choose another codec"
    )]
    NoEncoder {
        codec: &'static str,
        encoder: &'static str,
    },
    #[error("a frame of {bytes} bytes does not match the video size {}x{}", size.0, size.1)]
    FrameSize { bytes: usize, size: (u32, u32) },
    #[error("the video is already finished")]
    Finished,

    #[error("ffmpeg stopped taking frames ({0}) and said nothing")]
    Stopped(std::io::Error),
    #[error("waiting for ffmpeg: {0}")]
    Wait(std::io::Error),
    #[error("ffmpeg failed ({status}) writing {}: {message}", path.display())]
    Failed {
        status: std::process::ExitStatus,
        path: PathBuf,
        message: String,
    },
    #[error("moving the video to {}: {error}", path.display())]
    Move {
        path: PathBuf,
        error: std::io::Error,
    },
}

pub struct VideoEncoder {
    child: Child,
    stdin: Option<ChildStdin>,
    tmp: PathBuf,
    path: PathBuf,
    size: (u32, u32),
    frames: u32,
    clock: FrameClock,
    /// The last frame given to [`Self::push_at`] and its stamp (written once the next arrives).
    held: Option<(Vec<u8>, f64)>,
}

impl VideoEncoder {
    /// Starts ffmpeg for frames of `size` at `fps`, encoded as `settings` say, writing `path`
    /// when finished. Fails before any frame when ffmpeg or its encoder is missing.
    pub fn start(
        path: &Path,
        size: (u32, u32),
        fps: f32,
        settings: &VideoSettings,
    ) -> Result<Self, VideoError> {
        check_encoder(settings.codec)?;
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|error| VideoError::CreateDir {
                dir: dir.to_path_buf(),
                error,
            })?;
        }
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("video.mp4");
        let tmp = path.with_file_name(format!(".{name}.tmp{}.mp4", std::process::id()));
        let child = Command::new("ffmpeg")
            .args([
                "-y",
                "-loglevel",
                "error",
                "-f",
                "rawvideo",
                "-pix_fmt",
                "rgba",
            ])
            .args(["-s", &format!("{}x{}", size.0, size.1)])
            .args(["-framerate", &format!("{fps}")])
            .args(["-i", "-"])
            .args(encoder_args(settings))
            .arg(&tmp)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(VideoError::Start)?;
        let mut enc = Self {
            child,
            stdin: None,
            tmp,
            path: path.to_path_buf(),
            size,
            frames: 0,
            clock: FrameClock::new(fps),
            held: None,
        };
        enc.stdin = enc.child.stdin.take();
        Ok(enc)
    }

    /// Appends one frame of tightly packed RGBA rows.
    pub fn push(&mut self, rgba: &[u8]) -> Result<(), VideoError> {
        if rgba.len() != self.size.0 as usize * self.size.1 as usize * 4 {
            return Err(VideoError::FrameSize {
                bytes: rgba.len(),
                size: self.size,
            });
        }
        let stdin = self.stdin.as_mut().ok_or(VideoError::Finished)?;
        if let Err(e) = stdin.write_all(rgba) {
            // ffmpeg stopped taking frames: it has exited or will, and says why on stderr.
            return Err(match self.wait_for_exit() {
                Err(failed @ VideoError::Failed { .. }) => failed,
                _ => VideoError::Stopped(e),
            });
        }
        self.frames += 1;
        Ok(())
    }

    /// Appends a frame that shows time `t` (seconds, any origin): the frame before it is
    /// repeated or dropped so that the file's frame n shows time n / fps after the first.
    pub fn push_at(&mut self, rgba: Vec<u8>, t: f64) -> Result<(), VideoError> {
        let repeats = self.clock.before(t);
        if let Some((previous, _)) = self.held.take() {
            for _ in 0..repeats {
                self.push(&previous)?;
            }
        }
        self.held = Some((rgba, t));
        Ok(())
    }

    /// Closes the stream, waits for ffmpeg and moves the file into place.
    pub fn finish(mut self) -> Result<(PathBuf, u32), VideoError> {
        if let Some((last, t)) = self.held.take() {
            for _ in 0..self.clock.last(t) {
                self.push(&last)?;
            }
        }
        self.wait_for_exit()?;
        std::fs::rename(&self.tmp, &self.path).map_err(|error| VideoError::Move {
            path: self.path.clone(),
            error,
        })?;
        Ok((self.path.clone(), self.frames))
    }

    /// Closes ffmpeg's input and waits for it; a failure carries ffmpeg's own message and
    /// removes the temporary file.
    fn wait_for_exit(&mut self) -> Result<(), VideoError> {
        drop(self.stdin.take());
        let mut message = String::new();
        if let Some(mut e) = self.child.stderr.take() {
            use std::io::Read;
            let _ = e.read_to_string(&mut message);
        }
        let status = self.child.wait().map_err(VideoError::Wait)?;
        if !status.success() {
            let _ = std::fs::remove_file(&self.tmp);
            return Err(VideoError::Failed {
                status,
                path: self.path.clone(),
                message: message.trim().to_string(),
            });
        }
        Ok(())
    }
}

impl Drop for VideoEncoder {
    /// An encoder dropped unfinished (an error on the way) leaves no partial file.
    fn drop(&mut self) {
        if self.stdin.take().is_some() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
        // After a successful finish the file has moved and this does nothing.
        let _ = std::fs::remove_file(&self.tmp);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Copies written per pushed stamp, the last one's at the end.
    fn copies(fps: f32, stamps: &[f64]) -> Vec<u64> {
        let mut clock = FrameClock::new(fps);
        let mut out: Vec<u64> = stamps.iter().map(|&t| clock.before(t)).skip(1).collect();
        out.push(clock.last(*stamps.last().unwrap()));
        out
    }

    #[test]
    fn frames_at_the_video_rate_are_written_once() {
        // f32 stamps of whole output frames (as the window's simulated clock gives).
        let stamps: Vec<f64> = (0..5).map(|i| (i as f32 / 30.0) as f64).collect();
        assert_eq!(copies(30.0, &stamps), vec![1; 5]);
    }

    #[test]
    fn slow_frames_repeat_and_fast_frames_drop() {
        // A 10 Hz display recorded at 30 fps: each frame three times.
        assert_eq!(copies(30.0, &[0.0, 0.1, 0.2, 0.3]), vec![3, 3, 3, 1]);
        // 120 Hz into 30 fps: one in four survives (the newest at each frame time).
        let fast: Vec<f64> = (0..9).map(|i| i as f64 / 120.0).collect();
        assert_eq!(copies(30.0, &fast), vec![1, 0, 0, 0, 1, 0, 0, 0, 1]);
        // Paused (the simulated clock stands still): nothing until it moves on.
        assert_eq!(
            copies(30.0, &[1.0, 1.0, 1.0, 1.0 + 1.0 / 30.0]),
            vec![0, 0, 1, 1]
        );
    }

    #[test]
    fn the_first_stamp_is_time_zero_and_the_count_matches_the_duration() {
        let mut clock = FrameClock::new(25.0);
        let mut written = 0;
        let mut t = 7.0;
        while t < 9.0 {
            written += clock.before(t);
            t += 0.013;
        }
        written += clock.last(t);
        assert_eq!(written, clock.written());
        // Two seconds from 7.0 to the last stamp ≈ 9.0: 50 frames and the one at its end.
        let expected = ((t - 7.0) * 25.0).floor() as u64 + 1;
        assert_eq!(written, expected);
    }

    #[test]
    fn encoder_arguments_follow_the_settings() {
        let mut s = VideoSettings::default();
        let args = encoder_args(&s).join(" ");
        assert!(
            args.contains("libx264 -crf 18") && args.contains("yuv420p"),
            "{args}"
        );
        s.codec = VideoCodec::Libx265;
        s.crf = 28;
        let args = encoder_args(&s).join(" ");
        assert!(
            args.contains("libx265 -crf 28") && args.contains("-tag:v hvc1"),
            "{args}"
        );
        s.yuv444 = true;
        assert!(encoder_args(&s).join(" ").contains("yuv444p"));
        s.codec = VideoCodec::Lossless;
        s.yuv444 = false;
        let args = encoder_args(&s).join(" ");
        assert!(
            args.contains("-qp 0") && args.contains("yuv444p") && args.contains("high444"),
            "{args}"
        );
        assert!(!args.contains("-crf"), "{args}");
    }
}
