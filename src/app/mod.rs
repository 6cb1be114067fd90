//! The interactive window: winit 0.30 + egui over the same render seam as headless output.
//! Drag with the left mouse button to orbit, scroll to zoom. The full panels come later; this
//! window already edits the settings tree that scene files and `--set` write.

mod panel;

use std::sync::Arc;
use std::time::Instant;

use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::window::{Window, WindowId};

use crate::camera::{CameraPath, OrbitController};
use crate::gpu::{GpuContext, GpuOptions, GpuTimer};
use crate::render::{FrameInputs, FrameRenderer};
use crate::scene::{sample_particles, LoadedScene};
use crate::settings::Settings;
use crate::sim::gpu::GpuSolver;
use crate::sim::setup::SolverSetup;
use crate::sim::ParticleBuffers;

/// Opens the platform event loop if a display is reachable; says why not otherwise.
pub fn display_available() -> Result<EventLoop<()>, String> {
    #[cfg(all(unix, not(target_os = "macos")))]
    {
        let set = |v: &str| std::env::var_os(v).is_some_and(|s| !s.is_empty());
        if !set("DISPLAY") && !set("WAYLAND_DISPLAY") {
            return Err("neither DISPLAY nor WAYLAND_DISPLAY is set".into());
        }
    }
    EventLoop::new().map_err(|e| format!("cannot open the event loop: {e}"))
}

/// Runs the window until it is closed.
pub fn run_window(
    event_loop: EventLoop<()>,
    scene: LoadedScene,
    path: CameraPath,
    gpu: GpuOptions,
) -> anyhow::Result<()> {
    let mut app = App {
        settings: scene.settings.clone(),
        scene,
        start_camera: path.camera_at(0.0),
        gpu,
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
    scene: LoadedScene,
    settings: Settings,
    start_camera: crate::camera::Camera,
    gpu: GpuOptions,
    state: Option<WindowState>,
    error: Option<anyhow::Error>,
}

struct WindowState {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    ctx: GpuContext,
    renderer: FrameRenderer,
    /// The running simulation, or the still particles when `simulation.enabled` is false.
    solver: Option<GpuSolver>,
    still: Option<ParticleBuffers>,
    /// Surface flags of the still particles, for the volume renderer.
    still_fields: Option<wgpu::Buffer>,
    /// Wall-clock start of the simulation; it runs in real time or slower.
    sim_clock: Instant,
    timer: GpuTimer,
    /// The stream feather tracer, retracing every frame while `feathers.enabled`.
    tracer: crate::feathers::gpu::FeatherTracer,
    egui_ctx: egui::Context,
    egui_state: egui_winit::State,
    egui_renderer: egui_wgpu::Renderer,
    orbit: OrbitController,
    dragging: bool,
    cursor: Option<(f64, f64)>,
    last_frame: Instant,
    frame_ms: f32,
}

impl App {
    fn init(&mut self, event_loop: &ActiveEventLoop) -> anyhow::Result<WindowState> {
        let attrs = Window::default_attributes()
            .with_title(format!("sphlux — {}", self.settings.name))
            .with_inner_size(winit::dpi::PhysicalSize::new(
                self.settings.output.width.max(640),
                self.settings.output.height.max(400),
            ));
        let window = Arc::new(event_loop.create_window(attrs)?);
        let instance = GpuContext::create_instance();
        let surface = instance.create_surface(window.clone())?;
        let ctx = pollster::block_on(GpuContext::new(instance, Some(&surface), &self.gpu))?;
        let caps = surface.get_capabilities(&ctx.adapter);
        // The surface is configured with a plain (non-sRGB) format, as egui wants, and the scene
        // renders through an sRGB view of the same texture, as headless output does.
        let format = caps
            .formats
            .first()
            .copied()
            .ok_or_else(|| {
                anyhow::anyhow!("the window surface supports no formats on this adapter")
            })?
            .remove_srgb_suffix();
        let scene_format = format.add_srgb_suffix();
        let size = window.inner_size();
        let config = wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            format,
            width: size.width.max(1),
            height: size.height.max(1),
            present_mode: wgpu::PresentMode::AutoVsync,
            desired_maximum_frame_latency: 2,
            alpha_mode: caps.alpha_modes[0],
            view_formats: if scene_format != format {
                vec![scene_format]
            } else {
                vec![]
            },
            color_space: wgpu::SurfaceColorSpace::Auto,
        };
        surface.configure(&ctx.device, &config);
        let set = sample_particles(&self.settings);
        let (solver, still) = if self.settings.simulation.enabled {
            let setup = SolverSetup::from_settings(&self.settings);
            (Some(GpuSolver::new(&ctx, &setup)?), None)
        } else {
            (None, Some(ParticleBuffers::upload(&ctx, &set, set.len())?))
        };
        let still_fields = still.as_ref().map(|_| {
            crate::sim::still_fields(&ctx, &set, self.settings.simulation.particle_spacing)
        });
        let renderer = FrameRenderer::new(&ctx, scene_format);
        let timer = GpuTimer::new(&ctx, 8);
        let egui_ctx = egui::Context::default();
        let egui_state = egui_winit::State::new(
            egui_ctx.clone(),
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            Some(ctx.device.limits().max_texture_dimension_2d as usize),
        );
        let egui_renderer = egui_wgpu::Renderer::new(&ctx.device, format, Default::default());
        let tracer = crate::feathers::gpu::FeatherTracer::new(&ctx);
        Ok(WindowState {
            window,
            surface,
            config,
            ctx,
            renderer,
            solver,
            still,
            still_fields,
            sim_clock: Instant::now(),
            tracer,
            timer,
            egui_ctx,
            egui_state,
            egui_renderer,
            orbit: OrbitController::from_camera(&self.start_camera),
            dragging: false,
            cursor: None,
            last_frame: Instant::now(),
            frame_ms: 0.0,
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
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                st.config.width = size.width.max(1);
                st.config.height = size.height.max(1);
                st.surface.configure(&st.ctx.device, &st.config);
            }
            WindowEvent::MouseInput {
                state,
                button: MouseButton::Left,
                ..
            } => st.dragging = state == ElementState::Pressed && !consumed,
            WindowEvent::CursorMoved { position, .. } => {
                if let (true, Some((x, y))) = (st.dragging, st.cursor) {
                    st.orbit
                        .drag((position.x - x) as f32, (position.y - y) as f32);
                }
                st.cursor = Some((position.x, position.y));
            }
            WindowEvent::MouseWheel { delta, .. } if !consumed => {
                let lines = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                st.orbit.zoom(lines);
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = redraw(st, &mut self.settings, &self.scene) {
                    self.error = Some(e);
                    event_loop.exit();
                }
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, _event_loop: &ActiveEventLoop) {
        if let Some(st) = &self.state {
            st.window.request_redraw();
        }
    }
}

fn redraw(
    st: &mut WindowState,
    settings: &mut Settings,
    scene: &LoadedScene,
) -> anyhow::Result<()> {
    let frame = match st.surface.get_current_texture() {
        wgpu::CurrentSurfaceTexture::Success(f) | wgpu::CurrentSurfaceTexture::Suboptimal(f) => f,
        wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
            st.surface.configure(&st.ctx.device, &st.config);
            return Ok(());
        }
        wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => {
            return Ok(())
        }
        other => anyhow::bail!(
            "cannot draw to the window: {other:?}. Update the GPU driver or run with --headless."
        ),
    };
    let view = frame.texture.create_view(&Default::default());
    let scene_view = frame.texture.create_view(&wgpu::TextureViewDescriptor {
        format: Some(st.renderer.color_format()),
        ..Default::default()
    });
    let size = (st.config.width, st.config.height);

    // Advance the simulation towards the wall-clock time, at most one frame (1/30 s) of scene
    // time per drawn frame, so a slow machine shows slow motion rather than skipping. (A
    // blocking step per frame; issue 6 decouples the solver from the frame rate.)
    if let Some(solver) = st.solver.as_mut() {
        let target = st
            .sim_clock
            .elapsed()
            .as_secs_f32()
            .min(solver.time() + 1.0 / 30.0);
        if target > solver.time() {
            if let Err(e) = solver.advance_to(&st.ctx, target) {
                log::error!("{e}");
                st.still = None;
                st.solver = None;
                return Err(e.into());
            }
        }
    }
    // The feathers trace the fluxes of a transport pass: take a first microsecond step.
    if let Some(solver) = st.solver.as_mut() {
        if settings.feathers.enabled && solver.time() == 0.0 {
            solver.advance_to(&st.ctx, crate::feathers::gpu::FIRST_FLUX_TIME)?;
        }
    }
    let (particles, fields) = match (&st.solver, &st.still) {
        (Some(s), _) => (&s.particles, Some(s.fields())),
        (None, Some(p)) => (p, st.still_fields.as_ref()),
        (None, None) => anyhow::bail!("no particles to draw"),
    };

    // UI first, so this frame already shows its edits.
    let raw = st.egui_state.take_egui_input(&st.window);
    let stats = panel::Stats {
        simulated: st.solver.is_some(),
        particles: particles.count,
        frame_ms: st.frame_ms,
        adapter: &st.ctx.summary.name,
        scene: &scene.source,
    };
    let mut full = st
        .egui_ctx
        .run_ui(raw, |ui| panel::ui(ui, settings, &stats));
    st.egui_state
        .handle_platform_output(&st.window, full.platform_output);
    let prims = st.egui_ctx.tessellate(full.shapes, full.pixels_per_point);

    st.timer.begin_frame();
    let mut encoder = st.ctx.device.create_command_encoder(&Default::default());
    let camera = st.orbit.camera();
    // Retrace the stream feathers every frame, on the state the solver just reached.
    let mut feathers = None;
    if let (Some(solver), true) = (&st.solver, settings.feathers.enabled) {
        match st.tracer.trace(
            &st.ctx,
            &mut encoder,
            &solver.flux_sources(),
            &settings.feathers,
            Some(&mut st.timer),
        ) {
            Ok(_) => {
                feathers = st.tracer.lines(
                    &settings.feathers,
                    crate::feathers::gpu::concentration_ref(&solver.particles),
                )
            }
            Err(e) => {
                // Too many seeds or steps for this GPU: say so and draw none.
                log::error!("{e}");
                settings.feathers.enabled = false;
            }
        }
    }
    st.renderer.render(
        &st.ctx,
        &mut encoder,
        &scene_view,
        size,
        &FrameInputs {
            camera: &camera,
            settings: &settings.render,
            boundaries: &settings.boundaries,
            particle_spacing: settings.simulation.particle_spacing,
            particles,
            fields,
            feathers,
        },
        &mut st.timer,
    );

    let screen = egui_wgpu::ScreenDescriptor {
        size_in_pixels: [size.0, size.1],
        pixels_per_point: full.pixels_per_point,
    };
    for (id, deltas) in &full.textures_delta.set {
        for delta in deltas {
            st.egui_renderer
                .update_texture(&st.ctx.device, &st.ctx.queue, *id, delta);
        }
    }
    let extra = st.egui_renderer.update_buffers(
        &st.ctx.device,
        &st.ctx.queue,
        &mut encoder,
        &prims,
        &screen,
    );
    {
        let mut pass = encoder
            .begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("egui"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Load,
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            })
            .forget_lifetime();
        st.egui_renderer.render(&mut pass, &prims, &screen);
    }
    for id in &full.textures_delta.free {
        st.egui_renderer.free_texture(id);
    }
    // Applied above; egui checks (in debug builds) that no delta is dropped unhandled.
    full.textures_delta.clear();
    st.ctx
        .queue
        .submit(extra.into_iter().chain([encoder.finish()]));
    st.ctx.queue.present(frame);
    st.ctx.check_errors()?;
    // A volume frame that lacked room for its particle–cell pairs; the next one has it.
    if st.renderer.grow_if_needed(&st.ctx)? {
        st.window.request_redraw();
    }
    let now = Instant::now();
    st.frame_ms = 0.9 * st.frame_ms + 0.1 * (now - st.last_frame).as_secs_f32() * 1e3;
    st.last_frame = now;
    Ok(())
}
