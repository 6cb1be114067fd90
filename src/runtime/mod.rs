//! The runtime under every front end: the particle source (solver or still particles), the
//! stream feather tracer, the frame-0 flux rule and the frame renderer, built in one place and
//! driven by headless output, the window and the benches alike. Window and headless output
//! differ only in the target they draw into and in how they step: headless steps to each
//! output frame and waits ([`Runtime::advance_to_frame`]); the window records solver steps into
//! its frame's encoder and takes the step state, the ray caster's counters and the pass times
//! back asynchronously ([`Runtime::advance`], [`Runtime::record_frame`],
//! [`Runtime::after_submit`]), never waiting for the GPU.

pub mod measure;
mod source;

pub use source::{build_coupled, water_material, CoupledSolver, ParticleSource};

use crate::camera::Camera;
use crate::feathers::gpu::{concentration_ref, FeatherTracer, FIRST_FLUX_TIME};
use crate::gpu::{AsyncReadback, GpuContext, GpuError, GpuTimer, PassTiming};
use crate::render::feathers::FeatherDraw;
use crate::render::raycast::gpu_types::FrameCounters;
use crate::render::{FrameInputs, FrameRenderer, OffscreenTarget};
use crate::settings::Settings;
use crate::sim::gpu::{AdvanceStats, SimError};
use crate::sim::setup::SolverParams;
use crate::ui::SimStatus;

/// Why the runtime cannot go on.
#[derive(Debug, thiserror::Error)]
pub enum RuntimeError {
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error(transparent)]
    Gpu(#[from] GpuError),
    #[error("the stream feathers cannot be traced: {0}")]
    Feathers(String),
    #[error("{path}: {message}")]
    InvalidSettings { path: String, message: String },
    /// The colour map file exists but does not parse (settings validation checks only that
    /// it exists: reading transfer functions is the renderer's).
    #[error(transparent)]
    ColorMap(#[from] crate::settings::SettingsError),
}

impl From<crate::gpu::ReadbackError> for RuntimeError {
    fn from(e: crate::gpu::ReadbackError) -> Self {
        RuntimeError::Gpu(GpuError::Runtime(e.to_string()))
    }
}

/// How [`Runtime::sync`] brought the GPU state in line with edited settings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SyncOutcome {
    Unchanged,
    /// Solver parameters were rewritten in place; the fluid keeps running.
    Updated,
    /// Particles, boundaries or the spacing changed: the scene starts again at t = 0.
    Rebuilt,
}

/// The scene time of output frame `frame`: `frame / output.fps`, except that frame 0 of a
/// simulated scene with stream feathers is the state after a first transport step of
/// [`FIRST_FLUX_TIME`]: the feathers trace the fluxes (j_d) of a step, which the initial state
/// has none of.
pub fn frame_time(settings: &Settings, frame: u32) -> f32 {
    if frame == 0 && traces_feathers(settings) {
        FIRST_FLUX_TIME
    } else {
        frame as f32 / settings.output.fps
    }
}

/// Stream feathers are traced: they follow the solver's fluxes, so only simulated scenes have
/// them.
pub fn traces_feathers(settings: &Settings) -> bool {
    settings.feathers.enabled && settings.simulation.enabled
}

/// Settings that change what the solver was built from (particles, grid, boundaries).
fn needs_rebuild(a: &Settings, b: &Settings) -> bool {
    let (s, t) = (&a.simulation, &b.simulation);
    s.enabled != t.enabled
        || s.particle_spacing != t.particle_spacing
        || s.smoothing_ratio != t.smoothing_ratio
        || a.fluids != b.fluids
        || a.boundaries != b.boundaries
        || crate::settings::AirSettings::needs_restart(&a.air, &b.air)
        || crate::settings::PhaseSettings::needs_restart(&a.phase, &b.phase)
        || a.materials.len() != b.materials.len()
        || a.materials
            .iter()
            .zip(&b.materials)
            .any(|(m, n)| m.name != n.name)
}

/// Bytes of the air projection's state (`CgStateGpu`).
const AIR_SOLVE_BYTES: u64 = std::mem::size_of::<crate::air::gpu::projection::CgStateGpu>() as u64;

/// The window's asynchronous readbacks: step state, ray-caster counters, pass times.
struct LiveReadbacks {
    state: AsyncReadback,
    counters: AsyncReadback,
    /// The air's last pressure solve (`CgStateGpu`), for the recording policy.
    air_solve: AsyncReadback,
    timer: AsyncReadback,
    timer_labels: Vec<&'static str>,
}

/// Real-time pacing of the window's solver (which output frame it is asked to reach).
struct Pacing {
    /// The solver is asked to reach `frame_time(target_frame)` (whole output frames, the
    /// times headless output renders).
    target_frame: u32,
    /// Scene time owed to real-time pacing.
    clock: f64,
    /// Step count and when it was read, for the steps-per-second figure.
    last_steps: (u32, std::time::Instant),
}

impl Pacing {
    fn new() -> Self {
        Self {
            target_frame: 0,
            clock: 0.0,
            last_steps: (0, std::time::Instant::now()),
        }
    }
}

pub struct Runtime {
    /// The settings the source was built or last updated from (only its parts are compared).
    applied: Settings,
    pub source: ParticleSource,
    /// Created with the first frame that traces feathers.
    tracer: Option<FeatherTracer>,
    pub renderer: FrameRenderer,
    pub timer: GpuTimer,
    live: LiveReadbacks,
    pacing: Pacing,
    pub status: SimStatus,
    /// The ray caster's counters of a recent frame (samples, cells), when it ran.
    pub counters: Option<FrameCounters>,
    pub pass_times: Vec<PassTiming>,
    /// The water balance shown in the Statistics panel: the first of the run and the latest,
    /// with when it was read ([`Self::poll_water`]).
    water: Option<(
        crate::phase::sim::WaterRecord,
        crate::phase::sim::WaterRecord,
        std::time::Instant,
    )>,
}

impl Runtime {
    /// The source, tracer and renderer of `settings`, drawing into targets of `color_format`.
    pub fn new(
        ctx: &GpuContext,
        settings: &Settings,
        color_format: wgpu::TextureFormat,
    ) -> Result<Self, RuntimeError> {
        crate::render::colormap::ColorMap::resolve(&settings.render.colormap)?;
        let source = ParticleSource::new(ctx, settings)?;
        Ok(Self {
            applied: settings.clone(),
            source,
            tracer: None,
            renderer: FrameRenderer::new(ctx, color_format),
            timer: GpuTimer::new(ctx, 12),
            live: LiveReadbacks {
                state: AsyncReadback::for_buffers(ctx, "live step state", 256),
                counters: AsyncReadback::for_buffers(ctx, "live raycast counters", 32),
                air_solve: AsyncReadback::for_buffers(ctx, "live air solve", AIR_SOLVE_BYTES),
                timer: AsyncReadback::for_buffers(ctx, "live pass times", 24 * 8),
                timer_labels: Vec::new(),
            },
            pacing: Pacing::new(),
            status: SimStatus::default(),
            counters: None,
            pass_times: Vec::new(),
            water: None,
        })
    }

    /// Starts the scene again from `settings` at t = 0.
    pub fn reset(&mut self, ctx: &GpuContext, settings: &Settings) -> Result<(), RuntimeError> {
        // Let reads in flight finish before their sources go away.
        let _ = self.live.state.wait(ctx);
        let _ = self.live.counters.wait(ctx);
        self.source = ParticleSource::new(ctx, settings)?;
        self.applied = settings.clone();
        self.pacing = Pacing::new();
        self.status = SimStatus::default();
        self.water = None;
        Ok(())
    }

    /// Brings the GPU state in line with `settings`: parameters in place where the solver
    /// allows it, a rebuild where the particles change.
    pub fn sync(
        &mut self,
        ctx: &GpuContext,
        settings: &Settings,
    ) -> Result<SyncOutcome, RuntimeError> {
        if self.applied.simulation == settings.simulation
            && self.applied.materials == settings.materials
            && self.applied.fluids == settings.fluids
            && self.applied.boundaries == settings.boundaries
            && self.applied.air == settings.air
            && self.applied.phase == settings.phase
        {
            // Nothing the solver was built from changed (render and view edits need no sync).
            return Ok(SyncOutcome::Unchanged);
        }
        if let Err(e) = settings.validate() {
            return Err(RuntimeError::InvalidSettings {
                path: e.path,
                message: e.message,
            });
        }
        if needs_rebuild(&self.applied, settings) {
            self.reset(ctx, settings)?;
            return Ok(SyncOutcome::Rebuilt);
        }
        if let Some(solver) = self.source.solver_mut() {
            solver.update_params(ctx, &SolverParams::from_settings(settings))?;
        }
        if let Some(air) = self.source.air() {
            // Live air edits (buoyancy, vorticity, diffusivities, inlets, …): only the step's
            // constants and the inlets are rewritten; the grid, the faces, the number of
            // inlets and the air's heat capacity restart above (`AirSettings::needs_restart`).
            let (params, inlets) = crate::air::setup::AirSetup::live_params(settings);
            air.buffers.write_params(ctx, &params, inlets.len());
            air.buffers.write_inlets(ctx, &inlets);
            air.set_max_iterations(ctx, params.pressure_max_iterations);
        }
        if let Some(phase) = self.source.phase() {
            // Rates, thresholds, merging, emission, wetting time: uniform writes.
            phase.set_settings(ctx, &settings.phase);
        }
        self.applied = settings.clone();
        Ok(SyncOutcome::Updated)
    }

    /// What the air is doing now (one readback of the air fields and the last pressure
    /// solve; waits for the GPU), None without air.
    pub fn air_stats(
        &self,
        ctx: &GpuContext,
    ) -> Result<Option<crate::air::stats::AirStats>, RuntimeError> {
        let Some(air) = self.source.air() else {
            return Ok(None);
        };
        let fields = air.buffers.download(ctx)?;
        let mut stats = crate::air::stats::AirStats::of(&air.setup.grid, &fields);
        stats.pressure = Some(air.projection.read_report(ctx)?.into());
        Ok(Some(stats))
    }

    /// Where the water is now (one readback; waits for the GPU), None without the phase
    /// coupling.
    pub fn water_record(
        &self,
        ctx: &GpuContext,
    ) -> Result<Option<crate::phase::sim::WaterRecord>, RuntimeError> {
        match (self.source.phase(), self.source.solver()) {
            (Some(phase), Some(solver)) => Ok(Some(phase.water_record(ctx, solver)?)),
            _ => Ok(None),
        }
    }

    /// The window's water balance: (at the start, now), read again at most twice a second
    /// (a small readback that waits for the GPU); None without the phase coupling or when the
    /// read fails (the panel then shows nothing rather than stale figures).
    pub fn poll_water(
        &mut self,
        ctx: &GpuContext,
    ) -> Option<(
        crate::phase::sim::WaterRecord,
        crate::phase::sim::WaterRecord,
    )> {
        let fresh = self
            .water
            .as_ref()
            .is_some_and(|(_, _, at)| at.elapsed().as_secs_f64() < 0.5);
        if !fresh {
            match self.water_record(ctx) {
                Ok(Some(now)) => {
                    let start = self.water.map_or(now, |(s, _, _)| s);
                    self.water = Some((start, now, std::time::Instant::now()));
                }
                _ => self.water = None,
            }
        }
        self.water.map(|(s, n, _)| (s, n))
    }

    /// The solver, when the scene is simulated.
    pub fn solver(&self) -> Option<&crate::sim::gpu::GpuSolver> {
        self.source.solver()
    }

    pub fn solver_mut(&mut self) -> Option<&mut crate::sim::gpu::GpuSolver> {
        self.source.solver_mut()
    }

    /// Particle count of the scene.
    pub fn particle_count(&self) -> u32 {
        self.source.particle_count()
    }

    /// Scene time shown (as of the last state read back).
    pub fn time(&self) -> f32 {
        self.source.time()
    }

    /// Headless stepping: advances the solver to output frame `frame` and waits for it. Frame 0
    /// is only stepped when the feathers need a first transport step ([`frame_time`]); `None`
    /// when nothing was stepped.
    pub fn advance_to_frame(
        &mut self,
        ctx: &GpuContext,
        settings: &Settings,
        frame: u32,
    ) -> Result<Option<AdvanceStats>, RuntimeError> {
        let Some(solver) = self.source.solver_mut() else {
            return Ok(None);
        };
        if frame == 0 && !traces_feathers(settings) {
            return Ok(None);
        }
        let stats = solver.advance_frame(ctx, frame_time(settings, frame), Some(frame))?;
        let status = &mut self.status;
        status.time = stats.time;
        status.dt = stats.last_dt;
        status.steps += stats.steps;
        status.iterations = stats.iterations / stats.steps.max(1);
        status.avg_density_error = stats.avg_density_error;
        status.max_density_error = stats.max_density_error;
        Ok(Some(stats))
    }

    /// The output frame the window's solver is asked to reach.
    pub fn target_frame(&self) -> u32 {
        self.pacing.target_frame
    }

    /// Asks for one more output frame of scene time (the "step" button).
    pub fn step_frame(&mut self) {
        if self.status.failure.is_none() {
            self.pacing.target_frame += 1;
        }
    }

    /// Window stepping: moves the target time (while `playing`, at `view.speed` × `wall_dt`,
    /// never more than two output frames ahead of the solver) and records at most
    /// `view.steps_per_frame` solver steps towards it into `encoder`.
    pub fn advance(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        settings: &Settings,
        wall_dt: f32,
        playing: bool,
    ) {
        if self.status.failure.is_some() {
            return;
        }
        let fps = settings.output.fps as f64;
        let Some(time) = self.source.solver().map(|s| s.time()) else {
            return;
        };
        let pacing = &mut self.pacing;
        let shown = ((time as f64 * fps) + 1e-3).floor() as u32;
        // Up to five frames ahead are queued on the GPU, which steps to each in turn.
        let ahead = shown + 5;
        if playing {
            let wanted = if settings.view.speed > 0.0 {
                pacing.clock = (pacing.clock + wall_dt as f64 * settings.view.speed as f64)
                    .min((shown + 2) as f64 / fps);
                (pacing.clock * fps + 1e-6).floor() as u32
            } else {
                ahead
            };
            pacing.target_frame = pacing.target_frame.max(wanted.min(ahead));
        } else {
            pacing.clock = pacing.target_frame as f64 / fps;
        }
        let targets: Vec<f32> = if pacing.target_frame == 0 {
            vec![frame_time(settings, 0)]
        } else {
            // The f32 frame times headless output steps to: frame / fps.
            (shown + 1..=pacing.target_frame.min(ahead))
                .map(|k| frame_time(settings, k))
                .collect()
        };
        let target = targets.last().copied().unwrap_or(0.0);
        if let (Some(solver), true) = (self.source.solver_mut(), target > time) {
            solver.encode_live(ctx, encoder, settings.view.steps_per_frame, &targets);
        }
    }

    /// Waits until the solver has reached the window's target time and the state is read
    /// back (tests and `--screenshot-after`, which want a settled frame).
    pub fn settle(&mut self, ctx: &GpuContext, settings: &Settings) -> Result<(), RuntimeError> {
        let target = frame_time(settings, self.pacing.target_frame);
        if let Some(solver) = self.source.solver_mut() {
            if solver.time() < target {
                solver.advance_to(ctx, target)?;
                self.status.time = solver.time();
            }
        }
        Ok(())
    }

    /// Records the frame into `encoder`: the feathers traced on the current state when
    /// enabled, then particles, volume and surface into `view` of `size` pixels. The one frame
    /// the window and headless output both draw.
    pub fn record_frame(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        view: &wgpu::TextureView,
        size: (u32, u32),
        camera: &Camera,
        settings: &Settings,
    ) -> Result<(), RuntimeError> {
        self.timer.begin_frame();
        let traced = self.trace_feathers(ctx, encoder, settings, true)?;
        let inputs = frame_inputs(&self.source, self.tracer.as_ref(), traced, camera, settings);
        self.renderer
            .render(ctx, encoder, view, size, &inputs, &mut self.timer);
        self.timer.resolve(encoder);
        Ok(())
    }

    /// Traces the stream feathers on the solver's current fluxes into `encoder` when
    /// `settings` asks for them; true when there are lines to draw.
    fn trace_feathers(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        settings: &Settings,
        timed: bool,
    ) -> Result<bool, RuntimeError> {
        let Some(solver) = self.source.solver() else {
            return Ok(false);
        };
        if !settings.feathers.enabled {
            return Ok(false);
        }
        let tracer = self.tracer.get_or_insert_with(|| FeatherTracer::new(ctx));
        if settings.feathers.flux == crate::settings::FluxKind::Air {
            // The air's velocity, traced through the air grid; without air there is nothing
            // to follow (the settings check names `air.enabled`).
            let Some(air) = self.source.air() else {
                return Ok(false);
            };
            tracer
                .trace_air(
                    ctx,
                    encoder,
                    &air.buffers,
                    &settings.feathers,
                    timed.then_some(&mut self.timer),
                )
                .map_err(RuntimeError::Feathers)?;
            return Ok(true);
        }
        tracer
            .trace(
                ctx,
                encoder,
                &solver.flux_sources(),
                &solver.particles,
                &settings.feathers,
                timed.then_some(&mut self.timer),
            )
            .map_err(RuntimeError::Feathers)?;
        Ok(true)
    }

    /// Records the window's asynchronous readbacks after [`Self::record_frame`]: pass times,
    /// step state, the ray caster's counters.
    pub fn encode_readbacks(&mut self, encoder: &mut wgpu::CommandEncoder, settings: &Settings) {
        if let Some((buffer, bytes, labels)) = self.timer.resolve_source() {
            if self.live.timer.encode_buffers(encoder, &[(buffer, bytes)]) {
                self.live.timer_labels = labels;
            }
        }
        if let Some(s) = self.source.solver() {
            self.live.state.encode_buffers(encoder, &s.state_sources());
        }
        if settings.render.mode.ray_cast() {
            if let Some(c) = self.renderer.volume().counters_buffer() {
                self.live.counters.encode_buffers(encoder, &[(c, 32)]);
            }
        }
        if let Some(air) = self.source.air() {
            self.live
                .air_solve
                .encode_buffers(encoder, &[(air.projection.state(), AIR_SOLVE_BYTES)]);
        }
    }

    /// After the window frame's submission: starts the readbacks and takes those that
    /// arrived. Returns true when the ray caster grew a buffer (the next frame is complete
    /// again).
    pub fn after_submit(&mut self, ctx: &GpuContext) -> Result<bool, RuntimeError> {
        let live = &mut self.live;
        live.state.submitted();
        live.counters.submitted();
        live.air_solve.submitted();
        live.timer.submitted();
        if let Some(bytes) = live.state.try_take(ctx) {
            let bytes = bytes?;
            if let Some(solver) = self.source.solver_mut() {
                match solver.accept_state(&bytes) {
                    Ok(s) => {
                        let now = std::time::Instant::now();
                        let (steps0, t0) = self.pacing.last_steps;
                        let dt = (now - t0).as_secs_f32();
                        if dt > 0.25 {
                            let rate = s.step.saturating_sub(steps0) as f32 / dt;
                            self.status.steps_per_s = rate;
                            self.pacing.last_steps = (s.step, now);
                        }
                        self.status.time = s.time;
                        self.status.dt = s.dt;
                        self.status.steps = s.step;
                        self.status.iterations = s.last_iterations;
                        self.status.avg_density_error = s.avg_error;
                        self.status.max_density_error = s.max_error;
                    }
                    Err(e) => self.status.failure = Some(e.to_string()),
                }
            }
        }
        if let Some(bytes) = live.air_solve.try_take(ctx) {
            // The window's batches are not read back blocking (no `after_batch`): the same
            // recording policy from the solve read with the frame.
            let bytes = bytes?;
            if let Some(air) = self.source.air() {
                let state: crate::air::gpu::projection::CgStateGpu =
                    bytemuck::pod_read_unaligned(&bytes[..AIR_SOLVE_BYTES as usize]);
                air.adapt_recorded_iterations(
                    ctx,
                    &crate::air::gpu::projection::GpuPressureReport::from_state(&state),
                );
            }
        }
        if let Some(bytes) = live.timer.try_take(ctx) {
            self.pass_times = self.timer.decode(&live.timer_labels, &bytes?);
        }
        let mut grew = false;
        if let Some(bytes) = live.counters.try_take(ctx) {
            let bytes = bytes?;
            let counters: FrameCounters =
                bytemuck::pod_read_unaligned(&bytes[..std::mem::size_of::<FrameCounters>()]);
            grew = self.renderer.volume_mut().grow_for(ctx, &counters)?;
            self.counters = Some(counters);
        }
        ctx.check_errors()?;
        Ok(grew)
    }

    /// Draws the current state into `target`, complete: the feathers traced when enabled
    /// (their own submission), the frame rendered again while a ray-caster buffer had to grow
    /// (`FrameRenderer::render_offscreen_unread`, the one grow-and-retry path). Nothing is read
    /// back; something more may be drawn over it.
    pub fn render_offscreen(
        &mut self,
        ctx: &GpuContext,
        target: &OffscreenTarget,
        camera: &Camera,
        settings: &Settings,
    ) -> Result<(), RuntimeError> {
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        let traced = self.trace_feathers(ctx, &mut encoder, settings, false)?;
        ctx.queue.submit([encoder.finish()]);
        let inputs = frame_inputs(&self.source, self.tracer.as_ref(), traced, camera, settings);
        self.renderer
            .render_offscreen_unread(ctx, target, &inputs, &mut self.timer)?;
        Ok(())
    }

    /// [`Self::render_offscreen`] into a fresh target of `size`, read back.
    pub fn render_image(
        &mut self,
        ctx: &GpuContext,
        camera: &Camera,
        settings: &Settings,
        size: (u32, u32),
    ) -> Result<image::RgbaImage, RuntimeError> {
        let target = OffscreenTarget::new(ctx, size.0, size.1);
        self.render_offscreen(ctx, &target, camera, settings)?;
        Ok(target.read(ctx)?)
    }
}

/// What a frame shows, from the source, the traced lines (when `traced`) and the settings.
fn frame_inputs<'a>(
    source: &'a ParticleSource,
    tracer: Option<&'a FeatherTracer>,
    traced: bool,
    camera: &'a Camera,
    settings: &'a Settings,
) -> FrameInputs<'a> {
    let particles = source.particles();
    let feathers = match (tracer, traced) {
        (Some(t), true) => FeatherDraw::traced(t, &settings.feathers, concentration_ref(particles)),
        _ => None,
    };
    FrameInputs {
        camera,
        settings: &settings.render,
        boundaries: &settings.boundaries,
        particle_spacing: settings.simulation.particle_spacing,
        particles,
        fields: Some(source.fields()),
        feathers,
        air: source
            .air()
            .map(|a| crate::render::air::AirView::new(&a.buffers)),
        // The atlas's charts and films (ch. 4): the surfaces fog and show the wetting trails.
        rigid: source.phase().map(|p| crate::render::rigid::RigidView {
            charts: &p.render_charts,
            texels: Some(crate::render::rigid::RigidTexels {
                film_mass: &p.texels.mass,
                max_mass: &p.texels.max_mass,
                last_contact: &p.texels.last_contact,
            }),
            time: source.time(),
        }),
    }
}
