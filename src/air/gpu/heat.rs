//! Heat exchange air ↔ liquid particles on the GPU (Sec. 4.3.1, Eq. 4.7–4.9; Alg. 4.1 line 13),
//! the twin of [`crate::air::heat`] (f64). Four dispatches, recorded after the air step:
//!
//! 1. `air_heat_args`: one thread per live particle, none when the air step is skipped;
//! 2. `air_heat_cells`: per air cell, its stability bound s_c and the new T_c (gathered over the
//!    particles near it in the SPH grid's sorted order, and over the rigid particles of walls at
//!    a fixed temperature, which are thermostats; no float atomics, deterministic);
//! 3. `air_heat_particles`: per particle, the new T_i from the old T_c (state A, in place);
//!    `air_heat_rigid`: the same for the particles of dynamic solids (design note §2.3; their
//!    T_k in the solver's `boundary_thermal`, in place), only when there are some;
//! 4. `air_heat_commit`: the new T_c becomes the air's.
//!
//! Both sides evaluate the same pair flow (`heat_pair_flow` in `shaders/common/air_heat.wgsl`)
//! from the same start-of-phase temperatures, so Σ m C T over particles and cells is constant
//! up to summation rounding.

use bytemuck::{Pod, Zeroable};
use glam::{UVec3, Vec3};
use wgpu::util::DeviceExt;

use crate::air::gpu::AirBuffers;
use crate::air::gpu_types::args;
use crate::air::heat::HeatParams;
use crate::air::wgsl_constants;
use crate::gpu::pass::{storage_read, storage_rw, uniform};
use crate::gpu::{BoundKernel, Constant, GpuContext, Shader, ShaderError};
use crate::sim::gpu::CouplingSources;
use crate::sim::gpu_types::{SimParams, MAX_MATERIALS};

/// Most workgroups along x of the per-particle dispatch (then rows along y).
pub const HEAT_MAX_GROUPS: u32 = 65_535;

/// Byte offset of the dynamic solids' dispatch in the exchange's argument buffer.
const RIGID_ARGS: u64 = 16;

/// Constants of these passes (composed into every `air_*.wgsl` prelude).
pub const CONSTANTS: &[Constant] = &[
    Constant::u32("HEAT_MAX_MATERIALS", MAX_MATERIALS as u32),
    Constant::u32("HEAT_MAX_GROUPS", HEAT_MAX_GROUPS),
];

/// `HeatParams` of `shaders/common/air_heat.wgsl` (uniform).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct HeatParamsGpu {
    pub sph_origin: [f32; 3],
    pub h: f32,
    pub sph_dims: [u32; 3],
    pub material_count: u32,
    pub cell_capacity: f32,
    pub air_conductivity: f32,
    pub area_scale: f32,
    pub max_fraction: f32,
    pub boundary_origin: [f32; 3],
    pub rigid_area: f32,
    pub boundary_step: f32,
    /// 1 when rigid particles take part.
    pub rigid: u32,
    /// Boundary particles when some solid's temperature is dynamic (design note §2.3): then
    /// `boundary_rigid` holds (m_k C_k, air-facing) per particle and `air_heat_rigid` updates
    /// their T_k; 0 otherwise (thermostats only).
    pub rigid_count: u32,
    pub _pad1: u32,
    /// Per material: (ρ0 v, C, κ, 0).
    pub materials: [[f32; 4]; MAX_MATERIALS],
}

/// A liquid material as the exchange sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeatMaterial {
    /// ρ0 v: the mass of a particle of mass weight 1 [kg].
    pub mass: f64,
    /// C [J/(kg K)].
    pub heat_capacity: f64,
    /// κ [W/(m K)].
    pub conductivity: f64,
}

/// The solver's materials (`SimParams::materials`, mass ρ0 v).
pub fn solver_materials(p: &SimParams) -> Vec<HeatMaterial> {
    p.materials[..(p.material_count as usize).clamp(1, MAX_MATERIALS)]
        .iter()
        .map(|m| HeatMaterial {
            mass: m.rest_density as f64 * p.rest_volume as f64,
            heat_capacity: m.heat_capacity as f64,
            conductivity: m.heat_conductivity as f64,
        })
        .collect()
}

/// The rigid particles of walls at a fixed temperature: thermostats that exchange with the air
/// (their side is not updated; adiabatic walls have κ = 0 and so U = 0).
pub struct RigidSources<'a> {
    /// cells[c] = end of SPH cell c in the boundary's sorted order.
    pub cells: &'a wgpu::Buffer,
    /// Packed positions (`vec2<u32>`, `sim::gpu::boundary::BoundaryPacking`).
    pub packed: &'a wgpu::Buffer,
    /// (T, κ) per particle (`vec2<f32>`).
    pub thermal: &'a wgpu::Buffer,
    /// The packing's origin and step.
    pub origin: Vec3,
    pub step: f32,
    /// A of one rigid particle [m²] (see [`rigid_area`]).
    pub area: f32,
    /// Dynamic solids (design note §2.3): (m_k C_k [J/K], air-facing 1/0) per particle
    /// (`vec2<f32>`, capacity 0 for fixed walls) and the particle count; `thermal`'s T is then
    /// updated in place for them.
    pub dynamic: Option<(&'a wgpu::Buffer, u32)>,
}

/// A of a rigid particle (design note A33, A37): s² spread over the ⌈h/s⌉ sampled layers, so
/// that a flat wall whose layers all reach an air cell counts s² per column of particles.
pub fn rigid_area(spacing: f64, h: f64) -> f64 {
    spacing * spacing / (h / spacing).ceil().max(1.0)
}

/// The particle buffers the exchange reads and writes: the solver's, through
/// [`HeatSources::from_coupling`], or a test's.
pub struct HeatSources<'a> {
    /// cells[c] = end of SPH cell c in the sorted order.
    pub cells: &'a wgpu::Buffer,
    /// `vec4<f32>` position and mass weight, sorted order (what `cells` sorts).
    pub position: &'a wgpu::Buffer,
    /// `vec4<f32>` velocity and material bits, sorted order.
    pub velocity: &'a wgpu::Buffer,
    /// `vec4<f32>` (ρ, p, q, A) per particle, sorted order (A: Eq. 3.18, uncalibrated).
    pub fields: &'a wgpu::Buffer,
    /// `f32` T per particle, the same order, updated in place.
    pub temperature: &'a wgpu::Buffer,
    /// The live particle count in the first word.
    pub live: &'a wgpu::Buffer,
    pub grid_origin: Vec3,
    pub h: f32,
    pub grid_dims: UVec3,
    /// Particles the buffers hold room for (bounds nothing on the GPU; for the caller).
    pub capacity: u32,
    /// Thermostat walls, if some wall conducts.
    pub rigid: Option<RigidSources<'a>>,
}

impl<'a> HeatSources<'a> {
    /// The solver's buffers after its step: the step's sorted positions and grid, its A, and
    /// state A's temperature (written by the integration in the same cell order).
    pub fn from_coupling(s: &CouplingSources<'a>, capacity: u32) -> Self {
        HeatSources {
            cells: s.cells,
            position: s.sorted_position,
            velocity: s.sorted_velocity,
            fields: s.fields,
            temperature: s.temperature,
            live: s.live,
            grid_origin: s.grid_origin,
            h: s.h,
            grid_dims: s.grid_dims,
            capacity,
            rigid: s.boundary_conducts.then(|| RigidSources {
                cells: &s.boundary.cells,
                packed: &s.boundary.packed,
                thermal: &s.boundary.thermal,
                origin: s.boundary_origin,
                step: s.boundary_step,
                area: rigid_area(s.spacing as f64, s.h as f64) as f32,
                dynamic: s
                    .boundary_dynamic
                    .then_some((&s.boundary.rigid, s.boundary_count)),
            }),
        }
    }
}

/// The exchange's passes, bound to one air grid and one particle set.
pub struct HeatCoupling {
    args_pass: BoundKernel,
    cells_pass: BoundKernel,
    particles_pass: BoundKernel,
    /// The dynamic solids' side (`air_heat_rigid`), when there are some.
    rigid_pass: Option<BoundKernel>,
    commit_pass: BoundKernel,
    /// The per-particle dispatch arguments (written by `air_heat_args`).
    heat_args: wgpu::Buffer,
    /// [`HeatParamsGpu`] (uniform).
    pub params: wgpu::Buffer,
    /// The new T_c per cell, before the commit.
    pub next: wgpu::Buffer,
    /// s_c per cell.
    pub limits: wgpu::Buffer,
    air_args: wgpu::Buffer,
}

impl HeatCoupling {
    /// The passes for `air` and `sources`; `area_scale` = 1 / c_A ([`crate::air::heat::area_calibration`]).
    pub fn new(
        ctx: &GpuContext,
        air: &AirBuffers,
        sources: &HeatSources,
        materials: &[HeatMaterial],
        params: &HeatParams,
        area_scale: f64,
    ) -> Result<Self, ShaderError> {
        let device = &ctx.device;
        let gpu = Self::gpu_params(air, sources, materials, params, area_scale);
        let params_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("air heat params"),
            contents: bytemuck::bytes_of(&gpu),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        });
        let cells_bytes = (air.grid.cell_count() as u64 * 4).max(16);
        let scratch = |label: &str| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: cells_bytes,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            })
        };
        let placeholder = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("air heat no rigid"),
            contents: &[0u8; 16],
            usage: wgpu::BufferUsages::STORAGE,
        });
        let (rigid_cells, rigid_packed, rigid_thermal) = match &sources.rigid {
            Some(r) => (r.cells, r.packed, r.thermal),
            None => (&placeholder, &placeholder, &placeholder),
        };
        let dynamic = sources.rigid.as_ref().and_then(|r| r.dynamic);
        let rigid_capacity = dynamic.map_or(&placeholder, |(b, _)| b);
        let next = scratch("air heat next T_c");
        let limits = scratch("air heat s_c");
        let heat_args = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("air heat particle args"),
            // Particles at word 0, dynamic solid particles at word 4 (`RIGID_ARGS`).
            contents: bytemuck::cast_slice(&[0u32; 8]),
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::INDIRECT
                | wgpu::BufferUsages::COPY_SRC,
        });
        let rigid_count = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("air heat rigid count"),
            contents: bytemuck::cast_slice(&[gpu.rigid_count, 0, 0, 0]),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let constants = wgsl_constants();
        let shader = |file: &str| Shader::new(ctx, file, &constants);
        let args_pass = shader("air_heat_args.wgsl")?
            .compute(
                ctx,
                "heat_args_main",
                &[
                    storage_read("air_args"),
                    storage_read("live"),
                    storage_rw("heat_args"),
                    storage_read("rigid_count"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("air_args", &air.args),
                    ("live", sources.live),
                    ("heat_args", &heat_args),
                    ("rigid_count", &rigid_count),
                ],
            )?;
        let cells_pass = shader("air_heat_cells.wgsl")?
            .compute(
                ctx,
                "heat_cells",
                &[
                    uniform("grid"),
                    uniform("heat"),
                    storage_read("dt"),
                    storage_read("kind"),
                    storage_read("air_temperature"),
                    storage_rw("next"),
                    storage_rw("limits"),
                    storage_read("cells"),
                    storage_read("position"),
                    storage_read("velocity"),
                    storage_read("fields"),
                    storage_read("temperature"),
                    storage_read("live"),
                    storage_read("boundary_cells"),
                    storage_read("boundary"),
                    storage_read("boundary_thermal"),
                    storage_read("boundary_rigid"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("grid", &air.grid_uniform),
                    ("heat", &params_buf),
                    ("dt", &air.dt),
                    ("kind", &air.kind),
                    ("air_temperature", &air.temperature),
                    ("boundary_cells", rigid_cells),
                    ("boundary", rigid_packed),
                    ("boundary_thermal", rigid_thermal),
                    ("boundary_rigid", rigid_capacity),
                    ("next", &next),
                    ("limits", &limits),
                    ("cells", sources.cells),
                    ("position", sources.position),
                    ("velocity", sources.velocity),
                    ("fields", sources.fields),
                    ("temperature", sources.temperature),
                    ("live", sources.live),
                ],
            )?;
        let particles_pass = shader("air_heat_particles.wgsl")?
            .compute(
                ctx,
                "heat_particles",
                &[
                    uniform("grid"),
                    uniform("heat"),
                    storage_read("dt"),
                    storage_read("kind"),
                    storage_read("air_temperature"),
                    storage_read("limits"),
                    storage_read("position"),
                    storage_read("velocity"),
                    storage_read("fields"),
                    storage_rw("temperature"),
                    storage_read("live"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("grid", &air.grid_uniform),
                    ("heat", &params_buf),
                    ("dt", &air.dt),
                    ("kind", &air.kind),
                    ("air_temperature", &air.temperature),
                    ("limits", &limits),
                    ("position", sources.position),
                    ("velocity", sources.velocity),
                    ("fields", sources.fields),
                    ("temperature", sources.temperature),
                    ("live", sources.live),
                ],
            )?;
        let rigid_pass = match dynamic {
            Some((capacity, _)) => Some(
                shader("air_heat_rigid.wgsl")?
                    .compute(
                        ctx,
                        "heat_rigid",
                        &[
                            uniform("grid"),
                            uniform("heat"),
                            storage_read("dt"),
                            storage_read("kind"),
                            storage_read("air_temperature"),
                            storage_read("limits"),
                            storage_read("boundary"),
                            storage_read("boundary_rigid"),
                            storage_rw("boundary_thermal"),
                        ],
                    )?
                    .bind(
                        ctx,
                        &[
                            ("grid", &air.grid_uniform),
                            ("heat", &params_buf),
                            ("dt", &air.dt),
                            ("kind", &air.kind),
                            ("air_temperature", &air.temperature),
                            ("limits", &limits),
                            ("boundary", rigid_packed),
                            ("boundary_rigid", capacity),
                            ("boundary_thermal", rigid_thermal),
                        ],
                    )?,
            ),
            None => None,
        };
        let commit_pass = shader("air_heat_commit.wgsl")?
            .compute(
                ctx,
                "heat_commit",
                &[
                    uniform("grid"),
                    storage_read("next"),
                    storage_rw("air_temperature"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("grid", &air.grid_uniform),
                    ("next", &next),
                    ("air_temperature", &air.temperature),
                ],
            )?;
        Ok(HeatCoupling {
            args_pass,
            cells_pass,
            particles_pass,
            rigid_pass,
            commit_pass,
            heat_args,
            params: params_buf,
            next,
            limits,
            air_args: air.args.clone(),
        })
    }

    /// The uniform's contents.
    pub fn gpu_params(
        air: &AirBuffers,
        sources: &HeatSources,
        materials: &[HeatMaterial],
        params: &HeatParams,
        area_scale: f64,
    ) -> HeatParamsGpu {
        let mut table = [[0.0f32; 4]; MAX_MATERIALS];
        for (slot, m) in table.iter_mut().zip(materials) {
            *slot = [
                m.mass as f32,
                m.heat_capacity as f32,
                m.conductivity as f32,
                0.0,
            ];
        }
        HeatParamsGpu {
            sph_origin: sources.grid_origin.to_array(),
            h: sources.h,
            sph_dims: sources.grid_dims.to_array(),
            material_count: materials.len().clamp(1, MAX_MATERIALS) as u32,
            cell_capacity: params.cell_capacity(&air.grid) as f32,
            air_conductivity: params.air_conductivity as f32,
            area_scale: area_scale as f32,
            max_fraction: params.max_fraction as f32,
            boundary_origin: sources
                .rigid
                .as_ref()
                .map_or([0.0; 3], |r| r.origin.to_array()),
            rigid_area: sources.rigid.as_ref().map_or(0.0, |r| r.area),
            boundary_step: sources.rigid.as_ref().map_or(0.0, |r| r.step),
            rigid: sources.rigid.is_some() as u32,
            rigid_count: sources
                .rigid
                .as_ref()
                .and_then(|r| r.dynamic)
                .map_or(0, |(_, n)| n),
            _pad1: 0,
            materials: table,
        }
    }

    /// Records one exchange of the air step's Δτ (`AirBuffers::dt`); nothing runs when the
    /// air step is skipped (its dispatch arguments are zero).
    pub fn encode(&self, c: &mut wgpu::ComputePass<'_>) {
        self.args_pass.dispatch(c, 1, 1, 1);
        self.cells_pass
            .dispatch_indirect(c, &self.air_args, args::CELLS);
        self.particles_pass.dispatch_indirect(c, &self.heat_args, 0);
        // The dynamic solids' side reads the old T_c too (before the commit).
        if let Some(rigid) = &self.rigid_pass {
            rigid.dispatch_indirect(c, &self.heat_args, RIGID_ARGS);
        }
        self.commit_pass
            .dispatch_indirect(c, &self.air_args, args::CELLS);
    }
}

impl crate::sim::gpu::StepExtension for HeatCoupling {
    fn encode_step(&self, encoder: &mut wgpu::CommandEncoder) {
        let mut c = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("air heat exchange"),
            timestamp_writes: None,
        });
        self.encode(&mut c);
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}
