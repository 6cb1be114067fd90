//! Particle evaporation on the GPU (Sec. 4.4.3; Alg. 4.1 line 15; design note §2.8), the twin
//! of [`crate::phase::particles`] (f64). Two dispatches through the air step's indirect
//! arguments (a skipped step changes nothing):
//!
//! 1. [`EvapParticlesPass`] (`phase_evap_particles.wgsl`, per live particle): Ê_i and the new
//!    mass weight w_i (0: dead, dropped by the next neighbour-grid build);
//! 2. [`EvapCellsPass`] (`phase_evap_cells.wgsl`, per cell): ρ_c += Σ_i α_ic Ê_i / V_c, a
//!    gather over the SPH cells around it in the sorted order, with the per-cell residual.
//!
//! The per-particle dispatch is sized for `capacity` particles (threads past the live count
//! return at once).

use bytemuck::{Pod, Zeroable};
use glam::{UVec3, Vec3};
use wgpu::util::DeviceExt;

use super::texels::PhaseParamsGpu;
use super::PHASE_WORKGROUP;
use crate::air::gpu::AirBuffers;
use crate::air::gpu_types::args;
use crate::gpu::pass::{storage_read, storage_rw, uniform};
use crate::gpu::{BoundKernel, GpuContext, Shader, ShaderError};
use crate::phase::PhaseParams;

/// `PhaseSphGrid` of `shaders/common/phase.wgsl` (uniform).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct PhaseSphGridGpu {
    pub origin: [f32; 3],
    pub h: f32,
    pub dims: [u32; 3],
    pub _pad0: u32,
}

/// The particle buffers the evaporation reads and writes (the solver's sorted state, or a
/// test's).
pub struct EvapSources<'a> {
    /// cells[c] = end of SPH cell c in the sorted order.
    pub cells: &'a wgpu::Buffer,
    /// `vec4<f32>` position and mass weight, sorted order; w updated in place.
    pub position: &'a wgpu::Buffer,
    /// `vec4<f32>` velocity (material bits in w), sorted order.
    pub velocity: &'a wgpu::Buffer,
    /// `vec4<f32>` (ρ, p, q, A) per particle (A: Eq. 3.18, uncalibrated).
    pub fields: &'a wgpu::Buffer,
    /// `f32` T_i per particle.
    pub temperature: &'a wgpu::Buffer,
    /// The live particle count in the first word.
    pub live: &'a wgpu::Buffer,
    pub grid_origin: Vec3,
    pub h: f32,
    pub grid_dims: UVec3,
    /// Particles the buffers hold room for (sizes the per-particle dispatch).
    pub capacity: u32,
    /// m0 = ρ0 v [kg].
    pub particle_mass: f64,
    /// 1 / c_A.
    pub area_scale: f64,
}

/// Step 1: Ê_i and w_i per particle.
pub struct EvapParticlesPass {
    kernel: BoundKernel,
    slot: u64,
}

/// Step 2: the cells gather.
pub struct EvapCellsPass {
    kernel: BoundKernel,
}

/// The two passes and their buffers.
pub struct ParticleEvaporation {
    pub particles: EvapParticlesPass,
    pub cells: EvapCellsPass,
    pub params: wgpu::Buffer,
    pub sph_grid: wgpu::Buffer,
    /// `f32` Ê_i per particle [kg] (this step's).
    pub evaporated: wgpu::Buffer,
}

impl ParticleEvaporation {
    /// The passes for `air` and `sources`; `residual` is the per-cell vapour residual the
    /// cell update shares with the texel exchange (`TexelExchangeBuffers::vapour_residual`).
    pub fn new(
        ctx: &GpuContext,
        air: &AirBuffers,
        sources: &EvapSources,
        residual: &wgpu::Buffer,
        params: &PhaseParams,
    ) -> Result<Self, ShaderError> {
        let device = &ctx.device;
        let mut gpu = PhaseParamsGpu::new(params, air.grid.cell_volume(), 0, sources.particle_mass);
        gpu.area_scale = sources.area_scale as f32;
        let params_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("phase evaporation params"),
            contents: bytemuck::bytes_of(&gpu),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        });
        let sph = PhaseSphGridGpu {
            origin: sources.grid_origin.to_array(),
            h: sources.h,
            dims: sources.grid_dims.to_array(),
            _pad0: 0,
        };
        let sph_grid = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("phase sph grid"),
            contents: bytemuck::bytes_of(&sph),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let evaporated = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("phase evaporated"),
            size: (sources.capacity as u64 * 4).max(16),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let constants = crate::phase::wgsl_constants();
        let kernel = Shader::new(ctx, "phase_evap_particles.wgsl", &constants)?
            .compute(
                ctx,
                "evap_particles",
                &[
                    uniform("air_grid"),
                    uniform("phase"),
                    storage_read("dt"),
                    storage_read("air_temperature"),
                    storage_read("air_vapour"),
                    storage_read("air_velocity_x"),
                    storage_read("air_velocity_y"),
                    storage_read("air_velocity_z"),
                    storage_rw("position"),
                    storage_read("velocity"),
                    storage_read("fields"),
                    storage_read("temperature"),
                    storage_read("live"),
                    storage_rw("evaporated"),
                    storage_read("air_kind"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("air_grid", &air.grid_uniform),
                    ("phase", &params_buf),
                    ("dt", &air.dt),
                    ("air_temperature", &air.temperature),
                    ("air_vapour", &air.vapour),
                    ("air_velocity_x", &air.velocity[0]),
                    ("air_velocity_y", &air.velocity[1]),
                    ("air_velocity_z", &air.velocity[2]),
                    ("position", sources.position),
                    ("velocity", sources.velocity),
                    ("fields", sources.fields),
                    ("temperature", sources.temperature),
                    ("live", sources.live),
                    ("evaporated", &evaporated),
                    ("air_kind", &air.kind),
                ],
            )?;
        let slot = air.dispatch_slot_for(ctx, sources.capacity, PHASE_WORKGROUP);
        let particles = EvapParticlesPass { kernel, slot };
        let kernel = Shader::new(ctx, "phase_evap_cells.wgsl", &constants)?
            .compute(
                ctx,
                "evap_cells",
                &[
                    uniform("air_grid"),
                    uniform("phase"),
                    uniform("sph"),
                    storage_rw("air_vapour"),
                    storage_rw("vapour_residual"),
                    storage_read("cells"),
                    storage_read("position"),
                    storage_read("live"),
                    storage_read("evaporated"),
                    storage_read("air_kind"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("air_grid", &air.grid_uniform),
                    ("phase", &params_buf),
                    ("sph", &sph_grid),
                    ("air_vapour", &air.vapour),
                    ("vapour_residual", residual),
                    ("cells", sources.cells),
                    ("position", sources.position),
                    ("live", sources.live),
                    ("evaporated", &evaporated),
                    ("air_kind", &air.kind),
                ],
            )?;
        Ok(ParticleEvaporation {
            particles,
            cells: EvapCellsPass { kernel },
            params: params_buf,
            sph_grid,
            evaporated,
        })
    }

    /// Records one evaporation step with the air step's Δτ (before Alg. 4.2, Alg. 4.1 l. 15).
    pub fn encode(&self, air: &AirBuffers, c: &mut wgpu::ComputePass<'_>) {
        air.dispatch(c, &self.particles.kernel, self.particles.slot);
        air.dispatch(c, &self.cells.kernel, args::CELLS);
    }
}
