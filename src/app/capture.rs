//! Screenshots and recordings from the window. Frames come from the canvas through an
//! asynchronous readback and are written on a background thread, so the window never waits
//! on the GPU, the disk or ffmpeg.

use std::path::{Path, PathBuf};
use std::sync::mpsc;

use crate::output::{create_dir, OutputError};
use crate::settings::{RecordFormat, VideoClock, VideoSettings};
use crate::video::{VideoEncoder, VideoError};

/// Why a screenshot or recording failed.
#[derive(Debug, thiserror::Error)]
pub enum CaptureError {
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error(transparent)]
    Video(#[from] VideoError),
    #[error("the recording writer crashed")]
    WriterCrashed,
    #[error("the recording was already finished")]
    AlreadyFinished,
}

/// What a background writer reports: a message for the user, or why it failed.
pub type Written = Result<String, CaptureError>;

/// `DIR/PREFIX_NNNN.EXT` with the first number not taken.
pub fn next_free(dir: &Path, prefix: &str, ext: &str) -> PathBuf {
    next_free_except(dir, prefix, ext, &[])
}

/// [`next_free`], also skipping `reserved` (screenshots asked for and not yet written).
pub fn next_free_except(dir: &Path, prefix: &str, ext: &str, reserved: &[PathBuf]) -> PathBuf {
    (1..100_000)
        .map(|n| {
            dir.join(if ext.is_empty() {
                format!("{prefix}_{n:04}")
            } else {
                format!("{prefix}_{n:04}.{ext}")
            })
        })
        .find(|p| !p.exists() && !reserved.contains(p))
        .unwrap_or_else(|| dir.join(format!("{prefix}_overflow.{ext}")))
}

/// Writes one screenshot on a background thread; the result arrives on `done`.
pub fn save_screenshot(path: PathBuf, image: image::RgbaImage, done: mpsc::Sender<Written>) {
    std::thread::spawn(move || {
        let r = (|| {
            if let Some(dir) = path.parent() {
                create_dir(dir)?;
            }
            crate::output::write_png_atomic(&path, &image)?;
            Ok(format!("screenshot saved: {}", path.display()))
        })();
        let _ = done.send(r);
    });
}

enum Sink {
    Png(PathBuf),
    Video(VideoEncoder),
}

/// When a drawn frame was: the simulated time it shows and the wall clock.
#[derive(Clone, Copy, Debug)]
pub struct Stamp {
    pub simulated: f64,
    pub real: std::time::Instant,
}

impl Stamp {
    pub fn now(simulated: f32) -> Self {
        Self {
            simulated: simulated as f64,
            real: std::time::Instant::now(),
        }
    }
}

/// A recording in progress: a PNG sequence in a directory (one file per drawn frame), or an
/// MP4 through ffmpeg at `output.fps` whose frame n shows time n / fps of `output.video.clock`.
pub struct Recorder {
    tx: Option<mpsc::SyncSender<(image::RgbaImage, f64)>>,
    worker: Option<std::thread::JoinHandle<Written>>,
    pub target: PathBuf,
    pub frames: u32,
    pub size: (u32, u32),
    clock: VideoClock,
    started: std::time::Instant,
}

impl Recorder {
    /// Starts recording frames of `size` into `dir` (a new numbered sequence or video).
    pub fn start(
        dir: &Path,
        format: RecordFormat,
        size: (u32, u32),
        fps: f32,
        video: &VideoSettings,
    ) -> Result<Self, CaptureError> {
        create_dir(dir)?;
        let (target, sink) = match format {
            RecordFormat::Png => {
                let d = next_free(dir, "recording", "");
                create_dir(&d)?;
                (d.clone(), Sink::Png(d))
            }
            RecordFormat::Mp4 => {
                let p = next_free(dir, "recording", "mp4");
                let enc = VideoEncoder::start(&p, size, fps, video)?;
                (p, Sink::Video(enc))
            }
        };
        // A short queue: when the disk or ffmpeg falls behind, frames are dropped (and
        // counted) rather than the window waiting.
        let (tx, rx) = mpsc::sync_channel::<(image::RgbaImage, f64)>(8);
        let worker = std::thread::spawn(move || {
            let mut sink = sink;
            let mut n = 0u32;
            for (frame, t) in rx {
                match &mut sink {
                    Sink::Png(d) => {
                        crate::output::write_png_atomic(
                            &d.join(format!("frame_{n:05}.png")),
                            &frame,
                        )?;
                    }
                    Sink::Video(v) => v.push_at(frame.into_raw(), t)?,
                }
                n += 1;
            }
            match sink {
                Sink::Png(d) => Ok(format!("recorded {n} frames to {}", d.display())),
                Sink::Video(v) => {
                    let (p, frames) = v.finish()?;
                    Ok(format!(
                        "recorded {n} drawn frames as {frames} video frames to {}",
                        p.display()
                    ))
                }
            }
        });
        Ok(Self {
            tx: Some(tx),
            worker: Some(worker),
            target,
            frames: 0,
            size,
            clock: video.clock,
            started: std::time::Instant::now(),
        })
    }

    /// Queues a frame drawn at `stamp`; false when it was dropped (size changed, or the writer
    /// is behind: an MP4 then shows the frame before it longer).
    pub fn push(&mut self, frame: image::RgbaImage, stamp: Stamp) -> bool {
        if (frame.width(), frame.height()) != self.size {
            return false;
        }
        let Some(tx) = &self.tx else { return false };
        let t = match self.clock {
            VideoClock::Simulated => stamp.simulated,
            VideoClock::Real => stamp
                .real
                .saturating_duration_since(self.started)
                .as_secs_f64(),
        };
        let ok = tx.try_send((frame, t)).is_ok();
        self.frames += ok as u32;
        ok
    }

    /// Ends the recording and waits for the writer (what it wrote, or what went wrong).
    pub fn finish(mut self) -> Written {
        drop(self.tx.take());
        match self.worker.take().map(|w| w.join()) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err(CaptureError::WriterCrashed),
            None => Err(CaptureError::AlreadyFinished),
        }
    }
}

/// Why the canvas is being read back.
#[derive(Default)]
pub struct GrabRequest {
    pub screenshot: Option<PathBuf>,
    /// Exit once the screenshot is written (`--exit`).
    pub then_exit: bool,
}

/// The window's screenshots and recording: the canvas read back asynchronously and handed to
/// background writers, whose results come back as messages.
pub struct CaptureState {
    grab: crate::gpu::AsyncReadback,
    /// What the grab in flight is for, and when its frame was drawn.
    grab_for: Option<(GrabRequest, Stamp)>,
    /// Asked for and not yet started (a grab was in flight).
    pub pending: GrabRequest,
    pub recorder: Option<Recorder>,
    pub done_tx: mpsc::Sender<Written>,
    done_rx: mpsc::Receiver<Written>,
    /// Exit when the screenshot written by the next message is done.
    exit_on_saved: bool,
    /// Screenshot files asked for in this session (not yet written, or written).
    pub reserved: Vec<PathBuf>,
}

/// What a writer's message means for the window.
pub enum WriterNews {
    /// Show this to the user.
    Say(String),
    /// The `--exit` screenshot is written: close the window.
    Close,
    /// The `--exit` screenshot failed.
    Failed(CaptureError),
}

impl CaptureState {
    pub fn new(ctx: &crate::gpu::GpuContext, size: (u32, u32)) -> Self {
        let (done_tx, done_rx) = mpsc::channel();
        Self {
            grab: crate::gpu::AsyncReadback::for_texture(ctx, size.0, size.1),
            grab_for: None,
            pending: GrabRequest::default(),
            recorder: None,
            done_tx,
            done_rx,
            exit_on_saved: false,
            reserved: Vec::new(),
        }
    }

    /// A readback of the new canvas size (when none is in flight).
    pub fn resized(&mut self, ctx: &crate::gpu::GpuContext, size: (u32, u32)) {
        if self.grab.is_idle() {
            self.grab = crate::gpu::AsyncReadback::for_texture(ctx, size.0, size.1);
        }
    }

    /// Results of the background writers since the last frame.
    pub fn news(&mut self) -> Vec<WriterNews> {
        let mut out = Vec::new();
        while let Ok(r) = self.done_rx.try_recv() {
            match r {
                Ok(m) => {
                    out.push(WriterNews::Say(m));
                    if std::mem::take(&mut self.exit_on_saved) {
                        out.push(WriterNews::Close);
                        break;
                    }
                }
                Err(e) if self.exit_on_saved => {
                    out.push(WriterNews::Failed(e));
                    break;
                }
                Err(e) => out.push(WriterNews::Say(format!("error: {e}"))),
            }
        }
        out
    }

    /// Records the canvas readback when a screenshot or the recording wants this frame
    /// (drawn at `stamp`).
    pub fn encode(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        canvas: &wgpu::Texture,
        stamp: Stamp,
    ) {
        let wants = self.pending.screenshot.is_some() || self.recorder.is_some();
        if wants && self.grab.encode_texture(encoder, canvas) {
            self.grab_for = Some((std::mem::take(&mut self.pending), stamp));
        }
    }

    /// After the frame's submission: hands a canvas read back (of `size`) to the screenshot
    /// writer or the recorder.
    pub fn after_submit(
        &mut self,
        ctx: &crate::gpu::GpuContext,
        size: (u32, u32),
    ) -> Result<(), crate::gpu::ReadbackError> {
        self.grab.submitted();
        let bytes = if self.grab_for.as_ref().is_some_and(|(g, _)| g.then_exit) {
            // `--exit` wants this very frame: wait for it.
            self.grab.wait(ctx)
        } else {
            self.grab.try_take(ctx)
        };
        let Some(bytes) = bytes else { return Ok(()) };
        let (request, stamp) = self
            .grab_for
            .take()
            .unwrap_or_else(|| (GrabRequest::default(), Stamp::now(0.0)));
        let Some(image) = image::RgbaImage::from_raw(size.0, size.1, bytes?) else {
            // The window was resized while the grab was in flight.
            return Ok(());
        };
        if let Some(r) = self.recorder.as_mut() {
            r.push(image.clone(), stamp);
        }
        if let Some(file) = request.screenshot {
            self.exit_on_saved = request.then_exit;
            save_screenshot(file, image, self.done_tx.clone());
        }
        Ok(())
    }

    /// Ends a recording in progress and waits for its writer (closing the window).
    pub fn finish_recording(&mut self) {
        if let Some(r) = self.recorder.take() {
            match r.finish() {
                Ok(m) => log::info!("{m}"),
                Err(e) => log::error!("{e}"),
            }
        }
    }
}
