//! The GPU SPH solver: Alg. 3.1 of the dissertation as WGSL compute passes (one file per pass in
//! `shaders/sph_*.wgsl`), with the CPU reference in [`super::reference`].
//!
//! Data flow of one step (all on the GPU, no readback):
//!
//! 1. `sph_time_step`: CFL Δt from last step's maxima; indirect dispatch arguments (zero once
//!    the frame's target time is reached, so a batch of recorded steps ends early for free).
//! 2. Grid: `sph_grid_count` (clear, count), `sph_scan` (exclusive prefix sum),
//!    `sph_grid_scatter`, `sph_grid_sort_cells` (deterministic in-cell order), `sph_reorder`
//!    (state A → cell-ordered working copy B).
//! 3. `sph_density`, `sph_normals` (normals and surface indicator), `sph_surface_area`.
//! 4. `sph_forces`: non-pressure accelerations → v*, transport rates, j_d.
//! 5. PCISPH: `sph_pcisph_predict`, `sph_pcisph_control`, `sph_pcisph_accel` per iteration,
//!    up to the configured maximum; the control pass zeroes the remaining dispatches.
//! 6. `sph_integrate`: B + rates → A, maxima and blow-up flags.
//!
//! A is [`ParticleBuffers`] (what the renderer reads); during a step its buffers double as
//! scratch (normals and pressure accelerations in `position`, v* in `velocity`, rates in
//! `concentration`/`temperature`), which keeps the solver at about 120 bytes per particle.

use bytemuck::Zeroable;
use glam::{Vec3, Vec4};

use super::gpu_types::{
    args, dispatch_2d, MaterialGpu, ReduceGpu, SimParams, StepState, MAX_MATERIALS, SCAN_BLOCK,
    WORKGROUP,
};
use super::setup::SolverSetup;
use super::ParticleBuffers;
use crate::gpu::{
    read_buffer, read_buffers, shaders, ComputeStage, GpuContext, GpuError, GpuTimer,
};

/// Why the simulation cannot go on.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error(transparent)]
    Gpu(#[from] GpuError),
    #[error("{0}")]
    Setup(String),
    #[error(
        "the simulation blew up at step {step} (t = {time:.4} s): {what}.\n  Lower \
         simulation.time_step.max, raise materials[].viscosity or simulation.pressure.max_iterations, \
         or use a finer simulation.particle_spacing."
    )]
    BlewUp { step: u32, time: f32, what: String },
}

impl From<crate::gpu::ReadbackError> for SimError {
    fn from(e: crate::gpu::ReadbackError) -> Self {
        SimError::Gpu(GpuError::Runtime(e.to_string()))
    }
}

/// What [`GpuSolver::advance_to`] did.
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct AdvanceStats {
    pub steps: u32,
    pub iterations: u32,
    pub last_dt: f32,
    pub time: f32,
    pub avg_density_error: f32,
    pub max_density_error: f32,
    pub clamped_total: u32,
    /// Steps whose pressure solve ran out of recorded iterations (the next batch records the
    /// maximum).
    pub capped_steps: u32,
}

/// The particle state read back to the CPU (cell order, as on the GPU).
#[derive(Clone, Debug, Default)]
pub struct Snapshot {
    pub position: Vec<Vec4>,
    pub velocity: Vec<Vec4>,
    pub concentration: Vec<f32>,
    pub temperature: Vec<f32>,
    pub material: Vec<u32>,
    /// (density, pressure, surface δ, surface flag) of the last step.
    pub fields: Vec<Vec4>,
    /// (diffusive flux j_d, surface area A) of the last step.
    pub jd: Vec<Vec4>,
}

type Pipeline = ComputeStage;

/// Phases of a step, for per-phase GPU timing.
pub const PHASES: [&str; 5] = ["grid", "density", "non-pressure", "pcisph", "integrate"];

/// The solver buffers the stream feather lookups bind (see [`GpuSolver::flux_sources`]).
pub struct FluxSources<'a> {
    /// `SimParams` uniform (grid origin, dimensions, h, materials).
    pub params: &'a wgpu::Buffer,
    /// cells[c] = end of cell c in the sorted order.
    pub cells: &'a wgpu::Buffer,
    pub position: &'a wgpu::Buffer,
    pub velocity: &'a wgpu::Buffer,
    pub concentration: &'a wgpu::Buffer,
    /// (ρ, p, q, A) per particle.
    pub fields: &'a wgpu::Buffer,
    /// j_d per particle, packed (common/sph.wgsl `encode_flux`).
    pub jd: &'a wgpu::Buffer,
    pub particle_count: u32,
    /// False before the first step (no fluxes computed yet).
    pub steps_taken: bool,
}

/// The flux sources read back, in the solver's sorted order.
#[derive(Clone, Debug)]
pub struct FluxSnapshot {
    pub position: Vec<Vec3>,
    pub velocity: Vec<Vec3>,
    pub concentration: Vec<f32>,
    pub volume: Vec<f32>,
    pub jd: Vec<Vec3>,
    pub h: f32,
}

pub struct GpuSolver {
    /// The live particle state (state A), in cell order after each step.
    pub particles: ParticleBuffers,
    pub params: SimParams,
    boundary_len: u32,
    state: wgpu::Buffer,
    reduce: wgpu::Buffer,
    args: wgpu::Buffer,
    fields: wgpu::Buffer,
    jd: wgpu::Buffer,
    /// The parameters, grid and the cell-ordered state at the start of the last step (state B):
    /// the state that `fields` and `jd` were computed from (read by the stream feathers).
    params_buf: wgpu::Buffer,
    cells: wgpu::Buffer,
    b_position: wgpu::Buffer,
    b_velocity: wgpu::Buffer,
    b_concentration: wgpu::Buffer,
    buffer_bytes: u64,
    /// Of which: the static boundary particles, and the grid (fluid and boundary cells).
    boundary_bytes: u64,
    grid_bytes: u64,
    time_step: Pipeline,
    clear: Pipeline,
    count: Pipeline,
    block_totals: Pipeline,
    scan_totals: Pipeline,
    scan_blocks: Pipeline,
    scatter: Pipeline,
    sort_cells: Pipeline,
    reorder: Pipeline,
    density: Pipeline,
    normals: Pipeline,
    surface_area: Pipeline,
    forces: Pipeline,
    predict: Pipeline,
    control: Pipeline,
    accel: Pipeline,
    integrate: Pipeline,
    /// PCISPH iterations recorded per step (see sph_pcisph_control.wgsl).
    recorded_iterations: u32,
    /// The step state as last read back (only the GPU changes it between readbacks).
    last_state: StepState,
    /// Time step of the last batch (to size the next one).
    last_dt: f32,
    time: f32,
}

/// The materials as the GPU reads them; the viscosity includes the factor K of
/// `setup::viscosity_factor`.
fn gpu_materials(params: &super::setup::SolverParams) -> [MaterialGpu; MAX_MATERIALS] {
    let mut out = [MaterialGpu::zeroed(); MAX_MATERIALS];
    let k_visc = params.viscosity_factor();
    for (g, m) in out.iter_mut().zip(&params.materials) {
        *g = MaterialGpu {
            rest_density: m.rest_density as f32,
            viscosity: (k_visc * m.viscosity) as f32,
            surface_tension: m.surface_tension as f32,
            adhesion: m.adhesion as f32,
            diffusivity: m.diffusivity as f32,
            heat_conductivity: m.heat_conductivity as f32,
            heat_capacity: m.heat_capacity as f32,
            _pad: 0.0,
        };
    }
    out
}

/// Writes the body forces and the dye inlet (and their flags) into `params`.
fn set_body_forces(params: &mut SimParams, body: &super::setup::BodyForces) {
    let f3 = |v: glam::DVec3| v.as_vec3().to_array();
    params.body_flags = body.central.map_or(0, |_| super::gpu_types::body::CENTRAL)
        | body.stirrer.map_or(0, |_| super::gpu_types::body::STIRRER)
        | body.dye.map_or(0, |_| super::gpu_types::body::DYE);
    let central = body.central.unwrap_or(super::setup::CentralGravityParams {
        center: glam::DVec3::ZERO,
        strength: 0.0,
        softening: 1.0,
    });
    let stirrer = body.stirrer.unwrap_or(super::setup::StirrerParams {
        center: glam::DVec3::ZERO,
        axis: glam::DVec3::Y,
        radius: 1.0,
        strength: 0.0,
    });
    let dye = body.dye.unwrap_or(super::setup::DyeSourceParams {
        center: glam::DVec3::ZERO,
        radius: 0.0,
        value: 0.0,
    });
    params.central_center = f3(central.center);
    params.central_strength = central.strength as f32;
    params.central_softening = central.softening as f32;
    params.stirrer_center = f3(stirrer.center);
    params.stirrer_strength = stirrer.strength as f32;
    params.stirrer_axis = f3(stirrer.axis);
    params.stirrer_radius = stirrer.radius as f32;
    params.dye_center = f3(dye.center);
    params.dye_radius = dye.radius as f32;
    params.dye_value = dye.value as f32;
}

fn buffer(ctx: &GpuContext, label: &str, bytes: u64, extra: wgpu::BufferUsages) -> wgpu::Buffer {
    ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: bytes.max(16),
        usage: wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_DST
            | wgpu::BufferUsages::COPY_SRC
            | extra,
        mapped_at_creation: false,
    })
}

impl GpuSolver {
    pub fn new(ctx: &GpuContext, setup: &SolverSetup) -> Result<Self, SimError> {
        Self::with_capacity(ctx, setup, setup.fluid.len())
    }

    /// A solver whose per-particle buffers have room for `capacity` particles (at least the
    /// scene's), so that later stages (condensation) can add particles without reallocating.
    pub fn with_capacity(
        ctx: &GpuContext,
        setup: &SolverSetup,
        capacity: usize,
    ) -> Result<Self, SimError> {
        let p = &setup.params;
        let n = setup.fluid.len() as u32;
        if p.materials.len() > MAX_MATERIALS {
            return Err(SimError::Setup(format!(
                "{} materials given, at most {MAX_MATERIALS} are supported",
                p.materials.len()
            )));
        }
        let h = p.h as f32;
        // Grid over the domain (cell size h); the domain already has a margin of 2h.
        let origin = p.domain_min.as_vec3();
        let extent = (p.domain_max - p.domain_min).as_vec3();
        let dims = (extent / h).ceil().as_uvec3().max(glam::UVec3::ONE);
        let cell_count = dims.x as u64 * dims.y as u64 * dims.z as u64;
        if cell_count > 64 << 20 {
            return Err(SimError::Setup(format!(
                "the neighbour grid would have {cell_count} cells ({}×{}×{}); shrink the scene or \
                 increase simulation.particle_spacing",
                dims.x, dims.y, dims.z
            )));
        }
        let cell_count = cell_count as u32;
        let cell_of = |q: Vec3| -> u32 {
            let c = ((q - origin) / h)
                .floor()
                .as_ivec3()
                .clamp(glam::IVec3::ZERO, dims.as_ivec3() - 1);
            c.x as u32 + dims.x * (c.y as u32 + dims.y * c.z as u32)
        };
        // Boundary particles sorted by cell once; boundary_cells[c] = end of cell c.
        let mut border: Vec<(u32, Vec4, [f32; 2])> = setup
            .boundary
            .position
            .iter()
            .zip(&setup.boundary.volume)
            .zip(&setup.boundary.thermal)
            .map(|((&q, &v), &t)| (cell_of(q), q.extend(v), t))
            .collect();
        border.sort_by_key(|(c, _, _)| *c);
        let mut boundary_cells = vec![0u32; cell_count as usize];
        for (c, _, _) in &border {
            boundary_cells[*c as usize] += 1;
        }
        let mut acc = 0;
        for v in boundary_cells.iter_mut() {
            acc += *v;
            *v = acc;
        }
        let boundary_points: Vec<Vec3> = border.iter().map(|(_, v, _)| v.truncate()).collect();
        let packing = BoundaryPacking::fit(&boundary_points);
        let boundary: Vec<[u32; 2]> = boundary_points.iter().map(|&q| packing.encode(q)).collect();
        let boundary_volume: Vec<f32> = border.iter().map(|(_, v, _)| v.w).collect();
        // Walls that conduct heat need [T, κ] per boundary particle; adiabatic scenes (most)
        // skip the buffer (8 bytes per boundary particle).
        let conducts = border.iter().any(|(_, _, t)| t[1] > 0.0);
        let boundary_thermal: Vec<[f32; 2]> = if conducts {
            border.iter().map(|(_, _, t)| *t).collect()
        } else {
            vec![[0.0; 2]]
        };

        let (pgx, pgy) = dispatch_2d(n.div_ceil(WORKGROUP));
        let (cgx, cgy) = dispatch_2d(cell_count.div_ceil(WORKGROUP));
        let scan_blocks = cell_count.div_ceil(SCAN_BLOCK);
        let materials = gpu_materials(p);
        let v = p.rest_volume();
        let v0_max = setup
            .fluid
            .velocity
            .iter()
            .map(|v| v.length())
            .fold(0.0f32, f32::max);
        let height = (p.domain_max.y - p.domain_min.y) as f32;
        // The largest body acceleration (|g| without body forces): the first CFL time step
        // and the blow-up speed limit.
        let g = p.max_body_acceleration() as f32;
        let params = SimParams {
            grid_origin: origin.to_array(),
            h,
            grid_dims: dims.to_array(),
            cell_count,
            domain_min: p.domain_min.as_vec3().to_array(),
            rest_volume: v as f32,
            domain_max: p.domain_max.as_vec3().to_array(),
            spacing: p.spacing as f32,
            gravity: p.gravity.as_vec3().to_array(),
            particle_count: n,
            boundary_count: boundary.len() as u32,
            eta: p.eta as f32,
            min_iterations: p.min_iterations,
            max_iterations: p.max_iterations,
            dt_min: p.dt_min as f32,
            dt_max: p.dt_max as f32,
            cfl_velocity: p.cfl_velocity as f32,
            cfl_acceleration: p.cfl_acceleration as f32,
            delta_dt2: p.pcisph_delta_dt2() as f32,
            speed_limit: speed_limit(g, height, v0_max),
            material_count: p.materials.len() as u32,
            partial_count: pgx * pgy,
            scan_blocks,
            particle_groups_x: pgx,
            particle_groups_y: pgy,
            cell_groups_x: cgx,
            cell_groups_y: cgy,
            pressure_gradient_scale: p.pressure_gradient_scale() as f32,
            max_density_error: p.max_density_error as f32,
            boundary_conducts: conducts as u32,
            boundary_origin: packing.origin.to_array(),
            boundary_step: packing.step,
            central_center: [0.0; 3],
            central_strength: 0.0,
            stirrer_center: [0.0; 3],
            stirrer_strength: 0.0,
            stirrer_axis: [0.0; 3],
            stirrer_radius: 0.0,
            dye_center: [0.0; 3],
            dye_radius: 0.0,
            central_softening: 0.0,
            dye_value: 0.0,
            body_flags: 0,
            _pad_body: 0,
            materials,
        };
        let mut params = params;
        set_body_forces(&mut params, &p.body);

        let particles = ParticleBuffers::upload(ctx, &setup.fluid, capacity.max(n as usize))?;
        let cap = particles.capacity as u64;
        let none = wgpu::BufferUsages::empty();
        let params_buf = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("sph params"),
            size: std::mem::size_of::<SimParams>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        ctx.queue
            .write_buffer(&params_buf, 0, bytemuck::bytes_of(&params));
        let state = buffer(
            ctx,
            "sph step state",
            std::mem::size_of::<StepState>() as u64,
            none,
        );
        let initial = StepState {
            done: 1,
            recorded_iterations: p.max_iterations,
            dt_scale: 1.0,
            ..Default::default()
        };
        ctx.queue
            .write_buffer(&state, 0, bytemuck::bytes_of(&initial));
        let reduce = buffer(ctx, "sph reduce", 32, none);
        let r0 = ReduceGpu {
            v_max: v0_max.to_bits(),
            a_max: g.to_bits(),
            ..Default::default()
        };
        ctx.queue.write_buffer(&reduce, 0, bytemuck::bytes_of(&r0));
        let args_buf = buffer(
            ctx,
            "sph indirect args",
            args::BYTES,
            wgpu::BufferUsages::INDIRECT,
        );
        let partials = buffer(ctx, "sph partial sums", (pgx * pgy) as u64 * 4, none);
        let cells = buffer(ctx, "sph cells", cell_count as u64 * 4, none);
        let block_sums = buffer(ctx, "sph scan block sums", scan_blocks as u64 * 4, none);
        let boundary_buf = buffer(ctx, "sph boundary", boundary.len() as u64 * 8, none);
        ctx.queue
            .write_buffer(&boundary_buf, 0, bytemuck::cast_slice(&boundary));
        let boundary_volume_buf = buffer(
            ctx,
            "sph boundary volume",
            boundary_volume.len() as u64 * 4,
            none,
        );
        ctx.queue.write_buffer(
            &boundary_volume_buf,
            0,
            bytemuck::cast_slice(&boundary_volume),
        );
        let boundary_cells_buf = buffer(ctx, "sph boundary cells", cell_count as u64 * 4, none);
        let boundary_thermal_buf = buffer(
            ctx,
            "sph boundary thermal",
            boundary_thermal.len() as u64 * 8,
            none,
        );
        ctx.queue.write_buffer(
            &boundary_thermal_buf,
            0,
            bytemuck::cast_slice(&boundary_thermal),
        );
        ctx.queue.write_buffer(
            &boundary_cells_buf,
            0,
            bytemuck::cast_slice(&boundary_cells),
        );
        let b_position = buffer(ctx, "sph sorted position", cap * 16, none);
        let b_velocity = buffer(ctx, "sph sorted velocity", cap * 16, none);
        let b_concentration = buffer(ctx, "sph sorted concentration", cap * 4, none);
        let b_temperature = buffer(ctx, "sph sorted temperature", cap * 4, none);
        let fields = buffer(ctx, "sph fields", cap * 16, none);
        // j_d as (length, octahedral direction), see encode_flux in common/sph.wgsl.
        let jd = buffer(ctx, "sph jd", cap * 8, none);
        // The grid's sorted index lives in the j_d buffer: it is needed from the scatter to the
        // reorder, and j_d is only written later in the step (4 bytes per particle saved).
        let sorted_index = &jd;
        let buffer_bytes = [
            &particles.position,
            &particles.velocity,
            &particles.concentration,
            &particles.temperature,
            &params_buf,
            &state,
            &reduce,
            &args_buf,
            &partials,
            &cells,
            &block_sums,
            &boundary_buf,
            &boundary_volume_buf,
            &boundary_cells_buf,
            &boundary_thermal_buf,
            &b_position,
            &b_velocity,
            &b_concentration,
            &b_temperature,
            &fields,
            &jd,
        ]
        .iter()
        .map(|b| b.size())
        .sum();

        let boundary_bytes =
            boundary_buf.size() + boundary_volume_buf.size() + boundary_thermal_buf.size();
        let grid_bytes = cells.size() + boundary_cells_buf.size() + block_sums.size();
        let a = &particles;
        let mk = |file: &str, entry: &str, g0: &[&wgpu::Buffer], g1: Option<&wgpu::Buffer>| {
            make_pipeline(ctx, file, entry, g0, g1)
        };
        let pb = &params_buf;
        let time_step = mk(
            "sph_time_step.wgsl",
            "time_step",
            &[pb, &state, &reduce],
            Some(&args_buf),
        );
        let clear = mk("sph_grid_count.wgsl", "clear", &[pb, &cells], None);
        let count = mk(
            "sph_grid_count.wgsl",
            "count",
            &[pb, &cells, &a.position],
            None,
        );
        let block_totals = mk(
            "sph_scan.wgsl",
            "block_totals",
            &[pb, &cells, &block_sums],
            None,
        );
        // scan_totals does not touch the cells (binding 1), so its layout lacks it.
        let scan_totals = make_pipeline_sparse(
            ctx,
            "sph_scan.wgsl",
            "scan_totals",
            &[Some(pb), None, Some(&block_sums)],
            None,
        );
        let scan_blocks_p = mk(
            "sph_scan.wgsl",
            "scan_blocks",
            &[pb, &cells, &block_sums],
            None,
        );
        let scatter = mk(
            "sph_grid_scatter.wgsl",
            "scatter",
            &[pb, &cells, &a.position, sorted_index],
            None,
        );
        let sort_cells = mk(
            "sph_grid_sort_cells.wgsl",
            "sort_cells",
            &[pb, &cells, sorted_index],
            None,
        );
        let reorder = mk(
            "sph_reorder.wgsl",
            "reorder",
            &[
                pb,
                sorted_index,
                &a.position,
                &a.velocity,
                &a.concentration,
                &a.temperature,
                &b_position,
                &b_velocity,
                &b_concentration,
                &b_temperature,
            ],
            None,
        );
        let density = mk(
            "sph_density.wgsl",
            "density",
            &[
                pb,
                &cells,
                &boundary_cells_buf,
                &boundary_buf,
                &b_position,
                &b_velocity,
                &fields,
                &boundary_volume_buf,
            ],
            None,
        );
        let normals = mk(
            "sph_normals.wgsl",
            "normals_and_surface",
            &[pb, &cells, &b_position, &b_velocity, &fields, &a.position],
            None,
        );
        let surface_area = mk(
            "sph_surface_area.wgsl",
            "surface_area",
            &[pb, &cells, &b_position, &b_velocity, &fields],
            None,
        );
        let forces = mk(
            "sph_forces.wgsl",
            "forces",
            &[
                pb,
                &state,
                &cells,
                &boundary_cells_buf,
                &boundary_buf,
                &b_position,
                &b_velocity,
                &b_concentration,
                &b_temperature,
                &fields,
                &a.position,
                &a.velocity,
                &a.concentration,
                &a.temperature,
                &jd,
                &boundary_thermal_buf,
                &boundary_volume_buf,
            ],
            None,
        );
        let predict = mk(
            "sph_pcisph_predict.wgsl",
            "predict",
            &[
                pb,
                &state,
                &cells,
                &boundary_cells_buf,
                &boundary_buf,
                &b_position,
                &b_velocity,
                &a.velocity,
                &a.position,
                &fields,
                &partials,
                &reduce,
                &boundary_volume_buf,
            ],
            None,
        );
        let control = mk(
            "sph_pcisph_control.wgsl",
            "control",
            &[pb, &state, &partials, &reduce],
            Some(&args_buf),
        );
        let accel = mk(
            "sph_pcisph_accel.wgsl",
            "accel",
            &[
                pb,
                &cells,
                &boundary_cells_buf,
                &boundary_buf,
                &b_position,
                &b_velocity,
                &fields,
                &a.position,
                &boundary_volume_buf,
            ],
            None,
        );
        let integrate = mk(
            "sph_integrate.wgsl",
            "integrate",
            &[
                pb,
                &state,
                &b_position,
                &b_velocity,
                &b_concentration,
                &b_temperature,
                &a.position,
                &a.velocity,
                &a.concentration,
                &a.temperature,
                &reduce,
            ],
            None,
        );
        ctx.check_errors()?;
        Ok(Self {
            particles,
            params,
            boundary_len: boundary.len() as u32,
            state,
            reduce,
            args: args_buf,
            fields,
            jd,
            params_buf,
            cells,
            b_position,
            b_velocity,
            b_concentration,
            buffer_bytes,
            boundary_bytes,
            grid_bytes,
            time_step,
            clear,
            count,
            block_totals,
            scan_totals,
            scan_blocks: scan_blocks_p,
            scatter,
            sort_cells,
            reorder,
            density,
            normals,
            surface_area,
            forces,
            predict,
            control,
            accel,
            integrate,
            recorded_iterations: p.max_iterations,
            last_state: initial,
            last_dt: p.dt_max as f32,
            time: 0.0,
        })
    }

    /// Per-particle (ρ, p, q = φ/d, A) of the last step, in the order of `particles`.
    pub fn fields(&self) -> &wgpu::Buffer {
        &self.fields
    }

    /// PCISPH's δ·Δt² as the GPU uses it (see `SolverParams::pcisph_delta_dt2`).
    pub fn pcisph_delta_dt2(&self) -> f32 {
        self.params.delta_dt2
    }

    pub fn particle_count(&self) -> u32 {
        self.params.particle_count
    }

    /// What the stream feathers' flux lookups read (dissertation Sec. 6.5): the neighbour grid
    /// and the cell-ordered state the last step's transport pass computed j_d from. Valid after
    /// the first step (before it, `steps_taken` is false and everything is zero).
    pub fn flux_sources(&self) -> FluxSources<'_> {
        FluxSources {
            params: &self.params_buf,
            cells: &self.cells,
            position: &self.b_position,
            velocity: &self.b_velocity,
            concentration: &self.b_concentration,
            fields: &self.fields,
            jd: &self.jd,
            particle_count: self.params.particle_count,
            steps_taken: self.time > 0.0,
        }
    }

    /// The state behind [`Self::flux_sources`] read back (for the CPU reference tracer):
    /// positions, velocities, concentrations, volumes V = w v ρ0 / ρ (Eq. 3.11) and j_d.
    pub fn flux_snapshot(&self, ctx: &GpuContext) -> Result<FluxSnapshot, SimError> {
        let n = self.params.particle_count as u64;
        let v4 = |b: &wgpu::Buffer| -> Result<Vec<Vec4>, SimError> {
            Ok(bytemuck::cast_slice(&read_buffer(ctx, b, n * 16)?).to_vec())
        };
        let position = v4(&self.b_position)?;
        let velocity = v4(&self.b_velocity)?;
        let fields = v4(&self.fields)?;
        let concentration: Vec<f32> =
            bytemuck::cast_slice(&read_buffer(ctx, &self.b_concentration, n * 4)?).to_vec();
        let packed: Vec<[u32; 2]> =
            bytemuck::cast_slice(&read_buffer(ctx, &self.jd, n * 8)?).to_vec();
        let volume = position
            .iter()
            .zip(&velocity)
            .zip(&fields)
            .map(|((p, v), f)| {
                let m = self.params.materials[v.w.to_bits() as usize];
                p.w * self.params.rest_volume * m.rest_density / f.x
            })
            .collect();
        Ok(FluxSnapshot {
            position: position.iter().map(|p| p.truncate()).collect(),
            velocity: velocity.iter().map(|v| v.truncate()).collect(),
            concentration,
            volume,
            jd: packed.iter().map(|j| decode_flux(*j)).collect(),
            h: self.params.h,
        })
    }

    pub fn boundary_count(&self) -> u32 {
        self.boundary_len
    }

    /// All GPU memory the solver holds (state, working copy, grid, boundary), in bytes.
    pub fn gpu_bytes(&self) -> u64 {
        self.buffer_bytes
    }

    /// Bytes of the static boundary particles, and of the grid (both included in
    /// [`Self::gpu_bytes`]).
    pub fn boundary_and_grid_bytes(&self) -> (u64, u64) {
        (self.boundary_bytes, self.grid_bytes)
    }

    /// Simulated time reached (as of the last readback).
    pub fn time(&self) -> f32 {
        self.time
    }

    /// Applies a live edit of the settings: materials (viscosity, surface tension, adhesion,
    /// diffusivity, heat), gravity and body forces, PCISPH η and iteration bounds, time-step
    /// limits. What changes the particles, the grid or the boundaries needs a new solver;
    /// this returns an error naming it when `params` differs there.
    pub fn update_params(
        &mut self,
        ctx: &GpuContext,
        params: &super::setup::SolverParams,
    ) -> Result<(), SimError> {
        if params.materials.len() as u32 != self.params.material_count {
            return Err(SimError::Setup(
                "the number of materials changed: reset the simulation".into(),
            ));
        }
        if (params.spacing as f32 - self.params.spacing).abs() > 0.0
            || (params.h as f32 - self.params.h).abs() > 0.0
        {
            return Err(SimError::Setup(
                "the particle spacing or smoothing ratio changed: reset the simulation".into(),
            ));
        }
        let q = &mut self.params;
        q.gravity = params.gravity.as_vec3().to_array();
        q.eta = params.eta as f32;
        q.min_iterations = params.min_iterations;
        q.max_iterations = params.max_iterations;
        q.max_density_error = params.max_density_error as f32;
        q.dt_min = params.dt_min as f32;
        q.dt_max = params.dt_max as f32;
        q.cfl_velocity = params.cfl_velocity as f32;
        q.cfl_acceleration = params.cfl_acceleration as f32;
        q.materials = gpu_materials(params);
        set_body_forces(q, &params.body);
        // The blow-up guard follows the strongest acceleration (stronger gravity, faster fluid).
        let height = q.domain_max[1] - q.domain_min[1];
        q.speed_limit = q.speed_limit.max(speed_limit(
            params.max_body_acceleration() as f32,
            height,
            0.0,
        ));
        self.recorded_iterations = self
            .recorded_iterations
            .clamp(q.min_iterations.max(1), q.max_iterations.max(1));
        ctx.queue
            .write_buffer(&self.params_buf, 0, bytemuck::bytes_of(&self.params));
        Ok(())
    }

    /// Records `steps` steps; steps past the target time do nothing on the GPU. With a timer,
    /// each phase of the first step gets its own timed pass.
    pub fn encode_steps(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        steps: u32,
        mut timer: Option<&mut GpuTimer>,
    ) {
        for s in 0..steps {
            let timed = s == 0 && timer.is_some();
            let mut phase = 0;
            let mut pass = |encoder: &mut wgpu::CommandEncoder,
                            timer: &mut Option<&mut GpuTimer>| {
                let writes = if timed {
                    let t = timer.as_mut().map(|t| t.compute_pass_writes(PHASES[phase]));
                    phase += 1;
                    t.flatten()
                } else {
                    None
                };
                encoder
                    .begin_compute_pass(&wgpu::ComputePassDescriptor {
                        label: Some("sph step"),
                        timestamp_writes: writes,
                    })
                    .forget_lifetime()
            };
            {
                let mut c = pass(encoder, &mut timer);
                self.direct(&mut c, &self.time_step, 1);
                self.indirect(&mut c, &self.clear, args::CELLS);
                self.indirect(&mut c, &self.count, args::PARTICLES);
                self.indirect(&mut c, &self.block_totals, args::SCAN);
                self.indirect(&mut c, &self.scan_totals, args::ONE);
                self.indirect(&mut c, &self.scan_blocks, args::SCAN);
                self.indirect(&mut c, &self.scatter, args::PARTICLES);
                self.indirect(&mut c, &self.sort_cells, args::CELLS);
                self.indirect(&mut c, &self.reorder, args::PARTICLES);
            }
            {
                let mut c = pass(encoder, &mut timer);
                self.indirect(&mut c, &self.density, args::PARTICLES);
                self.indirect(&mut c, &self.normals, args::PARTICLES);
                self.indirect(&mut c, &self.surface_area, args::PARTICLES);
            }
            {
                let mut c = pass(encoder, &mut timer);
                self.indirect(&mut c, &self.forces, args::PARTICLES);
            }
            {
                let mut c = pass(encoder, &mut timer);
                for _ in 0..self.recorded_iterations.min(self.params.max_iterations) {
                    self.indirect(&mut c, &self.predict, args::PREDICT);
                    self.direct(&mut c, &self.control, 1);
                    self.indirect(&mut c, &self.accel, args::ACCEL);
                }
            }
            {
                let mut c = pass(encoder, &mut timer);
                self.indirect(&mut c, &self.integrate, args::PARTICLES);
            }
        }
    }

    fn bind(&self, c: &mut wgpu::ComputePass<'_>, p: &Pipeline) {
        p.bind(c);
    }

    fn direct(&self, c: &mut wgpu::ComputePass<'_>, p: &Pipeline, groups: u32) {
        self.bind(c, p);
        c.dispatch_workgroups(groups, 1, 1);
    }

    fn indirect(&self, c: &mut wgpu::ComputePass<'_>, p: &Pipeline, offset: u64) {
        self.bind(c, p);
        c.dispatch_workgroups_indirect(&self.args, offset);
    }

    /// Sets the time the next recorded steps advance to (and no frame times after it).
    pub fn set_target_time(&self, ctx: &GpuContext, target: f32) {
        self.set_targets(ctx, target, &[]);
    }

    /// Sets the time the next recorded steps advance to, then on to each of `next` (at most
    /// four, increasing) without waiting for the CPU.
    fn set_targets(&self, ctx: &GpuContext, target: f32, next: &[f32]) {
        ctx.queue
            .write_buffer(&self.state, 8, bytemuck::bytes_of(&target));
        let mut queued = [0.0f32; 4];
        for (q, t) in queued.iter_mut().zip(next) {
            *q = *t;
        }
        let offset = std::mem::offset_of!(StepState, next_targets) as u64;
        ctx.queue
            .write_buffer(&self.state, offset, bytemuck::bytes_of(&queued));
    }

    /// Tells the GPU how many PCISPH iterations the next batch records per step, and resets
    /// the peak-iteration counter.
    fn set_recorded_iterations(&self, ctx: &GpuContext) {
        let offset = std::mem::offset_of!(StepState, recorded_iterations) as u64;
        ctx.queue.write_buffer(
            &self.state,
            offset,
            bytemuck::bytes_of(&self.recorded_iterations),
        );
        let peak = std::mem::offset_of!(StepState, peak_iterations) as u64;
        ctx.queue
            .write_buffer(&self.state, peak, bytemuck::bytes_of(&0u32));
    }

    /// Records the maximum after a batch in which a step ran out of recorded iterations,
    /// otherwise a few more than the most any step of the batch needed.
    fn adapt_recorded_iterations(&mut self, before: &StepState, after: &StepState) {
        let max = self.params.max_iterations;
        self.recorded_iterations = if after.capped_steps > before.capped_steps {
            max
        } else {
            (after.peak_iterations + 3)
                .max(self.params.min_iterations + 2)
                .min(max)
        };
    }

    /// Reads the step bookkeeping (one small readback that waits for the GPU).
    pub fn read_state(&mut self, ctx: &GpuContext) -> Result<(StepState, ReduceGpu), SimError> {
        let bytes = read_buffers(
            ctx,
            &[
                (&self.state, std::mem::size_of::<StepState>() as u64),
                (&self.reduce, std::mem::size_of::<ReduceGpu>() as u64),
            ],
        )?;
        let state = *bytemuck::from_bytes::<StepState>(&bytes[0]);
        self.last_state = state;
        Ok((state, *bytemuck::from_bytes::<ReduceGpu>(&bytes[1])))
    }

    /// Advances the simulation to `target` seconds in batches of recorded steps, reading the
    /// step state back once per batch. Fails when the run blew up.
    pub fn advance_to(&mut self, ctx: &GpuContext, target: f32) -> Result<AdvanceStats, SimError> {
        self.set_target_time(ctx, target);
        let start = self.last_state;
        let mut prev = start;
        let mut stats = AdvanceStats::default();
        let mut time = start.time;
        while time < target {
            let remaining = target - time;
            let batch =
                ((remaining / self.last_dt.max(self.params.dt_min).max(1e-6)).ceil() as u32 + 1)
                    .clamp(1, 64);
            self.set_recorded_iterations(ctx);
            let mut encoder = ctx.device.create_command_encoder(&Default::default());
            self.encode_steps(&mut encoder, batch, None);
            ctx.queue.submit([encoder.finish()]);
            let (s, r) = self.read_state(ctx)?;
            self.adapt_recorded_iterations(&prev, &s);
            prev = s;
            ctx.check_errors()?;
            if let Some(e) = self.failure(&s) {
                return Err(e);
            }
            if s.step == start.step + stats.steps && s.time == time {
                // Nothing happened: the step state and the target disagree.
                break;
            }
            stats.steps = s.step - start.step;
            stats.iterations =
                s.total_iterations + s.iteration - start.total_iterations - start.iteration;
            stats.last_dt = s.dt;
            stats.avg_density_error = s.avg_error;
            stats.max_density_error = s.max_error;
            stats.clamped_total = s.clamped_total + r.clamped;
            stats.capped_steps = s.capped_steps - start.capped_steps;
            self.last_dt = s.dt.max(self.params.dt_min);
            time = s.time;
        }
        self.time = time;
        stats.time = time;
        Ok(stats)
    }

    /// Records up to `steps` steps towards the frame times `targets` into `encoder`, without reading anything
    /// back (the interactive window): steps past the target do nothing on the GPU. Copy
    /// [`Self::state_sources`] into an [`crate::gpu::AsyncReadback`] after it and hand the
    /// bytes to [`Self::accept_state`] when they arrive.
    /// `targets` are the frame times to step to, one after the other (the first up to five
    /// are used), each reached exactly as [`Self::advance_to`] reaches it.
    pub fn encode_live(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        steps: u32,
        targets: &[f32],
    ) {
        let Some((&first, rest)) = targets.split_first() else {
            return;
        };
        self.set_targets(ctx, first, &rest[..rest.len().min(4)]);
        self.set_recorded_iterations(ctx);
        self.encode_steps(encoder, steps, None);
    }

    /// The step state and reduction buffers (and their sizes), for an asynchronous readback.
    pub fn state_sources(&self) -> [(&wgpu::Buffer, u64); 2] {
        [
            (&self.state, std::mem::size_of::<StepState>() as u64),
            (&self.reduce, std::mem::size_of::<ReduceGpu>() as u64),
        ]
    }

    /// Takes a step state read back asynchronously: time, iteration recording, blow-up check.
    pub fn accept_state(&mut self, bytes: &[u8]) -> Result<StepState, SimError> {
        let n = std::mem::size_of::<StepState>();
        let state = *bytemuck::from_bytes::<StepState>(&bytes[..n]);
        let before = self.last_state;
        if state.step < before.step {
            // Read before a blocking advance that has since moved on.
            return Ok(before);
        }
        self.adapt_recorded_iterations(&before, &state);
        self.last_state = state;
        self.time = state.time;
        self.last_dt = state.dt.max(self.params.dt_min);
        match self.failure(&state) {
            Some(e) => Err(e),
            None => Ok(state),
        }
    }

    /// The error a step state reports, if the run blew up.
    fn failure(&self, s: &StepState) -> Option<SimError> {
        (s.failure != 0).then(|| SimError::BlewUp {
            step: s.failed_step,
            time: s.time,
            what: match s.failure {
                1 => {
                    "positions, velocities, concentrations or temperatures became non-finite".into()
                }
                _ => format!(
                    "a particle moved faster than {:.1} m/s",
                    self.params.speed_limit
                ),
            },
        })
    }

    /// The step state as last read back.
    pub fn last_state(&self) -> &StepState {
        &self.last_state
    }

    /// Runs `steps` steps towards `target` in one batch (no intermediate readback) and
    /// returns the step state before and after.
    pub fn run_batch(
        &mut self,
        ctx: &GpuContext,
        steps: u32,
        target: f32,
        timer: Option<&mut GpuTimer>,
    ) -> Result<(StepState, StepState), SimError> {
        let before = self.last_state;
        self.set_target_time(ctx, target);
        self.set_recorded_iterations(ctx);
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        match timer {
            Some(t) => {
                self.encode_steps(&mut encoder, steps, Some(&mut *t));
                t.resolve(&mut encoder);
            }
            None => self.encode_steps(&mut encoder, steps, None),
        }
        ctx.queue.submit([encoder.finish()]);
        let (after, _) = self.read_state(ctx)?;
        ctx.check_errors()?;
        self.adapt_recorded_iterations(&before, &after);
        self.time = after.time;
        Ok((before, after))
    }

    /// Reads the whole particle state back (tests, export).
    pub fn snapshot(&self, ctx: &GpuContext) -> Result<Snapshot, SimError> {
        let n = self.params.particle_count as u64;
        let a = &self.particles;
        let v4 = |b: &wgpu::Buffer| -> Result<Vec<Vec4>, SimError> {
            Ok(bytemuck::cast_slice(&read_buffer(ctx, b, n * 16)?).to_vec())
        };
        let f1 = |b: &wgpu::Buffer| -> Result<Vec<f32>, SimError> {
            Ok(bytemuck::cast_slice(&read_buffer(ctx, b, n * 4)?).to_vec())
        };
        let velocity = v4(&a.velocity)?;
        // GPU fields: (ρ, p, q = φ/d, A); j_d packed as (length, direction).
        let stored = v4(&self.fields)?;
        let packed: Vec<[u32; 2]> =
            bytemuck::cast_slice(&read_buffer(ctx, &self.jd, n * 8)?).to_vec();
        let d = 0.5 * self.params.spacing;
        Ok(Snapshot {
            position: v4(&a.position)?,
            material: velocity.iter().map(|v| v.w.to_bits()).collect(),
            velocity: velocity.iter().map(|v| v.truncate().extend(0.0)).collect(),
            concentration: f1(&a.concentration)?,
            temperature: f1(&a.temperature)?,
            fields: stored
                .iter()
                .map(|f| {
                    let delta = if f.z < 0.0 { (1.0 + f.z) / d } else { 0.0 };
                    let flag = if f.z > -0.5 { 1.0 } else { 0.0 };
                    Vec4::new(f.x, f.y, delta, flag)
                })
                .collect(),
            jd: packed
                .iter()
                .zip(&stored)
                .map(|(j, f)| decode_flux(*j).extend(f.w))
                .collect(),
        })
    }
}

/// Boundary positions as 21-bit fixed point per axis (two `u32`), over the boundary's bounding
/// box. Decoded by `boundary_position` in common/sph_boundary_grid.wgsl.
#[derive(Clone, Copy, Debug)]
pub struct BoundaryPacking {
    pub origin: Vec3,
    pub step: f32,
}

impl BoundaryPacking {
    const LEVELS: u32 = (1 << 21) - 1;

    pub fn fit(points: &[Vec3]) -> Self {
        let (lo, hi) = points.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), p| (lo.min(*p), hi.max(*p)),
        );
        if points.is_empty() {
            return Self {
                origin: Vec3::ZERO,
                step: 1.0,
            };
        }
        let extent = (hi - lo).max_element().max(1e-6);
        Self {
            origin: lo,
            step: extent / Self::LEVELS as f32,
        }
    }

    pub fn encode(&self, p: Vec3) -> [u32; 2] {
        let q = ((p - self.origin) / self.step)
            .round()
            .clamp(Vec3::ZERO, Vec3::splat(Self::LEVELS as f32))
            .as_uvec3();
        [q.x | (q.y << 21), (q.y >> 11) | (q.z << 10)]
    }

    pub fn decode(&self, w: [u32; 2]) -> Vec3 {
        let q = glam::UVec3::new(
            w[0] & 0x1f_ffff,
            (w[0] >> 21) | ((w[1] & 0x3ff) << 11),
            w[1] >> 10,
        );
        self.origin + q.as_vec3() * self.step
    }
}

/// Decodes `encode_flux` of common/sph.wgsl: length as f32 bits, direction octahedral in two
/// 16-bit snorms.
pub fn decode_flux(w: [u32; 2]) -> Vec3 {
    let m = f32::from_bits(w[0]);
    if m.is_nan() || m <= 0.0 {
        return Vec3::ZERO;
    }
    let snorm = |b: u32| ((b & 0xffff) as u16 as i16 as f32 / 32767.0).max(-1.0);
    let (ex, ey) = (snorm(w[1]), snorm(w[1] >> 16));
    let mut n = Vec3::new(ex, ey, 1.0 - ex.abs() - ey.abs());
    if n.z < 0.0 {
        let sx = if ex >= 0.0 { 1.0 } else { -1.0 };
        let sy = if ey >= 0.0 { 1.0 } else { -1.0 };
        n.x = (1.0 - ey.abs()) * sx;
        n.y = (1.0 - ex.abs()) * sy;
    }
    m * n.normalize()
}

/// Speeds above this mean the run exploded: ten times the free-fall speed over the domain
/// height, plus the fastest initial particle.
pub fn speed_limit(gravity: f32, height: f32, v0_max: f32) -> f32 {
    10.0 * (2.0 * gravity * height).sqrt() + 2.0 * v0_max + 1.0
}

fn make_pipeline(
    ctx: &GpuContext,
    file: &str,
    entry: &str,
    group0: &[&wgpu::Buffer],
    group1: Option<&wgpu::Buffer>,
) -> Pipeline {
    let group0: Vec<Option<&wgpu::Buffer>> = group0.iter().map(|b| Some(*b)).collect();
    make_pipeline_sparse(ctx, file, entry, &group0, group1)
}

/// A compute pipeline with an automatic layout, and its bind groups: `group0[k]` is bound at
/// binding k (`None` where the entry point does not use binding k).
fn make_pipeline_sparse(
    ctx: &GpuContext,
    file: &str,
    entry: &str,
    group0: &[Option<&wgpu::Buffer>],
    group1: Option<&wgpu::Buffer>,
) -> Pipeline {
    let source = shaders::source(file, super::gpu_types::WGSL_CONSTANTS)
        .expect("compiled-in shaders compose");
    ComputeStage::new(ctx, file, &source, entry, group0, group1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boundary_positions_round_trip_within_half_a_step() {
        let points = [
            Vec3::new(-0.0125, -0.0125, -0.0125),
            Vec3::new(0.8125, 0.5, 0.2125),
            Vec3::new(0.123_456, 0.333_333, 0.07),
        ];
        let packing = BoundaryPacking::fit(&points);
        assert!(packing.step < 0.5e-6, "step {}", packing.step);
        for p in points {
            let q = packing.decode(packing.encode(p));
            assert!(
                (q - p).abs().max_element() <= 0.51 * packing.step + 1e-7,
                "{p} -> {q}"
            );
        }
    }

    #[test]
    fn flux_decoding_inverts_the_octahedral_encoding() {
        // The WGSL encoder, transcribed (pack2x16snorm rounds to nearest).
        fn encode(v: Vec3) -> [u32; 2] {
            let m = v.length();
            let n = v / (v.x.abs() + v.y.abs() + v.z.abs());
            let (mut ex, mut ey) = (n.x, n.y);
            if n.z < 0.0 {
                ex = (1.0 - n.y.abs()) * if n.x >= 0.0 { 1.0 } else { -1.0 };
                ey = (1.0 - n.x.abs()) * if n.y >= 0.0 { 1.0 } else { -1.0 };
            }
            let s = |e: f32| ((e.clamp(-1.0, 1.0) * 32767.0).round() as i16 as u16) as u32;
            [m.to_bits(), s(ex) | (s(ey) << 16)]
        }
        for v in [
            Vec3::new(1e-7, -3e-7, 2e-7),
            Vec3::new(-0.3, 0.2, -0.9),
            Vec3::new(0.0, 0.0, -5.0),
            Vec3::new(2.0, -1.0, 0.0),
        ] {
            let d = decode_flux(encode(v));
            assert!((d - v).length() <= 1e-4 * v.length(), "{v} -> {d}");
        }
        assert_eq!(decode_flux([0, 0]), Vec3::ZERO);
    }
}
