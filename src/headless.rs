//! Headless output: the camera path rendered frame by frame to `DIR/frame_NNNNN.png`, plus
//! `DIR/run.json` (status, scene, settings after overrides, adapter, per-frame times).
//!
//! The output folder (and the export folder) belong to this run while it lasts
//! ([`OutputFolder`]: a lock, and a manifest of what the run writes). `run.json` is written when
//! the first frame starts, with the status `running`, again as frames are done, and at every
//! exit: `complete`, `failed` with the message, or `interrupted` (SIGINT / SIGTERM).

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use serde::Serialize;

use crate::camera::CameraPath;
use crate::gpu::{GpuContext, GpuOptions, PassTiming};
use crate::interrupt::{self, Interrupted};
use crate::output::{write_atomic, write_png_atomic, Cleanup, Manifest, OutputFolder, Sequence};
use crate::render::{OffscreenTarget, OFFSCREEN_FORMAT};
use crate::runtime::Runtime;
use crate::scene::LoadedScene;
use crate::settings::Warning;
use crate::sim::gpu::AdvanceStats;
use crate::ui::{PanelInfo, PanelState, SimStatus, UiOverlay};

/// One frame's record in `run.json`.
#[derive(Serialize, Debug, Clone)]
pub struct FrameRecord {
    pub index: u32,
    pub file: String,
    /// Scene time in seconds.
    pub time_s: f32,
    /// Wall-clock time for render, readback and PNG write.
    pub wall_ms: f64,
    /// GPU time per pass (empty where timestamp queries are unsupported).
    pub gpu: Vec<PassTiming>,
    /// Simulation work done to reach this frame (absent when the solver is off).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub simulation: Option<AdvanceStats>,
}

/// How a run ended, or that it is still going, in `run.json`.
#[derive(Serialize, Debug, Clone, PartialEq)]
#[serde(tag = "state", rename_all = "snake_case")]
pub enum RunStatus {
    /// Rendering; if process `pid` is no longer running, it was killed.
    Running {
        pid: u32,
    },
    Complete,
    Failed {
        message: String,
    },
    /// Stopped on SIGINT or SIGTERM after the frames listed.
    Interrupted,
}

/// Contents of `run.json`.
#[derive(Serialize, Debug, Clone)]
pub struct RunReport {
    pub status: RunStatus,
    pub sphlux_version: &'static str,
    /// The command line of the run.
    pub command_line: Vec<String>,
    /// Start time, seconds since 1970 (UTC).
    pub started_unix_s: u64,
    pub scene: String,
    pub scene_source: String,
    pub adapter: crate::gpu::AdapterSummary,
    pub particles: u32,
    pub width: u32,
    pub height: u32,
    pub fps: f32,
    /// Frames the run set out to render; `frames` lists those written.
    pub planned_frames: u32,
    pub frames: Vec<FrameRecord>,
    /// Set-ups that are valid but probably not meant, and bounded degradations on the way.
    pub warnings: Vec<Warning>,
    /// What was found in the output folders, by folder: files of an earlier run removed, files
    /// no sphlux run wrote left in place or overwritten (`--overwrite`).
    pub folders: std::collections::BTreeMap<String, Cleanup>,
    pub total_s: f64,
    /// The settings tree after every override: replaying it reproduces the run.
    pub settings: serde_json::Value,
}

/// Whether `e` is a run stopped by SIGINT or SIGTERM (see [`crate::exit::is_interrupted`]).
pub fn is_interrupted(e: &anyhow::Error) -> bool {
    crate::exit::is_interrupted(e)
}

/// Number of frames to render: `output.frames`, or the camera path's duration × fps (at least 1).
pub fn frame_count(scene: &LoadedScene, path: &CameraPath) -> u32 {
    let o = &scene.settings.output;
    if o.frames > 0 {
        o.frames
    } else {
        ((path.duration() * o.fps).round() as u32).max(1)
    }
}

/// Progress on a terminal as a bar, otherwise as plain lines.
enum Progress {
    Bar(indicatif::ProgressBar),
    Lines { total: u32, every: u32 },
}

impl Progress {
    fn new(total: u32) -> Self {
        if std::io::stderr().is_terminal() {
            let bar = indicatif::ProgressBar::new(total as u64);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{bar:40} {pos}/{len} frames  {per_sec}  eta {eta}",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            Progress::Bar(bar)
        } else {
            Progress::Lines {
                total,
                every: (total / 10).max(1),
            }
        }
    }
    fn frame_done(&self, index: u32, ms: f64) {
        match self {
            Progress::Bar(b) => b.inc(1),
            Progress::Lines { total, every } => {
                let done = index + 1;
                if done.is_multiple_of(*every) || done == *total {
                    eprintln!(
                        "frame {done}/{total} ({:.0}%), last {ms:.0} ms",
                        100.0 * done as f64 / *total as f64
                    );
                }
            }
        }
    }
    fn finish(&self) {
        if let Progress::Bar(b) = self {
            b.finish_and_clear();
        }
    }
}

/// Extras of headless output beyond the PNG frames.
#[derive(Clone, Debug, Default)]
pub struct HeadlessExtras {
    /// Draw the window's panels into every frame (`--ui`, for demo recordings).
    pub ui: bool,
    /// Also encode the frames as an MP4 through ffmpeg (`--video FILE.mp4`).
    pub video: Option<PathBuf>,
    /// Overwrite files in the output folders that no sphlux run wrote (`--overwrite`).
    pub overwrite: bool,
}

/// Renders every frame of `path` for `scene` into `scene.settings.output.dir`.
pub fn run(scene: &LoadedScene, path: &CameraPath, gpu: &GpuOptions) -> anyhow::Result<RunReport> {
    run_with(scene, path, gpu, &HeadlessExtras::default())
}

/// The panels drawn into headless frames: a fresh egui context fed a window of the frame's
/// size and no input.
struct HeadlessUi {
    ctx: egui::Context,
    overlay: UiOverlay,
    panel: PanelState,
    first: bool,
}

impl HeadlessUi {
    #[allow(clippy::too_many_arguments)]
    fn draw(
        &mut self,
        gpu: &GpuContext,
        target: &OffscreenTarget,
        settings: &crate::settings::Settings,
        status: &SimStatus,
        particles: u32,
        camera: crate::camera::Camera,
        frame_ms: f32,
        pass_times: &[crate::gpu::PassTiming],
    ) {
        let size = target.size;
        let input = || egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(size.0 as f32, size.1 as f32),
            )),
            ..Default::default()
        };
        let info = PanelInfo {
            status,
            simulated: settings.simulation.enabled,
            particles,
            frame_ms,
            adapter: &gpu.summary.name,
            scene: &settings.name,
            pass_times,
            timestamps: !pass_times.is_empty(),
            counters: None,
            recording: None,
            camera,
            size,
            pixels_per_point: 1.0,
        };
        // The panels show the settings; edits (there is no input) would go nowhere.
        let mut shown = settings.clone();
        let mut run = |panel: &mut PanelState| {
            self.ctx.run_ui(input(), |ui| {
                crate::ui::panel::ui(ui, &mut shown, panel, &info);
            })
        };
        let mut full = run(&mut self.panel);
        if std::mem::take(&mut self.first) {
            // egui sizes some widgets on their first pass: draw the second, with the font
            // textures of both.
            let second = run(&mut self.panel);
            full.textures_delta.append(second.textures_delta);
            full.shapes = second.shapes;
            full.pixels_per_point = second.pixels_per_point;
        }
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        let extra = self
            .overlay
            .draw(gpu, &self.ctx, &mut encoder, &target.view, size, full);
        gpu.queue
            .submit(extra.into_iter().chain([encoder.finish()]));
    }
}

/// The path as written, made absolute and without `.` parts, for comparing folders that do not
/// exist yet.
fn absolute(path: &Path) -> PathBuf {
    if let Ok(p) = std::fs::canonicalize(path) {
        return p;
    }
    let base = std::env::current_dir().unwrap_or_default();
    base.join(path)
        .components()
        .filter(|c| !matches!(c, std::path::Component::CurDir))
        .collect()
}

/// The folders this run writes, each with what it writes there: the output folder first, then
/// the export folder if it is another one.
fn output_plan(
    out_dir: &Path,
    export_dir: Option<&Path>,
    frames: u32,
    video: Option<&Path>,
) -> Vec<(PathBuf, Manifest)> {
    let mut out = Manifest {
        sequences: vec![Sequence::new("frame_", 5, ".png", frames)],
        files: vec!["run.json".into()],
    };
    if let Some(v) = video {
        if v.parent().is_some_and(|p| absolute(p) == absolute(out_dir)) {
            if let Some(name) = v.file_name().and_then(|n| n.to_str()) {
                out.files.push(name.into());
            }
        }
    }
    let mut plan = vec![(out_dir.to_path_buf(), out)];
    if let Some(e) = export_dir {
        let vtk = Manifest {
            sequences: vec![Sequence::new("particles_", 5, ".vtk", frames)],
            files: Vec::new(),
        };
        if absolute(e) == absolute(out_dir) {
            plan[0].1.extend(vtk);
        } else {
            plan.push((e.to_path_buf(), vtk));
        }
    }
    plan
}

/// Logs what claiming a folder found.
fn log_cleanup(dir: &Path, c: &Cleanup) {
    let d = dir.display();
    if !c.removed.is_empty() {
        log::info!("{d}: removed {} files of an earlier run", c.removed.len());
    }
    if !c.temporary_removed.is_empty() {
        log::info!(
            "{d}: removed {} temporary files of a run that was killed",
            c.temporary_removed.len()
        );
    }
    if !c.left.is_empty() {
        log::warn!(
            "{d}: left {} files that look like output but no sphlux run wrote: {}",
            c.left.len(),
            c.left
                .iter()
                .take(5)
                .cloned()
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    if !c.overwritten.is_empty() {
        log::warn!(
            "{d}: --overwrite: replacing {} files no sphlux run wrote: {}",
            c.overwritten.len(),
            c.overwritten
                .iter()
                .take(5)
                .cloned()
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
}

/// `run.json`, written atomically; the bytes are kept for a forced exit.
/// Returns its size.
fn write_report(
    dir: &Path,
    report: &RunReport,
    last: &std::sync::Mutex<Vec<u8>>,
) -> anyhow::Result<u64> {
    let json = serde_json::to_vec_pretty(report)?;
    write_atomic(&dir.join("run.json"), &json)
        .with_context(|| format!("writing {}", dir.join("run.json").display()))?;
    let size = json.len() as u64;
    if let Ok(mut l) = last.lock() {
        *l = json;
    }
    Ok(size)
}

/// What a second signal does before the process ends: the last `run.json` marked interrupted,
/// no temporary file and no lock left.
fn forced_exit_cleanup(
    dirs: Vec<PathBuf>,
    last: std::sync::Arc<std::sync::Mutex<Vec<u8>>>,
) -> impl Fn() + Send + 'static {
    move || {
        if let Ok(bytes) = last.lock() {
            if let Ok(mut v) = serde_json::from_slice::<serde_json::Value>(&bytes) {
                v["status"] = serde_json::json!({ "state": "interrupted" });
                if let Ok(json) = serde_json::to_vec_pretty(&v) {
                    let _ = crate::output::write_atomic_tagged(
                        &dirs[0].join("run.json"),
                        &json,
                        "forced",
                    );
                }
            }
        }
        for d in &dirs {
            crate::output::folder::abandon(d);
        }
    }
}

/// [`run`] with `--ui`, `--video` and `--overwrite`.
pub fn run_with(
    scene: &LoadedScene,
    path: &CameraPath,
    gpu: &GpuOptions,
    extras: &HeadlessExtras,
) -> anyhow::Result<RunReport> {
    let started = Instant::now();
    let started_unix_s = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    interrupt::install();
    let settings = &scene.settings;
    let out_dir = PathBuf::from(&settings.output.dir);
    let export_dir = (!settings.output.export_dir.is_empty() && settings.simulation.enabled)
        .then(|| PathBuf::from(&settings.output.export_dir));
    let frames = frame_count(scene, path);
    let (width, height) = (settings.output.width, settings.output.height);
    let warnings = settings.warnings();
    for w in &warnings {
        log::warn!("{w}");
    }

    // Claim the folders before any GPU work: a busy folder or a file that is not ours is
    // refused at once, and nothing in them changes until the run has started.
    let mut folders = Vec::new();
    for (dir, plan) in output_plan(
        &out_dir,
        export_dir.as_deref(),
        frames,
        extras.video.as_deref(),
    ) {
        folders.push(OutputFolder::claim(&dir, plan, extras.overwrite)?);
    }

    let ctx = GpuContext::new_headless(gpu)?;
    let mut runtime = Runtime::new(&ctx, settings, OFFSCREEN_FORMAT)?;
    let particle_count = runtime.particle_count();
    if particle_count == 0 {
        log::warn!(
            "scene \"{}\" has no fluid particles; frames show the background only",
            settings.name
        );
    }
    log::info!(
        "scene \"{}\": {particle_count} particles, {frames} frames at {width}x{height} → {}",
        settings.name,
        out_dir.display()
    );
    let simulated = runtime.solver().is_some();
    if !settings.output.export_dir.is_empty() && !simulated {
        log::warn!("output.export_dir is set but simulation.enabled is false: nothing is exported");
    }
    if settings.feathers.enabled && !simulated {
        log::warn!(
            "feathers.enabled is set but simulation.enabled is false: stream feathers trace \
             the solver's fluxes, so none are drawn"
        );
    }
    let target = OffscreenTarget::new(&ctx, width, height);
    let mut ui = extras.ui.then(|| HeadlessUi {
        ctx: egui::Context::default(),
        overlay: UiOverlay::new(&ctx, OFFSCREEN_FORMAT),
        panel: PanelState::new(&settings.name, &settings.view.capture_dir),
        first: true,
    });
    ctx.check_errors()?;
    if interrupt::requested() {
        return Err(Interrupted.into());
    }

    // The run starts: the folders are cleaned of the earlier run's files, run.json says so.
    let mut report = RunReport {
        status: RunStatus::Running {
            pid: std::process::id(),
        },
        sphlux_version: env!("CARGO_PKG_VERSION"),
        command_line: std::env::args().collect(),
        started_unix_s,
        scene: settings.name.clone(),
        scene_source: scene.source.clone(),
        adapter: ctx.summary.clone(),
        particles: particle_count,
        width,
        height,
        fps: settings.output.fps,
        planned_frames: frames,
        frames: Vec::with_capacity(frames as usize),
        warnings,
        folders: Default::default(),
        total_s: 0.0,
        settings: serde_json::to_value(settings)?,
    };
    for f in &mut folders {
        let cleanup = f.begin()?.clone();
        log_cleanup(f.dir(), &cleanup);
        report
            .folders
            .insert(f.dir().display().to_string(), cleanup);
    }
    let last_json = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    let size = write_report(&out_dir, &report, &last_json)?;
    folders[0].reserve(size);
    // The video's temporary file may lie outside the output folders: its folder is swept too.
    let mut swept: Vec<PathBuf> = folders.iter().map(|f| f.dir().to_path_buf()).collect();
    if let Some(v) = &extras.video {
        swept.push(
            v.parent()
                .filter(|p| !p.as_os_str().is_empty())
                .unwrap_or(Path::new("."))
                .to_path_buf(),
        );
    }
    let _forced = interrupt::on_forced_exit(forced_exit_cleanup(swept, last_json.clone()));

    let mut rendered = || -> anyhow::Result<()> {
        let mut video = match &extras.video {
            Some(p) => Some(crate::video::VideoEncoder::start(
                p,
                (width, height),
                settings.output.fps,
                &settings.output.video,
            )?),
            None => None,
        };
        let progress = Progress::new(frames);
        let mut last_write = Instant::now();
        for index in 0..frames {
            if interrupt::requested() {
                return Err(Interrupted.into());
            }
            let t0 = Instant::now();
            let time_s = index as f32 / settings.output.fps;
            let camera = path.camera_at(time_s);
            let simulation = runtime.advance_to_frame(&ctx, settings, index)?;
            if let Some(s) = runtime.solver_mut() {
                // Logged by the solver; kept here for run.json.
                report.warnings.extend(s.take_warnings());
            }
            if let (Some(dir), Some(s)) = (&export_dir, runtime.solver()) {
                let snap = s.snapshot(&ctx)?;
                let title = format!("sphlux {} t={time_s:.4}s", settings.name);
                crate::export::write_vtk(dir, index, &snap, &title)?;
            }
            runtime.render_offscreen(&ctx, &target, &camera, settings)?;
            if let Some(ui) = ui.as_mut() {
                // The previous frame's times: this one's are read after the panels are drawn.
                let last = report.frames.last();
                let ms = last.map_or(0.0, |r: &FrameRecord| r.wall_ms as f32);
                let passes = last.map_or(&[][..], |r| &r.gpu[..]);
                ui.draw(
                    &ctx,
                    &target,
                    settings,
                    &runtime.status,
                    particle_count,
                    camera,
                    ms,
                    passes,
                );
            }
            for w in runtime.renderer.warnings() {
                if !report.warnings.contains(&w) {
                    report.warnings.push(w);
                }
            }
            let image = target.read(&ctx)?;
            if let Some(v) = video.as_mut() {
                v.push(image.as_raw())?;
            }
            let gpu_times = runtime.timer.read(&ctx);
            ctx.check_errors()?;
            let file = format!("frame_{index:05}.png");
            write_png_atomic(&out_dir.join(&file), &image)?;
            let wall_ms = t0.elapsed().as_secs_f64() * 1e3;
            progress.frame_done(index, wall_ms);
            report.frames.push(FrameRecord {
                index,
                file,
                time_s,
                wall_ms,
                gpu: gpu_times,
                simulation,
            });
            // The record follows the frames, at most once a second.
            if last_write.elapsed().as_secs_f64() >= 1.0 && index + 1 < frames {
                report.total_s = started.elapsed().as_secs_f64();
                let size = write_report(&out_dir, &report, &last_json)?;
                folders[0].reserve(size);
                last_write = Instant::now();
            }
        }
        progress.finish();
        if let Some(v) = video.take() {
            let (file, n) = v.finish()?;
            log::info!("encoded {n} frames to {}", file.display());
        }
        Ok(())
    };
    let result = rendered();
    report.status = match &result {
        Ok(()) => RunStatus::Complete,
        Err(e) if is_interrupted(e) => RunStatus::Interrupted,
        Err(e) => RunStatus::Failed {
            message: format!("{e:#}"),
        },
    };
    report.total_s = started.elapsed().as_secs_f64();
    // On a full disk this frees the room for the record.
    folders[0].release_reserve();
    let written = write_report(&out_dir, &report, &last_json);
    if let (Err(_), Err(w)) = (&result, &written) {
        // A full disk, say: the failure itself is the message that matters.
        log::error!("the failure could not be recorded in run.json: {w:#}");
    }
    result?;
    written?;
    drop(folders);
    Ok(report)
}
