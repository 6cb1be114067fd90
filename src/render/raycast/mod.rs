//! Volume ray casting straight from the particles (dissertation ch. 5): a sparse perspective
//! grid built on the GPU every frame (Sec. 5.5.1), the sampling error analysis and the greedy
//! choice of sampling levels per ray bundle (Sec. 5.3–5.4, Alg. 5.1), and thread-coherent ray
//! casting of the bundles through the grid (Alg. 5.2) with merged cells and super-pixels,
//! composited over the frame.
//!
//! The stages, in order, each a pass struct that owns its kernels and is built with named
//! bindings (one WGSL file each):
//! - [`grid`]: raycast_prepare (clear, view-space particles, depth range), raycast_frame (near,
//!   far, M_z), raycast_grid count, raycast_scan, raycast_grid scatter, raycast_compact
//!   (non-empty cells, with raycast_scan);
//! - [`analysis`]: raycast_analyse, the error bounds of every non-empty cell (Sec. 5.3–5.4);
//! - [`greedy`]: raycast_greedy, the cell choice per bundle (Alg. 5.1 lines 14–16);
//! - [`march`]: raycast_march (Alg. 5.2);
//! - [`composite`]: raycast_composite, the image over the frame.
//!
//! [`params`] derives the per-frame parameters on the CPU (a pure function);
//! [`crate::render::transfer`] holds the transfer function. The per-particle passes follow the
//! live particle count on the GPU (`ParticleBuffers::live`, indirect dispatch). CPU twins:
//! [`reference`] (full rate, brute force) and [`adaptive`] (the adaptive frame, running the CPU
//! halves of [`analysis`], [`greedy`] and [`march`]).

pub mod adaptive;
mod analysis;
mod composite;
pub use composite::EMISSION_OVER_TRANSMITTANCE;
pub mod gpu_types;
mod greedy;
mod grid;
mod march;
pub mod params;
pub mod reference;

use self::analysis::AnalysisPass;
use self::composite::CompositePipeline;
use self::gpu_types::{
    FrameCounters, FrameInfo, MarchParams, RaycastParams, RC_ANALYSIS_OVER_BUDGET,
    RC_GRID_OVER_BUDGET, RC_MARCH_FLAGS, RC_MARCH_MAX_DISPATCHES, RC_MARCH_NEED_SPILL,
    RC_MARCH_OVER_BUDGET, RC_MARCH_SPILL,
};
use self::greedy::GreedyPass;
use self::grid::{storage, GridBuffers, GridPass};
use self::march::{MarchInputs, MarchPass, MarchState};
use crate::camera::Camera;
use crate::gpu::pass::BindGroups;
use crate::gpu::{read_buffer, GpuContext, GpuError, GpuTimer, ShaderError};
use crate::render::transfer::{ColorMap, TransferBounds};
use crate::settings::RenderSettings;
use crate::sim::ParticleBuffers;

pub use self::march::{error_heat, loop_budget, SOFTWARE_LOOP_BUDGET};
pub use self::params::{raycast_params, support_radius, surface_full_sum};
pub use crate::render::transfer::{transfer_table, value_range, TF_SIZE};

/// Kernel sum Σ V_j (1 − r²/h²)³ below which a sample counts as outside the fluid
/// (`RC_MIN_COVERAGE` in WGSL): without it the corrected-SPH quotient jumps from nothing to a
/// full sample at the very edge of a lone particle's support, where f32 and f64 round
/// differently.
pub const MIN_COVERAGE: f64 = 1e-3;

/// Sizes that decide the buffers and pipelines; a change rebuilds them.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Layout {
    size: (u32, u32),
    bundle: u32,
    samples: u32,
    max_depth_cells: u32,
    particle_capacity: u32,
    pair_capacity: u32,
    /// Non-empty cells the error analysis has room for (the rest are rendered at full rate).
    cell_capacity: u32,
    /// The march's state between dispatches.
    march: MarchState,
}

impl Layout {
    /// Cells of the dense index range the grid buffers hold (M_x · M_y · max M_z).
    fn cells(&self) -> u64 {
        let (w, h) = self.size;
        w.div_ceil(self.bundle) as u64
            * h.div_ceil(self.bundle) as u64
            * self.max_depth_cells as u64
    }
}

/// The passes of one layout, bound to their buffers.
struct Stages {
    layout: Layout,
    /// The particle, fields and clip buffers the bind groups point at.
    positions: wgpu::Buffer,
    live: wgpu::Buffer,
    fields: wgpu::Buffer,
    clip: wgpu::Buffer,
    grid_buffers: GridBuffers,
    grid: GridPass,
    analysis: AnalysisPass,
    greedy: GreedyPass,
    march: MarchPass,
    composite: BindGroups,
}

impl Stages {
    /// GPU memory of the grid, pair list, analysis and image (bytes).
    fn bytes(&self) -> u64 {
        self.grid_buffers
            .all()
            .iter()
            .map(|b| b.size())
            .sum::<u64>()
            + self.analysis.bytes()
            + self.greedy.cell_choice.size()
            + self.march.bytes()
    }
}

/// Owns the ray caster's pipelines and buffers.
pub struct VolumeRenderer {
    params: wgpu::Buffer,
    /// [`MarchParams`], read by the march and the analysis.
    march_params: wgpu::Buffer,
    transfer: wgpu::Buffer,
    /// Bounds of colour and κ over every value interval (the 2-D table of Sec. 5.3.1).
    transfer_bounds: wgpu::Buffer,
    transfer_key: Option<(String, Vec<[f32; 2]>, u32)>,
    /// All-interior fields for frames without any.
    no_fields: wgpu::Buffer,
    /// Clip buffer of frames without stream feathers (never read: RC_CLIP is off).
    no_clip: wgpu::Buffer,
    cell_capacity: u32,
    composite: CompositePipeline,
    stages: Option<Stages>,
    pair_capacity: u32,
    last_params: RaycastParams,
    /// A frame was prepared since the last overflow check.
    unchecked: bool,
    /// Loop iterations per march dispatch and invocation ([`loop_budget`]), the
    /// dispatches a frame records (grown like the pair list when a frame needs more), and
    /// whether cells too dense for one dispatch are read in chunks (the spill buffer).
    loop_budget: u32,
    march_dispatches: u32,
    march_spill: bool,
    /// Some frame had cells too dense for the error analysis within the loop budget (they
    /// were rendered at full rate).
    analysis_over_budget: bool,
}

/// The compiled-in ray-casting passes compose and bind: anything else is a defect of this
/// module, not of the input.
fn built<T>(pass: Result<T, ShaderError>) -> T {
    pass.unwrap_or_else(|e| panic!("volume renderer passes: {e}"))
}

impl VolumeRenderer {
    pub fn new(
        ctx: &GpuContext,
        color_format: wgpu::TextureFormat,
        depth_format: wgpu::TextureFormat,
    ) -> Self {
        let params = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("raycast params"),
            size: std::mem::size_of::<RaycastParams>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let march_params = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("raycast march params"),
            size: std::mem::size_of::<MarchParams>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let transfer = storage(ctx, "raycast transfer function", TF_SIZE as u64 * 16);
        let transfer_bounds = storage(
            ctx,
            "raycast transfer-function bounds",
            (TF_SIZE * TF_SIZE) as u64 * 32,
        );
        let no_fields = storage(ctx, "raycast no fields", 16);
        let no_clip = storage(ctx, "raycast no clip", 16);
        ctx.queue.write_buffer(
            &no_fields,
            0,
            bytemuck::cast_slice(&[1000.0f32, 0.0, -1.0, 0.0]),
        );
        Self {
            params,
            march_params,
            transfer,
            transfer_bounds,
            transfer_key: None,
            no_fields,
            no_clip,
            cell_capacity: 1 << 14,
            composite: built(CompositePipeline::new(ctx, color_format, depth_format)),
            stages: None,
            pair_capacity: 1 << 16,
            last_params: RaycastParams::default(),
            unchecked: false,
            loop_budget: loop_budget(ctx),
            march_dispatches: 1,
            march_spill: false,
            analysis_over_budget: false,
        }
    }

    /// Bounded degradations so far, for the log and run.json: cells the error analysis could
    /// not bound within the software GPU's loop limit, rendered at full rate.
    pub fn warnings(&self) -> Vec<crate::settings::Warning> {
        let mut warnings = Vec::new();
        if self.analysis_over_budget {
            warnings.push(crate::settings::Warning::new(
                "render.volume.error_tolerance",
                "some depth cells hold too many particles for the error analysis within this \
                 software GPU's loop limit (65 535 iterations per shader invocation) and are \
                 rendered at full rate (exact, slower); lower render.volume.bundle or \
                 render.volume.samples_per_cell to adapt them",
            ));
        }
        warnings
    }

    /// Sets the march's loop budget per dispatch and invocation (a debug knob for tests:
    /// `u32::MAX` is the single-dispatch march, which llvmpipe silently truncates on dense
    /// bundles; the default is [`loop_budget`]).
    pub fn with_loop_budget(mut self, iterations: u32) -> Self {
        self.loop_budget = iterations.max(1);
        self
    }

    /// Dispatches the march records per frame (1 where one dispatch stays within the loop
    /// budget; tests and `bench raycast`).
    pub fn march_dispatches(&self) -> u32 {
        self.march_dispatches
    }

    /// Starts with room for `pairs` particle–cell pairs (tests of the growth path).
    pub fn with_pair_capacity(mut self, pairs: u32) -> Self {
        self.pair_capacity = pairs.max(1);
        self
    }

    /// GPU memory of the grid, pair list and image (bytes), 0 before the first frame.
    pub fn gpu_bytes(&self) -> u64 {
        self.stages.as_ref().map_or(0, Stages::bytes)
    }

    /// The parameters of the last prepared frame.
    pub fn last_params(&self) -> &RaycastParams {
        &self.last_params
    }

    fn build(
        &self,
        ctx: &GpuContext,
        layout: Layout,
        particles: &ParticleBuffers,
        fields: &wgpu::Buffer,
        clip: &wgpu::Buffer,
    ) -> Result<Stages, ShaderError> {
        let constants = gpu_types::wgsl_constants(layout.bundle, layout.samples);
        let grid_buffers = GridBuffers::new(
            ctx,
            layout.cells(),
            layout.particle_capacity as u64,
            layout.pair_capacity,
        );
        let grid = GridPass::new(
            ctx,
            &constants,
            &self.params,
            &self.march_params,
            particles,
            fields,
            &grid_buffers,
        )?;
        let analysis = AnalysisPass::new(
            ctx,
            &constants,
            layout.samples,
            layout.cell_capacity,
            (&self.params, &self.march_params),
            &grid_buffers,
            &self.transfer_bounds,
            fields,
        )?;
        let greedy = GreedyPass::new(
            ctx,
            &constants,
            layout.cell_capacity,
            &self.params,
            &grid_buffers,
            &analysis,
        )?;
        let march = MarchPass::new(
            ctx,
            &constants,
            layout.size,
            &MarchInputs {
                params: &self.params,
                march_params: &self.march_params,
                transfer: &self.transfer,
                clip,
                bundle: layout.bundle,
                samples: layout.samples,
                state: layout.march,
            },
            &grid_buffers,
            &analysis,
            &greedy,
        )?;
        let composite = self.composite.bind(ctx, &self.params, &march.image)?;
        Ok(Stages {
            layout,
            positions: particles.position.clone(),
            live: particles.live.clone(),
            fields: fields.clone(),
            clip: clip.clone(),
            grid_buffers,
            grid,
            analysis,
            greedy,
            march,
            composite,
        })
    }

    /// Uploads the transfer function and its bounds table when the colour map, the opacity
    /// curve or the absorption changed.
    fn update_transfer(&mut self, ctx: &GpuContext, settings: &RenderSettings) {
        let v = &settings.volume;
        let key = (
            settings.colormap.clone(),
            v.opacity.clone(),
            v.absorption.to_bits(),
        );
        if self.transfer_key.as_ref() == Some(&key) {
            return;
        }
        match ColorMap::resolve(&settings.colormap) {
            Ok(map) => {
                let table = transfer_table(&map, v);
                ctx.queue
                    .write_buffer(&self.transfer, 0, bytemuck::cast_slice(&table));
                let bounds = TransferBounds::new(&table, v.absorption);
                ctx.queue.write_buffer(
                    &self.transfer_bounds,
                    0,
                    bytemuck::cast_slice(bounds.entries()),
                );
            }
            Err(e) => log::warn!("colour map: {e}"),
        }
        self.transfer_key = Some(key);
    }

    /// Records the grid and ray-casting passes of one frame into `encoder`.
    #[allow(clippy::too_many_arguments)]
    pub fn prepare(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        timer: &mut GpuTimer,
        camera: &Camera,
        size: (u32, u32),
        settings: &RenderSettings,
        particles: &ParticleBuffers,
        fields: Option<&wgpu::Buffer>,
        h: f32,
        clip: Option<&wgpu::Buffer>,
    ) {
        self.update_transfer(ctx, settings);
        let v = &settings.volume;
        let fields = fields.unwrap_or(&self.no_fields).clone();
        let clip_on = clip.is_some();
        let clip = clip.unwrap_or(&self.no_clip).clone();
        let range = particles.range(settings.color_by);
        let range = value_range(settings, [range.min, range.max]);
        let mut params = raycast_params(camera, size, settings, h, range, self.pair_capacity);
        if clip_on {
            params.flags |= gpu_types::RC_CLIP;
        }
        let layout = Layout {
            size: (params.size[0], params.size[1]),
            bundle: v.bundle,
            samples: v.samples_per_cell,
            max_depth_cells: params.max_depth_cells,
            particle_capacity: particles.capacity,
            pair_capacity: self.pair_capacity,
            cell_capacity: self.cell_capacity,
            march: MarchState {
                casts: if params.error_tolerance > 0.0
                    && params.flags & gpu_types::RC_DIAGNOSTIC_ERROR != 0
                {
                    2
                } else {
                    1
                },
                rays: self.loop_budget != u32::MAX,
                spill: self.march_spill && self.loop_budget != u32::MAX,
            },
        };
        if self.stages.as_ref().is_none_or(|s| {
            s.layout != layout
                || s.positions != particles.position
                || s.live != particles.live
                || s.fields != fields
                || s.clip != clip
        }) {
            self.stages = Some(built(self.build(ctx, layout, particles, &fields, &clip)));
        }
        ctx.queue
            .write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
        self.last_params = params;
        self.unchecked = true;
        let s = self.stages.as_ref().expect("built above");
        let march = MarchParams {
            budget: self.loop_budget,
            dispatches: if self.loop_budget == u32::MAX {
                1
            } else {
                self.march_dispatches
            },
            flags: if layout.march.spill {
                RC_MARCH_SPILL
            } else {
                0
            },
            _pad: 0,
        };
        ctx.queue
            .write_buffer(&self.march_params, 0, bytemuck::bytes_of(&march));
        // Every bundle starts at its first cell.
        encoder.clear_buffer(&s.march.bundle_state, 0, None);
        {
            let mut c = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("volume grid"),
                timestamp_writes: timer.compute_pass_writes("volume grid"),
            });
            let cells = params.bundles[0] * params.bundles[1] * params.max_depth_cells;
            s.grid.encode(&mut c, cells);
        }
        if params.error_tolerance > 0.0 {
            let mut c = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("volume adapt"),
                timestamp_writes: timer.compute_pass_writes("volume adapt"),
            });
            s.analysis.encode(&mut c);
            s.greedy.encode(&mut c, &params);
        }
        let mut c = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("volume march"),
            timestamp_writes: timer.compute_pass_writes("volume march"),
        });
        s.march.encode(&mut c, &params, &march);
    }

    /// Composites the last ray-cast image into `pass`.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>) {
        if let Some(s) = &self.stages {
            self.composite.draw(pass, &s.composite);
        }
    }

    /// After a submitted frame: whether the pair list (the frame lacked particles) or the
    /// analysis buffers (some cells fell back to full rate) were too small. If so they have
    /// been grown and the frame should be rendered again.
    pub fn grow_if_needed(&mut self, ctx: &GpuContext) -> Result<bool, GpuError> {
        if self.stages.is_none() || !std::mem::take(&mut self.unchecked) {
            return Ok(false);
        }
        let counters = self.read_counters(ctx)?;
        self.grow_for(ctx, &counters)
    }

    /// The counters buffer of the last frame (32 bytes of [`FrameCounters`]), for an
    /// asynchronous readback; none before the first volume frame.
    pub fn counters_buffer(&self) -> Option<&wgpu::Buffer> {
        self.stages.as_ref().map(|s| &s.grid_buffers.counters)
    }

    /// [`Self::grow_if_needed`] on counters read back some frames later (the window, which
    /// never waits for the GPU): the frames in between may miss particles or run at full rate.
    pub fn grow_for(
        &mut self,
        ctx: &GpuContext,
        counters: &FrameCounters,
    ) -> Result<bool, GpuError> {
        let Some(s) = &self.stages else {
            return Ok(false);
        };
        // Cells beyond the analysis capacity were drawn at full rate (correct, slower): make
        // room, and render the frame again so that it does not depend on the frames before.
        let cells = counters.non_empty_cells;
        let mut grew = false;
        // Cells beyond what a binding holds of their bounds stay at full rate.
        let most_cells = analysis::most_cells(ctx, s.layout.samples);
        if self.last_params.error_tolerance > 0.0
            && cells > self.cell_capacity
            && self.cell_capacity < most_cells
        {
            self.cell_capacity = (cells + cells / 4).min(most_cells);
            grew = true;
        }
        grew |= self.grow_march(counters)?;
        if counters.pairs <= self.pair_capacity {
            return Ok(grew);
        }
        let limits = ctx.device.limits();
        let allowed = (limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size)
            / 4)
        .min(u32::MAX as u64) as u32;
        if counters.pairs > allowed {
            return Err(GpuError::Runtime(format!(
                "the volume renderer needs {} particle–cell pairs but this adapter binds at most {allowed}: \
                 lower output.width/height, raise render.volume.bundle or use fewer particles",
                counters.pairs
            )));
        }
        self.pair_capacity = (counters.pairs + counters.pairs / 4).min(allowed);
        Ok(true)
    }

    /// More march dispatches (or the spill buffer) where the last frame left bundles
    /// unfinished; an error where a single chunk of a cell exceeds the loop budget, which no
    /// split can fix (the image would be silently truncated).
    fn grow_march(&mut self, counters: &FrameCounters) -> Result<bool, GpuError> {
        if counters.march_unfinished & RC_GRID_OVER_BUDGET != 0 {
            return Err(GpuError::Runtime(format!(
                "a particle's support covers more cells of the volume grid than this software \
                 GPU's loop limit lets one shader invocation visit (65 535 iterations; the \
                 particle is very close to the camera): move camera.eye (or the orbit) away \
                 from the fluid or raise render.volume.bundle (budget {} iterations)",
                self.loop_budget
            )));
        }
        if counters.march_unfinished & RC_MARCH_OVER_BUDGET != 0 {
            return Err(GpuError::Runtime(format!(
                "the volume renderer's march cannot stay within this software GPU's loop limit \
                 (65 535 iterations per shader invocation): a single depth cell holds too many \
                 particles; lower render.volume.bundle or render.volume.samples_per_cell, or \
                 raise output.width/height (budget {} iterations per dispatch)",
                self.loop_budget
            )));
        }
        if counters.march_unfinished & RC_ANALYSIS_OVER_BUDGET != 0 && !self.analysis_over_budget {
            self.analysis_over_budget = true;
            for w in self.warnings() {
                log::warn!("{w}");
            }
        }
        let mut grew = false;
        if counters.march_unfinished & RC_MARCH_NEED_SPILL != 0 && !self.march_spill {
            self.march_spill = true;
            grew = true;
        }
        let unfinished = counters.march_unfinished & !RC_MARCH_FLAGS;
        if unfinished > 0 {
            // Room to read cells in chunks packs the dispatches full.
            if !self.march_spill {
                self.march_spill = true;
                grew = true;
            }
            let wanted = counters.march_dispatches;
            let d = self.march_dispatches;
            let next = wanted.max(d + 1).min(RC_MARCH_MAX_DISPATCHES);
            if next > d {
                log::debug!(
                    "volume march: {unfinished} bundles unfinished after {d} dispatches, now {next}"
                );
                self.march_dispatches = next;
                grew = true;
            } else if !grew {
                return Err(GpuError::Runtime(format!(
                    "the volume renderer's march needs more than {RC_MARCH_MAX_DISPATCHES} \
                     dispatches on this software GPU; lower render.volume.bundle or the \
                     particle count"
                )));
            }
        }
        Ok(grew)
    }

    /// The last frame's counters (pairs, samples, particle reads), after it was submitted.
    pub fn read_counters(&self, ctx: &GpuContext) -> Result<FrameCounters, GpuError> {
        let Some(s) = &self.stages else {
            return Ok(FrameCounters::default());
        };
        Ok(bytemuck::pod_read_unaligned(&read_buffer(
            ctx,
            &s.grid_buffers.counters,
            32,
        )?))
    }

    /// Non-empty cells of the last frame.
    pub fn read_non_empty_cells(&self, ctx: &GpuContext) -> Result<u32, GpuError> {
        Ok(self.read_counters(ctx)?.non_empty_cells)
    }

    /// The greedy pass's choice per non-empty cell (a level, or `RC_SUPER_PIXEL`), in compact
    /// order (tests, statistics).
    pub fn read_choices(&self, ctx: &GpuContext) -> Result<Vec<u32>, GpuError> {
        let Some(s) = &self.stages else {
            return Ok(Vec::new());
        };
        let n = self.read_non_empty_cells(ctx)?.min(s.layout.cell_capacity);
        Ok(bytemuck::pod_collect_to_vec(&read_buffer(
            ctx,
            &s.greedy.cell_choice,
            n as u64 * 4,
        )?))
    }

    /// The error analysis's bounds of the first `cells` analysed cells: per cell and level,
    /// (lo rgb, T lo) and (hi rgb, T hi) (tests).
    pub fn read_cell_bounds(
        &self,
        ctx: &GpuContext,
        cells: u32,
    ) -> Result<Vec<[f32; 4]>, GpuError> {
        let Some(s) = &self.stages else {
            return Ok(Vec::new());
        };
        let levels = analysis::levels(s.layout.samples) as u64;
        let n = cells.min(s.layout.cell_capacity) as u64 * levels * 2;
        Ok(bytemuck::pod_collect_to_vec(&read_buffer(
            ctx,
            &s.analysis.cell_bounds,
            n * 16,
        )?))
    }

    /// The last frame's (I.rgb, T) per pixel and its frame info (tests).
    pub fn read_image(&self, ctx: &GpuContext) -> Result<(FrameInfo, Vec<[f32; 4]>), GpuError> {
        let Some(s) = &self.stages else {
            return Ok((FrameInfo::default(), Vec::new()));
        };
        let info: FrameInfo =
            bytemuck::pod_read_unaligned(&read_buffer(ctx, &s.grid_buffers.frame, 32)?);
        let n = s.layout.size.0 as u64 * s.layout.size.1 as u64;
        let image = bytemuck::pod_collect_to_vec(&read_buffer(ctx, &s.march.image, n * 16)?);
        Ok((info, image))
    }
}
