//! Headless output: the camera path rendered frame by frame to `DIR/frame_NNNNN.png`, plus
//! `DIR/run.json` (scene, settings after overrides, adapter, per-frame times).

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use serde::Serialize;

use crate::camera::CameraPath;
use crate::feathers::gpu::{concentration_ref, FeatherTracer, FIRST_FLUX_TIME};
use crate::gpu::{GpuContext, GpuOptions, GpuTimer, PassTiming};
use crate::output::{write_atomic, write_png_atomic};
use crate::render::feathers::FeatherDraw;
use crate::render::{FrameInputs, FrameRenderer, OffscreenTarget, OFFSCREEN_FORMAT};
use crate::scene::{sample_particles, LoadedScene};
use crate::sim::gpu::{AdvanceStats, GpuSolver};
use crate::sim::setup::SolverSetup;
use crate::sim::ParticleBuffers;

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

/// Contents of `run.json`.
#[derive(Serialize, Debug, Clone)]
pub struct RunReport {
    pub sphlux_version: &'static str,
    pub scene: String,
    pub scene_source: String,
    pub adapter: crate::gpu::AdapterSummary,
    pub particles: u32,
    pub width: u32,
    pub height: u32,
    pub fps: f32,
    pub frames: Vec<FrameRecord>,
    pub total_s: f64,
    /// The settings tree after every override: replaying it reproduces the run.
    pub settings: serde_json::Value,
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

/// Removes `frame_NNNNN.png` files of an earlier, longer run so the directory holds one sequence.
fn remove_stale_frames(dir: &Path, keep: u32) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let mut removed = 0;
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(name) = name.to_str() else { continue };
        let Some(num) = name
            .strip_prefix("frame_")
            .and_then(|n| n.strip_suffix(".png"))
        else {
            continue;
        };
        if num.len() == 5
            && num.parse::<u32>().is_ok_and(|n| n >= keep)
            && std::fs::remove_file(e.path()).is_ok()
        {
            removed += 1;
        }
    }
    removed
}

/// Extras of headless output beyond the PNG frames.
#[derive(Clone, Debug, Default)]
pub struct HeadlessExtras {
    /// Draw the window's panels into every frame (`--ui`, for demo recordings).
    pub ui: bool,
    /// Also encode the frames as an MP4 through ffmpeg (`--video FILE.mp4`).
    pub video: Option<PathBuf>,
}

/// Renders every frame of `path` for `scene` into `scene.settings.output.dir`.
pub fn run(scene: &LoadedScene, path: &CameraPath, gpu: &GpuOptions) -> anyhow::Result<RunReport> {
    run_with(scene, path, gpu, &HeadlessExtras::default())
}

/// The panels drawn into headless frames: a fresh egui context fed a window of the frame's
/// size and no input.
struct HeadlessUi {
    ctx: egui::Context,
    overlay: crate::app::overlay::UiOverlay,
    panel: crate::app::panel::PanelState,
    first: bool,
}

impl HeadlessUi {
    #[allow(clippy::too_many_arguments)]
    fn draw(
        &mut self,
        gpu: &GpuContext,
        target: &OffscreenTarget,
        settings: &crate::settings::Settings,
        status: &crate::app::live::SimStatus,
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
        let info = crate::app::panel::PanelInfo {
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
        let mut run = |panel: &mut crate::app::panel::PanelState| {
            self.ctx.run_ui(input(), |ui| {
                crate::app::panel::ui(ui, &mut shown, panel, &info);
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

/// [`run`] with `--ui` and `--video`.
pub fn run_with(
    scene: &LoadedScene,
    path: &CameraPath,
    gpu: &GpuOptions,
    extras: &HeadlessExtras,
) -> anyhow::Result<RunReport> {
    let started = Instant::now();
    let settings = &scene.settings;
    let out_dir = PathBuf::from(&settings.output.dir);
    let frames = frame_count(scene, path);
    let (width, height) = (settings.output.width, settings.output.height);

    let ctx = GpuContext::new_headless(gpu)?;
    let set = sample_particles(settings);
    if set.is_empty() {
        log::warn!(
            "scene \"{}\" has no fluid particles; frames show the background only",
            settings.name
        );
    }
    log::info!(
        "scene \"{}\": {} particles, {frames} frames at {width}x{height} → {}",
        settings.name,
        set.len(),
        out_dir.display()
    );
    let mut solver = if settings.simulation.enabled {
        Some(GpuSolver::new(&ctx, &SolverSetup::from_settings(settings))?)
    } else {
        None
    };
    if !settings.output.export_dir.is_empty() && solver.is_none() {
        log::warn!("output.export_dir is set but simulation.enabled is false: nothing is exported");
    }
    let still = match solver {
        Some(_) => None,
        None => Some(ParticleBuffers::upload(&ctx, &set, set.len())?),
    };
    let still_fields = still
        .as_ref()
        .map(|_| crate::sim::still_fields(&ctx, &set, settings.simulation.particle_spacing));
    let mut tracer = match (&solver, settings.feathers.enabled) {
        (Some(_), true) => Some(FeatherTracer::new(&ctx)),
        (None, true) => {
            log::warn!(
                "feathers.enabled is set but simulation.enabled is false: stream feathers trace \
                 the solver's fluxes, so none are drawn"
            );
            None
        }
        _ => None,
    };
    let mut renderer = FrameRenderer::new(&ctx, OFFSCREEN_FORMAT);
    let target = OffscreenTarget::new(&ctx, width, height);
    let mut video = match &extras.video {
        Some(p) => Some(
            crate::video::VideoEncoder::start(p, (width, height), settings.output.fps)
                .map_err(anyhow::Error::msg)?,
        ),
        None => None,
    };
    let mut ui = extras.ui.then(|| HeadlessUi {
        ctx: egui::Context::default(),
        overlay: crate::app::overlay::UiOverlay::new(&ctx, OFFSCREEN_FORMAT),
        panel: crate::app::panel::PanelState::new(&settings.name, &settings.view.capture_dir),
        first: true,
    });
    let mut status = crate::app::live::SimStatus::default();
    let mut timer = GpuTimer::new(&ctx, 8);
    ctx.check_errors()?;

    std::fs::create_dir_all(&out_dir)
        .with_context(|| format!("creating output directory {}", out_dir.display()))?;
    let stale = remove_stale_frames(&out_dir, frames);
    if stale > 0 {
        log::info!(
            "removed {stale} frame files of an earlier run from {}",
            out_dir.display()
        );
    }

    let progress = Progress::new(frames);
    let mut records = Vec::with_capacity(frames as usize);
    for index in 0..frames {
        let t0 = Instant::now();
        let time_s = index as f32 / settings.output.fps;
        let camera = path.camera_at(time_s);
        let simulation = match solver.as_mut() {
            Some(s) if index > 0 => Some(s.advance_to(&ctx, time_s)?),
            // The feathers need the fluxes of one transport pass: frame 0 shows the state
            // after a first step of a microsecond.
            Some(s) if tracer.is_some() => Some(s.advance_to(&ctx, FIRST_FLUX_TIME)?),
            _ => None,
        };
        let lines = match (tracer.as_mut(), solver.as_ref()) {
            (Some(t), Some(s)) => {
                let mut encoder = ctx.device.create_command_encoder(&Default::default());
                t.trace(
                    &ctx,
                    &mut encoder,
                    &s.flux_sources(),
                    &s.particles,
                    &settings.feathers,
                    None,
                )
                .map_err(anyhow::Error::msg)?;
                ctx.queue.submit([encoder.finish()]);
                FeatherDraw::traced(t, &settings.feathers, concentration_ref(&s.particles))
            }
            _ => None,
        };
        if !settings.output.export_dir.is_empty() {
            if let Some(s) = solver.as_ref() {
                let snap = s.snapshot(&ctx)?;
                let title = format!("sphlux {} t={time_s:.4}s", settings.name);
                crate::export::write_vtk(
                    Path::new(&settings.output.export_dir),
                    index,
                    &snap,
                    &title,
                )?;
            }
        }
        let particles = match (&solver, &still) {
            (Some(s), _) => &s.particles,
            (None, Some(p)) => p,
            (None, None) => unreachable!("either the solver or the still particles exist"),
        };
        renderer.render_offscreen_unread(
            &ctx,
            &target,
            &FrameInputs {
                camera: &camera,
                settings: &settings.render,
                boundaries: &settings.boundaries,
                particle_spacing: settings.simulation.particle_spacing,
                particles,
                fields: solver
                    .as_ref()
                    .map(|s| s.fields())
                    .or(still_fields.as_ref()),
                feathers: lines,
            },
            &mut timer,
        )?;
        if let Some(ui) = ui.as_mut() {
            if let Some(s) = &simulation {
                status.time = s.time;
                status.dt = s.last_dt;
                status.steps += s.steps;
                status.iterations = s.iterations / s.steps.max(1);
                status.avg_density_error = s.avg_density_error;
                status.max_density_error = s.max_density_error;
            }
            // The previous frame's times: this one's are read after the panels are drawn.
            let last = records.last();
            let ms = last.map_or(0.0, |r: &FrameRecord| r.wall_ms as f32);
            let passes = last.map_or(&[][..], |r| &r.gpu[..]);
            ui.draw(
                &ctx,
                &target,
                settings,
                &status,
                particles.count,
                camera,
                ms,
                passes,
            );
        }
        let image = target.read(&ctx)?;
        if let Some(v) = video.as_mut() {
            v.push(image.as_raw()).map_err(anyhow::Error::msg)?;
        }
        let gpu_times = timer.read(&ctx);
        ctx.check_errors()?;
        let file = format!("frame_{index:05}.png");
        write_png_atomic(&out_dir.join(&file), &image)?;
        let wall_ms = t0.elapsed().as_secs_f64() * 1e3;
        progress.frame_done(index, wall_ms);
        records.push(FrameRecord {
            index,
            file,
            time_s,
            wall_ms,
            gpu: gpu_times,
            simulation,
        });
    }
    progress.finish();
    if let Some(v) = video.take() {
        let (file, n) = v.finish().map_err(anyhow::Error::msg)?;
        log::info!("encoded {n} frames to {}", file.display());
    }

    let report = RunReport {
        sphlux_version: env!("CARGO_PKG_VERSION"),
        scene: settings.name.clone(),
        scene_source: scene.source.clone(),
        adapter: ctx.summary.clone(),
        particles: set.len() as u32,
        width,
        height,
        fps: settings.output.fps,
        frames: records,
        total_s: started.elapsed().as_secs_f64(),
        settings: serde_json::to_value(settings)?,
    };
    let json = serde_json::to_vec_pretty(&report)?;
    write_atomic(&out_dir.join("run.json"), &json)
        .with_context(|| format!("writing {}/run.json", out_dir.display()))?;
    Ok(report)
}
