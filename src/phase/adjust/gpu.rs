//! The adjustment passes on the GPU (`shaders/phase_adjust_propose.wgsl`, `_accept`,
//! `_apply`; CPU twin [`super::reference`]). Recorded after the SPH step (as a
//! [`StepExtension`], or by an owner's extension through [`AdjustPasses::encode`]): they read
//! state A, which the step left in the cell order of its neighbour grid, and that grid. A
//! skipped step (`StepState::stepping` = 0) dispatches nothing, so it merges nothing. The
//! particles a merge kills (w = 0) are dropped by the next step's grid build.

use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

use super::{wgsl_constants, AdjustParams, NONE};
use crate::gpu::pass::{storage_read, storage_rw, uniform};
use crate::gpu::{read_buffers, BoundKernel, GpuContext, ReadbackError, Shader, ShaderError};
use crate::sim::gpu::grid::NeighbourGrid;
use crate::sim::gpu::{GpuSolver, StepExtension};

/// The passes' uniform (keep in sync with `AdjustParams` in
/// `shaders/common/phase_adjust.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct AdjustParamsGpu {
    pub grid_origin: [f32; 3],
    pub h: f32,
    pub grid_dims: [u32; 3],
    pub cell_count: u32,
    /// Neighbour radius [m] (≤ h).
    pub radius: f32,
    pub threshold: f32,
    pub enabled: u32,
    pub _pad: u32,
}

impl AdjustParamsGpu {
    pub fn new(grid: &NeighbourGrid, spacing: f32, params: &AdjustParams) -> Self {
        Self {
            grid_origin: grid.origin.to_array(),
            h: grid.h,
            grid_dims: grid.dims.to_array(),
            cell_count: grid.cell_count,
            radius: params.radius(spacing, grid.h),
            threshold: params.redistribute_threshold as f32,
            enabled: params.enabled as u32,
            _pad: 0,
        }
    }
}

/// The buffers the passes bind: the particles (state A order = the grid's slot order) and
/// the grid.
pub struct AdjustSources<'a> {
    /// The SPH `StepState` (the `stepping` flag).
    pub state: &'a wgpu::Buffer,
    /// The live particle count in the first word.
    pub live: &'a wgpu::Buffer,
    /// cells[c] = end of cell c in the particles' order.
    pub cells: &'a wgpu::Buffer,
    /// `vec4<f32>` position, mass weight.
    pub position: &'a wgpu::Buffer,
    /// `vec4<f32>` velocity, material bits.
    pub velocity: &'a wgpu::Buffer,
    /// `f32`.
    pub temperature: &'a wgpu::Buffer,
    /// `f32`.
    pub concentration: &'a wgpu::Buffer,
    pub grid: NeighbourGrid,
    /// Particle spacing s.
    pub spacing: f32,
    /// Particles the buffers hold.
    pub capacity: u32,
}

impl<'a> AdjustSources<'a> {
    /// `solver`'s state A and neighbour grid.
    pub fn of_solver(solver: &'a GpuSolver) -> Self {
        let c = solver.coupling_sources();
        let a = &solver.particles;
        let dims = c.grid_dims;
        Self {
            state: c.state,
            live: &a.live,
            cells: c.cells,
            position: &a.position,
            velocity: &a.velocity,
            temperature: &a.temperature,
            concentration: &a.concentration,
            grid: NeighbourGrid {
                origin: c.grid_origin,
                h: c.h,
                dims,
                cell_count: dims.x * dims.y * dims.z,
            },
            spacing: c.spacing,
            capacity: a.capacity,
        }
    }
}

/// The three passes and their scratch (3 words per particle).
pub struct AdjustPasses {
    plan: BoundKernel,
    clear: BoundKernel,
    propose: BoundKernel,
    accept: BoundKernel,
    apply: BoundKernel,
    uniform: wgpu::Buffer,
    args: wgpu::Buffer,
    /// Per particle: the partner of its accepted operation ([`NONE`]: none).
    accepted: wgpu::Buffer,
    grid: NeighbourGrid,
    spacing: f32,
}

impl AdjustPasses {
    pub fn new(
        ctx: &GpuContext,
        s: &AdjustSources,
        params: &AdjustParams,
    ) -> Result<Self, ShaderError> {
        let device = &ctx.device;
        let gpu = AdjustParamsGpu::new(&s.grid, s.spacing, params);
        let uniform_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("adjust params"),
            contents: bytemuck::bytes_of(&gpu),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        });
        let args = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("adjust args"),
            contents: &[0u8; 16],
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::INDIRECT,
        });
        let per_particle = |label: &str| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: (s.capacity.max(1) as u64) * 4,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            })
        };
        let slot = per_particle("adjust slot");
        let proposal = per_particle("adjust proposal");
        let accepted = per_particle("adjust accepted");
        let constants = wgsl_constants();
        let shader = |file: &str| Shader::new(ctx, file, &constants);
        let propose_file = shader("phase_adjust_propose.wgsl")?;
        let plan = propose_file
            .compute(
                ctx,
                "plan",
                &[
                    uniform("adjust"),
                    storage_read("step_state"),
                    storage_read("live"),
                    storage_rw("args"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("adjust", &uniform_buf),
                    ("step_state", s.state),
                    ("live", s.live),
                    ("args", &args),
                ],
            )?;
        let clear = propose_file
            .compute(
                ctx,
                "clear",
                &[
                    storage_read("live"),
                    storage_rw("slot"),
                    storage_rw("proposal"),
                ],
            )?
            .bind(
                ctx,
                &[("live", s.live), ("slot", &slot), ("proposal", &proposal)],
            )?;
        let propose = propose_file
            .compute(
                ctx,
                "propose",
                &[
                    uniform("adjust"),
                    storage_read("live"),
                    storage_read("cells"),
                    storage_read("position"),
                    storage_read("velocity"),
                    storage_rw("slot"),
                    storage_rw("proposal"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("adjust", &uniform_buf),
                    ("live", s.live),
                    ("cells", s.cells),
                    ("position", s.position),
                    ("velocity", s.velocity),
                    ("slot", &slot),
                    ("proposal", &proposal),
                ],
            )?;
        let accept = shader("phase_adjust_accept.wgsl")?
            .compute(
                ctx,
                "accept",
                &[
                    storage_read("live"),
                    storage_read("slot"),
                    storage_read("proposal"),
                    storage_rw("accepted"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("live", s.live),
                    ("slot", &slot),
                    ("proposal", &proposal),
                    ("accepted", &accepted),
                ],
            )?;
        let apply = shader("phase_adjust_apply.wgsl")?
            .compute(
                ctx,
                "apply",
                &[
                    storage_read("live"),
                    storage_read("accepted"),
                    storage_rw("position"),
                    storage_rw("velocity"),
                    storage_rw("temperature"),
                    storage_rw("concentration"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("live", s.live),
                    ("accepted", &accepted),
                    ("position", s.position),
                    ("velocity", s.velocity),
                    ("temperature", s.temperature),
                    ("concentration", s.concentration),
                ],
            )?;
        Ok(Self {
            plan,
            clear,
            propose,
            accept,
            apply,
            uniform: uniform_buf,
            args,
            accepted,
            grid: s.grid,
            spacing: s.spacing,
        })
    }

    /// The passes over `solver`'s particles and neighbour grid.
    pub fn for_solver(
        ctx: &GpuContext,
        solver: &GpuSolver,
        params: &AdjustParams,
    ) -> Result<Self, ShaderError> {
        Self::new(ctx, &AdjustSources::of_solver(solver), params)
    }

    /// Takes new parameters (from the next recorded step on).
    pub fn set_params(&self, ctx: &GpuContext, params: &AdjustParams) {
        let gpu = AdjustParamsGpu::new(&self.grid, self.spacing, params);
        ctx.queue
            .write_buffer(&self.uniform, 0, bytemuck::bytes_of(&gpu));
    }

    /// Records plan, clear, propose, accept and apply (one compute pass).
    pub fn encode(&self, encoder: &mut wgpu::CommandEncoder) {
        let mut c = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("adjust particles"),
            timestamp_writes: None,
        });
        self.plan.dispatch(&mut c, 1, 1, 1);
        for pass in [&self.clear, &self.propose, &self.accept, &self.apply] {
            pass.dispatch_indirect(&mut c, &self.args, 0);
        }
    }

    /// The partner of each of the first `n` particles' accepted operation of the last run
    /// ([`NONE`]: none; valid only when that run dispatched), for tests.
    pub fn read_partners(&self, ctx: &GpuContext, n: u32) -> Result<Vec<u32>, ReadbackError> {
        if n == 0 {
            return Ok(Vec::new());
        }
        let bytes = read_buffers(ctx, &[(&self.accepted, n as u64 * 4)])?;
        Ok(bytemuck::pod_collect_to_vec(&bytes[0]))
    }
}

/// No partner (re-exported for the readers of [`AdjustPasses::read_partners`]).
pub const NO_PARTNER: u32 = NONE;

impl StepExtension for AdjustPasses {
    fn encode_step(&self, encoder: &mut wgpu::CommandEncoder) {
        self.encode(encoder);
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}
