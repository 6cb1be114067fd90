//! The GPU streamline tracer (shaders/feathers_trace.wgsl): every seed of the planar grid traced
//! in parallel through the solver's particles. CPU reference: [`super::trace`].

use glam::Vec3;

use super::decompose::FluxKind;
use super::gpu_types::{StreamVertex, TraceParams, FEATHER_WG};
use crate::gpu::pass::{storage_read, storage_rw, uniform, ComputeKernel, Shader};
use crate::gpu::{GpuContext, GpuTimer, LiveArgs, ShaderError};
use crate::settings::FeatherSettings;
use crate::sim::gpu::FluxSources;
use crate::sim::ParticleBuffers;

use super::trace::STAGNATION_SPEED;

/// Simulated time of the first frame when stream feathers are on (s): one short step computes
/// the fluxes they trace.
pub const FIRST_FLUX_TIME: f32 = 1e-6;

/// The concentration at which a tube has its nominal radius: the data's largest.
pub fn concentration_ref(particles: &crate::sim::ParticleBuffers) -> f32 {
    let r = particles.range(crate::settings::Quantity::Concentration);
    if r.max > 0.0 {
        r.max
    } else {
        1.0
    }
}

/// Quads around a tube (SIDES in feathers_draw.wgsl) and vertices per tube segment.
pub const TUBE_SIDES: u32 = 8;
pub const TUBE_VERTICES: u32 = TUBE_SIDES * 6;
/// Two barbs of one triangle each per barb point.
pub const BARB_VERTICES: u32 = 6;
/// A barb point every BARB_EVERY points (common/feathers.wgsl).
pub const BARB_EVERY: u32 = 3;

/// Lines and points a trace holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TraceShape {
    pub seeds: u32,
    /// Points per line slot: RK4 steps + 1.
    pub max_points: u32,
}

impl TraceShape {
    pub fn of(settings: &FeatherSettings) -> Self {
        let [nx, ny] = settings.seeds.resolution;
        Self {
            seeds: nx.max(1) * ny.max(1),
            max_points: steps(settings) + 1,
        }
    }
}

/// RK4 steps of a line: duration / step, at least 1.
pub fn steps(settings: &FeatherSettings) -> u32 {
    ((settings.duration / settings.step).round() as u32).max(1)
}

/// The seed plane's centre and its two axes scaled by width and height, in f32.
pub fn seed_frame(settings: &FeatherSettings) -> (Vec3, Vec3, Vec3) {
    let (c, u, v) = super::trace::seed_axes(&settings.seeds);
    (c.as_vec3(), u.as_vec3(), v.as_vec3())
}

pub fn kind_index(kind: FluxKind) -> u32 {
    FluxKind::ALL
        .iter()
        .position(|k| *k == kind)
        .expect("every kind is in ALL") as u32
}

/// RK4 steps one `advance` dispatch takes (STEPS_PER_DISPATCH in feathers_trace.wgsl).
pub const STEPS_PER_DISPATCH: u32 = 4;

/// The traced lines of the last trace, as a renderer draws them: the line buffers, the draw
/// lists the trace appended and their indirect draws.
pub struct FeatherLines<'a> {
    /// `shape.seeds × shape.max_points` [`StreamVertex`] slots, line s from s · max_points.
    pub points: &'a wgpu::Buffer,
    /// Points written per line.
    pub lengths: &'a wgpu::Buffer,
    /// The point slot of every tube segment's first point, and of every barb point.
    pub segments: &'a wgpu::Buffer,
    pub barb_points: &'a wgpu::Buffer,
    /// Two indirect draws: tubes at byte 0 ([`TUBE_VERTICES`] per segment), barbs at 16
    /// ([`BARB_VERTICES`] per barb point).
    pub draw_args: &'a wgpu::Buffer,
    pub shape: TraceShape,
}

/// The trace kernels (shaders/feathers_trace.wgsl) with their checked layouts; bound to the
/// solver's buffers at each trace.
struct TraceKernels {
    prepare: ComputeKernel,
    seed: ComputeKernel,
    advance: ComputeKernel,
    finish: ComputeKernel,
}

impl TraceKernels {
    fn new(ctx: &GpuContext) -> Result<Self, ShaderError> {
        let shader = Shader::new(ctx, "feathers_trace.wgsl", &wgsl_constants())?;
        // seed and advance trace lines through the flux lookups.
        let tracing = [
            uniform("params"),
            uniform("feather"),
            storage_read("cells"),
            storage_rw("points"),
            storage_rw("lengths"),
            storage_rw("flux_particles"),
        ];
        Ok(Self {
            prepare: shader.compute(
                ctx,
                "prepare",
                &[
                    uniform("params"),
                    storage_read("position"),
                    storage_read("velocity"),
                    storage_read("concentration"),
                    storage_read("fields"),
                    storage_read("jd"),
                    storage_rw("flux_particles"),
                    storage_read("live"),
                ],
            )?,
            seed: shader.compute(ctx, "seed", &tracing)?,
            advance: shader.compute(ctx, "advance", &tracing)?,
            finish: shader.compute(
                ctx,
                "finish",
                &[
                    uniform("feather"),
                    storage_rw("lengths"),
                    storage_rw("segments"),
                    storage_rw("barb_points"),
                    storage_rw("draw_args"),
                ],
            )?,
        })
    }
}

/// Owns the trace pipelines (prepare, seed, advance, finish) and the line buffers.
pub struct FeatherTracer {
    kernels: TraceKernels,
    params: wgpu::Buffer,
    points: wgpu::Buffer,
    lengths: wgpu::Buffer,
    /// Draw lists the trace appends: segment and barb point slots, and the two indirect
    /// draws (tubes, barbs).
    segments: wgpu::Buffer,
    barb_points: wgpu::Buffer,
    draw_args: wgpu::Buffer,
    /// Each particle's lookup data, gathered by `prepare` (48 bytes per particle, for the
    /// capacity of the particle buffers).
    flux_particles: wgpu::Buffer,
    /// The indirect dispatch of `prepare` over the live particles, and the count buffer it
    /// follows.
    live: Option<(wgpu::Buffer, LiveArgs)>,
    /// Shape of the last trace (None before any, or when the last had no sources).
    traced: Option<TraceShape>,
    /// The air trace's kernels, built at the first air trace.
    air_kernels: Option<AirTraceKernels>,
}

/// The air trace's kernels (shaders/air_render_feathers.wgsl).
struct AirTraceKernels {
    seed: ComputeKernel,
    advance: ComputeKernel,
}

impl AirTraceKernels {
    fn new(ctx: &GpuContext) -> Result<Self, ShaderError> {
        let shader = Shader::new(ctx, "air_render_feathers.wgsl", &air_trace_constants())?;
        let tracing = [
            uniform("feather"),
            uniform("air_grid"),
            storage_read("air_kind"),
            storage_read("air_velocity_x"),
            storage_read("air_velocity_y"),
            storage_read("air_velocity_z"),
            storage_rw("points"),
            storage_rw("lengths"),
        ];
        Ok(Self {
            seed: shader.compute(ctx, "seed", &tracing)?,
            advance: shader.compute(ctx, "advance", &tracing)?,
        })
    }
}

/// The air trace's prelude: the air's constants and the march's steps per dispatch
/// (common/feathers_line.wgsl).
pub fn air_trace_constants() -> Vec<crate::gpu::Constant> {
    let mut all = crate::air::wgsl_constants();
    all.push(crate::gpu::Constant::u32(
        "STEPS_PER_DISPATCH",
        STEPS_PER_DISPATCH,
    ));
    all
}

/// Bytes of one particle's lookup data (`FluxParticle` in feathers_trace.wgsl).
const FLUX_PARTICLE_BYTES: u64 = 48;

fn storage(ctx: &GpuContext, label: &str, bytes: u64) -> wgpu::Buffer {
    ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: bytes.max(16),
        usage: wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_SRC
            | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

impl FeatherTracer {
    pub fn new(ctx: &GpuContext) -> Self {
        let kernels =
            TraceKernels::new(ctx).unwrap_or_else(|e| panic!("stream feather trace passes: {e}"));
        let params = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("feathers trace params"),
            size: std::mem::size_of::<TraceParams>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self {
            kernels,
            flux_particles: storage(ctx, "feathers flux particles", FLUX_PARTICLE_BYTES),
            params,
            points: storage(ctx, "feathers points", 64 * 2),
            lengths: storage(ctx, "feathers lengths", 4),
            segments: storage(ctx, "feathers segments", 4),
            barb_points: storage(ctx, "feathers barb points", 4),
            draw_args: ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("feathers draw args"),
                size: 32,
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::INDIRECT
                    | wgpu::BufferUsages::COPY_DST
                    | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
            live: None,
            traced: None,
            air_kernels: None,
        }
    }

    /// Bytes the lines of `shape` take.
    pub fn bytes(shape: TraceShape) -> u64 {
        shape.seeds as u64 * shape.max_points as u64 * std::mem::size_of::<StreamVertex>() as u64
    }

    /// Grows the line buffers for the shape of `settings`, resets the draw counts and writes
    /// the trace parameters (shared by the particle and the air traces).
    fn prepare_lines(
        &mut self,
        ctx: &GpuContext,
        settings: &FeatherSettings,
    ) -> Result<TraceShape, String> {
        let shape = TraceShape::of(settings);
        let bytes = Self::bytes(shape);
        let limit = ctx.device.limits().max_storage_buffer_binding_size;
        if bytes > limit {
            return Err(format!(
                "stream feathers: {} seeds × {} points need {} MiB, more than a GPU binding \
                 holds ({} MiB); lower feathers.seeds.resolution or feathers.duration / \
                 feathers.step",
                shape.seeds,
                shape.max_points,
                bytes >> 20,
                limit >> 20
            ));
        }
        if bytes > self.points.size() {
            self.points = storage(ctx, "feathers points", bytes);
        }
        if shape.seeds as u64 * 4 > self.lengths.size() {
            self.lengths = storage(ctx, "feathers lengths", shape.seeds as u64 * 4);
        }
        let segment_bytes = shape.seeds as u64 * (shape.max_points as u64 - 1) * 4;
        if segment_bytes > self.segments.size() {
            self.segments = storage(ctx, "feathers segments", segment_bytes);
        }
        let barb_bytes = shape.seeds as u64 * shape.max_points.div_ceil(BARB_EVERY) as u64 * 4;
        if barb_bytes > self.barb_points.size() {
            self.barb_points = storage(ctx, "feathers barb points", barb_bytes);
        }
        // The instance counts start at 0; the trace adds its segments and barb points.
        let args: [u32; 8] = [TUBE_VERTICES, 0, 0, 0, BARB_VERTICES, 0, 0, 0];
        ctx.queue
            .write_buffer(&self.draw_args, 0, bytemuck::cast_slice(&args));
        let (center, u, v) = seed_frame(settings);
        let params = TraceParams {
            seed_center: center.to_array(),
            seed_count: shape.seeds,
            seed_u: u.to_array(),
            resolution_x: settings.seeds.resolution[0].max(1),
            seed_v: v.to_array(),
            resolution_y: settings.seeds.resolution[1].max(1),
            step: settings.step,
            steps: shape.max_points - 1,
            kind: kind_index(settings.flux),
            max_diffusive_speed: settings.max_diffusive_speed,
            stagnation_speed: STAGNATION_SPEED as f32,
            min_coverage: super::flux::MIN_COVERAGE as f32,
            _pad0: 0.0,
            _pad1: 0.0,
        };
        ctx.queue
            .write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
        Ok(shape)
    }

    /// Records the trace of every seed through the air grid's velocity (`feathers.flux =
    /// "air"`, shaders/air_render_feathers.wgsl) into `encoder`, then the same `finish` as the
    /// particle trace. CPU reference: [`super::trace::trace_air`].
    pub fn trace_air(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        air: &crate::air::gpu::AirBuffers,
        settings: &FeatherSettings,
        timer: Option<&mut GpuTimer>,
    ) -> Result<TraceShape, String> {
        let shape = self.prepare_lines(ctx, settings)?;
        if self.air_kernels.is_none() {
            self.air_kernels = Some(AirTraceKernels::new(ctx).map_err(|e| e.to_string())?);
        }
        let k = self.air_kernels.as_ref().expect("made above");
        let tracing = [
            ("feather", &self.params),
            ("air_grid", &air.grid_uniform),
            ("air_kind", &air.kind),
            ("air_velocity_x", &air.velocity[0]),
            ("air_velocity_y", &air.velocity[1]),
            ("air_velocity_z", &air.velocity[2]),
            ("points", &self.points),
            ("lengths", &self.lengths),
        ];
        let bind = |kernel: &ComputeKernel, buffers: &[(&str, &wgpu::Buffer)]| {
            kernel.bind(ctx, buffers).map_err(|e| e.to_string())
        };
        let seed = bind(&k.seed, &tracing)?;
        let advance = bind(&k.advance, &tracing)?;
        let finish = bind(
            &self.kernels.finish,
            &[
                ("feather", &self.params),
                ("lengths", &self.lengths),
                ("segments", &self.segments),
                ("barb_points", &self.barb_points),
                ("draw_args", &self.draw_args),
            ],
        )?;
        let timestamp_writes = timer.and_then(|t| t.compute_pass_writes("feathers trace"));
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("feathers air trace"),
            timestamp_writes,
        });
        let groups = shape.seeds.div_ceil(crate::air::gpu_types::AIR_WORKGROUP);
        seed.dispatch(&mut pass, groups, 1, 1);
        for _ in 0..(shape.max_points - 1).div_ceil(STEPS_PER_DISPATCH) {
            advance.dispatch(&mut pass, groups, 1, 1);
        }
        finish.dispatch(&mut pass, shape.seeds.div_ceil(FEATHER_WG), 1, 1);
        drop(pass);
        self.traced = Some(shape);
        Ok(shape)
    }

    /// Records the trace of every seed into `encoder`, through the fluxes of `sources` for
    /// the live particles of `particles` (the solver's: `particles.live` holds the count the
    /// lookups gather). Grows the line buffers as needed; a shape beyond the device's binding
    /// size is an error naming the settings to lower.
    pub fn trace(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        sources: &FluxSources<'_>,
        particles: &ParticleBuffers,
        settings: &FeatherSettings,
        timer: Option<&mut GpuTimer>,
    ) -> Result<TraceShape, String> {
        let shape = self.prepare_lines(ctx, settings)?;
        let limit = ctx.device.limits().max_storage_buffer_binding_size;
        if !sources.steps_taken || settings.flux == FluxKind::Air {
            // No fluxes yet, or the air's flux (traced by `trace_air` through the air grid,
            // not the particles): no lines.
            encoder.clear_buffer(&self.lengths, 0, None);
            self.traced = Some(shape);
            return Ok(shape);
        }
        // Room for every particle the buffers can hold, allocated once per capacity.
        let particle_bytes = particles.capacity as u64 * FLUX_PARTICLE_BYTES;
        if particle_bytes > self.flux_particles.size() {
            if particle_bytes > limit {
                return Err(format!(
                    "stream feathers: {} particles need {} MiB of lookup data, more than a GPU \
                     binding holds ({} MiB)",
                    particles.capacity,
                    particle_bytes >> 20,
                    limit >> 20
                ));
            }
            self.flux_particles = storage(ctx, "feathers flux particles", particle_bytes);
        }
        if self.live.as_ref().is_none_or(|(b, _)| *b != particles.live) {
            let args = LiveArgs::new(
                ctx,
                "feathers live particles",
                &particles.live,
                FEATHER_WG,
                0,
            )
            .map_err(|e| e.to_string())?;
            self.live = Some((particles.live.clone(), args));
        }
        let (_, live) = self.live.as_ref().expect("made above");
        let k = &self.kernels;
        let bind = |kernel: &ComputeKernel, buffers: &[(&str, &wgpu::Buffer)]| {
            kernel.bind(ctx, buffers).map_err(|e| e.to_string())
        };
        let prepare = bind(
            &k.prepare,
            &[
                ("params", sources.params),
                ("position", sources.position),
                ("velocity", sources.velocity),
                ("concentration", sources.concentration),
                ("fields", sources.fields),
                ("jd", sources.jd),
                ("flux_particles", &self.flux_particles),
                ("live", &particles.live),
            ],
        )?;
        let tracing = [
            ("params", sources.params),
            ("feather", &self.params),
            ("cells", sources.cells),
            ("points", &self.points),
            ("lengths", &self.lengths),
            ("flux_particles", &self.flux_particles),
        ];
        let seed = bind(&k.seed, &tracing)?;
        let advance = bind(&k.advance, &tracing)?;
        let finish = bind(
            &k.finish,
            &[
                ("feather", &self.params),
                ("lengths", &self.lengths),
                ("segments", &self.segments),
                ("barb_points", &self.barb_points),
                ("draw_args", &self.draw_args),
            ],
        )?;
        let timestamp_writes = timer.and_then(|t| t.compute_pass_writes("feathers trace"));
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("feathers trace"),
            timestamp_writes,
        });
        live.encode(&mut pass);
        live.dispatch(&mut pass, &prepare);
        let groups = shape.seeds.div_ceil(FEATHER_WG);
        seed.dispatch(&mut pass, groups, 1, 1);
        for _ in 0..(shape.max_points - 1).div_ceil(STEPS_PER_DISPATCH) {
            advance.dispatch(&mut pass, groups, 1, 1);
        }
        finish.dispatch(&mut pass, groups, 1, 1);
        drop(pass);
        self.traced = Some(shape);
        Ok(shape)
    }

    /// The shape of the last trace.
    pub fn traced(&self) -> Option<TraceShape> {
        self.traced
    }

    /// The lines of the last trace, for a renderer to draw (none before the first trace).
    pub fn lines(&self) -> Option<FeatherLines<'_>> {
        Some(FeatherLines {
            points: &self.points,
            lengths: &self.lengths,
            segments: &self.segments,
            barb_points: &self.barb_points,
            draw_args: &self.draw_args,
            shape: self.traced?,
        })
    }

    /// The instance counts of the last trace's draws: (tube segments, barb points).
    pub fn read_draw_counts(&self, ctx: &GpuContext) -> Result<(u32, u32), crate::gpu::GpuError> {
        let bytes = crate::gpu::read_buffer(ctx, &self.draw_args, 32)?;
        let args: &[u32] = bytemuck::cast_slice(&bytes);
        Ok((args[1], args[5]))
    }

    /// The last trace read back: each line's points (for tests and the benchmark).
    pub fn read(&self, ctx: &GpuContext) -> Result<Vec<Vec<StreamVertex>>, crate::gpu::GpuError> {
        let Some(shape) = self.traced else {
            return Ok(Vec::new());
        };
        let data = crate::gpu::read_buffers(
            ctx,
            &[
                (&self.lengths, shape.seeds as u64 * 4),
                (&self.points, Self::bytes(shape)),
            ],
        )
        .map_err(crate::gpu::GpuError::from)?;
        let lengths: &[u32] = bytemuck::cast_slice(&data[0]);
        let points: &[StreamVertex] = bytemuck::cast_slice(&data[1]);
        Ok(lengths
            .iter()
            .enumerate()
            .map(|(s, &n)| {
                let base = s * shape.max_points as usize;
                points[base..base + (n as usize).min(shape.max_points as usize)].to_vec()
            })
            .collect())
    }
}

/// The WGSL prelude of the feather passes: the solver's constants (the trace reads its
/// buffers) and the feathers' own; the draw adds its flags (`render::feathers`). The shaders
/// declare none of these.
pub fn wgsl_constants() -> Vec<crate::gpu::Constant> {
    use crate::gpu::Constant;
    crate::sim::gpu_types::WGSL_CONSTANTS
        .iter()
        .copied()
        .chain([
            Constant::u32("FEATHER_WG", FEATHER_WG),
            Constant::u32("FLUX_ADVECTIVE", kind_index(FluxKind::Advective)),
            Constant::u32("FLUX_DIFFUSIVE_MEAN", kind_index(FluxKind::DiffusiveMean)),
            Constant::u32("FLUX_DIFFUSIVE_MAX", kind_index(FluxKind::DiffusiveMax)),
            Constant::u32("FLUX_UNIFIED_MEAN", kind_index(FluxKind::UnifiedMean)),
            Constant::u32("FLUX_UNIFIED_MAX", kind_index(FluxKind::UnifiedMax)),
            Constant::u32("BARB_EVERY", BARB_EVERY),
            Constant::u32("STEPS_PER_DISPATCH", STEPS_PER_DISPATCH),
            Constant::u32("SIDES", TUBE_SIDES),
            Constant::f32("BARB_LENGTH", super::barbs::BARB_LENGTH as f32),
            Constant::f32(
                "MAX_RELATIVE_LENGTH",
                super::barbs::MAX_RELATIVE_LENGTH as f32,
            ),
        ])
        .collect()
}
