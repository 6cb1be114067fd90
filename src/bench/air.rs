//! `sphlux bench air`: the air step of ch. 4 on the GPU, phase by phase, beside the SPH step
//! of the same scene, and the pressure solve with and without its preconditioner.
//!
//! **The air step by phase** (Alg. 4.1 lines 7–13). The scene ([`plume_settings`]) is a room
//! whose air grid is n³ cells of Δx = 2h (k = 2, the smallest Sec. 4.2.2 allows): a hot plate
//! (a 70 °C thermostat) under a puddle of 60 °C water, an inlet of warm moist air above it and a
//! warm blob of 40 °C air in the middle, so that classify, buoyancy, transport, the projection
//! and the heat exchange all have work. [`AirSim`] is built on the scene's [`GpuSolver`] as
//! `runtime::source` builds it, but not attached: each measured step is one SPH step (the
//! solver alone, submitted and waited for), then the air step phase by phase, each phase
//! recorded alone ([`AirSim::encode_phase`]), submitted and waited for, then one whole air
//! step ([`crate::sim::gpu::StepExtension::encode_step`], one command buffer). A time is
//! wall-clock from recording to the end of the wait (recording is part of the cost); the
//! figures are medians over the measured steps. Between steps the air adapts the CG iterations
//! it records as a coupled run does after each batch (`StepExtension::after_batch`: a few more
//! than the last solve needed). Where the device has
//! timestamp queries, each phase is also bracketed by timestamps (`gpu_ms`); llvmpipe's are
//! wrong for some passes, so the table prints them only as a second column, never in the
//! ratios.
//! As many steps again time the projection alone with the maximum recorded (what every step
//! recorded before that policy: after the GPU-side stop the rest dispatch nothing, but they
//! are recorded and cost their empty dispatches).
//!
//! **The solve** (line 11, kept from the first version of this bench): ms per solve and CG
//! iterations to the residual with plain CG and with MG-PCG, on a closed box of n³ cells
//! holding a random divergent velocity (the worst case: every wavelength present).
//!
//! Nothing here asserts a time.

use std::time::Instant;

use anyhow::Context;
use glam::DVec3;
use serde::Serialize;

use crate::air::gpu::projection::{Projection, ProjectionOptions};
use crate::air::gpu::AirBuffers;
use crate::air::pressure::Preconditioner;
use crate::air::setup::AirSetup;
use crate::air::sim::{AirPhase, AirSim};
use crate::air::{AirFields, AirGrid, AirParams, Axis, CellKind, FaceBoundary};
use crate::gpu::{GpuContext, GpuOptions, GpuTimer};
use crate::settings::Settings;
use crate::sim::gpu::{GpuSolver, StepExtension, PHASES};

use super::{median, ratio};

/// Options of `sphlux bench air`.
#[derive(Clone, Debug)]
pub struct AirBenchOptions {
    /// Cells per axis of the box.
    pub sizes: Vec<u32>,
    /// Steps (and solves per preconditioner) measured per size, after the warm-up.
    pub steps: u32,
    /// Coupled steps (SPH + air) before measuring, so the plume is moving.
    pub warmup_steps: u32,
    /// Relative residual the benchmark-box solve stops at.
    pub tolerance: f64,
    /// Most CG iterations per benchmark-box solve.
    pub max_iterations: u32,
}

impl Default for AirBenchOptions {
    fn default() -> Self {
        AirBenchOptions {
            sizes: vec![32, 64],
            steps: 3,
            warmup_steps: 3,
            tolerance: AirParams::default().pressure_tolerance,
            max_iterations: 1000,
        }
    }
}

/// One phase of the air step: median times over the measured steps.
#[derive(Serialize, Debug, Clone)]
pub struct AirPhaseTime {
    pub phase: String,
    /// Wall ms from recording the phase alone to the end of the wait.
    pub wall_ms: f64,
    /// GPU ms between timestamps around the phase; `None` without timestamp queries.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gpu_ms: Option<f64>,
}

/// The air step of the plume scene at one size, beside its SPH step.
#[derive(Serialize, Debug, Clone)]
pub struct AirStepRow {
    /// The n asked for (cells per axis).
    pub size: u32,
    /// Cells per axis the scene's grid has (n³ unless f32 rounding added a layer).
    pub dims: [u32; 3],
    pub cells: u64,
    /// Faces of all three axes (the velocity unknowns).
    pub faces: u64,
    /// Cells that are neither solid nor inlet at set-up.
    pub air_cells: u64,
    /// Bytes of the shared air fields ([`AirBuffers`]) and of the projection's own buffers.
    pub air_buffer_bytes: u64,
    pub projection_bytes: u64,
    pub multigrid_levels: usize,
    /// Fluid and boundary (rigid) particles of the SPH solver.
    pub particles: u32,
    pub boundary_particles: u32,
    /// Neighbour-grid cells of the SPH solver (edge h).
    pub sph_cells: u64,
    /// Steps measured (medians over these).
    pub steps: u32,
    /// Δτ of the last measured step (the SPH step's), ms.
    pub dt_ms: f64,
    /// The phases in the air step's order.
    pub phases: Vec<AirPhaseTime>,
    /// Sum of the phases' wall medians.
    pub phase_sum_ms: f64,
    /// One whole air step in one command buffer (wall, median).
    pub air_step_ms: f64,
    /// One SPH step of the same solver without the air (wall to its state readback, median).
    pub sph_step_ms: f64,
    /// GPU ms of the same (timestamps around the air step; the sum of the SPH step's timed
    /// phases, `sim::gpu::PHASES`); `None` without timestamp queries.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub air_step_gpu_ms: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sph_step_gpu_ms: Option<f64>,
    /// `air_step_ms / sph_step_ms`.
    pub air_over_sph: f64,
    /// CG iterations of the step's projection (median) and the last step's relative residual.
    pub projection_iterations: f64,
    pub projection_residual: f64,
    /// CG iterations recorded into each projection's command buffer.
    pub projection_recorded: u32,
    /// The projection alone (wall, median) with the maximum of CG iterations recorded over as
    /// many further steps, that maximum and the largest relative residual of those solves.
    pub projection_max_recorded_ms: f64,
    pub projection_max_recorded: f64,
    pub projection_max_recorded_residual: f64,
}

/// One measured solve of the benchmark box.
#[derive(Serialize, Debug, Clone)]
pub struct SolveTime {
    /// "CG" or "MG-PCG".
    pub variant: String,
    /// Wall ms per solve (median of the measured solves).
    pub ms: f64,
    /// CG iterations per solve (median).
    pub iterations: f64,
    /// Relative residual of the last solve.
    pub relative_residual: f64,
    /// Iterations recorded into the last command buffer.
    pub recorded: u32,
}

#[derive(Serialize, Debug, Clone)]
pub struct SolveRow {
    pub size: u32,
    pub cells: u32,
    pub multigrid_levels: usize,
    pub solves: Vec<SolveTime>,
}

#[derive(Serialize, Debug)]
pub struct AirBenchReport {
    pub adapter: crate::gpu::AdapterSummary,
    /// Whether `gpu_ms` columns were measured (timestamp queries).
    pub timestamps: bool,
    pub step_scene: &'static str,
    pub steps: Vec<AirStepRow>,
    pub solve_scene: &'static str,
    pub tolerance: f64,
    pub solves: Vec<SolveRow>,
}

/// Particle spacing of the plume scene [m] (h = 2 s = 1 cm, Δx = 2 cm as in `warm_plume`).
const PLUME_SPACING: f64 = 0.005;

/// The plume scene whose air grid is `n`³ cells of Δx = 2h: an open-top room L × 2L/3 × L,
/// since the solver's domain adds 2h on every side and half the scene's height on top
/// (`SolverParams::from_settings`), L = (2n − 4) h (less 1 % of h, so that f32 rounding adds
/// no layer). A 70 °C plate and a 60 °C puddle of three particle layers cover the middle
/// quarter of the floor; an inlet of 45 °C air at 60 % RH blows upwards above it.
pub fn plume_settings(n: u32) -> anyhow::Result<Settings> {
    let s = PLUME_SPACING;
    let h = 2.0 * s;
    let n = n.max(4) as f64;
    let l = (2.0 * n - 4.0) * h - 0.01 * h;
    let height = l / 1.5;
    let c = 0.5 * l;
    let (plate, puddle, inlet) = (0.125 * l, 0.125 * l - 0.5 * s, 0.1 * l);
    // Plate up to 2h; puddle 3 s above it; inlet one cell (2h) above the puddle.
    let (plate_top, puddle_top) = (2.0 * h, 2.0 * h + 3.0 * s);
    let inlet_lo = (puddle_top + h).min(0.5 * height);
    let text = format!(
        "name = \"bench_air_plume\"\n\
         [simulation]\nparticle_spacing = {s}\n\
         [[fluids]]\nshape = {{ kind = \"box\", min = [{}, {plate_top}, {}], max = [{}, {puddle_top}, {}] }}\n\
         temperature = {{ kind = \"constant\", value = 60.0 }}\n\
         [[boundaries]]\nkind = \"container\"\nmin = [0, 0, 0]\nmax = [{l}, {height}, {l}]\nopen_top = true\n\
         [[boundaries]]\nkind = \"box\"\nmin = [{}, 0, {}]\nmax = [{}, {plate_top}, {}]\ntemperature = 70.0\n\
         [air]\nenabled = true\ncell_size = {}\ntemperature = 20.0\nrelative_humidity = 0.4\n\
         vorticity = 0.2\nboundary = \"closed\"\n\
         [[air.inlets]]\nshape = {{ kind = \"box\", min = [{}, {inlet_lo}, {}], max = [{}, {}, {}] }}\n\
         velocity = [0.0, 0.05, 0.0]\ntemperature = 45.0\nrelative_humidity = 0.6\n",
        c - puddle,
        c - puddle,
        c + puddle,
        c + puddle,
        c - plate,
        c - plate,
        c + plate,
        c + plate,
        2.0 * h,
        c - inlet,
        c - inlet,
        c + inlet,
        inlet_lo + 2.0 * h,
        c + inlet,
    );
    Ok(crate::settings::parse_settings(
        &text,
        "bench air",
        "bench_air_plume",
    )?)
}

/// The warm blob: air cells within a quarter of the grid's shortest extent of its centre at
/// 40 °C.
fn add_warm_blob(setup: &mut AirSetup) {
    let g = setup.grid;
    let centre = g.origin + 0.5 * g.dims.as_dvec3() * g.dx;
    let r = 0.25 * g.dims.min_element() as f64 * g.dx;
    for c in 0..g.cell_count() {
        let (i, j, k) = g.cell_coords(c);
        if setup.fields.kind[c] == CellKind::Air && (g.cell_centre(i, j, k) - centre).length() < r {
            setup.fields.temperature[c] = 40.0;
        }
    }
}

/// Bytes of the fields every air pass shares.
fn air_buffer_bytes(b: &AirBuffers) -> u64 {
    let mut bytes = b.grid_uniform.size() + b.params.size() + b.inlets.size() + b.dt.size();
    bytes += b.velocity.iter().map(|v| v.size()).sum::<u64>();
    for x in [
        &b.temperature,
        &b.vapour,
        &b.kind,
        &b.solid,
        &b.cell_velocity,
        &b.pressure,
        &b.args,
    ] {
        bytes += x.size();
    }
    bytes
}

/// A pair of timestamps around what is recorded between [`Self::begin`] and [`Self::end`]
/// (empty passes carry them, so no pass of the air step changes).
struct Bracket {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    period_ns: f64,
}

impl Bracket {
    fn new(ctx: &GpuContext) -> Option<Bracket> {
        if !ctx
            .device
            .features()
            .contains(wgpu::Features::TIMESTAMP_QUERY)
        {
            return None;
        }
        Some(Bracket {
            set: ctx.device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("bench air timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: 2,
            }),
            resolve: ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("bench air timestamp resolve"),
                size: 16,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
            period_ns: ctx.queue.get_timestamp_period() as f64,
        })
    }

    fn stamp(&self, encoder: &mut wgpu::CommandEncoder, begin: Option<u32>, end: Option<u32>) {
        encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("bench air timestamp"),
            timestamp_writes: Some(wgpu::ComputePassTimestampWrites {
                query_set: &self.set,
                beginning_of_pass_write_index: begin,
                end_of_pass_write_index: end,
            }),
        });
    }

    fn read(&self, ctx: &GpuContext) -> anyhow::Result<f64> {
        let bytes = crate::gpu::read_buffer(ctx, &self.resolve, 16)?;
        let t: [u64; 2] = bytemuck::pod_read_unaligned(&bytes[..16]);
        Ok(t[1].saturating_sub(t[0]) as f64 * self.period_ns * 1e-6)
    }
}

/// Records `record` alone, submits it and waits: wall ms (recording included) and, with a
/// bracket, GPU ms between timestamps around it.
fn timed(
    ctx: &GpuContext,
    bracket: Option<&Bracket>,
    record: impl FnOnce(&mut wgpu::CommandEncoder),
) -> anyhow::Result<(f64, Option<f64>)> {
    let t0 = Instant::now();
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    if let Some(b) = bracket {
        b.stamp(&mut encoder, Some(0), None);
    }
    record(&mut encoder);
    if let Some(b) = bracket {
        b.stamp(&mut encoder, None, Some(1));
        encoder.resolve_query_set(&b.set, 0..2, &b.resolve, 0);
    }
    ctx.queue.submit([encoder.finish()]);
    ctx.wait_idle()?;
    let wall = t0.elapsed().as_secs_f64() * 1e3;
    let gpu = bracket.map(|b| b.read(ctx)).transpose()?;
    Ok((wall, gpu))
}

/// The plume scene at `n`: warm-up, then `opts.steps` measured steps.
fn step_row(
    ctx: &GpuContext,
    n: u32,
    opts: &AirBenchOptions,
    bracket: Option<&Bracket>,
    progress: bool,
) -> anyhow::Result<AirStepRow> {
    let settings = plume_settings(n)?;
    let mut solver = GpuSolver::from_settings(ctx, &settings)
        .with_context(|| format!("bench air: the {n}³ plume scene's solver"))?;
    let mut setup = AirSetup::from_settings(&settings)
        .map_err(|e| anyhow::anyhow!("bench air: {}: {}", e.path, e.message))?
        .context("bench air: the plume scene has no air")?;
    add_warm_blob(&mut setup);
    let grid = setup.grid;
    let air_cells = setup.fields.kind.iter().filter(|k| k.is_air()).count() as u64;
    let air = AirSim::new(ctx, setup, &solver)?;
    if progress {
        eprintln!(
            "bench air: {n}³ plume ({}×{}×{} cells, {} particles, {} boundary), {} warm-up steps ...",
            grid.dims.x,
            grid.dims.y,
            grid.dims.z,
            solver.particle_count(),
            solver.boundary_count(),
            opts.warmup_steps
        );
    }
    // A far target: every recorded step runs.
    let far = 1e6;
    for _ in 0..opts.warmup_steps {
        solver.run_batch(ctx, 1, far, None)?;
        timed(ctx, None, |e| air.encode_step(e))?;
        air.after_batch(ctx)?;
    }
    let steps = opts.steps.max(1) as usize;
    let (mut sph, mut sph_gpu) = (Vec::with_capacity(steps), Vec::with_capacity(steps));
    let (mut whole, mut whole_gpu) = (Vec::with_capacity(steps), Vec::with_capacity(steps));
    let mut timer = GpuTimer::new(ctx, PHASES.len() as u32);
    let mut wall = vec![Vec::with_capacity(steps); AirPhase::ALL.len()];
    let mut gpu = vec![Vec::with_capacity(steps); AirPhase::ALL.len()];
    let mut iterations = Vec::with_capacity(steps);
    let mut report = None;
    for s in 0..steps {
        // The wall time to the step state's readback; the GPU phases of the same step.
        timer.begin_frame();
        let t0 = Instant::now();
        solver.run_batch(ctx, 1, far, timer.supported().then_some(&mut timer))?;
        sph.push(t0.elapsed().as_secs_f64() * 1e3);
        let phases = timer.read(ctx);
        if !phases.is_empty() {
            sph_gpu.push(phases.iter().map(|t| t.ms).sum::<f64>());
        }
        for (i, &phase) in AirPhase::ALL.iter().enumerate() {
            let (w, g) = timed(ctx, bracket, |e| air.encode_phase(phase, e))?;
            wall[i].push(w);
            gpu[i].extend(g);
        }
        let r = air.projection.read_report(ctx)?;
        iterations.push(r.iterations as f64);
        report = Some(r);
        let (w, g) = timed(ctx, bracket, |e| air.encode_step(e))?;
        whole.push(w);
        whole_gpu.extend(g);
        air.after_batch(ctx)?;
        if progress {
            eprintln!(
                "bench air: {n}³ step {}: SPH {:.1} ms, air {:.1} ms",
                s + 1,
                sph[s],
                whole[s]
            );
        }
    }
    let report = report.context("bench air: no step measured")?;
    // The same steps once more with the maximum of CG iterations recorded (what every step
    // recorded before `AirSim::after_batch` adapted it): the projection alone timed, the
    // other phases untimed.
    let max_iterations = air.setup.params.pressure_max_iterations;
    let (mut policy, mut policy_recorded, mut policy_residual) =
        (Vec::with_capacity(steps), Vec::with_capacity(steps), 0.0f64);
    for _ in 0..steps {
        let next = max_iterations;
        air.projection.set_recorded_iterations(ctx, next);
        solver.run_batch(ctx, 1, far, None)?;
        use AirPhase::*;
        timed(ctx, None, |e| {
            for p in [StepArgs, Classify, Forces, Advection, Diffusion] {
                air.encode_phase(p, e);
            }
        })?;
        policy.push(timed(ctx, None, |e| air.encode_phase(Projection, e))?.0);
        timed(ctx, None, |e| air.encode_phase(Heat, e))?;
        let last = air.projection.read_report(ctx)?;
        policy_recorded.push(next as f64);
        policy_residual = policy_residual.max(last.relative_residual as f64);
    }
    let phases: Vec<AirPhaseTime> = AirPhase::ALL
        .iter()
        .enumerate()
        .map(|(i, p)| AirPhaseTime {
            phase: p.name().into(),
            wall_ms: median(&wall[i]),
            gpu_ms: (!gpu[i].is_empty()).then(|| median(&gpu[i])),
        })
        .collect();
    let (air_step_ms, sph_step_ms) = (median(&whole), median(&sph));
    let cells = grid.cell_count() as u64;
    let sph_dims = solver.coupling_sources().grid_dims;
    Ok(AirStepRow {
        size: n,
        dims: grid.dims.to_array(),
        cells,
        faces: Axis::ALL.iter().map(|&a| grid.face_count(a) as u64).sum(),
        air_cells,
        air_buffer_bytes: air_buffer_bytes(&air.buffers),
        projection_bytes: air.projection.gpu_bytes(),
        multigrid_levels: air.projection.level_count(),
        particles: solver.particle_count(),
        boundary_particles: solver.boundary_count(),
        sph_cells: sph_dims.x as u64 * sph_dims.y as u64 * sph_dims.z as u64,
        steps: steps as u32,
        dt_ms: solver.last_state().dt as f64 * 1e3,
        phase_sum_ms: phases.iter().map(|p| p.wall_ms).sum(),
        phases,
        air_step_ms,
        sph_step_ms,
        air_over_sph: ratio(air_step_ms, sph_step_ms),
        air_step_gpu_ms: (!whole_gpu.is_empty()).then(|| median(&whole_gpu)),
        sph_step_gpu_ms: (!sph_gpu.is_empty()).then(|| median(&sph_gpu)),
        projection_iterations: median(&iterations),
        projection_residual: report.relative_residual as f64,
        projection_recorded: report.recorded,
        projection_max_recorded_ms: median(&policy),
        projection_max_recorded: median(&policy_recorded),
        projection_max_recorded_residual: policy_residual,
    })
}

/// The benchmark box: n³ cells of 0.1 m, closed, a random divergent velocity (fixed seed).
pub fn divergent_box(n: u32) -> (AirGrid, AirFields<f32>) {
    let grid = AirGrid::new(
        DVec3::ZERO,
        DVec3::splat(n as f64 * 0.1),
        0.05,
        2,
        [FaceBoundary::Closed; 6],
    );
    let mut f = AirFields::<f32>::uniform(&grid, 20.0, 0.0);
    let mut s = 0x2545_f491_4f6c_dd1du64;
    for a in 0..3 {
        for (fi, u) in f.velocity[a].iter_mut().enumerate() {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let (i, j, k) = grid.face_coords(Axis::ALL[a], fi);
            let idx = [i, j, k];
            if idx[a] > 0 && idx[a] < grid.dims[a] as usize {
                *u = ((s >> 40) as f32 / (1u32 << 24) as f32) - 0.5;
            }
        }
    }
    (grid, f)
}

fn solve(
    ctx: &GpuContext,
    air: &AirBuffers,
    fields: &AirFields<f32>,
    opts: &AirBenchOptions,
    preconditioner: Preconditioner,
) -> anyhow::Result<(SolveTime, usize)> {
    let projection = Projection::new(
        ctx,
        air,
        &ProjectionOptions {
            preconditioner,
            recorded_iterations: opts.max_iterations,
        },
    )?;
    // Warm-up: the maximum recorded, then the policy (a few more than needed).
    air.upload(ctx, fields);
    let first = projection.run(ctx)?;
    let next = crate::air::gpu::projection::next_recorded_iterations(&first, opts.max_iterations);
    projection.set_recorded_iterations(ctx, next);
    let (mut ms, mut iterations, mut last) = (Vec::new(), Vec::new(), first);
    for _ in 0..opts.steps.max(1) {
        air.upload(ctx, fields);
        let t0 = Instant::now();
        last = projection.run(ctx)?;
        ms.push(t0.elapsed().as_secs_f64() * 1e3);
        iterations.push(last.iterations as f64);
    }
    Ok((
        SolveTime {
            variant: match preconditioner {
                Preconditioner::None => "CG".into(),
                Preconditioner::Multigrid => "MG-PCG".into(),
            },
            ms: median(&ms),
            iterations: median(&iterations),
            relative_residual: last.relative_residual as f64,
            recorded: last.recorded,
        },
        projection.level_count(),
    ))
}

fn solve_row(
    ctx: &GpuContext,
    n: u32,
    opts: &AirBenchOptions,
    progress: bool,
) -> anyhow::Result<SolveRow> {
    let params = AirParams {
        pressure_tolerance: opts.tolerance,
        pressure_max_iterations: opts.max_iterations,
        ..Default::default()
    };
    let (grid, fields) = divergent_box(n.max(1));
    let air = AirBuffers::new(ctx, &grid, &params, &[], &fields);
    let mut row = SolveRow {
        size: n,
        cells: grid.cell_count() as u32,
        multigrid_levels: 1,
        solves: Vec::new(),
    };
    for pc in [Preconditioner::None, Preconditioner::Multigrid] {
        if progress {
            eprintln!("bench air: {n}³ box, projection {pc:?} ...");
        }
        let (s, levels) = solve(ctx, &air, &fields, opts, pc)?;
        row.multigrid_levels = row.multigrid_levels.max(levels);
        row.solves.push(s);
    }
    Ok(row)
}

pub fn run(
    gpu: &GpuOptions,
    opts: &AirBenchOptions,
    progress: bool,
) -> anyhow::Result<AirBenchReport> {
    let ctx = GpuContext::new_headless(gpu)?;
    let bracket = Bracket::new(&ctx);
    let mut steps = Vec::new();
    let mut solves = Vec::new();
    for &n in &opts.sizes {
        let row = step_row(&ctx, n, opts, bracket.as_ref(), progress)?;
        if progress {
            eprint!("{}", format_step_row(&row));
        }
        steps.push(row);
        let row = solve_row(&ctx, n, opts, progress)?;
        if progress {
            eprint!("{}", format_solve_row(&row));
        }
        solves.push(row);
    }
    Ok(AirBenchReport {
        adapter: ctx.summary.clone(),
        timestamps: bracket.is_some(),
        step_scene: "plume: open-top room over an n³ air grid (Δx = 2h = 2 cm), 70 °C plate, \
                     60 °C puddle, 45 °C inlet, 40 °C blob",
        steps,
        solve_scene: "closed box of n³ cells, random divergent face velocities",
        tolerance: opts.tolerance,
        solves,
    })
}

fn format_step_row(r: &AirStepRow) -> String {
    let [x, y, z] = r.dims;
    let mut s = format!(
        "{x}×{y}×{z} air grid: {} cells, {} faces, {} air cells, {:.1} MiB air fields + {:.1} MiB \
         projection, {} MG levels; SPH: {} particles, {} boundary, {} grid cells; Δτ {:.2} ms; \
         median of {} steps\n",
        r.cells,
        r.faces,
        r.air_cells,
        r.air_buffer_bytes as f64 / 1048576.0,
        r.projection_bytes as f64 / 1048576.0,
        r.multigrid_levels,
        r.particles,
        r.boundary_particles,
        r.sph_cells,
        r.dt_ms,
        r.steps
    );
    let gpu = |g: Option<f64>| g.map_or("-".into(), |g| format!("{g:.2}"));
    for p in &r.phases {
        s.push_str(&format!(
            "  {:<22} {:>10.2} {:>10}\n",
            p.phase,
            p.wall_ms,
            gpu(p.gpu_ms)
        ));
    }
    let phase_gpu: Option<f64> = r.phases.iter().map(|p| p.gpu_ms).sum();
    for (what, wall, g) in [
        ("sum of the phases", r.phase_sum_ms, phase_gpu),
        ("air step (one batch)", r.air_step_ms, r.air_step_gpu_ms),
        ("SPH step", r.sph_step_ms, r.sph_step_gpu_ms),
    ] {
        s.push_str(&format!("  {what:<22} {wall:>10.2} {:>10}\n", gpu(g)));
    }
    s.push_str(&format!(
        "  air / SPH step {:.2} (wall); projection {} CG iterations (recorded {}), ‖r‖/‖b‖ {:.2e}\n",
        r.air_over_sph, r.projection_iterations, r.projection_recorded, r.projection_residual
    ));
    s.push_str(&format!(
        "  projection with all {} iterations recorded: {:.2} ms, ‖r‖/‖b‖ ≤ {:.2e}\n",
        r.projection_max_recorded, r.projection_max_recorded_ms, r.projection_max_recorded_residual
    ));
    s
}

fn format_solve_row(r: &SolveRow) -> String {
    let mut s = String::new();
    for p in &r.solves {
        s.push_str(&format!(
            "{:>5}³ {:>9} {:>3} {:>8} {:>10.2} {:>8.1} {:>9} {:>10.2e} {:>10.2}\n",
            r.size,
            r.cells,
            r.multigrid_levels,
            p.variant,
            p.ms,
            p.iterations,
            p.recorded,
            p.relative_residual,
            ratio(p.ms, p.iterations),
        ));
    }
    s
}

/// A plain-text table of the report.
pub fn format_report(r: &AirBenchReport) -> String {
    let mut s = format!(
        "adapter: {} ({}, {})\nair step by phase: {}\n  {:<22} {:>10} {:>10}\n",
        r.adapter.name,
        r.adapter.backend,
        r.adapter.device_type,
        r.step_scene,
        "phase",
        "wall ms",
        if r.timestamps {
            "GPU ms"
        } else {
            "(no GPU ms)"
        },
    );
    for row in &r.steps {
        s.push_str(&format_step_row(row));
    }
    s.push_str(&format!(
        "pressure solve: {}; tolerance {:e}\n{:>6} {:>9} {:>3} {:>8} {:>10} {:>8} {:>9} {:>10} {:>10}\n",
        r.solve_scene,
        r.tolerance,
        "grid",
        "cells",
        "MG",
        "solver",
        "ms/solve",
        "iter",
        "recorded",
        "‖r‖/‖b‖",
        "ms/iter"
    ));
    for row in &r.solves {
        s.push_str(&format_solve_row(row));
    }
    s
}
