//! Headless output: the camera path rendered frame by frame to `DIR/frame_NNNNN.png` (named by
//! `output.pattern`; `output.frame_start..=frame_end` every `frame_step`th frame, the others
//! simulated only), plus `DIR/run.json` (status, exit code, UTC start and end, commit, scene,
//! settings after overrides, adapter, per-frame times) and `DIR/scene.toml` (the settings as a
//! scene file that replays the run).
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
use crate::output::provenance::{git_commit, rfc3339_utc};
use crate::output::{write_atomic, write_png_atomic, Cleanup, Manifest, OutputFolder, Sequence};
use crate::render::{OffscreenTarget, OFFSCREEN_FORMAT};
use crate::runtime::Runtime;
use crate::scene::replay::absolute;
use crate::scene::LoadedScene;
use crate::settings::{FramePattern, FrameRange, SettingsError, Warning};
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
    /// The air (ch. 4) at this frame: vapour mass, temperatures, speed, the last pressure
    /// solve (absent without `air.enabled`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub air: Option<crate::air::stats::AirStats>,
    /// Where the water is (ch. 4): liquid particles, vapour, films and their sum (absent
    /// without `phase.enabled`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub water: Option<crate::phase::sim::WaterRecord>,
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
    Interrupted {
        message: String,
    },
}

impl RunStatus {
    /// What `--headless` exits with for this status (`None` while running).
    pub fn exit_code(&self, error: Option<&anyhow::Error>) -> Option<u8> {
        match self {
            RunStatus::Running { .. } => None,
            RunStatus::Complete => Some(crate::exit::SUCCESS),
            RunStatus::Interrupted { .. } => Some(crate::exit::INTERRUPTED),
            RunStatus::Failed { .. } => {
                Some(error.map_or(crate::exit::BAD_INPUT, crate::exit::code_of))
            }
        }
    }
}

/// The message of an interrupted run.
fn interrupted_message(written: usize, planned: u32) -> String {
    format!("interrupted (SIGINT or SIGTERM) after {written} of {planned} frames")
}

/// Contents of `run.json`.
#[derive(Serialize, Debug, Clone)]
pub struct RunReport {
    pub status: RunStatus,
    /// The exit status of the run (as the process exits with it; absent while running):
    /// 0 complete, 130 interrupted, else the code of the failure (see `crate::exit`).
    pub exit_code: Option<u8>,
    pub sphlux_version: &'static str,
    /// The git commit sphlux was built from (`-dirty` with changes), null when not built in a
    /// git checkout.
    pub git_commit: Option<&'static str>,
    /// The command line of the run.
    pub command_line: Vec<String>,
    /// Start time, seconds since 1970 (UTC).
    pub started_unix_s: u64,
    /// Start and end time, RFC 3339 in UTC (end: null while running).
    pub started_utc: String,
    pub ended_utc: Option<String>,
    pub scene: String,
    pub scene_source: String,
    /// The GPU adapter (null when the run failed before one was found).
    pub adapter: Option<crate::gpu::AdapterSummary>,
    pub particles: u32,
    pub width: u32,
    pub height: u32,
    pub fps: f32,
    /// Frames the run set out to render; `frames` lists those written.
    pub planned_frames: u32,
    /// The range rendered: `frame_start`, `+ frame_step`, … ≤ `frame_end` (inclusive) of the
    /// path's `path_frames` frames.
    pub frame_start: u32,
    pub frame_end: u32,
    pub frame_step: u32,
    pub path_frames: u32,
    pub frames: Vec<FrameRecord>,
    /// Set-ups that are valid but probably not meant, and bounded degradations on the way.
    pub warnings: Vec<Warning>,
    /// What was found in the output folders, by folder: files of an earlier run kept (this run
    /// does not write them) or removed (`--overwrite`), files no sphlux run wrote left in place
    /// or overwritten (`--overwrite`), temporary files of killed runs removed.
    pub folders: std::collections::BTreeMap<String, Cleanup>,
    pub total_s: f64,
    /// The settings tree after every override, camera path inlined and output folders
    /// absolute: replaying it (`sphlux DIR/run.json`, or `DIR/scene.toml`) reproduces the run.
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

/// Progress on a terminal as a bar, otherwise as plain lines; none with `-q` (log level below
/// info).
enum Progress {
    Bar(indicatif::ProgressBar),
    Lines { total: u32, every: u32 },
    Quiet,
}

impl Progress {
    fn new(total: u32) -> Self {
        if log::max_level() < log::LevelFilter::Info {
            Progress::Quiet
        } else if std::io::stderr().is_terminal() {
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
    /// `done` frames of the total rendered, the last in `ms`.
    fn frame_done(&self, done: u32, ms: f64) {
        match self {
            Progress::Bar(b) => b.inc(1),
            Progress::Lines { total, every } => {
                if done.is_multiple_of(*every) || done == *total {
                    eprintln!(
                        "frame {done}/{total} ({:.0}%), last {ms:.0} ms",
                        100.0 * done as f64 / *total as f64
                    );
                }
            }
            Progress::Quiet => {}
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
            water: None,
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

/// The folders this run writes, each with what it writes there: the output folder first, then
/// the export folder if it is another one.
fn output_plan(
    out_dir: &Path,
    export_dir: Option<&Path>,
    pattern: &FramePattern,
    range: FrameRange,
    video: Option<&Path>,
) -> Vec<(PathBuf, Manifest)> {
    let frames = |prefix: &str, digits: u32, suffix: &str| {
        Sequence::new(prefix, digits, suffix, range.len()).with_range(range.start, range.step)
    };
    let mut out = Manifest {
        sequences: vec![frames(&pattern.prefix, pattern.digits, &pattern.suffix)],
        files: vec![REPORT_FILE.into(), SCENE_FILE.into()],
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
            sequences: vec![frames("particles_", 5, ".vtk")],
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

/// The run record's name in the output folder.
pub const REPORT_FILE: &str = "run.json";
/// The replayable scene file's name in the output folder.
pub const SCENE_FILE: &str = "scene.toml";

/// Logs what claiming a folder found.
fn log_cleanup(dir: &Path, c: &Cleanup) {
    let d = dir.display();
    if !c.removed.is_empty() {
        log::info!(
            "{d}: --overwrite: removed {} files of an earlier run",
            c.removed.len()
        );
    }
    if !c.kept.is_empty() {
        log::info!(
            "{d}: kept {} files of an earlier run that this run does not write (--overwrite \
             removes them)",
            c.kept.len()
        );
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
    let path = dir.join(REPORT_FILE);
    write_atomic(&path, &json).map_err(|error| crate::output::OutputError::Write {
        path: path.clone(),
        error,
    })?;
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
                let written = v["frames"].as_array().map_or(0, Vec::len);
                let planned = v["planned_frames"].as_u64().unwrap_or(0) as u32;
                v["status"] = serde_json::json!({
                    "state": "interrupted",
                    "message": format!(
                        "{}; stopped at once by a second signal",
                        interrupted_message(written, planned)
                    ),
                });
                v["exit_code"] = crate::exit::INTERRUPTED.into();
                v["ended_utc"] = rfc3339_utc(std::time::SystemTime::now()).into();
                if let Ok(json) = serde_json::to_vec_pretty(&v) {
                    let _ = crate::output::write_atomic_tagged(
                        &dirs[0].join(REPORT_FILE),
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

/// The work of frames simulated but not rendered, added to the next rendered frame's.
fn accumulate(into: &mut Option<AdvanceStats>, next: Option<AdvanceStats>) {
    *into = match (into.take(), next) {
        (Some(a), Some(b)) => Some(AdvanceStats {
            steps: a.steps + b.steps,
            iterations: a.iterations + b.iterations,
            capped_steps: a.capped_steps + b.capped_steps,
            ..b
        }),
        (a, b) => b.or(a),
    };
}

/// `DIR/scene.toml`: the settings of the run (`replay`) as a scene file that replays it.
fn write_scene_file(
    out_dir: &Path,
    scene: &LoadedScene,
    replay: &crate::settings::Settings,
) -> anyhow::Result<()> {
    let path = out_dir.join(SCENE_FILE);
    let header = format!(
        "The settings of a sphlux headless run of \"{}\" ({}), camera path inlined.\n\
         Replay: sphlux --headless {} --out DIR",
        replay.name,
        scene.source,
        path.display()
    );
    let text = crate::scene::replay::scene_file(replay, &header)
        .with_context(|| format!("writing the settings as a scene file {}", path.display()))?;
    crate::output::write_file(&path, text.as_bytes())?;
    Ok(())
}

/// A failure after SIGINT or SIGTERM counts as the interruption: a child that got the
/// terminal's Ctrl+C too (ffmpeg) fails the run on the way out, and the signal is the cause.
fn signal_is_the_cause(result: anyhow::Result<()>) -> anyhow::Result<()> {
    match result {
        Err(e) if !is_interrupted(&e) && interrupt::requested() => {
            log::debug!("after an interrupt: {e:#}");
            Err(Interrupted.into())
        }
        r => r,
    }
}

/// Sets how the run ended: status and message, exit code, end time, duration.
fn conclude(report: &mut RunReport, error: Option<&anyhow::Error>, started: Instant) {
    report.status = match error {
        None => RunStatus::Complete,
        Some(e) if is_interrupted(e) => RunStatus::Interrupted {
            message: interrupted_message(report.frames.len(), report.planned_frames),
        },
        Some(e) => RunStatus::Failed {
            message: format!("{e:#}"),
        },
    };
    report.exit_code = report.status.exit_code(error);
    report.ended_utc = Some(rfc3339_utc(std::time::SystemTime::now()));
    report.total_s = started.elapsed().as_secs_f64();
}

/// The frame range out of the path's `count` frames; a range past the end names the field.
fn frame_range(scene: &LoadedScene, count: u32) -> Result<FrameRange, SettingsError> {
    scene
        .settings
        .output
        .frame_range(count)
        .map_err(|inv| SettingsError::Invalid {
            file: scene.source.clone(),
            pos: None,
            field: Some(inv.path),
            message: inv.message,
        })
}

/// [`run`] with `--ui`, `--video` and `--overwrite`.
pub fn run_with(
    scene: &LoadedScene,
    path: &CameraPath,
    gpu: &GpuOptions,
    extras: &HeadlessExtras,
) -> anyhow::Result<RunReport> {
    let started = Instant::now();
    let started_at = std::time::SystemTime::now();
    let started_unix_s = started_at
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    interrupt::install();
    let settings = &scene.settings;
    let out_dir = PathBuf::from(&settings.output.dir);
    let export_dir = (!settings.output.export_dir.is_empty() && settings.simulation.enabled)
        .then(|| PathBuf::from(&settings.output.export_dir));
    let path_frames = frame_count(scene, path);
    let range = frame_range(scene, path_frames)?;
    let frames = range.len();
    let pattern = FramePattern::parse(&settings.output.pattern).map_err(|message| {
        SettingsError::Invalid {
            file: scene.source.clone(),
            pos: None,
            field: Some("output.pattern".into()),
            message,
        }
    })?;
    let replay = crate::scene::replay::replayable(settings, path);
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
        &pattern,
        range,
        extras.video.as_deref(),
    ) {
        folders.push(OutputFolder::claim(&dir, plan, extras.overwrite)?);
    }

    // The record, from here on written whatever happens: a failure to set the GPU up is
    // recorded too (with no adapter where none was found).
    let mut report = RunReport {
        status: RunStatus::Running {
            pid: std::process::id(),
        },
        exit_code: None,
        sphlux_version: env!("CARGO_PKG_VERSION"),
        git_commit: git_commit(),
        command_line: std::env::args().collect(),
        started_unix_s,
        started_utc: rfc3339_utc(started_at),
        ended_utc: None,
        scene: settings.name.clone(),
        scene_source: scene.source.clone(),
        adapter: None,
        particles: 0,
        width,
        height,
        fps: settings.output.fps,
        planned_frames: frames,
        frame_start: range.start,
        frame_end: range.end,
        frame_step: range.step,
        path_frames,
        frames: Vec::with_capacity(frames as usize),
        warnings,
        folders: Default::default(),
        total_s: 0.0,
        settings: serde_json::to_value(&replay)?,
    };
    let setup = (|| {
        let ctx = GpuContext::new_headless(gpu)?;
        let runtime = Runtime::new(&ctx, settings, OFFSCREEN_FORMAT)?;
        let target = OffscreenTarget::new(&ctx, width, height);
        let ui = extras.ui.then(|| HeadlessUi {
            ctx: egui::Context::default(),
            overlay: UiOverlay::new(&ctx, OFFSCREEN_FORMAT),
            panel: PanelState::new(&settings.name, &settings.view.capture_dir),
            first: true,
        });
        ctx.check_errors()?;
        if interrupt::requested() {
            return Err(Interrupted.into());
        }
        anyhow::Ok((ctx, runtime, target, ui))
    })();
    let (ctx, mut runtime, target, mut ui) = match setup {
        Ok(s) => s,
        Err(e) => {
            let e = signal_is_the_cause(Err(e)).expect_err("the setup failed");
            conclude(&mut report, Some(&e), started);
            for f in &mut folders {
                let dir = f.dir().display().to_string();
                match f.begin() {
                    Ok(cleanup) => {
                        report.folders.insert(dir, cleanup.clone());
                    }
                    Err(w) => {
                        log::error!("the failure could not be recorded in run.json: {w}");
                        return Err(e);
                    }
                }
            }
            if let Err(w) = write_report(&out_dir, &report, &Default::default()) {
                log::error!("the failure could not be recorded in run.json: {w:#}");
            }
            // So that the run can be tried again elsewhere, on another GPU.
            if let Err(w) = write_scene_file(&out_dir, scene, &replay) {
                log::error!("{w:#}");
            }
            return Err(e);
        }
    };
    report.adapter = Some(ctx.summary.clone());
    let particle_count = runtime.particle_count();
    report.particles = particle_count;
    if particle_count == 0 {
        log::warn!(
            "scene \"{}\" has no fluid particles; frames show the background only",
            settings.name
        );
    }
    let which = if frames == path_frames {
        String::new()
    } else {
        format!(
            " (frames {}..={} every {} of {path_frames})",
            range.start, range.end, range.step
        )
    };
    log::info!(
        "scene \"{}\": {particle_count} particles, {frames} frames{which} at {width}x{height} → {}",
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

    // The run starts: the folders are cleaned of temporary files, run.json says so.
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
        write_scene_file(&out_dir, scene, &replay)?;
        let mut video = match &extras.video {
            // Only rendered frames are in the video: its clock runs `frame_step` times slower.
            Some(p) => Some(crate::video::VideoEncoder::start(
                p,
                (width, height),
                settings.output.fps / range.step as f32,
                &settings.output.video,
            )?),
            None => None,
        };
        let progress = Progress::new(frames);
        let mut last_write = Instant::now();
        let mut simulation = None;
        // The frames before the range are simulated without output: say how far that got.
        let mut lead_in = crate::progress::Progress::new();
        for index in 0..=range.end {
            if interrupt::requested() {
                return Err(Interrupted.into());
            }
            let t0 = Instant::now();
            let time_s = index as f32 / settings.output.fps;
            // Every frame is simulated (the solver reaches each frame's time as in a full
            // run), so a frame's image is the same whatever range renders it.
            accumulate(
                &mut simulation,
                runtime.advance_to_frame(&ctx, settings, index)?,
            );
            if let Some(s) = runtime.solver_mut() {
                // Logged by the solver; kept here for run.json.
                report.warnings.extend(s.take_warnings());
            }
            if !range.contains(index) {
                if index < range.start && lead_in.due() {
                    log::info!(
                        "simulated frame {index} of 0..{} (simulated only, before the range), \
                         {:.0} s",
                        range.start - 1,
                        lead_in.elapsed()
                    );
                }
                continue;
            }
            let camera = path.camera_at(time_s);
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
            let air = runtime.air_stats(&ctx)?;
            let water = runtime.water_record(&ctx)?;
            ctx.check_errors()?;
            let file = pattern.name(index);
            write_png_atomic(&out_dir.join(&file), &image)?;
            let wall_ms = t0.elapsed().as_secs_f64() * 1e3;
            let done = report.frames.len() as u32 + 1;
            progress.frame_done(done, wall_ms);
            report.frames.push(FrameRecord {
                index,
                file,
                time_s,
                wall_ms,
                gpu: gpu_times,
                simulation: simulation.take(),
                air,
                water,
            });
            // The record follows the frames, at most once a second.
            if last_write.elapsed().as_secs_f64() >= 1.0 && done < frames {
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
    let result = signal_is_the_cause(rendered());
    conclude(&mut report, result.as_ref().err(), started);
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
