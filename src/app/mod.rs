//! The interactive window: winit 0.30 + egui over the render path headless output uses. Each
//! frame draws the scene and the panels into a canvas (as headless draws into its offscreen
//! target), copies it to the window, and reads it back asynchronously for screenshots and
//! recordings. The solver runs decoupled from drawing (see `view.*` in the settings) and
//! nothing waits for the GPU except what the user asks to wait for (measure, save on exit).

mod canvas;
pub mod capture;
pub mod files;
mod input;
mod pacing;
pub mod replay;
mod surface;

use std::path::PathBuf;
use std::sync::Arc;

use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::window::{Window, WindowId};

use crate::camera::{CameraPath, OrbitController};
use crate::gpu::{GpuContext, GpuOptions};
use crate::render::OFFSCREEN_FORMAT;
use crate::runtime::{Runtime, SyncOutcome};
use crate::scene::LoadedScene;
use crate::settings::Settings;
use crate::ui::history::{Axis, Sample};
use crate::ui::remembered::{self, Placement, Remembered};
use crate::ui::{Action, PanelInfo, PanelState, UiOverlay};
use canvas::BlitRenderer;
use capture::{CaptureState, Recorder, WriterNews};
use input::CameraInput;
use pacing::FramePacing;
use surface::{present_mode, SurfaceState};

/// Why no window can open.
#[derive(Debug, thiserror::Error)]
pub enum NoDisplay {
    #[error("neither DISPLAY nor WAYLAND_DISPLAY is set")]
    Unset,
    // Not `#[from]`: that would make the winit error a source too, printed twice in a chain.
    #[error("cannot open the event loop: {0}")]
    EventLoop(winit::error::EventLoopError),
}

impl From<winit::error::EventLoopError> for NoDisplay {
    fn from(e: winit::error::EventLoopError) -> Self {
        Self::EventLoop(e)
    }
}

/// Opens the platform event loop if a display is reachable; says why not otherwise.
pub fn display_available() -> Result<EventLoop<()>, NoDisplay> {
    #[cfg(all(unix, not(target_os = "macos")))]
    {
        let set = |v: &str| std::env::var_os(v).is_some_and(|s| !s.is_empty());
        if !set("DISPLAY") && !set("WAYLAND_DISPLAY") {
            return Err(NoDisplay::Unset);
        }
    }
    Ok(EventLoop::new()?)
}

/// Command-line extras of the window.
#[derive(Clone, Debug, Default)]
pub struct WindowOptions {
    /// Take a screenshot after this many drawn frames.
    pub screenshot_after: Option<u32>,
    /// Where that screenshot goes (default: the next free name in `view.capture_dir`).
    pub screenshot_file: Option<PathBuf>,
    /// Close the window once that screenshot is written.
    pub exit_after_screenshot: bool,
}

/// Runs the window until it is closed.
pub fn run_window(
    event_loop: EventLoop<()>,
    scene: LoadedScene,
    path: CameraPath,
    gpu: GpuOptions,
    options: WindowOptions,
) -> anyhow::Result<()> {
    // Ctrl+C or SIGTERM close the window as its close button does, so a recording in progress
    // is finished (an MP4 would otherwise stay a temporary file).
    crate::interrupt::install();
    for w in scene.settings.warnings() {
        log::warn!("{w}");
    }
    let config_dir = remembered::config_dir();
    let memory = Remembered::load(config_dir.as_deref());
    let mut app = App {
        config_dir,
        memory,
        settings: scene.settings.clone(),
        scene,
        path,
        gpu,
        options,
        state: None,
        error: None,
    };
    event_loop.run_app(&mut app)?;
    match app.error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

struct App {
    /// Where the window's memory lives (none: nothing remembered).
    config_dir: Option<PathBuf>,
    /// As read at start.
    memory: Remembered,
    scene: LoadedScene,
    settings: Settings,
    path: CameraPath,
    gpu: GpuOptions,
    options: WindowOptions,
    state: Option<WindowState>,
    error: Option<anyhow::Error>,
}

/// The panels: egui's context and its winit state, what the panels keep, and the overlay
/// that paints them over the canvas.
struct Gui {
    ctx: egui::Context,
    state: egui_winit::State,
    panel: PanelState,
    overlay: UiOverlay,
}

/// Everything the open window holds, by part.
struct WindowState {
    ctx: GpuContext,
    surface: SurfaceState,
    live: Runtime,
    gui: Gui,
    input: CameraInput,
    capture: CaptureState,
    pacing: FramePacing,
    /// The last settings edit the runtime refused (said once).
    last_sync_error: Option<String>,
    /// The native file dialog while it is open.
    dialog: Option<files::Dialog>,
    config_dir: Option<PathBuf>,
}

impl App {
    fn init(&mut self, event_loop: &ActiveEventLoop) -> anyhow::Result<WindowState> {
        // An output size (`--size`, or the scene's) that makes a usable window and is not the
        // default; else the size and place of the last window; else the output size where
        // usable, else 1280×720.
        let o = &self.settings.output;
        let default = crate::settings::OutputSettings::default();
        let usable = o.width >= 640 && o.height >= 400;
        let asked = usable && (o.width, o.height) != (default.width, default.height);
        let last = self.memory.window.filter(|_| !asked);
        let (w, h) = if let Some(p) = last {
            (p.size[0].max(320), p.size[1].max(240))
        } else if usable {
            (o.width, o.height)
        } else {
            (1280, 720)
        };
        let mut attrs = Window::default_attributes()
            .with_title(format!("sphlux — {}", self.settings.name))
            .with_inner_size(winit::dpi::PhysicalSize::new(w, h));
        if let Some([x, y]) = last.and_then(|p| p.position) {
            attrs = attrs.with_position(winit::dpi::PhysicalPosition::new(x, y));
        }
        let window = Arc::new(event_loop.create_window(attrs)?);
        let instance = GpuContext::create_instance();
        let surface = instance.create_surface(window.clone())?;
        let ctx = pollster::block_on(GpuContext::new(instance, Some(&surface), &self.gpu))?;
        let caps = surface.get_capabilities(&ctx.adapter);
        let format = caps
            .formats
            .first()
            .copied()
            .ok_or_else(|| {
                // A GPU failure (exit code 3), not an input error.
                crate::gpu::GpuError::Runtime(
                    "the window surface supports no formats on this adapter".into(),
                )
            })?
            .remove_srgb_suffix();
        // The canvas holds sRGB bytes; an sRGB view of the surface takes them unchanged.
        let view_format = format.add_srgb_suffix();
        let size = window.inner_size();
        let vsync = self.settings.view.vsync;
        let config = wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            format,
            width: size.width.max(1),
            height: size.height.max(1),
            present_mode: present_mode(vsync, &caps),
            desired_maximum_frame_latency: 2,
            alpha_mode: caps.alpha_modes[0],
            view_formats: if view_format != format {
                vec![view_format]
            } else {
                vec![]
            },
            color_space: wgpu::SurfaceColorSpace::Auto,
        };
        surface.configure(&ctx.device, &config);
        let live = Runtime::new(&ctx, &self.settings, OFFSCREEN_FORMAT)?;
        let blit = BlitRenderer::new(&ctx, view_format)?;
        let canvas = blit.canvas(&ctx, (config.width, config.height));
        let capture = CaptureState::new(&ctx, (config.width, config.height));
        let egui_ctx = egui::Context::default();
        let egui_state = egui_winit::State::new(
            egui_ctx.clone(),
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            Some(ctx.device.limits().max_texture_dimension_2d as usize),
        );
        let overlay = UiOverlay::new(&ctx, OFFSCREEN_FORMAT);
        let home = OrbitController::from_camera(&self.path.camera_at(0.0));
        let builtin = crate::scene::list_builtin()
            .iter()
            .any(|(n, _)| *n == self.settings.name);
        let scene_name = if builtin {
            self.settings.name.clone()
        } else {
            self.scene.source.clone()
        };
        let mut panel = PanelState::new(&scene_name, &self.settings.view.capture_dir);
        let config_dir = self.config_dir.as_deref();
        panel
            .scenes
            .extend(files::user_scenes(&files::scene_dirs(config_dir)));
        panel.recent = self.memory.recent.clone();
        panel.sections = self.memory.sections.clone();
        panel.plots_open = self.memory.plots;
        panel.plots_axis = if self.memory.plots_by_frame {
            Axis::Frame
        } else {
            Axis::Time
        };
        Ok(WindowState {
            surface: SurfaceState {
                window,
                surface,
                config,
                vsync,
                blit,
                canvas,
                scaled: None,
            },
            live,
            gui: Gui {
                ctx: egui_ctx,
                state: egui_state,
                panel,
                overlay,
            },
            input: CameraInput::new(home),
            capture,
            pacing: FramePacing::new(),
            last_sync_error: None,
            dialog: None,
            config_dir: self.config_dir.clone(),
            ctx,
        })
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.state.is_some() {
            return;
        }
        match self.init(event_loop) {
            Ok(s) => self.state = Some(s),
            Err(e) => {
                self.error = Some(e);
                event_loop.exit();
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(st) = self.state.as_mut() else {
            return;
        };
        let consumed = st
            .gui
            .state
            .on_window_event(&st.surface.window, &event)
            .consumed;
        match event {
            WindowEvent::CloseRequested => {
                closing(st);
                event_loop.exit();
            }
            WindowEvent::Resized(size) => st.surface.resize(&st.ctx, size.width, size.height),
            WindowEvent::DroppedFile(file) => {
                if let Err(e) = open_file(
                    st,
                    &mut self.settings,
                    &mut self.scene,
                    &mut self.path,
                    &file,
                ) {
                    self.error = Some(e);
                    event_loop.exit();
                }
            }
            WindowEvent::RedrawRequested => {
                match redraw(
                    st,
                    &mut self.settings,
                    &mut self.scene,
                    &mut self.path,
                    &self.options,
                ) {
                    Ok(true) => {}
                    Ok(false) => {
                        closing(st);
                        event_loop.exit();
                    }
                    Err(e) => {
                        closing(st);
                        self.error = Some(e);
                        event_loop.exit();
                    }
                }
            }
            event => {
                let on_ui = consumed || pointer_on_ui(&st.gui, &st.surface, st.input.cursor);
                let height = st.surface.config.height as f32;
                st.input.handle(&event, on_ui, height);
            }
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        if crate::interrupt::requested() {
            if let Some(st) = self.state.as_mut() {
                closing(st);
            }
            event_loop.exit();
            return;
        }
        if let Some(st) = &self.state {
            st.surface.window.request_redraw();
        }
    }
}

/// Whether the cursor is over the panels, a popup or the seed handle (input goes to egui).
fn pointer_on_ui(gui: &Gui, surface: &SurfaceState, cursor: Option<(f64, f64)>) -> bool {
    let over_panel = cursor.is_some_and(|(x, y)| {
        let scale = surface.window.scale_factor() as f32;
        gui.panel
            .covers(egui::pos2(x as f32 / scale, y as f32 / scale))
    });
    over_panel || gui.ctx.is_pointer_over_egui() || gui.ctx.egui_is_using_pointer()
}

/// What the session did, for the log (frames drawn, solver steps, both per second).
fn summary(st: &WindowState) {
    let wall = st.pacing.started.elapsed().as_secs_f32().max(1e-3);
    let steps = st.live.status.steps;
    let frames = st.pacing.frames;
    log::info!(
        "window: {frames} frames in {wall:.1} s ({:.1} fps); solver at t = {:.3} s after {steps} steps ({:.0} steps/s)",
        frames as f32 / wall,
        st.live.time(),
        steps as f32 / wall
    );
}

/// The window closes: the session's summary, the recording finished, the memory written.
fn closing(st: &mut WindowState) {
    summary(st);
    st.capture.finish_recording();
    remember(st);
}

/// What the window remembers for the next run, written now.
fn remember(st: &WindowState) {
    let window = &st.surface.window;
    let size = window.inner_size();
    let memory = Remembered {
        window: Some(Placement {
            position: window.outer_position().ok().map(|p| [p.x, p.y]),
            size: [size.width, size.height],
        }),
        sections: st.gui.panel.sections.clone(),
        plots: st.gui.panel.plots_open,
        plots_by_frame: st.gui.panel.plots_axis == Axis::Frame,
        recent: st.gui.panel.recent.clone(),
    };
    if let Err(e) = memory.save(st.config_dir.as_deref()) {
        log::warn!("the window state is not remembered: {e}");
    }
}

/// `file` was opened (recent files first, written at once).
fn note_recent(st: &mut WindowState, file: &std::path::Path) {
    remembered::push_recent(&mut st.gui.panel.recent, file);
    remember(st);
}

/// Opens a dropped or chosen file: a scene loads, a camera path replaces the path, anything
/// else is said in the panel.
fn open_file(
    st: &mut WindowState,
    settings: &mut Settings,
    scene: &mut LoadedScene,
    path: &mut CameraPath,
    file: &std::path::Path,
) -> anyhow::Result<()> {
    match files::open(file) {
        Ok(files::Opened::Scene(loaded)) => {
            if use_scene(st, settings, scene, path, *loaded)? {
                st.gui.panel.scene_choice = file.display().to_string();
                note_recent(st, file);
            }
        }
        Ok(files::Opened::CameraPath(p)) => {
            replay::inline_camera(settings, &p);
            *path = p;
            st.gui.panel.camera_file = file.display().to_string();
            st.gui
                .panel
                .say(format!("loaded camera path {}", file.display()));
            note_recent(st, file);
        }
        Err(e) => st.gui.panel.say(format!("error: {e}")),
    }
    Ok(())
}

/// Replaces the scene (keeping the window's `view` settings); false when its camera path
/// does not load (said in the panel).
fn use_scene(
    st: &mut WindowState,
    settings: &mut Settings,
    scene: &mut LoadedScene,
    path: &mut CameraPath,
    loaded: LoadedScene,
) -> anyhow::Result<bool> {
    let p = match loaded.camera_path() {
        Ok(p) => p,
        Err(e) => {
            st.gui.panel.say(format!("error: {e}"));
            return Ok(false);
        }
    };
    let view = settings.view.clone();
    *settings = loaded.settings.clone();
    settings.view = view;
    *scene = loaded;
    *path = p;
    st.input
        .set_home(OrbitController::from_camera(&path.camera_at(0.0)));
    st.live.reset(&st.ctx, settings)?;
    st.gui.panel.history.clear();
    st.surface
        .window
        .set_title(&format!("sphlux — {}", settings.name));
    st.gui.panel.say(format!("loaded {}", scene.source));
    Ok(true)
}

/// The file dialog's answer, once it closed.
fn poll_dialog(
    st: &mut WindowState,
    settings: &mut Settings,
    scene: &mut LoadedScene,
    path: &mut CameraPath,
) -> anyhow::Result<()> {
    let Some(answer) = st.dialog.as_ref().and_then(|d| d.poll()) else {
        return Ok(());
    };
    st.dialog = None;
    match answer {
        Ok(Some(file)) => open_file(st, settings, scene, path, &file)?,
        Ok(None) => st.gui.panel.say(
            "no file chosen (if no dialog appeared, this desktop has no file chooser: type the \
             path into the file field or drop the file on the window)",
        ),
        Err(e) => st.gui.panel.say(format!("error: {e}")),
    }
    Ok(())
}

fn open_dialog(st: &mut WindowState, kind: files::DialogKind) {
    if st.dialog.is_some() {
        st.gui.panel.say("a file dialog is open already");
        return;
    }
    let start = PathBuf::from("scenes");
    let start = if start.is_dir() {
        start
    } else {
        PathBuf::from(".")
    };
    let start = std::path::absolute(&start).unwrap_or(start);
    match files::Dialog::open(kind, &start, &*st.surface.window) {
        Ok(d) => st.dialog = Some(d),
        Err(e) => st.gui.panel.say(format!("error: {e}")),
    }
}

/// One frame: writer results, settings edits to the runtime, panels, solver steps, scene,
/// panels over it, readbacks, present. Returns false when the window should close.
fn redraw(
    st: &mut WindowState,
    settings: &mut Settings,
    scene: &mut LoadedScene,
    path: &mut CameraPath,
    options: &WindowOptions,
) -> anyhow::Result<bool> {
    // While the GPU is behind there is nothing new to show; come back shortly (the event loop
    // keeps handling the window meanwhile).
    let Some(wall_dt) = st.pacing.begin(&st.ctx.device) else {
        std::thread::sleep(std::time::Duration::from_millis(2));
        return Ok(true);
    };
    for news in st.capture.news() {
        match news {
            WriterNews::Say(m) => st.gui.panel.say(m),
            WriterNews::Close => return Ok(false),
            WriterNews::Failed(e) => {
                st.gui.panel.say(format!("error: {e}"));
                // Keep the cause's type so the exit code says "output failure" (5).
                return Err(match e {
                    capture::CaptureError::Output(o) => anyhow::Error::new(o),
                    capture::CaptureError::Video(v) => anyhow::Error::new(v),
                    other => anyhow::Error::new(std::io::Error::other(other.to_string())),
                });
            }
        }
    }
    poll_dialog(st, settings, scene, path)?;
    sync_settings(st, settings);
    if st.surface.follow(&st.ctx, settings.view.vsync) {
        st.capture.resized(&st.ctx, st.surface.size());
    }
    let camera = if settings.view.follow_path {
        path.camera_at(st.live.time())
    } else {
        st.input.orbit.camera()
    };

    // Panels first, so this frame already shows their edits.
    let (panels, actions) = run_panels(st, settings, scene, &camera);
    for action in actions {
        handle_action(st, settings, scene, path, action, &camera)?;
    }
    if let Some(n) = options.screenshot_after {
        if st.pacing.frames == n {
            // A settled frame: the solver has reached its target time.
            st.live.settle(&st.ctx, settings)?;
            st.capture.pending.screenshot =
                Some(options.screenshot_file.clone().unwrap_or_else(|| {
                    capture::next_free(
                        std::path::Path::new(&settings.view.capture_dir),
                        "screenshot",
                        "png",
                    )
                }));
            st.capture.pending.then_exit = options.exit_after_screenshot;
        }
    }

    let mut encoder = st.ctx.device.create_command_encoder(&Default::default());
    st.live.advance(
        &st.ctx,
        &mut encoder,
        settings,
        wall_dt,
        settings.view.playing,
    );
    let (scene_view, scene_size) = st.surface.scene_target(&st.ctx, settings.view.render_scale);
    let rendered = st.live.record_frame(
        &st.ctx,
        &mut encoder,
        &scene_view,
        scene_size,
        &camera,
        settings,
    );
    st.live.encode_readbacks(&mut encoder, settings);
    st.surface.upscale(&mut encoder);
    if let Err(e) = rendered {
        // E.g. too many feather seeds for this GPU: say so and go on without them (this
        // frame shows the last one under the panels).
        st.gui.panel.say(format!("error: {e:#}"));
        settings.feathers.enabled = false;
    }
    let size = st.surface.size();
    let extra = st.gui.overlay.draw(
        &st.ctx,
        &st.gui.ctx,
        &mut encoder,
        &st.surface.canvas.view,
        size,
        panels,
    );
    // Read the canvas back for a screenshot or the recording.
    st.capture.encode(
        &mut encoder,
        &st.surface.canvas.texture,
        capture::Stamp::now(st.live.time()),
    );
    let frame = st.surface.acquire(&st.ctx)?;
    if let Some(f) = &frame {
        st.surface.blit_to(&mut encoder, f);
    }
    st.ctx
        .queue
        .submit(extra.into_iter().chain([encoder.finish()]));
    st.pacing.submitted(&st.ctx.queue);
    if let Some(f) = frame {
        st.ctx.queue.present(f);
    }
    st.live.after_submit(&st.ctx)?;
    st.capture.after_submit(&st.ctx, st.surface.canvas.size)?;
    st.gui.panel.history.push(Sample::new(
        st.pacing.frames as u64,
        &st.live.status,
        st.pacing.frame_ms,
        &st.live.pass_times,
    ));
    st.pacing.frames += 1;
    Ok(true)
}

/// The settings edited last frame reach the solver and renderer (a refusal is said once).
fn sync_settings(st: &mut WindowState, settings: &Settings) {
    match st.live.sync(&st.ctx, settings) {
        Ok(SyncOutcome::Rebuilt) => {
            st.gui
                .panel
                .say("the particles changed: the scene starts again");
            st.last_sync_error = None;
        }
        Ok(_) => st.last_sync_error = None,
        Err(e) => {
            let e = format!("not applied: {e:#}");
            if st.last_sync_error.as_deref() != Some(&e) {
                st.gui.panel.say(e.clone());
                st.last_sync_error = Some(e);
            }
        }
    }
}

/// Runs the panels on this frame's input: what egui draws and the actions the user took.
fn run_panels(
    st: &mut WindowState,
    settings: &mut Settings,
    scene: &LoadedScene,
    camera: &crate::camera::Camera,
) -> (egui::FullOutput, Vec<Action>) {
    let raw = st.gui.state.take_egui_input(&st.surface.window);
    let water = st.live.poll_water(&st.ctx);
    let info = PanelInfo {
        status: &st.live.status,
        simulated: st.live.solver().is_some(),
        particles: st.live.particle_count(),
        frame_ms: st.pacing.frame_ms,
        adapter: &st.ctx.summary.name,
        scene: &scene.settings.name,
        pass_times: &st.live.pass_times,
        timestamps: st.live.timer.supported(),
        counters: st.live.counters,
        recording: st
            .capture
            .recorder
            .as_ref()
            .map(|r| (r.target.display().to_string(), r.frames)),
        camera: *camera,
        size: st.surface.size(),
        pixels_per_point: st.surface.window.scale_factor() as f32,
        water,
    };
    let mut actions = Vec::new();
    let panel = &mut st.gui.panel;
    let full = st.gui.ctx.run_ui(raw, |ui| {
        actions = crate::ui::panel::ui(ui, settings, panel, &info);
    });
    st.gui
        .state
        .handle_platform_output(&st.surface.window, full.platform_output.clone());
    (full, actions)
}

fn handle_action(
    st: &mut WindowState,
    settings: &mut Settings,
    scene: &mut LoadedScene,
    path: &mut CameraPath,
    action: Action,
    camera: &crate::camera::Camera,
) -> anyhow::Result<()> {
    let capture_dir = PathBuf::from(&settings.view.capture_dir);
    match action {
        Action::Step => st.live.step_frame(),
        Action::Reset => {
            if let Err(e) = st.live.reset(&st.ctx, settings) {
                st.gui.panel.say(format!("error: {e:#}"));
            }
        }
        Action::LoadScene(name) => match crate::scene::load(&name) {
            Ok(loaded) => {
                let file = std::path::Path::new(&name);
                if use_scene(st, settings, scene, path, loaded)? && file.is_file() {
                    note_recent(st, file);
                }
            }
            Err(e) => st.gui.panel.say(format!("error: {e}")),
        },
        Action::OpenFile(file) => {
            open_file(st, settings, scene, path, std::path::Path::new(&file))?
        }
        Action::OpenSceneDialog => open_dialog(st, files::DialogKind::Scene),
        Action::OpenCameraDialog => open_dialog(st, files::DialogKind::CameraPath),
        Action::SavePlotsCsv => match st.gui.panel.history.save_csv(&capture_dir) {
            Ok(f) => st.gui.panel.say(format!("plots saved: {}", f.display())),
            Err(e) => st.gui.panel.say(format!("error: {e}")),
        },
        Action::Screenshot => {
            let file =
                capture::next_free_except(&capture_dir, "screenshot", "png", &st.capture.reserved);
            st.capture.reserved.push(file.clone());
            st.capture.pending.screenshot = Some(file);
        }
        Action::ToggleRecording => match st.capture.recorder.take() {
            Some(r) => {
                st.gui.panel.say("finishing the recording…");
                let tx = st.capture.done_tx.clone();
                std::thread::spawn(move || {
                    let _ = tx.send(r.finish());
                });
            }
            None => {
                match Recorder::start(
                    &capture_dir,
                    settings.view.record,
                    st.surface.canvas.size,
                    settings.output.fps,
                    &settings.output.video,
                ) {
                    Ok(r) => {
                        st.gui
                            .panel
                            .say(format!("recording to {}", r.target.display()));
                        st.capture.recorder = Some(r);
                    }
                    Err(e) => st.gui.panel.say(format!("error: {e}")),
                }
            }
        },
        Action::SaveScene => {
            let file = PathBuf::from(&st.gui.panel.scene_file);
            let fps = settings.output.fps;
            let frame = (st.live.time() * fps + 1e-3).floor() as u32;
            let held = (!settings.view.follow_path).then_some(camera);
            let mut s = replay::replay_settings(settings, path, held, frame);
            s.output.width = st.surface.canvas.size.0;
            s.output.height = st.surface.canvas.size.1;
            match replay::save_scene(&file, &s) {
                Ok(()) => st.gui.panel.say(format!(
                    "saved {}: `sphlux --headless --scene {}` renders this view as its frame {frame}",
                    file.display(),
                    file.display()
                )),
                Err(e) => st.gui.panel.say(format!("error: {e}")),
            }
        }
        Action::ResetCamera => {
            st.input.orbit = st.input.home.clone();
        }
        Action::AddKeyframe => {
            let keys = &mut settings.camera.keyframes;
            if settings.camera.file.is_some() || settings.camera.orbit.is_some() {
                // Start a keyframe path of our own.
                settings.camera.file = None;
                settings.camera.orbit = None;
                keys.clear();
            }
            let t = st.live.time();
            let t = match keys.last() {
                Some(k) if k.time >= t => k.time + 1.0,
                _ => t,
            };
            keys.push(replay::keyframe(camera, t));
            st.gui
                .panel
                .say(format!("keyframe {} at t = {t:.2} s", keys.len()));
            refresh_path(st, settings, scene, path);
        }
        Action::ClearKeyframes => {
            settings.camera.keyframes.clear();
            refresh_path(st, settings, scene, path);
        }
        Action::SaveCameraPath => {
            let file = PathBuf::from(&st.gui.panel.camera_file);
            match replay::save_camera_path(&file, path) {
                Ok(()) => st.gui.panel.say(format!("saved {}", file.display())),
                Err(e) => st.gui.panel.say(format!("error: {e}")),
            }
        }
        Action::LoadCameraPath => {
            match crate::scene::load_camera_path(&st.gui.panel.camera_file, None) {
                Ok(p) => {
                    replay::inline_camera(settings, &p);
                    *path = p;
                    st.gui
                        .panel
                        .say(format!("loaded camera path {}", st.gui.panel.camera_file));
                    let file = PathBuf::from(&st.gui.panel.camera_file);
                    if file.is_file() {
                        note_recent(st, &file);
                    }
                }
                Err(e) => st.gui.panel.say(format!("error: {e}")),
            }
        }
        Action::Measure => {
            let size = st.surface.canvas.size;
            st.gui.panel.measurement = Some(
                crate::runtime::measure::against_full_rate(
                    &mut st.live,
                    &st.ctx,
                    camera,
                    settings,
                    size,
                )
                .map_err(|e| format!("{e:#}")),
            );
        }
    }
    Ok(())
}

/// The camera path after an edit of `settings.camera`.
fn refresh_path(
    st: &mut WindowState,
    settings: &Settings,
    scene: &mut LoadedScene,
    path: &mut CameraPath,
) {
    scene.settings.camera = settings.camera.clone();
    match scene.camera_path() {
        Ok(p) => *path = p,
        Err(e) => st.gui.panel.say(format!("error: {e}")),
    }
}
