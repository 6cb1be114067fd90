//! The interactive window: winit 0.30 + egui over the render path headless output uses. Each
//! frame draws the scene and the panels into a canvas (as headless draws into its offscreen
//! target), copies it to the window, and reads it back asynchronously for screenshots and
//! recordings. The solver runs decoupled from drawing (see `view.*` in the settings) and
//! nothing waits for the GPU except what the user asks to wait for (measure, save on exit).

mod canvas;
pub mod capture;
pub mod replay;

use std::path::PathBuf;
use std::sync::{mpsc, Arc};
use std::time::Instant;

use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::keyboard::ModifiersState;
use winit::window::{Window, WindowId};

use crate::camera::{CameraPath, OrbitController};
use crate::gpu::{AsyncReadback, GpuContext, GpuOptions};
use crate::render::OFFSCREEN_FORMAT;
use crate::runtime::{Runtime, SyncOutcome};
use crate::scene::LoadedScene;
use crate::settings::Settings;
use crate::ui::{Action, PanelInfo, PanelState, UiOverlay};
use canvas::{BlitRenderer, Canvas};
use capture::Recorder;

/// Why no window can open.
#[derive(Debug, thiserror::Error)]
pub enum NoDisplay {
    #[error("neither DISPLAY nor WAYLAND_DISPLAY is set")]
    Unset,
    #[error("cannot open the event loop: {0}")]
    EventLoop(#[from] winit::error::EventLoopError),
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
    let interrupted = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let flag = interrupted.clone();
    if let Err(e) =
        ctrlc::set_handler(move || flag.store(true, std::sync::atomic::Ordering::SeqCst))
    {
        log::warn!("cannot handle Ctrl+C ({e}): interrupting loses a recording in progress");
    }
    let mut app = App {
        interrupted,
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
    /// Set by Ctrl+C / SIGTERM.
    interrupted: Arc<std::sync::atomic::AtomicBool>,
    scene: LoadedScene,
    settings: Settings,
    path: CameraPath,
    gpu: GpuOptions,
    options: WindowOptions,
    state: Option<WindowState>,
    error: Option<anyhow::Error>,
}

/// Why the canvas is being read back.
#[derive(Default)]
struct GrabRequest {
    screenshot: Option<PathBuf>,
    /// Exit once the screenshot is written (`--exit`).
    then_exit: bool,
}

struct WindowState {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    ctx: GpuContext,
    live: Runtime,
    blit: BlitRenderer,
    canvas: Canvas,
    /// The scene at `view.render_scale` of the canvas, when below 1.
    scaled: Option<Canvas>,
    grab: AsyncReadback,
    /// What the grab in flight is for.
    grab_for: Option<GrabRequest>,
    /// Asked for and not yet started (a grab was in flight).
    pending: GrabRequest,
    recorder: Option<Recorder>,
    overlay: UiOverlay,
    egui_ctx: egui::Context,
    egui_state: egui_winit::State,
    panel: PanelState,
    orbit: OrbitController,
    home: OrbitController,
    /// The mouse button dragging the camera, if any.
    drag: Option<MouseButton>,
    modifiers: ModifiersState,
    cursor: Option<(f64, f64)>,
    last_frame: Instant,
    started: Instant,
    frame_ms: f32,
    frames: u32,
    vsync: bool,
    done_tx: mpsc::Sender<capture::Written>,
    done_rx: mpsc::Receiver<capture::Written>,
    /// Exit when the screenshot written by the next message is done.
    exit_on_saved: bool,
    last_sync_error: Option<String>,
    /// Screenshot files asked for in this session (not yet written, or written).
    reserved: Vec<PathBuf>,
    /// Frames submitted and not yet finished by the GPU: at most `MAX_FRAMES_IN_FLIGHT`, so a
    /// slow GPU shows fewer frames instead of queueing seconds of them.
    in_flight: Arc<std::sync::atomic::AtomicU32>,
}

/// Frames the window lets the GPU fall behind by.
const MAX_FRAMES_IN_FLIGHT: u32 = 2;

fn present_mode(vsync: bool, caps: &wgpu::SurfaceCapabilities) -> wgpu::PresentMode {
    if vsync {
        wgpu::PresentMode::AutoVsync
    } else if caps.present_modes.contains(&wgpu::PresentMode::Immediate) {
        wgpu::PresentMode::Immediate
    } else {
        wgpu::PresentMode::AutoNoVsync
    }
}

impl App {
    fn init(&mut self, event_loop: &ActiveEventLoop) -> anyhow::Result<WindowState> {
        // The output size (`--size`) where it makes a usable window, else 1280×720.
        let o = &self.settings.output;
        let (w, h) = if o.width >= 640 && o.height >= 400 {
            (o.width, o.height)
        } else {
            (1280, 720)
        };
        let attrs = Window::default_attributes()
            .with_title(format!("sphlux — {}", self.settings.name))
            .with_inner_size(winit::dpi::PhysicalSize::new(w, h));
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
                anyhow::anyhow!("the window surface supports no formats on this adapter")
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
        let blit = BlitRenderer::new(&ctx, view_format);
        let canvas = blit.canvas(&ctx, (config.width, config.height));
        let grab = AsyncReadback::for_texture(&ctx, config.width, config.height);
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
        let (done_tx, done_rx) = mpsc::channel();
        let builtin = crate::scene::list_builtin()
            .iter()
            .any(|(n, _)| *n == self.settings.name);
        let scene_name = if builtin {
            self.settings.name.clone()
        } else {
            self.scene.source.clone()
        };
        Ok(WindowState {
            window,
            surface,
            config,
            ctx,
            live,
            blit,
            canvas,
            scaled: None,
            grab,
            grab_for: None,
            pending: GrabRequest::default(),
            recorder: None,
            overlay,
            egui_ctx,
            egui_state,
            panel: PanelState::new(&scene_name, &self.settings.view.capture_dir),
            orbit: home.clone(),
            home,
            drag: None,
            modifiers: ModifiersState::empty(),
            cursor: None,
            last_frame: Instant::now(),
            started: Instant::now(),
            frame_ms: 0.0,
            frames: 0,
            vsync,
            done_tx,
            done_rx,
            exit_on_saved: false,
            last_sync_error: None,
            reserved: Vec::new(),
            in_flight: Default::default(),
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
        let consumed = st.egui_state.on_window_event(&st.window, &event).consumed;
        match event {
            WindowEvent::CloseRequested => {
                finish_recording(st);
                event_loop.exit();
            }
            WindowEvent::Resized(size) => {
                st.config.width = size.width.max(1);
                st.config.height = size.height.max(1);
                st.surface.configure(&st.ctx.device, &st.config);
            }
            WindowEvent::ModifiersChanged(m) => st.modifiers = m.state(),
            WindowEvent::MouseInput { state, button, .. } => {
                if state == ElementState::Pressed {
                    if !consumed && !pointer_on_ui(st) {
                        st.drag = Some(button);
                    }
                } else if st.drag == Some(button) {
                    st.drag = None;
                }
            }
            WindowEvent::CursorMoved { position, .. } => {
                if let (Some(button), Some((x, y))) = (st.drag, st.cursor) {
                    let (dx, dy) = ((position.x - x) as f32, (position.y - y) as f32);
                    let pan = matches!(button, MouseButton::Right | MouseButton::Middle)
                        || st.modifiers.shift_key();
                    if pan {
                        st.orbit.pan(dx, dy, st.config.height as f32);
                    } else if button == MouseButton::Left {
                        st.orbit.drag(dx, dy);
                    }
                }
                st.cursor = Some((position.x, position.y));
            }
            WindowEvent::MouseWheel { delta, .. } if !consumed && !pointer_on_ui(st) => {
                let lines = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                st.orbit.zoom(lines);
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
                        finish_recording(st);
                        event_loop.exit();
                    }
                    Err(e) => {
                        finish_recording(st);
                        self.error = Some(e);
                        event_loop.exit();
                    }
                }
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        if self.interrupted.load(std::sync::atomic::Ordering::SeqCst) {
            if let Some(st) = self.state.as_mut() {
                finish_recording(st);
            }
            event_loop.exit();
            return;
        }
        if let Some(st) = &self.state {
            st.window.request_redraw();
        }
    }
}

/// Whether the cursor is over the panels, a popup or the seed handle (input goes to egui).
fn pointer_on_ui(st: &WindowState) -> bool {
    let over_panel = st.cursor.is_some_and(|(x, y)| {
        let scale = st.window.scale_factor() as f32;
        st.panel
            .covers(egui::pos2(x as f32 / scale, y as f32 / scale))
    });
    over_panel || st.egui_ctx.is_pointer_over_egui() || st.egui_ctx.egui_is_using_pointer()
}

/// What the session did, for the log (frames drawn, solver steps, both per second).
fn summary(st: &WindowState) {
    let wall = st.started.elapsed().as_secs_f32().max(1e-3);
    let steps = st.live.status.steps;
    log::info!(
        "window: {} frames in {wall:.1} s ({:.1} fps); solver at t = {:.3} s after {steps} steps ({:.0} steps/s)",
        st.frames,
        st.frames as f32 / wall,
        st.live.time(),
        steps as f32 / wall
    );
}

fn finish_recording(st: &mut WindowState) {
    summary(st);
    if let Some(r) = st.recorder.take() {
        match r.finish() {
            Ok(m) => log::info!("{m}"),
            Err(e) => log::error!("{e}"),
        }
    }
}

/// One frame. Returns false when the window should close.
fn redraw(
    st: &mut WindowState,
    settings: &mut Settings,
    scene: &mut LoadedScene,
    path: &mut CameraPath,
    options: &WindowOptions,
) -> anyhow::Result<bool> {
    use std::sync::atomic::Ordering;
    // Frame pacing: while the GPU is `MAX_FRAMES_IN_FLIGHT` frames behind there is nothing new
    // to show; come back shortly (the event loop keeps handling the window meanwhile).
    let _ = st.ctx.device.poll(wgpu::PollType::Poll);
    if st.in_flight.load(Ordering::Acquire) >= MAX_FRAMES_IN_FLIGHT {
        std::thread::sleep(std::time::Duration::from_millis(2));
        return Ok(true);
    }
    let now = Instant::now();
    let wall_dt = (now - st.last_frame).as_secs_f32().min(0.25);
    st.frame_ms = if st.frame_ms == 0.0 {
        wall_dt * 1e3
    } else {
        0.9 * st.frame_ms + 0.1 * wall_dt * 1e3
    };
    st.last_frame = now;

    // Results of background writers.
    while let Ok(r) = st.done_rx.try_recv() {
        match r {
            Ok(m) => {
                st.panel.say(m);
                if std::mem::take(&mut st.exit_on_saved) {
                    return Ok(false);
                }
            }
            Err(e) => {
                st.panel.say(format!("error: {e}"));
                if st.exit_on_saved {
                    anyhow::bail!("{e}");
                }
            }
        }
    }

    // The settings edited last frame reach the solver and renderer.
    match st.live.sync(&st.ctx, settings) {
        Ok(SyncOutcome::Rebuilt) => {
            st.panel
                .say("the particles changed: the scene starts again");
            st.last_sync_error = None;
        }
        Ok(_) => st.last_sync_error = None,
        Err(e) => {
            let e = format!("not applied: {e:#}");
            if st.last_sync_error.as_deref() != Some(&e) {
                st.panel.say(e.clone());
                st.last_sync_error = Some(e);
            }
        }
    }
    if st.vsync != settings.view.vsync {
        st.vsync = settings.view.vsync;
        let caps = st.surface.get_capabilities(&st.ctx.adapter);
        st.config.present_mode = present_mode(st.vsync, &caps);
        st.surface.configure(&st.ctx.device, &st.config);
    }
    let size = (st.config.width, st.config.height);
    if st.canvas.size != size {
        st.canvas = st.blit.canvas(&st.ctx, size);
        if st.grab.is_idle() {
            st.grab = AsyncReadback::for_texture(&st.ctx, size.0, size.1);
        }
    }

    let camera = if settings.view.follow_path {
        path.camera_at(st.live.time())
    } else {
        st.orbit.camera()
    };

    // Panels first, so this frame already shows their edits.
    let raw = st.egui_state.take_egui_input(&st.window);
    let info = PanelInfo {
        status: &st.live.status,
        simulated: st.live.solver().is_some(),
        particles: st.live.particle_count(),
        frame_ms: st.frame_ms,
        adapter: &st.ctx.summary.name,
        scene: &scene.settings.name,
        pass_times: &st.live.pass_times,
        timestamps: st.live.timer.supported(),
        counters: st.live.counters,
        recording: st
            .recorder
            .as_ref()
            .map(|r| (r.target.display().to_string(), r.frames)),
        camera,
        size,
        pixels_per_point: st.window.scale_factor() as f32,
    };
    let mut actions = Vec::new();
    let full = st.egui_ctx.run_ui(raw, |ui| {
        actions = crate::ui::panel::ui(ui, settings, &mut st.panel, &info);
    });
    st.egui_state
        .handle_platform_output(&st.window, full.platform_output.clone());
    for action in actions {
        handle_action(st, settings, scene, path, action, &camera)?;
    }
    if let Some(n) = options.screenshot_after {
        if st.frames == n {
            // A settled frame: the solver has reached its target time.
            st.live.settle(&st.ctx, settings)?;
            st.pending.screenshot = Some(options.screenshot_file.clone().unwrap_or_else(|| {
                capture::next_free(
                    std::path::Path::new(&settings.view.capture_dir),
                    "screenshot",
                    "png",
                )
            }));
            st.pending.then_exit = options.exit_after_screenshot;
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
    let scale = settings.view.render_scale.clamp(0.1, 1.0);
    let scene_size = (
        ((size.0 as f32 * scale).round() as u32).max(1),
        ((size.1 as f32 * scale).round() as u32).max(1),
    );
    if scene_size == size {
        st.scaled = None;
    } else if st.scaled.as_ref().is_none_or(|c| c.size != scene_size) {
        st.scaled = Some(st.blit.canvas(&st.ctx, scene_size));
    }
    let scene_view = st.scaled.as_ref().map_or(&st.canvas.view, |c| &c.view);
    let rendered = st.live.record_frame(
        &st.ctx,
        &mut encoder,
        scene_view,
        scene_size,
        &camera,
        settings,
    );
    st.live.encode_readbacks(&mut encoder, settings);
    if let Some(scaled) = &st.scaled {
        st.blit.upscale(&mut encoder, scaled, &st.canvas.view);
    }
    if let Err(e) = rendered {
        // E.g. too many feather seeds for this GPU: say so and go on without them (this
        // frame shows the last one under the panels).
        st.panel.say(format!("error: {e:#}"));
        settings.feathers.enabled = false;
    }
    let extra = st.overlay.draw(
        &st.ctx,
        &st.egui_ctx,
        &mut encoder,
        &st.canvas.view,
        size,
        full,
    );
    // Read the canvas back for a screenshot or the recording.
    let wants_grab = st.pending.screenshot.is_some() || st.recorder.is_some();
    if wants_grab && st.grab.encode_texture(&mut encoder, &st.canvas.texture) {
        st.grab_for = Some(std::mem::take(&mut st.pending));
    }

    let frame = match st.surface.get_current_texture() {
        wgpu::CurrentSurfaceTexture::Success(f) | wgpu::CurrentSurfaceTexture::Suboptimal(f) => {
            Some(f)
        }
        wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
            st.surface.configure(&st.ctx.device, &st.config);
            None
        }
        wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => None,
        other => anyhow::bail!(
            "cannot draw to the window: {other:?}. Update the GPU driver or run with --headless."
        ),
    };
    if let Some(f) = &frame {
        let view = f.texture.create_view(&wgpu::TextureViewDescriptor {
            format: Some(f.texture.format().add_srgb_suffix()),
            ..Default::default()
        });
        st.blit.draw(&mut encoder, &st.canvas, &view);
    }
    st.ctx
        .queue
        .submit(extra.into_iter().chain([encoder.finish()]));
    st.in_flight.fetch_add(1, Ordering::AcqRel);
    let in_flight = st.in_flight.clone();
    st.ctx.queue.on_submitted_work_done(move || {
        in_flight.fetch_sub(1, Ordering::AcqRel);
    });
    if let Some(f) = frame {
        st.ctx.queue.present(f);
    }
    st.live.after_submit(&st.ctx)?;
    st.grab.submitted();
    take_grab(st)?;
    st.frames += 1;
    Ok(true)
}

/// Hands a canvas read back to the screenshot writer or the recorder.
fn take_grab(st: &mut WindowState) -> anyhow::Result<()> {
    let bytes = if st.grab_for.as_ref().is_some_and(|g| g.then_exit) {
        // `--exit` wants this very frame: wait for it.
        st.grab.wait(&st.ctx)
    } else {
        st.grab.try_take(&st.ctx)
    };
    let Some(bytes) = bytes else { return Ok(()) };
    let request = st.grab_for.take().unwrap_or_default();
    let image = image::RgbaImage::from_raw(st.canvas.size.0, st.canvas.size.1, bytes?);
    let Some(image) = image else {
        // The window was resized while the grab was in flight.
        return Ok(());
    };
    if let Some(r) = st.recorder.as_mut() {
        r.push(image.clone());
    }
    if let Some(file) = request.screenshot {
        st.exit_on_saved = request.then_exit;
        capture::save_screenshot(file, image, st.done_tx.clone());
    }
    Ok(())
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
                st.panel.say(format!("error: {e:#}"));
            }
        }
        Action::LoadScene(name) => match crate::scene::load(&name) {
            Ok(loaded) => match loaded.camera_path() {
                Ok(p) => {
                    let view = settings.view.clone();
                    *settings = loaded.settings.clone();
                    settings.view = view;
                    *scene = loaded;
                    *path = p;
                    st.home = OrbitController::from_camera(&path.camera_at(0.0));
                    st.orbit = st.home.clone();
                    st.live.reset(&st.ctx, settings)?;
                    st.window.set_title(&format!("sphlux — {}", settings.name));
                    st.panel.say(format!("loaded {}", scene.source));
                }
                Err(e) => st.panel.say(format!("error: {e}")),
            },
            Err(e) => st.panel.say(format!("error: {e}")),
        },
        Action::Screenshot => {
            let file = capture::next_free_except(&capture_dir, "screenshot", "png", &st.reserved);
            st.reserved.push(file.clone());
            st.pending.screenshot = Some(file);
        }
        Action::ToggleRecording => match st.recorder.take() {
            Some(r) => {
                st.panel.say("finishing the recording…");
                let tx = st.done_tx.clone();
                std::thread::spawn(move || {
                    let _ = tx.send(r.finish());
                });
            }
            None => {
                match Recorder::start(
                    &capture_dir,
                    settings.view.record,
                    st.canvas.size,
                    settings.output.fps,
                ) {
                    Ok(r) => {
                        st.panel.say(format!("recording to {}", r.target.display()));
                        st.recorder = Some(r);
                    }
                    Err(e) => st.panel.say(format!("error: {e}")),
                }
            }
        },
        Action::SaveScene => {
            let file = PathBuf::from(&st.panel.scene_file);
            let fps = settings.output.fps;
            let frame = (st.live.time() * fps + 1e-3).floor() as u32;
            let held = (!settings.view.follow_path).then_some(camera);
            let mut s = replay::replay_settings(settings, path, held, frame);
            s.output.width = st.canvas.size.0;
            s.output.height = st.canvas.size.1;
            match replay::save_scene(&file, &s) {
                Ok(()) => st.panel.say(format!(
                    "saved {}: `sphlux --headless --scene {}` renders this view as its frame {frame}",
                    file.display(),
                    file.display()
                )),
                Err(e) => st.panel.say(format!("error: {e}")),
            }
        }
        Action::ResetCamera => {
            st.orbit = st.home.clone();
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
            st.panel
                .say(format!("keyframe {} at t = {t:.2} s", keys.len()));
            refresh_path(st, settings, scene, path);
        }
        Action::ClearKeyframes => {
            settings.camera.keyframes.clear();
            refresh_path(st, settings, scene, path);
        }
        Action::SaveCameraPath => {
            let file = PathBuf::from(&st.panel.camera_file);
            match replay::save_camera_path(&file, path) {
                Ok(()) => st.panel.say(format!("saved {}", file.display())),
                Err(e) => st.panel.say(format!("error: {e}")),
            }
        }
        Action::LoadCameraPath => match crate::scene::load_camera_path(&st.panel.camera_file, None)
        {
            Ok(p) => {
                replay::inline_camera(settings, &p);
                *path = p;
                st.panel
                    .say(format!("loaded camera path {}", st.panel.camera_file));
            }
            Err(e) => st.panel.say(format!("error: {e}")),
        },
        Action::Measure => {
            let size = st.canvas.size;
            st.panel.measurement = Some(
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
        Err(e) => st.panel.say(format!("error: {e}")),
    }
}
