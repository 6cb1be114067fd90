//! Alg. 4.2 on the GPU (Sec. 4.4.2; Alg. 4.1 line 16; design note §2.7), the twin of
//! [`crate::phase::exchange`] (f64). Four dispatches, all gathers (no float atomics,
//! deterministic), each through the air step's indirect arguments so that a skipped step
//! changes nothing:
//!
//! 1. [`TexelEstimatePass`] (`phase_texel_estimate.wgsl`, per texel): (Ê_t, Ĉ_t);
//! 2. [`TexelCellBalancePass`] (`phase_texel_cell_balance.wgsl`, per cell): w^cond_c;
//! 3. [`TexelUpdatePass`] (`phase_texel_update.wgsl`, per texel): m_t;
//! 4. [`TexelCellUpdatePass`] (`phase_texel_cell_update.wgsl`, per cell): the air's ρ_c, with
//!    the per-cell f32 residual (module doc of the WGSL file, figures in `docs/phase.md`).
//!
//! The texels' stencils (8 (cell, α) each) and the static cell → texel list (CSR) are built
//! on the CPU from the texel positions and the static solid cells
//! ([`crate::phase::exchange::texel_stencils_in_air`],
//! [`crate::phase::exchange::cell_texels`]) with the same f32 weights on both sides, so every
//! pair's transfer is the same number for its texel and its cell.

use bytemuck::{Pod, Zeroable};
use glam::DVec3;
use wgpu::util::DeviceExt;

use super::PHASE_WORKGROUP;
use crate::air::gpu::AirBuffers;
use crate::air::gpu_types::args;
use crate::gpu::pass::{storage_read, storage_rw, uniform};
use crate::gpu::{BoundKernel, GpuContext, Shader, ShaderError};
use crate::phase::exchange::{cell_texels, texel_stencils_in_air, CellStencil, CellTexels};
use crate::phase::PhaseParams;

/// `PhaseParams` of `shaders/common/phase.wgsl` (uniform).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct PhaseParamsGpu {
    pub a: f32,
    pub b: f32,
    pub cell_volume: f32,
    pub min_weight: f32,
    pub texel_count: u32,
    /// 1: the cell update keeps its rounding in a per-cell residual.
    pub compensate: u32,
    /// m0 = ρ0 v [kg] (particle evaporation).
    pub particle_mass: f32,
    /// 1 / c_A ([`crate::air::heat::area_calibration`]).
    pub area_scale: f32,
}

impl PhaseParamsGpu {
    pub fn new(p: &PhaseParams, cell_volume: f64, texel_count: u32, particle_mass: f64) -> Self {
        PhaseParamsGpu {
            a: p.a_eff() as f32,
            b: p.b_eff() as f32,
            cell_volume: cell_volume as f32,
            min_weight: p.min_weight as f32,
            texel_count,
            compensate: 1,
            particle_mass: particle_mass as f32,
            area_scale: 1.0,
        }
    }
}

/// The texel atlas's buffers the exchange reads (and `mass`, which it updates).
pub struct TexelSources<'a> {
    /// `vec4<f32>` (x, y, z, A_t) per texel.
    pub position: &'a wgpu::Buffer,
    /// `f32` m^max_t per texel [kg].
    pub max_mass: &'a wgpu::Buffer,
    /// `f32` T_t per texel [°C].
    pub temperature: &'a wgpu::Buffer,
    /// `u32` per texel: 1 = wetted recently (no condensation, A15).
    pub wetted: &'a wgpu::Buffer,
    /// `f32` m_t per texel [kg], updated in place.
    pub mass: &'a wgpu::Buffer,
    /// The texel positions on the CPU (the static stencils and cell lists are built from them).
    pub positions: &'a [DVec3],
    /// The air's static solid cells, per cell (`AirSetup::solid`; empty for none): the stencils
    /// leave them out ([`crate::phase::exchange::texel_stencils_in_air`]).
    pub solid: &'a [bool],
}

/// The exchange's own buffers: stencils, the cell → texel list and the scratch between passes.
pub struct TexelExchangeBuffers {
    pub params: wgpu::Buffer,
    /// `u32` × 8 per texel.
    pub stencil_cells: wgpu::Buffer,
    /// `f32` × 8 per texel (0 in unused slots).
    pub stencil_weights: wgpu::Buffer,
    pub cell_start: wgpu::Buffer,
    pub cell_texel: wgpu::Buffer,
    pub cell_weight: wgpu::Buffer,
    /// `vec2<f32>` (Ê_t, Ĉ_t) per texel [kg].
    pub flux: wgpu::Buffer,
    /// `f32` w^cond_c per cell.
    pub cell_factor: wgpu::Buffer,
    /// `f32` per cell: the vapour density the cell update could not add to ρ_c in f32 yet
    /// [kg/m³]; part of the cell's vapour (m_c = (ρ_c + residual) V_c).
    pub vapour_residual: wgpu::Buffer,
    /// The stencils as built (f32 weights, as f64): the CPU twin's.
    pub stencils: Vec<CellStencil>,
    pub cell_list: CellTexels,
    pub texel_count: u32,
}

/// A buffer holding `bytes`, padded to at least 16 bytes (bindings may not be empty).
pub(crate) fn init(
    ctx: &GpuContext,
    label: &str,
    bytes: &[u8],
    usage: wgpu::BufferUsages,
) -> wgpu::Buffer {
    let mut padded = bytes.to_vec();
    padded.resize(bytes.len().max(16), 0);
    ctx.device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: &padded,
            usage,
        })
}

impl TexelExchangeBuffers {
    pub fn new(
        ctx: &GpuContext,
        air: &AirBuffers,
        positions: &[DVec3],
        solid: &[bool],
        params: &PhaseParams,
    ) -> Self {
        let storage = wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_DST
            | wgpu::BufferUsages::COPY_SRC;
        let stencils: Vec<CellStencil> = texel_stencils_in_air(&air.grid, solid, positions)
            .iter()
            .map(CellStencil::rounded)
            .collect();
        let cell_list = cell_texels(air.grid.cell_count(), &stencils);
        let mut cells = Vec::with_capacity(8 * stencils.len());
        let mut weights = Vec::with_capacity(8 * stencils.len());
        for s in &stencils {
            for k in 0..8 {
                cells.push(if k < s.len { s.cells[k] } else { 0 });
                weights.push(if k < s.len { s.weights[k] as f32 } else { 0.0 });
            }
        }
        let n = positions.len() as u32;
        let gpu = PhaseParamsGpu::new(params, air.grid.cell_volume(), n, 0.0);
        let cell_bytes = air.grid.cell_count() * 4;
        TexelExchangeBuffers {
            params: init(
                ctx,
                "phase params",
                bytemuck::bytes_of(&gpu),
                wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            ),
            stencil_cells: init(
                ctx,
                "texel stencil cells",
                bytemuck::cast_slice(&cells),
                storage,
            ),
            stencil_weights: init(
                ctx,
                "texel stencil weights",
                bytemuck::cast_slice(&weights),
                storage,
            ),
            cell_start: init(
                ctx,
                "cell texel start",
                bytemuck::cast_slice(&cell_list.start),
                storage,
            ),
            cell_texel: init(
                ctx,
                "cell texel list",
                bytemuck::cast_slice(&cell_list.texel),
                storage,
            ),
            cell_weight: init(
                ctx,
                "cell texel weight",
                bytemuck::cast_slice(&cell_list.weight),
                storage,
            ),
            flux: init(ctx, "texel flux", &vec![0u8; positions.len() * 8], storage),
            cell_factor: init(
                ctx,
                "cell condensation factor",
                &vec![0u8; cell_bytes],
                storage,
            ),
            vapour_residual: init(ctx, "vapour residual", &vec![0u8; cell_bytes], storage),
            stencils,
            cell_list,
            texel_count: n,
        }
    }

    /// Replace the model's constants (a panel edit) and the compensation switch.
    pub fn write_params(
        &self,
        ctx: &GpuContext,
        grid_volume: f64,
        p: &PhaseParams,
        compensate: bool,
    ) {
        let mut gpu = PhaseParamsGpu::new(p, grid_volume, self.texel_count, 0.0);
        gpu.compensate = compensate as u32;
        ctx.queue
            .write_buffer(&self.params, 0, bytemuck::bytes_of(&gpu));
    }
}

/// Step 1: (Ê_t, Ĉ_t) per texel.
pub struct TexelEstimatePass {
    kernel: BoundKernel,
    slot: u64,
}

/// Step 2: w^cond_c per cell.
pub struct TexelCellBalancePass {
    kernel: BoundKernel,
}

/// Step 3: m_t per texel.
pub struct TexelUpdatePass {
    kernel: BoundKernel,
    slot: u64,
}

/// Step 4: ρ_c per cell (with the residual).
pub struct TexelCellUpdatePass {
    kernel: BoundKernel,
}

/// Alg. 4.2's four passes on one air grid and one texel set.
pub struct TexelExchange {
    pub buffers: TexelExchangeBuffers,
    pub estimate: TexelEstimatePass,
    pub balance: TexelCellBalancePass,
    pub update: TexelUpdatePass,
    pub cell_update: TexelCellUpdatePass,
}

impl TexelEstimatePass {
    pub fn new(
        ctx: &GpuContext,
        air: &AirBuffers,
        texels: &TexelSources,
        b: &TexelExchangeBuffers,
    ) -> Result<Self, ShaderError> {
        let kernel = Shader::new(
            ctx,
            "phase_texel_estimate.wgsl",
            &crate::phase::wgsl_constants(),
        )?
        .compute(
            ctx,
            "texel_estimate",
            &[
                uniform("air_grid"),
                uniform("phase"),
                storage_read("dt"),
                storage_read("air_temperature"),
                storage_read("air_vapour"),
                storage_read("air_velocity_x"),
                storage_read("air_velocity_y"),
                storage_read("air_velocity_z"),
                storage_read("texel_position"),
                storage_read("texel_max_mass"),
                storage_read("texel_temperature"),
                storage_read("texel_wetted"),
                storage_read("texel_mass"),
                storage_read("stencil_cells"),
                storage_read("stencil_weights"),
                storage_rw("texel_flux"),
            ],
        )?
        .bind(
            ctx,
            &[
                ("air_grid", &air.grid_uniform),
                ("phase", &b.params),
                ("dt", &air.dt),
                ("air_temperature", &air.temperature),
                ("air_vapour", &air.vapour),
                ("air_velocity_x", &air.velocity[0]),
                ("air_velocity_y", &air.velocity[1]),
                ("air_velocity_z", &air.velocity[2]),
                ("texel_position", texels.position),
                ("texel_max_mass", texels.max_mass),
                ("texel_temperature", texels.temperature),
                ("texel_wetted", texels.wetted),
                ("texel_mass", texels.mass),
                ("stencil_cells", &b.stencil_cells),
                ("stencil_weights", &b.stencil_weights),
                ("texel_flux", &b.flux),
            ],
        )?;
        let slot = air.dispatch_slot_for(ctx, b.texel_count, PHASE_WORKGROUP);
        Ok(TexelEstimatePass { kernel, slot })
    }

    pub fn encode(&self, air: &AirBuffers, c: &mut wgpu::ComputePass<'_>) {
        air.dispatch(c, &self.kernel, self.slot);
    }
}

impl TexelCellBalancePass {
    pub fn new(
        ctx: &GpuContext,
        air: &AirBuffers,
        b: &TexelExchangeBuffers,
    ) -> Result<Self, ShaderError> {
        let kernel = Shader::new(
            ctx,
            "phase_texel_cell_balance.wgsl",
            &crate::phase::wgsl_constants(),
        )?
        .compute(
            ctx,
            "texel_cell_balance",
            &[
                uniform("air_grid"),
                uniform("phase"),
                storage_read("air_vapour"),
                storage_read("vapour_residual"),
                storage_read("cell_start"),
                storage_read("cell_texel"),
                storage_read("cell_weight"),
                storage_read("texel_flux"),
                storage_rw("cell_factor"),
            ],
        )?
        .bind(
            ctx,
            &[
                ("air_grid", &air.grid_uniform),
                ("phase", &b.params),
                ("air_vapour", &air.vapour),
                ("vapour_residual", &b.vapour_residual),
                ("cell_start", &b.cell_start),
                ("cell_texel", &b.cell_texel),
                ("cell_weight", &b.cell_weight),
                ("texel_flux", &b.flux),
                ("cell_factor", &b.cell_factor),
            ],
        )?;
        Ok(TexelCellBalancePass { kernel })
    }

    pub fn encode(&self, air: &AirBuffers, c: &mut wgpu::ComputePass<'_>) {
        air.dispatch(c, &self.kernel, args::CELLS);
    }
}

impl TexelUpdatePass {
    pub fn new(
        ctx: &GpuContext,
        air: &AirBuffers,
        texels: &TexelSources,
        b: &TexelExchangeBuffers,
    ) -> Result<Self, ShaderError> {
        let kernel = Shader::new(
            ctx,
            "phase_texel_update.wgsl",
            &crate::phase::wgsl_constants(),
        )?
        .compute(
            ctx,
            "texel_update",
            &[
                uniform("phase"),
                storage_read("texel_max_mass"),
                storage_rw("texel_mass"),
                storage_read("stencil_cells"),
                storage_read("stencil_weights"),
                storage_read("texel_flux"),
                storage_read("cell_factor"),
            ],
        )?
        .bind(
            ctx,
            &[
                ("phase", &b.params),
                ("texel_max_mass", texels.max_mass),
                ("texel_mass", texels.mass),
                ("stencil_cells", &b.stencil_cells),
                ("stencil_weights", &b.stencil_weights),
                ("texel_flux", &b.flux),
                ("cell_factor", &b.cell_factor),
            ],
        )?;
        let slot = air.dispatch_slot_for(ctx, b.texel_count, PHASE_WORKGROUP);
        Ok(TexelUpdatePass { kernel, slot })
    }

    pub fn encode(&self, air: &AirBuffers, c: &mut wgpu::ComputePass<'_>) {
        air.dispatch(c, &self.kernel, self.slot);
    }
}

impl TexelCellUpdatePass {
    pub fn new(
        ctx: &GpuContext,
        air: &AirBuffers,
        b: &TexelExchangeBuffers,
    ) -> Result<Self, ShaderError> {
        let kernel = Shader::new(
            ctx,
            "phase_texel_cell_update.wgsl",
            &crate::phase::wgsl_constants(),
        )?
        .compute(
            ctx,
            "texel_cell_update",
            &[
                uniform("air_grid"),
                uniform("phase"),
                storage_rw("air_vapour"),
                storage_rw("vapour_residual"),
                storage_read("cell_start"),
                storage_read("cell_texel"),
                storage_read("cell_weight"),
                storage_read("texel_flux"),
                storage_read("cell_factor"),
            ],
        )?
        .bind(
            ctx,
            &[
                ("air_grid", &air.grid_uniform),
                ("phase", &b.params),
                ("air_vapour", &air.vapour),
                ("vapour_residual", &b.vapour_residual),
                ("cell_start", &b.cell_start),
                ("cell_texel", &b.cell_texel),
                ("cell_weight", &b.cell_weight),
                ("texel_flux", &b.flux),
                ("cell_factor", &b.cell_factor),
            ],
        )?;
        Ok(TexelCellUpdatePass { kernel })
    }

    pub fn encode(&self, air: &AirBuffers, c: &mut wgpu::ComputePass<'_>) {
        air.dispatch(c, &self.kernel, args::CELLS);
    }
}

impl TexelExchange {
    /// The passes for `air` and the atlas's `texels` (the per-texel dispatch registers an air
    /// dispatch slot).
    pub fn new(
        ctx: &GpuContext,
        air: &AirBuffers,
        texels: &TexelSources,
        params: &PhaseParams,
    ) -> Result<Self, ShaderError> {
        let buffers = TexelExchangeBuffers::new(ctx, air, texels.positions, texels.solid, params);
        Ok(TexelExchange {
            estimate: TexelEstimatePass::new(ctx, air, texels, &buffers)?,
            balance: TexelCellBalancePass::new(ctx, air, &buffers)?,
            update: TexelUpdatePass::new(ctx, air, texels, &buffers)?,
            cell_update: TexelCellUpdatePass::new(ctx, air, &buffers)?,
            buffers,
        })
    }

    /// Records one step of Alg. 4.2 with the air step's Δτ; nothing runs when the step is
    /// skipped (the air's dispatch arguments are zero).
    pub fn encode(&self, air: &AirBuffers, c: &mut wgpu::ComputePass<'_>) {
        self.estimate.encode(air, c);
        self.balance.encode(air, c);
        self.update.encode(air, c);
        self.cell_update.encode(air, c);
    }
}
