//! MP4 output through `ffmpeg` (when it is on PATH): raw RGBA frames piped into its stdin,
//! H.264 out. The file appears under its name only when ffmpeg finished it (atomic, like every
//! other output).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};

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
}

impl VideoEncoder {
    /// Starts ffmpeg for frames of `size` at `fps`, writing `path` when finished.
    pub fn start(path: &Path, size: (u32, u32), fps: f32) -> Result<Self, VideoError> {
        check_ffmpeg()?;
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
            // H.264 in yuv420p (what players expect) needs even sizes.
            .args(["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"])
            .args([
                "-c:v",
                "libx264",
                "-pix_fmt",
                "yuv420p",
                "-movflags",
                "+faststart",
            ])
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

    /// Closes the stream, waits for ffmpeg and moves the file into place.
    pub fn finish(mut self) -> Result<(PathBuf, u32), VideoError> {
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
