//! The live scene behind the window (and headless `--ui` frames): the GPU solver or the still
//! particles, the stream feather tracer and the frame renderer, kept in step with the settings
//! tree. Nothing here waits for the GPU: solver steps are recorded into the frame's encoder and
//! the step state, the ray caster's counters and the pass times come back asynchronously.

use crate::camera::Camera;
use crate::feathers::gpu::{concentration_ref, FeatherTracer, FIRST_FLUX_TIME};
use crate::gpu::{AsyncReadback, GpuContext, GpuTimer, PassTiming};
use crate::render::raycast::adaptive::over_background;
use crate::render::raycast::gpu_types::FrameCounters;
use crate::render::{FrameInputs, FrameRenderer};
use crate::scene::sample_particles;
use crate::settings::Settings;
use crate::sim::gpu::GpuSolver;
use crate::sim::setup::{SolverParams, SolverSetup};
use crate::sim::ParticleBuffers;

/// What the panels show about the simulation (as of the last state read back).
#[derive(Clone, Debug, Default)]
pub struct SimStatus {
    pub time: f32,
    pub dt: f32,
    pub steps: u32,
    /// PCISPH iterations of the last step.
    pub iterations: u32,
    pub avg_density_error: f32,
    pub max_density_error: f32,
    /// Solver steps per wall-clock second (smoothed).
    pub steps_per_s: f32,
    /// The run blew up (paused until reset).
    pub failure: Option<String>,
}

/// How [`LiveScene::sync`] brought the GPU state in line with edited settings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SyncOutcome {
    Unchanged,
    /// Solver parameters were rewritten in place; the fluid keeps running.
    Updated,
    /// Particles, boundaries or the spacing changed: the scene starts again at t = 0.
    Rebuilt,
}

pub struct LiveScene {
    /// The settings the solver was built or last updated from (only its parts are compared).
    applied: Settings,
    pub solver: Option<GpuSolver>,
    still: Option<ParticleBuffers>,
    still_fields: Option<wgpu::Buffer>,
    tracer: FeatherTracer,
    pub renderer: FrameRenderer,
    pub timer: GpuTimer,
    state_read: AsyncReadback,
    counters_read: AsyncReadback,
    timer_read: AsyncReadback,
    timer_labels: Vec<&'static str>,
    /// The solver is asked to reach `target_frame / output.fps` (whole output frames, the
    /// times headless output renders).
    target_frame: u32,
    /// Scene time owed to real-time pacing.
    clock: f64,
    last_steps: (u32, std::time::Instant),
    pub status: SimStatus,
    /// The ray caster's counters of a recent frame (samples, cells), when it ran.
    pub counters: Option<FrameCounters>,
    pub pass_times: Vec<PassTiming>,
}

/// Settings that change what the solver was built from (particles, grid, boundaries).
fn needs_rebuild(a: &Settings, b: &Settings) -> bool {
    let (s, t) = (&a.simulation, &b.simulation);
    s.enabled != t.enabled
        || s.particle_spacing != t.particle_spacing
        || s.smoothing_ratio != t.smoothing_ratio
        || a.fluids != b.fluids
        || a.boundaries != b.boundaries
        || a.materials.len() != b.materials.len()
        || a.materials
            .iter()
            .zip(&b.materials)
            .any(|(m, n)| m.name != n.name)
}

impl LiveScene {
    pub fn new(
        ctx: &GpuContext,
        settings: &Settings,
        color_format: wgpu::TextureFormat,
    ) -> anyhow::Result<Self> {
        let mut live = Self {
            applied: settings.clone(),
            solver: None,
            still: None,
            still_fields: None,
            tracer: FeatherTracer::new(ctx),
            renderer: FrameRenderer::new(ctx, color_format),
            timer: GpuTimer::new(ctx, 12),
            state_read: AsyncReadback::for_buffers(ctx, "live step state", 256),
            counters_read: AsyncReadback::for_buffers(ctx, "live raycast counters", 32),
            timer_read: AsyncReadback::for_buffers(ctx, "live pass times", 24 * 8),
            timer_labels: Vec::new(),
            target_frame: 0,
            clock: 0.0,
            last_steps: (0, std::time::Instant::now()),
            status: SimStatus::default(),
            counters: None,
            pass_times: Vec::new(),
        };
        live.reset(ctx, settings)?;
        Ok(live)
    }

    /// Starts the scene again from `settings` at t = 0.
    pub fn reset(&mut self, ctx: &GpuContext, settings: &Settings) -> anyhow::Result<()> {
        // Let reads in flight finish before their sources go away.
        let _ = self.state_read.wait(ctx);
        let _ = self.counters_read.wait(ctx);
        self.solver = None;
        self.still = None;
        self.still_fields = None;
        if settings.simulation.enabled {
            let setup = SolverSetup::from_settings(settings);
            self.solver = Some(GpuSolver::new(ctx, &setup)?);
        } else {
            let set = sample_particles(settings);
            self.still = Some(ParticleBuffers::upload(ctx, &set, set.len())?);
            self.still_fields = Some(crate::sim::still_fields(
                ctx,
                &set,
                settings.simulation.particle_spacing,
            ));
        }
        self.applied = settings.clone();
        self.target_frame = 0;
        self.clock = 0.0;
        self.status = SimStatus::default();
        self.last_steps = (0, std::time::Instant::now());
        Ok(())
    }

    /// Brings the GPU state in line with `settings`: parameters in place where the solver
    /// allows it, a rebuild where the particles change.
    pub fn sync(&mut self, ctx: &GpuContext, settings: &Settings) -> anyhow::Result<SyncOutcome> {
        if self.applied.simulation == settings.simulation
            && self.applied.materials == settings.materials
            && self.applied.fluids == settings.fluids
            && self.applied.boundaries == settings.boundaries
        {
            // Nothing the solver was built from changed (render and view edits need no sync).
            return Ok(SyncOutcome::Unchanged);
        }
        if let Err(e) = settings.validate() {
            anyhow::bail!("{}: {}", e.path, e.message);
        }
        if needs_rebuild(&self.applied, settings) {
            self.reset(ctx, settings)?;
            return Ok(SyncOutcome::Rebuilt);
        }
        if let Some(solver) = self.solver.as_mut() {
            solver.update_params(ctx, &SolverParams::from_settings(settings))?;
        }
        self.applied = settings.clone();
        Ok(SyncOutcome::Updated)
    }

    /// Particle count of the scene.
    pub fn particle_count(&self) -> u32 {
        match (&self.solver, &self.still) {
            (Some(s), _) => s.particles.count,
            (None, Some(p)) => p.count,
            _ => 0,
        }
    }

    /// Scene time shown (as of the last state read back).
    pub fn time(&self) -> f32 {
        self.solver.as_ref().map_or(0.0, |s| s.time())
    }

    /// The output frame the solver is asked to reach.
    pub fn target_frame(&self) -> u32 {
        self.target_frame
    }

    /// Asks for one more output frame of scene time (the "step" button).
    pub fn step_frame(&mut self) {
        if self.status.failure.is_none() {
            self.target_frame += 1;
        }
    }

    fn target_time(&self, settings: &Settings) -> f32 {
        if self.target_frame == 0 && settings.feathers.enabled {
            // The feathers trace the fluxes of a transport pass (as headless frame 0 does).
            FIRST_FLUX_TIME
        } else {
            self.target_frame as f32 / settings.output.fps
        }
    }

    /// Moves the target time (while `playing`, at `view.speed` × `wall_dt`, never more than
    /// two output frames ahead of the solver) and records at most `view.steps_per_frame`
    /// solver steps towards it.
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
        let Some(time) = self.solver.as_ref().map(|s| s.time()) else {
            return;
        };
        let shown = ((time as f64 * fps) + 1e-3).floor() as u32;
        // Up to five frames ahead are queued on the GPU, which steps to each in turn.
        let ahead = shown + 5;
        if playing {
            let wanted = if settings.view.speed > 0.0 {
                self.clock = (self.clock + wall_dt as f64 * settings.view.speed as f64)
                    .min((shown + 2) as f64 / fps);
                (self.clock * fps + 1e-6).floor() as u32
            } else {
                ahead
            };
            self.target_frame = self.target_frame.max(wanted.min(ahead));
        } else {
            self.clock = self.target_frame as f64 / fps;
        }
        let targets: Vec<f32> = if self.target_frame == 0 {
            vec![self.target_time(settings)]
        } else {
            // The f32 frame times headless output steps to: frame / fps.
            (shown + 1..=self.target_frame.min(ahead))
                .map(|k| k as f32 / settings.output.fps)
                .collect()
        };
        let target = targets.last().copied().unwrap_or(0.0);
        if let (Some(solver), true) = (self.solver.as_mut(), target > time) {
            solver.encode_live(ctx, encoder, settings.view.steps_per_frame, &targets);
        }
    }

    /// Records the frame: feathers (retraced on the current state), particles, volume,
    /// surface, into `view` of `size` pixels, and the asynchronous readbacks.
    pub fn render(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        view: &wgpu::TextureView,
        size: (u32, u32),
        camera: &Camera,
        settings: &Settings,
    ) -> anyhow::Result<()> {
        self.timer.begin_frame();
        let mut feathers = None;
        if let (Some(solver), true) = (&self.solver, settings.feathers.enabled) {
            self.tracer
                .trace(
                    ctx,
                    encoder,
                    &solver.flux_sources(),
                    &solver.particles,
                    &settings.feathers,
                    Some(&mut self.timer),
                )
                .map_err(anyhow::Error::msg)?;
            feathers = crate::render::feathers::FeatherDraw::traced(
                &self.tracer,
                &settings.feathers,
                concentration_ref(&solver.particles),
            );
        }
        let (particles, fields) = match (&self.solver, &self.still) {
            (Some(s), _) => (&s.particles, Some(s.fields())),
            (None, Some(p)) => (p, self.still_fields.as_ref()),
            (None, None) => anyhow::bail!("no particles to draw"),
        };
        self.renderer.render(
            ctx,
            encoder,
            view,
            size,
            &FrameInputs {
                camera,
                settings: &settings.render,
                boundaries: &settings.boundaries,
                particle_spacing: settings.simulation.particle_spacing,
                particles,
                fields,
                feathers,
            },
            &mut self.timer,
        );
        self.timer.resolve(encoder);
        if let Some((buffer, bytes, labels)) = self.timer.resolve_source() {
            if self.timer_read.encode_buffers(encoder, &[(buffer, bytes)]) {
                self.timer_labels = labels;
            }
        }
        if let Some(s) = &self.solver {
            self.state_read.encode_buffers(encoder, &s.state_sources());
        }
        if settings.render.mode.ray_cast() {
            if let Some(c) = self.renderer.volume().counters_buffer() {
                self.counters_read.encode_buffers(encoder, &[(c, 32)]);
            }
        }
        Ok(())
    }

    /// After the frame's submission: starts the readbacks and takes those that arrived.
    /// Returns true when the ray caster grew a buffer (the next frame is complete again).
    pub fn after_submit(&mut self, ctx: &GpuContext) -> anyhow::Result<bool> {
        self.state_read.submitted();
        self.counters_read.submitted();
        self.timer_read.submitted();
        if let Some(bytes) = self.state_read.try_take(ctx) {
            let bytes = bytes?;
            if let Some(solver) = self.solver.as_mut() {
                match solver.accept_state(&bytes) {
                    Ok(s) => {
                        let now = std::time::Instant::now();
                        let (steps0, t0) = self.last_steps;
                        let dt = (now - t0).as_secs_f32();
                        if dt > 0.25 {
                            let rate = s.step.saturating_sub(steps0) as f32 / dt;
                            self.status.steps_per_s = rate;
                            self.last_steps = (s.step, now);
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
        if let Some(bytes) = self.timer_read.try_take(ctx) {
            self.pass_times = self.timer.decode(&self.timer_labels, &bytes?);
        }
        let mut grew = false;
        if let Some(bytes) = self.counters_read.try_take(ctx) {
            let counters: FrameCounters = *bytemuck::from_bytes(&bytes?[..32]);
            grew = self.renderer.volume_mut().grow_for(ctx, &counters)?;
            self.counters = Some(counters);
        }
        ctx.check_errors()?;
        Ok(grew)
    }

    /// Waits until the solver has reached the target time and the state is read back (tests
    /// and `--screenshot-after`, which want a settled frame).
    pub fn settle(&mut self, ctx: &GpuContext, settings: &Settings) -> anyhow::Result<()> {
        let target = self.target_time(settings);
        if let Some(solver) = self.solver.as_mut() {
            if solver.time() < target {
                solver.advance_to(ctx, target)?;
                self.status.time = solver.time();
            }
        }
        Ok(())
    }

    /// Renders the current frame offscreen at `size` with the current settings (the
    /// feathers retraced): the image headless output writes for this state and camera.
    pub fn render_image(
        &mut self,
        ctx: &GpuContext,
        camera: &Camera,
        settings: &Settings,
        size: (u32, u32),
    ) -> anyhow::Result<image::RgbaImage> {
        let target = crate::render::OffscreenTarget::new(ctx, size.0, size.1);
        for _attempt in 0..4 {
            let mut encoder = ctx.device.create_command_encoder(&Default::default());
            self.render(ctx, &mut encoder, &target.view, size, camera, settings)?;
            ctx.queue.submit([encoder.finish()]);
            self.after_submit(ctx)?;
            if !self.renderer.grow_if_needed(ctx)? {
                break;
            }
        }
        Ok(target.read(ctx)?)
    }

    /// The statistics panel's "measure" button: the current frame at the current E_I and at
    /// full rate (E_I = 0), side by side, at `size`. Waits for the GPU (user-asked).
    pub fn measure_full_rate(
        &mut self,
        ctx: &GpuContext,
        camera: &Camera,
        settings: &Settings,
        size: (u32, u32),
    ) -> anyhow::Result<Measurement> {
        if !settings.render.mode.ray_cast() {
            anyhow::bail!(
                "the measurement compares ray-cast frames: choose a volume or surface mode"
            );
        }
        let mut full_settings = settings.clone();
        full_settings.render.volume.error_tolerance = 0.0;
        full_settings.render.volume.diagnostic = crate::settings::VolumeDiagnostic::None;
        let mut adaptive_settings = settings.clone();
        adaptive_settings.render.volume.diagnostic = crate::settings::VolumeDiagnostic::None;
        let mut run = |s: &Settings| -> anyhow::Result<(f64, image::RgbaImage, Vec<[f32; 4]>, FrameCounters)> {
            // Once to size the buffers, once timed.
            self.render_image(ctx, camera, s, size)?;
            let started = std::time::Instant::now();
            let png = self.render_image(ctx, camera, s, size)?;
            let ms = started.elapsed().as_secs_f64() * 1e3;
            let volume = self.renderer.volume();
            let counters = volume.read_counters(ctx)?;
            let (_, image) = volume.read_image(ctx)?;
            Ok((ms, png, image, counters))
        };
        let (full_ms, _, full_image, full_counters) = run(&full_settings)?;
        let (ms, _, image, counters) = run(&adaptive_settings)?;
        let choices = self.renderer.volume().read_choices(ctx)?;
        let bg = settings
            .render
            .background
            .map(crate::render::srgb_to_linear);
        let (image, full_image) = (
            over_background(&image, bg),
            over_background(&full_image, bg),
        );
        let mut max_error = 0.0f32;
        let mut sum = 0.0f64;
        for (p, q) in image.iter().zip(&full_image) {
            let e = (0..3).map(|c| (p[c] - q[c]).abs()).fold(0.0, f32::max);
            max_error = max_error.max(e);
            sum += e as f64;
        }
        let mut classes = std::collections::BTreeMap::<u32, u32>::new();
        for c in &choices {
            *classes.entry(*c).or_default() += 1;
        }
        let cells = choices.len().max(1) as f32;
        let class_share = classes
            .into_iter()
            .map(|(c, n)| {
                let name = if c == crate::render::raycast::gpu_types::RC_SUPER_PIXEL {
                    "super-pixel".to_string()
                } else if c == 0 {
                    "full rate (level 0)".to_string()
                } else {
                    format!("level {c} (1/{} samples)", 1u32 << c)
                };
                (name, n as f32 / cells)
            })
            .collect();
        Ok(Measurement {
            error_tolerance: settings.render.volume.error_tolerance,
            adaptive_ms: ms,
            full_ms,
            speedup: full_ms / ms.max(1e-6),
            samples_ratio: counters.bundle_samples as f64
                / (full_counters.bundle_samples as f64).max(1.0),
            reads_ratio: counters.particle_reads as f64
                / (full_counters.particle_reads as f64).max(1.0),
            max_error,
            mean_error: (sum / image.len().max(1) as f64) as f32,
            non_empty_cells: choices.len() as u32,
            class_share,
        })
    }
}

/// The current frame against full rate (statistics panel).
#[derive(Clone, Debug)]
pub struct Measurement {
    pub error_tolerance: f32,
    pub adaptive_ms: f64,
    pub full_ms: f64,
    pub speedup: f64,
    /// Samples taken relative to full rate.
    pub samples_ratio: f64,
    /// Particle reads relative to full rate.
    pub reads_ratio: f64,
    /// Largest and mean colour difference to the full-rate frame (linear, 0..1).
    pub max_error: f32,
    pub mean_error: f32,
    pub non_empty_cells: u32,
    /// Share of non-empty cells per sampling class.
    pub class_share: Vec<(String, f32)>,
}
