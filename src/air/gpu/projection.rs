//! The pressure projection on the GPU (Alg. 4.1 line 11): right-hand side
//! (`air_divergence.wgsl`), preconditioned CG over the air cells (`air_cg_vector.wgsl`,
//! `air_cg_control.wgsl`, multigrid V-cycle `air_mg_coef.wgsl` + `air_mg_vcycle.wgsl`), the
//! null space per closed air region (`air_regions.wgsl`: the rhs made compatible, φ's mean
//! removed, per region labelled at set-up from the solid cells; see
//! [`crate::air::pressure`]) and the gradient subtraction on free faces
//! (`air_project.wgsl`). φ ends in [`AirBuffers::pressure`], the velocity in
//! [`AirBuffers::velocity`]. CPU twin: [`crate::air::pressure::project_with`].
//!
//! **GPU-side stop** (as PCISPH, `sph_pcisph_control.wgsl`): [`Projection::encode`] records a
//! fixed number of CG iterations ([`Projection::recorded_iterations`]) whose per-cell passes
//! are indirect dispatches; the control pass after each residual update zeroes their
//! arguments once ‖r‖ ≤ tol·‖b‖ (or the iterations allowed, `params.pressure_max_iterations`,
//! are spent), so the rest of the recorded iterations cost an empty dispatch each and no CPU
//! readback happens inside a solve. The iteration count and the final relative residual stay
//! in a small state buffer ([`Projection::state`], read with [`Projection::read_report`]).
//! Recording policy: the maximum at first; [`next_recorded_iterations`] records a few more
//! than the last solve needed, and the maximum again after a solve that ran out of recorded
//! iterations (its report says `capped`).
//!
//! Reductions are per-workgroup fixed-order trees summed in a fixed order by one workgroup,
//! the smoother writes each cell from one thread: two runs are bit-identical.
//!
//! **Skipped steps**: every dispatch but the first is indirect, through a slot of
//! [`AirBuffers::args`] (zero when the SPH step is skipped) or the CG's own arguments, which
//! `air_cg_reset.wgsl` rewrites from that step flag at the start (full, or zero when
//! skipped); it also clears the state only for a step that runs. So a skipped step leaves φ,
//! the velocity and the last report as they were.

use bytemuck::{Pod, Zeroable};

use crate::air::gpu::AirBuffers;
use crate::air::gpu_types::AIR_WORKGROUP;
use crate::air::pressure::multigrid::{self, Preconditioner};
use crate::air::pressure::{PressureReport, Regions, REGION_NONE};
use crate::air::Axis;
use crate::gpu::pass::{storage_read, storage_rw, uniform, Binding, ComputeKernel, Shader};
use crate::gpu::{BoundKernel, Constant, GpuContext, ReadbackError, ShaderError};

/// Threads of the one-workgroup control passes.
pub const CONTROL_THREADS: u32 = 256;
/// u32 words per indirect dispatch block in the argument buffer (one block per level).
pub const ARGS_STRIDE: u32 = 4;
/// Most workgroups per dispatch dimension (WebGPU's limit); larger dispatches are split
/// into rows.
pub const MAX_GROUPS_PER_DIMENSION: u32 = 65535;

/// Constants of the pressure passes (composed into every `air_*.wgsl` prelude).
pub const GPU_CONSTANTS: &[Constant] = &[
    Constant::u32("AIR_CG_CONTROL_THREADS", CONTROL_THREADS),
    Constant::u32("AIR_CG_ARGS_STRIDE", ARGS_STRIDE),
    Constant::f32("AIR_MG_COARSE_SCALE", multigrid::COARSE_SCALE as f32),
    Constant::u32("AIR_REGION_NONE", REGION_NONE),
];

/// `AirRegionConfig` of `shaders/air_regions.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct RegionConfigGpu {
    /// Closed air regions (static, from the solid cells).
    pub region_count: u32,
    /// Chunks of `AIR_WG` cells their cell lists fill.
    pub chunk_count: u32,
    pub cell_count: u32,
    pub _pad0: u32,
}

/// The closed regions' cell lists for `air_regions.wgsl`: every region's cells padded with
/// [`REGION_NONE`] to whole chunks of [`AIR_WORKGROUP`] cells, and each region's first chunk
/// (and the end).
pub fn region_chunks(regions: &Regions) -> (Vec<u32>, Vec<u32>) {
    let wg = AIR_WORKGROUP as usize;
    let mut cells = Vec::new();
    let mut starts = vec![0u32];
    for members in &regions.cells {
        cells.extend(members.iter().map(|&c| c as u32));
        cells.resize(cells.len().div_ceil(wg) * wg, REGION_NONE);
        starts.push((cells.len() / wg) as u32);
    }
    (cells, starts)
}

/// `AirCgState` of `shaders/common/air_cg.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct CgStateGpu {
    pub iteration: u32,
    pub done: u32,
    pub converged: u32,
    pub singular: u32,
    pub solvable: f32,
    /// Unused (0): the means removed are per closed region ([`Projection::region_count`]).
    pub rhs_mean: f32,
    /// Unused (0), as `rhs_mean`.
    pub phi_mean: f32,
    pub bb: f32,
    pub rr: f32,
    pub rz: f32,
    pub alpha: f32,
    pub beta: f32,
    pub relative_residual: f32,
    pub recorded: u32,
    pub _pad0: u32,
    pub _pad1: u32,
}

/// `AirCgConfig` of `shaders/common/air_cg.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct CgConfigGpu {
    pub recorded: u32,
    pub partial_count: u32,
    pub level_count: u32,
    pub _pad0: u32,
}

/// `AirMgLevel` of `shaders/common/air_cg.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct MgLevelGpu {
    pub dims: [u32; 3],
    pub cell_count: u32,
    pub fine_dims: [u32; 3],
    pub fine_count: u32,
}

/// Workgroups for `count` threads of [`AIR_WORKGROUP`], split into rows of at most
/// [`MAX_GROUPS_PER_DIMENSION`] (the shaders index `wg.x + wg.y · nwg.x`).
pub fn groups(count: u32) -> [u32; 3] {
    let g = count.div_ceil(AIR_WORKGROUP).max(1);
    if g > MAX_GROUPS_PER_DIMENSION {
        [
            MAX_GROUPS_PER_DIMENSION,
            g.div_ceil(MAX_GROUPS_PER_DIMENSION),
            1,
        ]
    } else {
        [g, 1, 1]
    }
}

/// What one GPU solve did (from [`Projection::state`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GpuPressureReport {
    /// CG iterations run.
    pub iterations: u32,
    /// ‖r‖/‖b‖ of the recursively updated residual at the end (0 with a zero right-hand side).
    pub relative_residual: f32,
    /// Stopped at ‖r‖ ≤ tol·‖b‖.
    pub converged: bool,
    /// Iterations recorded into the command buffer.
    pub recorded: u32,
    /// No air cell touches an open face (the whole grid is closed regions).
    pub singular: bool,
}

impl GpuPressureReport {
    pub fn from_state(s: &CgStateGpu) -> Self {
        GpuPressureReport {
            iterations: s.iteration,
            relative_residual: s.relative_residual,
            converged: s.converged != 0,
            recorded: s.recorded,
            singular: s.singular != 0,
        }
    }
    /// It stopped unconverged because the recorded iterations ran out before the maximum.
    pub fn capped(&self, max_iterations: u32) -> bool {
        !self.converged && self.iterations >= self.recorded && self.recorded < max_iterations
    }
    pub fn report(&self) -> PressureReport {
        PressureReport {
            iterations: self.iterations,
            relative_residual: self.relative_residual as f64,
        }
    }
}

/// Iterations to record for the next solve after `last`: the maximum after a capped solve,
/// else the last count and a margin of 3 (the right-hand side changes slowly from step to
/// step), at most `max_iterations`.
pub fn next_recorded_iterations(last: &GpuPressureReport, max_iterations: u32) -> u32 {
    if last.capped(max_iterations) {
        max_iterations
    } else {
        (last.iterations + 3).min(max_iterations).max(1)
    }
}

/// How the GPU projection is set up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProjectionOptions {
    pub preconditioner: Preconditioner,
    /// CG iterations recorded per solve (normally `params.pressure_max_iterations`).
    pub recorded_iterations: u32,
}

impl Default for ProjectionOptions {
    fn default() -> Self {
        ProjectionOptions {
            preconditioner: Preconditioner::Multigrid,
            recorded_iterations: crate::air::AirParams::default().pressure_max_iterations,
        }
    }
}

/// Buffers and kernels of one multigrid level.
struct Level {
    cells: u32,
    uniform: wgpu::Buffer,
    coef: wgpu::Buffer,
    /// Own right-hand side and iterate (coarse levels; the finest uses the CG's r and z).
    b: Option<wgpu::Buffer>,
    z: Option<wgpu::Buffer>,
}

struct LevelKernels {
    coef: BoundKernel,
    first: BoundKernel,
    red: BoundKernel,
    black: BoundKernel,
    /// Coarse levels: restriction into this level, prolongation from it.
    restrict: Option<BoundKernel>,
    prolong: Option<BoundKernel>,
}

/// The GPU pressure projection of one [`AirBuffers`].
pub struct Projection {
    preconditioner: Preconditioner,
    /// CG iterations [`Self::encode`] records; atomic so that the owner of a shared
    /// (`Arc`) air step may adapt it between batches ([`next_recorded_iterations`]).
    recorded: std::sync::atomic::AtomicU32,
    levels: Vec<Level>,
    kernels: Vec<LevelKernels>,
    r: wgpu::Buffer,
    z: wgpu::Buffer,
    p: wgpu::Buffer,
    q: wgpu::Buffer,
    partials: wgpu::Buffer,
    state: wgpu::Buffer,
    config: wgpu::Buffer,
    config_value: CgConfigGpu,
    args: wgpu::Buffer,
    /// `args` of a solve that runs (the reset pass's source; kept for its bind group).
    _args_full: wgpu::Buffer,
    /// `AirBuffers::args` and this projection's slots in it (all zero when the step is
    /// skipped): per level the coefficient pass, all cells, all faces.
    air_args: wgpu::Buffer,
    level_slots: Vec<u64>,
    cell_slot: u64,
    face_slot: u64,
    reset: BoundKernel,
    divergence: BoundKernel,
    remove_mean: BoundKernel,
    control_mean: BoundKernel,
    control_start: BoundKernel,
    control_alpha: BoundKernel,
    control_check: BoundKernel,
    control_beta: BoundKernel,
    matvec: BoundKernel,
    update: BoundKernel,
    dot_rz: BoundKernel,
    update_p: BoundKernel,
    /// Per closed region (none: `region_count` 0): chunk sums and means of r, then of φ,
    /// and φ's shift (`air_regions.wgsl`).
    region_count: u32,
    region_partials_r: BoundKernel,
    region_partials_phi: BoundKernel,
    region_means: BoundKernel,
    region_shift_phi: BoundKernel,
    chunk_slot: u64,
    region_slot: u64,
    project: BoundKernel,
}

fn shader(ctx: &GpuContext, file: &str) -> Result<Shader, ShaderError> {
    Shader::new(ctx, file, &crate::air::wgsl_constants())
}

/// A kernel of `entry` bound to `(binding, buffer)` pairs (declaration and resource at once).
fn bind(
    ctx: &GpuContext,
    kernel: &ComputeKernel,
    b: &[(Binding, &wgpu::Buffer)],
) -> Result<BoundKernel, ShaderError> {
    let bufs: Vec<(&str, &wgpu::Buffer)> = b.iter().map(|(d, buf)| (d.name, *buf)).collect();
    kernel.bind(ctx, &bufs)
}

fn compute(
    ctx: &GpuContext,
    shader: &Shader,
    entry: &str,
    b: &[(Binding, &wgpu::Buffer)],
) -> Result<ComputeKernel, ShaderError> {
    let decl: Vec<Binding> = b.iter().map(|(d, _)| *d).collect();
    shader.compute(ctx, entry, &decl)
}

fn kernel(
    ctx: &GpuContext,
    shader: &Shader,
    entry: &str,
    b: &[(Binding, &wgpu::Buffer)],
) -> Result<BoundKernel, ShaderError> {
    bind(ctx, &compute(ctx, shader, entry, b)?, b)
}

impl Projection {
    pub fn new(
        ctx: &GpuContext,
        air: &AirBuffers,
        options: &ProjectionOptions,
    ) -> Result<Self, ShaderError> {
        let device = &ctx.device;
        let grid = &air.grid;
        let cells = grid.cell_count() as u32;
        let faces = Axis::ALL.iter().map(|&a| grid.face_count(a) as u32).sum();
        let storage = |label: &str, bytes: u64, extra: wgpu::BufferUsages| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: bytes.max(16),
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_SRC
                    | wgpu::BufferUsages::COPY_DST
                    | extra,
                mapped_at_creation: false,
            })
        };
        let none = wgpu::BufferUsages::empty();
        let uniform_buf = |label: &str, bytes: &[u8]| {
            use wgpu::util::DeviceExt;
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytes,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            })
        };
        let dims = match options.preconditioner {
            Preconditioner::None => vec![grid.dims.to_array()],
            Preconditioner::Multigrid => multigrid::level_dims(grid.dims.to_array()),
        };
        let mut levels = Vec::new();
        for (l, d) in dims.iter().enumerate() {
            let n = d[0] * d[1] * d[2];
            let fine = if l == 0 { *d } else { dims[l - 1] };
            let value = MgLevelGpu {
                dims: *d,
                cell_count: n,
                fine_dims: fine,
                fine_count: fine[0] * fine[1] * fine[2],
            };
            levels.push(Level {
                cells: n,
                uniform: uniform_buf("air mg level", bytemuck::bytes_of(&value)),
                coef: storage("air mg coef", n as u64 * 16, none),
                b: (l > 0).then(|| storage("air mg b", n as u64 * 4, none)),
                z: (l > 0).then(|| storage("air mg z", n as u64 * 4, none)),
            });
        }
        let n4 = cells as u64 * 4;
        let r = storage("air cg r", n4, none);
        let z = storage("air cg z", n4, none);
        let p = storage("air cg p", n4, none);
        let q = storage("air cg q", n4, none);
        let g0 = groups(cells);
        let partial_count = g0[0] * g0[1];
        let partials = storage("air cg partials", partial_count as u64 * 16, none);
        let state = storage(
            "air cg state",
            std::mem::size_of::<CgStateGpu>() as u64,
            none,
        );
        let config_value = CgConfigGpu {
            recorded: options.recorded_iterations,
            partial_count,
            level_count: levels.len() as u32,
            _pad0: 0,
        };
        let config = uniform_buf("air cg config", bytemuck::bytes_of(&config_value));
        let mut full = vec![0u32; levels.len() * ARGS_STRIDE as usize];
        for (l, level) in levels.iter().enumerate() {
            let g = groups(level.cells);
            full[l * ARGS_STRIDE as usize..l * ARGS_STRIDE as usize + 3].copy_from_slice(&g);
        }
        let args = storage(
            "air cg args",
            full.len() as u64 * 4,
            wgpu::BufferUsages::INDIRECT,
        );
        let args_full = storage("air cg full args", full.len() as u64 * 4, none);
        let level_slots: Vec<u64> = levels
            .iter()
            .map(|l| air.dispatch_slot(ctx, groups(l.cells)))
            .collect();
        let cell_slot = air.dispatch_slot(ctx, groups(cells));
        let face_slot = air.dispatch_slot(ctx, groups(faces));
        ctx.queue
            .write_buffer(&args_full, 0, bytemuck::cast_slice(&full));

        let l0 = &levels[0];
        let z_or_r = match options.preconditioner {
            Preconditioner::None => &r,
            Preconditioner::Multigrid => &z,
        };

        let reset = kernel(
            ctx,
            &shader(ctx, "air_cg_reset.wgsl")?,
            "cg_reset",
            &[
                (uniform("config"), &config),
                (storage_read("air_args"), &air.args),
                (storage_read("args_full"), &args_full),
                (storage_rw("args"), &args),
                (storage_rw("state"), &state),
            ],
        )?;
        // Closed regions, labelled once from the static solid cells (pressure module
        // comment: liquid cells count as air here).
        let regions = Regions::closed(grid, |c| !air.solid_cells.get(c).copied().unwrap_or(false));
        let (region_cells, starts) = region_chunks(&regions);
        let region_count = regions.cells.len() as u32;
        let chunk_count = (region_cells.len() / AIR_WORKGROUP as usize) as u32;
        let init = |label: &str, bytes: &[u8], usage: wgpu::BufferUsages| {
            use wgpu::util::DeviceExt;
            let mut padded = bytes.to_vec();
            padded.resize(bytes.len().max(16), 0);
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: &padded,
                usage,
            })
        };
        let st = wgpu::BufferUsages::STORAGE;
        let region_config = init(
            "air region config",
            bytemuck::bytes_of(&RegionConfigGpu {
                region_count,
                chunk_count,
                cell_count: cells,
                _pad0: 0,
            }),
            wgpu::BufferUsages::UNIFORM,
        );
        let region_of = init(
            "air region of cell",
            bytemuck::cast_slice(&regions.of_cell),
            st,
        );
        let region_list = init("air region cells", bytemuck::cast_slice(&region_cells), st);
        let region_starts = init("air region chunks", bytemuck::cast_slice(&starts), st);
        let chunk_sums = storage("air region chunk sums", chunk_count as u64 * 8, none);
        let region_mean = storage("air region means", region_count as u64 * 4, none);
        let reg = shader(ctx, "air_regions.wgsl")?;
        let partials_of = |values: &wgpu::Buffer| {
            kernel(
                ctx,
                &reg,
                "region_partials",
                &[
                    (uniform("regions"), &region_config),
                    (storage_read("coef"), &levels[0].coef),
                    (storage_rw("values"), values),
                    (storage_read("region_cells"), &region_list),
                    (storage_rw("chunk_sums"), &chunk_sums),
                ],
            )
        };
        let region_partials_r = partials_of(&r)?;
        let region_partials_phi = partials_of(&air.pressure)?;
        let region_means = kernel(
            ctx,
            &reg,
            "region_means",
            &[
                (uniform("regions"), &region_config),
                (storage_rw("chunk_sums"), &chunk_sums),
                (storage_read("region_chunks"), &region_starts),
                (storage_rw("region_mean"), &region_mean),
            ],
        )?;
        let region_shift_phi = kernel(
            ctx,
            &reg,
            "region_shift",
            &[
                (uniform("regions"), &region_config),
                (storage_read("coef"), &levels[0].coef),
                (storage_rw("values"), &air.pressure),
                (storage_rw("region_mean"), &region_mean),
                (storage_read("region_of"), &region_of),
            ],
        )?;
        let chunk_slot = air.dispatch_slot(ctx, groups(chunk_count * AIR_WORKGROUP));
        let region_slot = air.dispatch_slot(
            ctx,
            [
                region_count.clamp(1, MAX_GROUPS_PER_DIMENSION),
                region_count.div_ceil(MAX_GROUPS_PER_DIMENSION).max(1),
                1,
            ],
        );

        let div = shader(ctx, "air_divergence.wgsl")?;
        let divergence = kernel(
            ctx,
            &div,
            "divergence",
            &[
                (uniform("grid"), &air.grid_uniform),
                (storage_read("coef"), &l0.coef),
                (storage_read("velocity_x"), &air.velocity[0]),
                (storage_read("velocity_y"), &air.velocity[1]),
                (storage_read("velocity_z"), &air.velocity[2]),
                (storage_rw("r"), &r),
                (storage_rw("x"), &air.pressure),
                (storage_rw("partials"), &partials),
            ],
        )?;
        let remove_mean = kernel(
            ctx,
            &div,
            "remove_mean",
            &[
                (uniform("grid"), &air.grid_uniform),
                (storage_read("coef"), &l0.coef),
                (storage_read("region_of"), &region_of),
                (storage_read("region_mean"), &region_mean),
                (storage_rw("r"), &r),
                (storage_rw("partials"), &partials),
            ],
        )?;

        let ctl = shader(ctx, "air_cg_control.wgsl")?;
        let scalar = [
            (uniform("config"), &config),
            (storage_read("partials"), &partials),
            (storage_rw("state"), &state),
        ];
        let stopping = [
            (uniform("config"), &config),
            (storage_read("partials"), &partials),
            (storage_rw("state"), &state),
            (storage_rw("args"), &args),
        ];
        let stopping_params = [
            (uniform("params"), &air.params),
            (uniform("config"), &config),
            (storage_read("partials"), &partials),
            (storage_rw("state"), &state),
            (storage_rw("args"), &args),
        ];
        let control_mean = kernel(ctx, &ctl, "control_mean", &scalar)?;
        let control_start = kernel(ctx, &ctl, "control_start", &stopping_params)?;
        let control_alpha = kernel(ctx, &ctl, "control_alpha", &stopping)?;
        let control_check = kernel(ctx, &ctl, "control_check", &stopping_params)?;
        let control_beta = kernel(ctx, &ctl, "control_beta", &scalar)?;

        let vec = shader(ctx, "air_cg_vector.wgsl")?;
        let lv = (uniform("level"), &l0.uniform);
        let matvec = kernel(
            ctx,
            &vec,
            "matvec",
            &[
                lv,
                (storage_read("coef"), &l0.coef),
                (storage_read("p_in"), &p),
                (storage_rw("q"), &q),
                (storage_rw("partials"), &partials),
            ],
        )?;
        let update = kernel(
            ctx,
            &vec,
            "update",
            &[
                lv,
                (storage_read("state"), &state),
                (storage_read("p_in"), &p),
                (storage_read("q_in"), &q),
                (storage_rw("x"), &air.pressure),
                (storage_rw("r"), &r),
                (storage_rw("partials"), &partials),
            ],
        )?;
        let dot_rz = kernel(
            ctx,
            &vec,
            "dot_rz",
            &[
                lv,
                (storage_read("r_in"), &r),
                (storage_read("z_in"), z_or_r),
                (storage_rw("partials"), &partials),
            ],
        )?;
        let update_p = kernel(
            ctx,
            &vec,
            "update_p",
            &[
                lv,
                (storage_read("state"), &state),
                (storage_read("z_in"), z_or_r),
                (storage_rw("p"), &p),
            ],
        )?;
        let proj = shader(ctx, "air_project.wgsl")?;
        let project = kernel(
            ctx,
            &proj,
            "project",
            &[
                (uniform("grid"), &air.grid_uniform),
                (storage_read("kind"), &air.kind),
                (storage_read("phi"), &air.pressure),
                (storage_rw("velocity_x"), &air.velocity[0]),
                (storage_rw("velocity_y"), &air.velocity[1]),
                (storage_rw("velocity_z"), &air.velocity[2]),
            ],
        )?;

        let coef_shader = shader(ctx, "air_mg_coef.wgsl")?;
        let vc = shader(ctx, "air_mg_vcycle.wgsl")?;
        let b_of = |l: usize| levels[l].b.as_ref().unwrap_or(&r);
        let z_of = |l: usize| levels[l].z.as_ref().unwrap_or(&z);
        let smooth_decl = |l: usize| {
            [
                (uniform("level"), &levels[l].uniform),
                (storage_read("coef"), &levels[l].coef),
                (storage_read("b"), b_of(l)),
                (storage_rw("z"), z_of(l)),
            ]
        };
        let first_k = compute(ctx, &vc, "smooth_first", &smooth_decl(0))?;
        let red_k = compute(ctx, &vc, "smooth_red", &smooth_decl(0))?;
        let black_k = compute(ctx, &vc, "smooth_black", &smooth_decl(0))?;
        let mut kernels = Vec::new();
        let mut coarse_k: Option<[ComputeKernel; 3]> = None;
        for l in 0..levels.len() {
            let s = smooth_decl(l);
            let (coef, restrict, prolong) = if l == 0 {
                let fine = [
                    (uniform("grid"), &air.grid_uniform),
                    (storage_read("kind"), &air.kind),
                    (storage_rw("coef"), &levels[0].coef),
                ];
                (kernel(ctx, &coef_shader, "coef_fine", &fine)?, None, None)
            } else {
                let c_decl = [
                    (uniform("level"), &levels[l].uniform),
                    (storage_read("fine_coef"), &levels[l - 1].coef),
                    (storage_rw("coef"), &levels[l].coef),
                ];
                let r_decl = [
                    (uniform("level"), &levels[l].uniform),
                    (storage_read("fine_coef"), &levels[l - 1].coef),
                    (storage_read("fine_b"), b_of(l - 1)),
                    (storage_read("fine_z_in"), z_of(l - 1)),
                    (storage_rw("coarse_b"), b_of(l)),
                ];
                let p_decl = [
                    (uniform("level"), &levels[l].uniform),
                    (storage_read("fine_coef"), &levels[l - 1].coef),
                    (storage_read("coarse_z"), z_of(l)),
                    (storage_rw("fine_z"), z_of(l - 1)),
                ];
                if coarse_k.is_none() {
                    coarse_k = Some([
                        compute(ctx, &coef_shader, "coef_coarse", &c_decl)?,
                        compute(ctx, &vc, "restrict_residual", &r_decl)?,
                        compute(ctx, &vc, "prolong", &p_decl)?,
                    ]);
                }
                let [ck, rk, pk] = coarse_k.as_ref().expect("set above");
                (
                    bind(ctx, ck, &c_decl)?,
                    Some(bind(ctx, rk, &r_decl)?),
                    Some(bind(ctx, pk, &p_decl)?),
                )
            };
            kernels.push(LevelKernels {
                coef,
                first: bind(ctx, &first_k, &s)?,
                red: bind(ctx, &red_k, &s)?,
                black: bind(ctx, &black_k, &s)?,
                restrict,
                prolong,
            });
        }

        Ok(Projection {
            preconditioner: options.preconditioner,
            recorded: options.recorded_iterations.into(),
            levels,
            kernels,
            r,
            z,
            p,
            q,
            partials,
            state,
            config,
            config_value,
            args,
            _args_full: args_full,
            air_args: air.args.clone(),
            level_slots,
            cell_slot,
            face_slot,
            reset,
            divergence,
            remove_mean,
            control_mean,
            control_start,
            control_alpha,
            control_check,
            control_beta,
            matvec,
            update,
            dot_rz,
            update_p,
            region_count,
            region_partials_r,
            region_partials_phi,
            region_means,
            region_shift_phi,
            chunk_slot,
            region_slot,
            project,
        })
    }

    pub fn preconditioner(&self) -> Preconditioner {
        self.preconditioner
    }

    /// Closed air regions (labelled at set-up from the solid cells), each with its own mean
    /// removal.
    pub fn region_count(&self) -> usize {
        self.region_count as usize
    }

    /// Multigrid levels (1 without the preconditioner).
    pub fn level_count(&self) -> usize {
        self.levels.len()
    }

    /// CG iterations the next [`Self::encode`] records.
    pub fn recorded_iterations(&self) -> u32 {
        self.recorded.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// Sets the iterations recorded per solve (see [`next_recorded_iterations`]); takes effect
    /// with the next recording (the control pass's copy with the next submission).
    pub fn set_recorded_iterations(&self, ctx: &GpuContext, n: u32) {
        self.recorded.store(n, std::sync::atomic::Ordering::Relaxed);
        let config = CgConfigGpu {
            recorded: n,
            ..self.config_value
        };
        ctx.queue
            .write_buffer(&self.config, 0, bytemuck::bytes_of(&config));
    }

    /// The solve's state buffer ([`CgStateGpu`]), for a readback once per frame.
    pub fn state(&self) -> &wgpu::Buffer {
        &self.state
    }

    /// The indirect argument buffer (one block of [`ARGS_STRIDE`] words per level).
    pub fn args(&self) -> &wgpu::Buffer {
        &self.args
    }

    /// The CG residual, direction and scratch vectors (tests).
    pub fn vectors(&self) -> [&wgpu::Buffer; 5] {
        [&self.r, &self.z, &self.p, &self.q, &self.partials]
    }

    /// Bytes of the solver's own buffers.
    pub fn gpu_bytes(&self) -> u64 {
        let mut b = self.r.size() + self.z.size() + self.p.size() + self.q.size();
        b += self.partials.size() + self.args.size() * 2 + self.state.size();
        for l in &self.levels {
            b += l.coef.size();
            b += l.b.as_ref().map_or(0, |x| x.size()) + l.z.as_ref().map_or(0, |x| x.size());
        }
        b
    }

    /// Reads the state of the last solve (blocks).
    pub fn read_state(&self, ctx: &GpuContext) -> Result<CgStateGpu, ReadbackError> {
        let bytes = crate::gpu::read_buffer(ctx, &self.state, self.state.size())?;
        Ok(bytemuck::pod_read_unaligned(
            &bytes[..std::mem::size_of::<CgStateGpu>()],
        ))
    }

    pub fn read_report(&self, ctx: &GpuContext) -> Result<GpuPressureReport, ReadbackError> {
        Ok(GpuPressureReport::from_state(&self.read_state(ctx)?))
    }

    /// Through a slot of `AirBuffers::args` (nothing when the step is skipped).
    fn stepped(&self, k: &BoundKernel, c: &mut wgpu::ComputePass<'_>, slot: u64) {
        k.dispatch_indirect(c, &self.air_args, slot);
    }

    fn indirect(&self, k: &BoundKernel, c: &mut wgpu::ComputePass<'_>, level: usize) {
        k.dispatch_indirect(c, &self.args, (level as u32 * ARGS_STRIDE * 4) as u64);
    }

    /// z = M⁻¹ r: one V-cycle (multigrid::v_cycle's order of sweeps), indirect.
    fn encode_v_cycle(&self, c: &mut wgpu::ComputePass<'_>) {
        if self.preconditioner == Preconditioner::None {
            return;
        }
        let last = self.levels.len() - 1;
        for (l, k) in self.kernels.iter().enumerate() {
            let pairs = if l == last {
                multigrid::COARSEST_SWEEPS
            } else {
                multigrid::SWEEPS
            };
            self.indirect(&k.first, c, l);
            self.indirect(&k.black, c, l);
            for _ in 1..pairs {
                self.indirect(&k.red, c, l);
                self.indirect(&k.black, c, l);
            }
            if l == last {
                for _ in 0..pairs {
                    self.indirect(&k.black, c, l);
                    self.indirect(&k.red, c, l);
                }
            } else if let Some(r) = &self.kernels[l + 1].restrict {
                self.indirect(r, c, l + 1);
            }
        }
        for l in (0..last).rev() {
            if let Some(p) = &self.kernels[l + 1].prolong {
                self.indirect(p, c, l);
            }
            let k = &self.kernels[l];
            for _ in 0..multigrid::SWEEPS {
                self.indirect(&k.black, c, l);
                self.indirect(&k.red, c, l);
            }
        }
    }

    /// Records one whole projection: level operators, right-hand side, the recorded CG
    /// iterations (those after the stop dispatch nothing), φ's mean and the gradient.
    pub fn encode(&self, encoder: &mut wgpu::CommandEncoder) {
        let mut c = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("air pressure projection"),
            timestamp_writes: None,
        });
        // The CG's own arguments from the step flag (zero when the step is skipped), then
        // everything else indirect, so a skipped step changes neither φ, u nor the report.
        self.reset.dispatch(&mut c, 1, 1, 1);
        let one = crate::air::gpu_types::args::ONE;
        for (k, &slot) in self.kernels.iter().zip(&self.level_slots) {
            self.stepped(&k.coef, &mut c, slot);
        }
        self.stepped(&self.divergence, &mut c, self.cell_slot);
        self.stepped(&self.control_mean, &mut c, one);
        // The compatibility condition per closed region: rhs minus its region's mean.
        if self.region_count > 0 {
            self.stepped(&self.region_partials_r, &mut c, self.chunk_slot);
            self.stepped(&self.region_means, &mut c, self.region_slot);
        }
        self.stepped(&self.remove_mean, &mut c, self.cell_slot);
        self.stepped(&self.control_start, &mut c, one);
        // The first direction p = M⁻¹ b.
        self.encode_v_cycle(&mut c);
        self.indirect(&self.dot_rz, &mut c, 0);
        self.stepped(&self.control_beta, &mut c, one);
        self.indirect(&self.update_p, &mut c, 0);
        for _ in 0..self.recorded_iterations() {
            self.indirect(&self.matvec, &mut c, 0);
            self.stepped(&self.control_alpha, &mut c, one);
            self.indirect(&self.update, &mut c, 0);
            self.stepped(&self.control_check, &mut c, one);
            self.encode_v_cycle(&mut c);
            self.indirect(&self.dot_rz, &mut c, 0);
            self.stepped(&self.control_beta, &mut c, one);
            self.indirect(&self.update_p, &mut c, 0);
        }
        // φ's constant per closed region: its mean there removed.
        if self.region_count > 0 {
            self.stepped(&self.region_partials_phi, &mut c, self.chunk_slot);
            self.stepped(&self.region_means, &mut c, self.region_slot);
            self.stepped(&self.region_shift_phi, &mut c, self.cell_slot);
        }
        self.stepped(&self.project, &mut c, self.face_slot);
    }

    /// Encodes, submits and waits for one projection, then reads its report (tests, bench).
    pub fn run(&self, ctx: &GpuContext) -> Result<GpuPressureReport, ReadbackError> {
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        self.encode(&mut encoder);
        ctx.queue.submit([encoder.finish()]);
        self.read_report(ctx)
    }
}
