//! The GPU SPH solver: Alg. 3.1 of the dissertation as WGSL compute passes (one file per pass in
//! `shaders/sph_*.wgsl`), with the CPU reference in [`super::reference`].
//!
//! Data flow of one step (all on the GPU, no readback), one module per stage:
//!
//! 1. [`stepping`] (`sph_time_step`): CFL Δt from last step's maxima; indirect dispatch
//!    arguments from the live particle count (zero once the frame's target time is reached,
//!    so a batch of recorded steps ends early for free).
//! 2. [`grid`]: `sph_grid_count` (clear, count), `sph_scan` (exclusive prefix sum),
//!    `sph_grid_scatter`, `sph_grid_sort_cells` (deterministic in-cell order), `sph_reorder`
//!    (state A → cell-ordered working copy B).
//! 3. [`density`] (`sph_density`), [`surface`] (`sph_normals`: normals and surface indicator;
//!    `sph_surface_area`).
//! 4. [`forces`] (`sph_forces`): non-pressure accelerations → v*, transport rates, j_d.
//! 5. [`pcisph`]: `sph_pcisph_predict`, `sph_pcisph_control`, `sph_pcisph_accel` per
//!    iteration, up to the configured maximum; the control pass zeroes the remaining
//!    dispatches.
//! 6. [`integrate`] (`sph_integrate`): B + rates → A, maxima and blow-up flags.
//!
//! Between steps, [`append`] (`sph_append`) adds particles after the live ones; the grid build
//! of step 2 drops dead ones (`position.w <= 0`), so the live count changes on the GPU.
//!
//! [`params`] builds the uniform ([`SimParams`]) from the set-up, [`boundary`] packs the
//! boundary particles, [`buffers`] holds the solver's buffers. Every pass bounds its threads
//! by the live particle count on the GPU (`ParticleBuffers::live`), so a later pass can change
//! the count without a CPU round trip; capacity beyond it is allocated once.
//!
//! A is [`ParticleBuffers`] (what the renderer reads); during a step its buffers double as
//! scratch (normals and pressure accelerations in `position`, v* in `velocity`, rates in
//! `concentration`/`temperature`), which keeps the solver at about 120 bytes per particle.

pub mod append;
pub mod boundary;
pub mod buffers;
pub mod density;
pub mod forces;
pub mod grid;
pub mod guard;
pub mod integrate;
pub mod params;
pub mod pcisph;
pub mod rigid;
pub mod stepping;
pub mod surface;

use glam::{Vec3, Vec4};

use self::buffers::SolverBuffers;
use self::guard::Progress;
use self::stepping::{StateReadback, Stepping, LIVE_BYTES, QUEUED_TARGETS};
use super::gpu_types::{SimParams, StepState, WGSL_CONSTANTS};
use super::setup::{SolverParams, SolverSetup};
use super::snapshot::RawParticles;
use super::ParticleBuffers;
use crate::gpu::{read_buffers, GpuContext, GpuError, GpuTimer, Shader, ShaderError};
use crate::settings::{Settings, Warning};

pub use self::boundary::BoundaryPacking;
pub use self::params::speed_limit;
pub use super::snapshot::{decode_flux, Snapshot};

/// Why the simulation cannot go on.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error(transparent)]
    Gpu(#[from] GpuError),
    #[error(transparent)]
    Shader(#[from] ShaderError),
    #[error("{0}")]
    Setup(String),
    /// SIGINT or SIGTERM arrived between two batches of steps.
    #[error(transparent)]
    Interrupted(#[from] crate::interrupt::Interrupted),
    #[error("reading the solver state back: {0}")]
    Readback(String),
    #[error(
        "the simulation blew up at step {step} (t = {time:.4} s): {what}.\n  Lower \
         simulation.time_step.max, raise materials[].viscosity or simulation.pressure.max_iterations, \
         or use a finer simulation.particle_spacing."
    )]
    BlewUp { step: u32, time: f32, what: String },
    /// A run that cannot end well (see [`crate::sim::guard`]): `field` is the setting to
    /// change.
    #[error(
        "the simulation ran away at step {step} (t = {time:.4} s): {what}.\n  {field}: {advice}"
    )]
    Runaway {
        step: u32,
        time: f32,
        what: String,
        field: String,
        advice: String,
    },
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

impl AdvanceStats {
    /// The figures from `start` to the readback `now`.
    fn between(start: &StepState, now: &StateReadback) -> Self {
        let s = &now.state;
        Self {
            steps: s.step - start.step,
            iterations: s.total_iterations + s.iteration - start.total_iterations - start.iteration,
            last_dt: s.dt,
            time: s.time,
            avg_density_error: s.avg_error,
            max_density_error: s.max_error,
            clamped_total: s.clamped_total + now.reduce.clamped,
            capped_steps: s.capped_steps - start.capped_steps,
        }
    }
}

/// One progress line of a long frame: frame, step, simulated time, Δt, steps/s, an estimate
/// of the wall time left.
fn log_progress(frame: Option<u32>, target: f32, start: &StepState, now: &StepState, secs: f64) {
    let steps = now.step - start.step;
    let rate = steps as f64 / secs.max(1e-9);
    let left = ((target - now.time) as f64 / (now.dt as f64).max(1e-12)) / rate.max(1e-9);
    let label = frame.map_or_else(|| "stepping".to_string(), |f| format!("frame {f}"));
    log::info!(
        "{label}: step {}, t = {:.5} s of {target:.5} s, Δt = {:.2e} s, {rate:.0} steps/s, \
         about {left:.0} s left",
        now.step,
        now.time,
        now.dt
    );
}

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
    /// The live particle count on the GPU (`u32` in the first word; `ParticleBuffers::live`).
    pub live: &'a wgpu::Buffer,
    /// The live count at the last readback (see [`GpuSolver::particle_count`]).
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

/// Work recorded after every SPH step, into the same command buffer, reading the solver's
/// buffers on the GPU (the air phase of ch. 4: Alg. 4.1 lines 7–13 follow the SPH step).
/// Steps past the target time are skipped on the GPU; an extension reads
/// [`CouplingSources::state`] (`StepState::stepping`, `StepState::dt`) to skip with them.
pub trait StepExtension: std::any::Any + Send + Sync {
    fn encode_step(&self, encoder: &mut wgpu::CommandEncoder);
    /// The extension as `Any`, so its owner finds it again ([`GpuSolver::extension`]).
    fn as_any(&self) -> &dyn std::any::Any;
    /// After each blocking batch of steps, once the GPU is idle (the step state was just
    /// read): a place to read a small report and adapt what the next batch records. Batches
    /// are the same in every run of a scene, so what this decides is too. Default: nothing.
    fn after_batch(&self, _ctx: &GpuContext) -> Result<(), crate::gpu::ReadbackError> {
        Ok(())
    }
}

/// The solver buffers a [`StepExtension`] binds (see [`GpuSolver::coupling_sources`]).
pub struct CouplingSources<'a> {
    /// `StepState` (Δτ, `stepping`: 0 when the step is skipped).
    pub state: &'a wgpu::Buffer,
    /// `SimParams` uniform.
    pub params: &'a wgpu::Buffer,
    /// cells[c] = end of SPH cell c in the sorted order (this step's grid).
    pub cells: &'a wgpu::Buffer,
    /// `vec4<f32>` position and mass weight, sorted order (start of this step).
    pub sorted_position: &'a wgpu::Buffer,
    /// `vec4<f32>` velocity and material bits, sorted order (start of this step).
    pub sorted_velocity: &'a wgpu::Buffer,
    /// `f32` temperature, sorted order (start of this step).
    pub sorted_temperature: &'a wgpu::Buffer,
    /// `vec4<f32>` (ρ, p, q, A) of this step, sorted order (A: Eq. 3.18).
    pub fields: &'a wgpu::Buffer,
    /// `f32` temperature of state A after the step: the same (sorted) order, what the next
    /// step starts from (the heat exchange updates it in place).
    pub temperature: &'a wgpu::Buffer,
    /// The live particle count (`u32` in the first word).
    pub live: &'a wgpu::Buffer,
    /// The boundary particles (static grid of the same cells, packed positions, (T, κ)).
    pub boundary: &'a boundary::BoundaryBuffers,
    /// Whether some wall conducts heat (else `boundary.thermal` is a placeholder).
    pub boundary_conducts: bool,
    /// Whether some solid's temperature is dynamic (design note §2.3): then `boundary.thermal`
    /// holds T_k (updated every step) and `boundary.rigid` (m_k C_k, air-facing) per particle.
    pub boundary_dynamic: bool,
    /// Boundary particles.
    pub boundary_count: u32,
    /// Unpacking of the boundary positions: origin + q · step.
    pub boundary_origin: glam::Vec3,
    pub boundary_step: f32,
    /// Particle spacing s.
    pub spacing: f32,
    /// The SPH neighbour grid: origin, cell edge h, cells along x, y, z.
    pub grid_origin: glam::Vec3,
    pub h: f32,
    pub grid_dims: glam::UVec3,
}

/// The passes of one step, in order.
struct StepPasses {
    time_step: stepping::TimeStepPass,
    grid: grid::GridPasses,
    density: density::DensityPass,
    surface: surface::SurfacePasses,
    forces: forces::ForcesPass,
    rigid: Option<rigid::RigidHeatPasses>,
    pressure: pcisph::PressureSolve,
    integrate: integrate::IntegratePass,
}

pub struct GpuSolver {
    /// The live particle state (state A), in cell order after each step.
    pub particles: ParticleBuffers,
    pub params: SimParams,
    buffers: SolverBuffers,
    passes: StepPasses,
    stepping: Stepping,
    /// Warnings not yet taken ([`Self::take_warnings`]).
    warnings: Vec<Warning>,
    /// Runaway classes already warned about (bits `1 << failure code`): each once per run.
    warned: u32,
    /// The fastest initial particle and the largest body acceleration (the per-frame step
    /// estimate before the first step).
    v0_max: f32,
    body_acceleration: f32,
    /// Recorded after every step ([`Self::attach`]).
    extensions: Vec<std::sync::Arc<dyn StepExtension>>,
    /// The set-up index of each sorted boundary particle when some solid is dynamic
    /// ([`Self::boundary_temperatures`]), else empty.
    boundary_order: Vec<u32>,
}

/// A storage buffer (at least 16 bytes) that can be written and copied from.
fn storage_buffer(
    ctx: &GpuContext,
    label: &str,
    bytes: u64,
    extra: wgpu::BufferUsages,
) -> wgpu::Buffer {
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

/// A solver pass's shader, behind the solver's constants.
fn shader(ctx: &GpuContext, file: &str) -> Result<Shader, ShaderError> {
    Shader::new(ctx, file, WGSL_CONSTANTS)
}

/// The first `n` elements of `T` of each buffer, with one readback; nothing is read for
/// `n = 0`.
fn read_elements<T: bytemuck::Pod>(
    ctx: &GpuContext,
    buffers: &[&wgpu::Buffer],
    n: u32,
) -> Result<Vec<Vec<T>>, SimError> {
    if n == 0 {
        return Ok(buffers.iter().map(|_| Vec::new()).collect());
    }
    let size = n as u64 * std::mem::size_of::<T>() as u64;
    let sources: Vec<(&wgpu::Buffer, u64)> = buffers.iter().map(|b| (*b, size)).collect();
    // The readback bytes need not be aligned for T: copy, never cast in place.
    Ok(read_buffers(ctx, &sources)?
        .iter()
        .map(|bytes| bytemuck::pod_collect_to_vec(bytes))
        .collect())
}

impl GpuSolver {
    pub fn new(ctx: &GpuContext, setup: &SolverSetup) -> Result<Self, SimError> {
        Self::with_capacity(ctx, setup, setup.fluid.len())
    }

    /// The solver of `settings`, after the checks that need no particles
    /// ([`guard::check_scene`]: size against the adapter's limits, unresolvable forces,
    /// absurd frame times), so that an oversized scene is refused before it is sampled. The
    /// set-up logs its progress; the checks' warnings wait in [`Self::take_warnings`].
    pub fn from_settings(ctx: &GpuContext, settings: &Settings) -> Result<Self, SimError> {
        Self::from_settings_with_room(ctx, settings, |_| Ok(0))
    }

    /// [`Self::from_settings`] with room for `room(setup)` particles beyond the scene's (the
    /// particles condensation may add, ch. 4), decided once the set-up is sampled.
    pub fn from_settings_with_room(
        ctx: &GpuContext,
        settings: &Settings,
        room: impl FnOnce(&SolverSetup) -> Result<usize, SimError>,
    ) -> Result<Self, SimError> {
        let warnings = guard::check_scene(settings, &ctx.device.limits())?;
        let setup = SolverSetup::from_settings(settings);
        let extra = room(&setup)?;
        let mut solver = Self::with_capacity(ctx, &setup, setup.fluid.len() + extra)?;
        solver.warnings.extend(warnings);
        Ok(solver)
    }

    /// The set-up index of each boundary particle in the GPU's sorted order (empty when no
    /// solid's temperature is dynamic: then no pass reads boundary particles by index).
    pub fn boundary_order(&self) -> &[u32] {
        &self.boundary_order
    }

    /// The warnings (bounded degradations, slow set-ups) since the last call: each kind once
    /// per run.
    pub fn take_warnings(&mut self) -> Vec<Warning> {
        std::mem::take(&mut self.warnings)
    }

    /// A warning of a stage built on the solver (kept with the solver's own).
    pub fn add_warning(&mut self, warning: Warning) {
        self.warnings.push(warning);
    }

    /// A solver whose per-particle buffers have room for `capacity` particles (at least the
    /// scene's), so that later stages (condensation) can add particles without reallocating.
    pub fn with_capacity(
        ctx: &GpuContext,
        setup: &SolverSetup,
        capacity: usize,
    ) -> Result<Self, SimError> {
        params::check_materials(&setup.params)?;
        let progress = Progress::new();
        let large =
            setup.fluid.len() + setup.boundary.position.len() >= crate::sim::estimate::LARGE_SCENE;
        let grid = grid::NeighbourGrid::over_domain(&setup.params)?;
        let boundary =
            boundary::SortedBoundary::sort(&setup.boundary, grid.cell_count, |q| grid.cell_of(q));
        if large {
            log::info!(
                "set-up: neighbour grid of {} cells, {} boundary particles sorted ({:.1} s)",
                grid.cell_count,
                boundary.len(),
                progress.elapsed()
            );
        }
        let params = params::sim_params(setup, &grid, &boundary);
        let particles =
            ParticleBuffers::upload(ctx, &setup.fluid, capacity.max(setup.fluid.len()))?;
        let initial = stepping::initial_state(&params);
        let reduce = stepping::initial_reduce(
            params::max_initial_speed(setup),
            setup.params.max_body_acceleration() as f32,
        );
        let buffers = SolverBuffers::new(
            ctx,
            &params,
            particles.capacity,
            &boundary,
            &initial,
            &reduce,
        );
        let (b, a) = (&buffers, &particles);
        let passes = StepPasses {
            time_step: stepping::TimeStepPass::new(ctx, b, a)?,
            grid: grid::GridPasses::new(ctx, b, a)?,
            density: density::DensityPass::new(ctx, b, a)?,
            surface: surface::SurfacePasses::new(ctx, b, a)?,
            forces: forces::ForcesPass::new(ctx, b, a)?,
            rigid: if boundary.dynamic {
                Some(rigid::RigidHeatPasses::new(ctx, b)?)
            } else {
                None
            },
            pressure: pcisph::PressureSolve::new(ctx, b, a)?,
            integrate: integrate::IntegratePass::new(ctx, b, a)?,
        };
        ctx.check_errors()?;
        let solver = Self {
            stepping: Stepping::new(&params, initial),
            particles,
            params,
            buffers,
            passes,
            warnings: Vec::new(),
            warned: 0,
            v0_max: params::max_initial_speed(setup),
            body_acceleration: setup.params.max_body_acceleration() as f32,
            extensions: Vec::new(),
            boundary_order: boundary.order.clone(),
        };
        if large {
            log::info!(
                "set-up: {} fluid particles uploaded, {} MiB of solver buffers, passes built \
                 ({:.1} s)",
                setup.fluid.len(),
                solver.gpu_bytes() >> 20,
                progress.elapsed()
            );
        }
        Ok(solver)
    }

    /// Per-particle (ρ, p, q = φ/d, A) of the last step, in the order of `particles`.
    pub fn fields(&self) -> &wgpu::Buffer {
        &self.buffers.fields
    }

    /// PCISPH's δ·Δt² as the GPU uses it (see `SolverParams::pcisph_delta_dt2`).
    pub fn pcisph_delta_dt2(&self) -> f32 {
        self.params.delta_dt2
    }

    /// The live particle count as of the last step-state readback (or the upload): the GPU
    /// holds the current one in `particles.live`, which [`Self::snapshot`] reads.
    pub fn particle_count(&self) -> u32 {
        self.stepping.live_count()
    }

    /// What the stream feathers' flux lookups read (dissertation Sec. 6.5): the neighbour grid
    /// and the cell-ordered state the last step's transport pass computed j_d from. Valid after
    /// the first step (before it, `steps_taken` is false and everything is zero).
    pub fn flux_sources(&self) -> FluxSources<'_> {
        let b = &self.buffers;
        FluxSources {
            params: &b.params,
            cells: &b.cells,
            position: &b.sorted.position,
            velocity: &b.sorted.velocity,
            concentration: &b.sorted.concentration,
            fields: &b.fields,
            jd: &b.jd,
            live: &self.particles.live,
            particle_count: self.particle_count(),
            steps_taken: self.time() > 0.0,
        }
    }

    /// What a [`StepExtension`] binds: the step state and the cell-ordered state of the step.
    pub fn coupling_sources(&self) -> CouplingSources<'_> {
        let b = &self.buffers;
        CouplingSources {
            state: &b.state,
            params: &b.params,
            cells: &b.cells,
            sorted_position: &b.sorted.position,
            sorted_velocity: &b.sorted.velocity,
            sorted_temperature: &b.sorted.temperature,
            fields: &b.fields,
            temperature: &self.particles.temperature,
            live: &self.particles.live,
            boundary: &b.boundary,
            boundary_conducts: self.params.boundary_conducts != 0,
            boundary_dynamic: self.params.rigid_stable_dt > 0.0,
            boundary_count: self.params.boundary_count,
            boundary_origin: glam::Vec3::from_array(self.params.boundary_origin),
            boundary_step: self.params.boundary_step,
            spacing: self.params.spacing,
            grid_origin: glam::Vec3::from_array(self.params.grid_origin),
            h: self.params.h,
            grid_dims: glam::UVec3::from_array(self.params.grid_dims),
        }
    }

    /// The attached extension of type `T`, if any.
    pub fn extension<T: StepExtension>(&self) -> Option<&T> {
        self.extensions
            .iter()
            .find_map(|e| e.as_any().downcast_ref::<T>())
    }

    /// Records `extension` after every step from now on.
    pub fn attach(&mut self, extension: std::sync::Arc<dyn StepExtension>) {
        self.extensions.push(extension);
    }

    /// The live particle count on the GPU now (one small readback that waits for the GPU).
    pub fn read_live_count(&self, ctx: &GpuContext) -> Result<u32, SimError> {
        let bytes = read_buffers(ctx, &[(&self.particles.live, LIVE_BYTES)])?;
        let count: u32 = bytemuck::pod_read_unaligned(&bytes[0][..4]);
        if count > self.particles.capacity {
            return Err(SimError::Readback(format!(
                "the live particle count {count} exceeds the capacity {}",
                self.particles.capacity
            )));
        }
        Ok(count)
    }

    /// The state behind [`Self::flux_sources`] read back (for the CPU reference tracer):
    /// positions, velocities, concentrations, volumes V = w v ρ0 / ρ (Eq. 3.11) and j_d.
    pub fn flux_snapshot(&self, ctx: &GpuContext) -> Result<FluxSnapshot, SimError> {
        let n = self.read_live_count(ctx)?;
        let b = &self.buffers;
        let s = &b.sorted;
        let [position, velocity, fields] = <[Vec<Vec4>; 3]>::try_from(read_elements::<Vec4>(
            ctx,
            &[&s.position, &s.velocity, &b.fields],
            n,
        )?)
        .expect("three buffers read");
        let concentration = read_elements::<f32>(ctx, &[&s.concentration], n)?.remove(0);
        let packed = read_elements::<[u32; 2]>(ctx, &[&b.jd], n)?.remove(0);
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
        self.params.boundary_count
    }

    /// The boundary particles' temperatures now (T_k of dynamic solids, the fixed value of the
    /// others), in the set-up order of `SolverSetup::boundary`; empty when no solid is dynamic.
    pub fn boundary_temperatures(&self, ctx: &GpuContext) -> Result<Vec<f32>, SimError> {
        if self.boundary_order.is_empty() {
            return Ok(Vec::new());
        }
        let n = self.boundary_order.len() as u32;
        let sorted =
            read_elements::<[f32; 2]>(ctx, &[&self.buffers.boundary.thermal], n)?.remove(0);
        let mut out = vec![0.0; sorted.len()];
        for (th, &k) in sorted.iter().zip(&self.boundary_order) {
            out[k as usize] = th[0];
        }
        Ok(out)
    }

    /// All GPU memory the solver holds (state, working copy, grid, boundary), in bytes.
    pub fn gpu_bytes(&self) -> u64 {
        let a = &self.particles;
        a.position.size()
            + a.velocity.size()
            + a.concentration.size()
            + a.temperature.size()
            + self.buffers.bytes()
    }

    /// Bytes of the static boundary particles, and of the grid (both included in
    /// [`Self::gpu_bytes`]).
    pub fn boundary_and_grid_bytes(&self) -> (u64, u64) {
        (
            self.buffers.boundary.particle_bytes(),
            self.buffers.grid_bytes(),
        )
    }

    /// Simulated time reached (as of the last readback).
    pub fn time(&self) -> f32 {
        self.stepping.last_state().time
    }

    /// Applies a live edit of the settings: materials (viscosity, surface tension, adhesion,
    /// diffusivity, heat), gravity and body forces, PCISPH η and iteration bounds, time-step
    /// limits. What changes the particles, the grid or the boundaries needs a new solver;
    /// this returns an error naming it when `params` differs there.
    pub fn update_params(
        &mut self,
        ctx: &GpuContext,
        params: &SolverParams,
    ) -> Result<(), SimError> {
        params::apply_live_edit(&mut self.params, params)?;
        self.body_acceleration = params.max_body_acceleration() as f32;
        self.stepping.clamp_recorded_iterations(&self.params);
        ctx.queue
            .write_buffer(&self.buffers.params, 0, bytemuck::bytes_of(&self.params));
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
        let p = &self.passes;
        let args = &self.buffers.args;
        let iterations = self
            .stepping
            .recorded_iterations()
            .min(self.params.max_iterations);
        for s in 0..steps {
            let mut timer = if s == 0 { timer.as_deref_mut() } else { None };
            let mut phase = |phase: usize| {
                encoder
                    .begin_compute_pass(&wgpu::ComputePassDescriptor {
                        label: Some("sph step"),
                        timestamp_writes: timer
                            .as_deref_mut()
                            .and_then(|t| t.compute_pass_writes(PHASES[phase])),
                    })
                    .forget_lifetime()
            };
            {
                let mut c = phase(0);
                p.time_step.encode(&mut c);
                p.grid.encode(&mut c, args);
            }
            {
                let mut c = phase(1);
                p.density.encode(&mut c, args);
                p.surface.encode(&mut c, args);
            }
            {
                let mut c = phase(2);
                p.forces.encode(&mut c, args);
                if let Some(rigid) = &p.rigid {
                    rigid.encode(&mut c, args);
                }
            }
            p.pressure.encode(&mut phase(3), args, iterations);
            p.integrate.encode(&mut phase(4), args);
            for extension in &self.extensions {
                extension.encode_step(encoder);
            }
        }
    }

    /// Sets the time the next recorded steps advance to (and no frame times after it).
    pub fn set_target_time(&self, ctx: &GpuContext, target: f32) {
        Stepping::write_targets(ctx, &self.buffers.state, target, &[]);
    }

    /// Reads the step bookkeeping back (one small readback that waits for the GPU).
    fn read_state(&self, ctx: &GpuContext) -> Result<StateReadback, SimError> {
        let bytes: Vec<u8> = read_buffers(ctx, &self.state_sources())?.concat();
        StateReadback::parse(&bytes)
    }

    /// Records `steps` steps, submits them, waits for the step state and takes it (the one
    /// bookkeeping path of the blocking entry points).
    fn run_steps(
        &mut self,
        ctx: &GpuContext,
        steps: u32,
        timer: Option<&mut GpuTimer>,
    ) -> Result<StateReadback, SimError> {
        self.stepping.begin_batch(ctx, &self.buffers.state);
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        match timer {
            Some(t) => {
                self.encode_steps(&mut encoder, steps, Some(&mut *t));
                t.resolve(&mut encoder);
            }
            None => self.encode_steps(&mut encoder, steps, None),
        }
        ctx.queue.submit([encoder.finish()]);
        let read = self.read_state(ctx)?;
        ctx.check_errors()?;
        self.stepping.accept(read, &self.params)?;
        for e in &self.extensions {
            e.after_batch(ctx)?;
        }
        Ok(read)
    }

    /// Advances the simulation to `target` seconds in batches of recorded steps, reading the
    /// step state back once per batch. Fails when the run blew up or ran away.
    pub fn advance_to(&mut self, ctx: &GpuContext, target: f32) -> Result<AdvanceStats, SimError> {
        self.advance_frame(ctx, target, None)
    }

    /// [`Self::advance_to`] for output frame `frame` (named in the progress lines). Refuses a
    /// frame that needs more than [`guard::MAX_STEPS_PER_FRAME`] steps up front, logs
    /// progress every [`guard::PROGRESS_INTERVAL`] while a frame takes long, and after the
    /// frame stops a run whose every step was a runaway step, or keeps a warning when some
    /// were ([`guard::frame_check`]).
    pub fn advance_frame(
        &mut self,
        ctx: &GpuContext,
        target: f32,
        frame: Option<u32>,
    ) -> Result<AdvanceStats, SimError> {
        guard::check_body_forces(&self.params)?;
        let start = *self.stepping.last_state();
        let frame_time = (target - start.time) as f64;
        let steps = guard::steps_left(
            &self.params,
            &start,
            frame_time,
            self.v0_max,
            self.body_acceleration,
        );
        if steps > guard::MAX_STEPS_PER_FRAME {
            return Err(guard::too_many_steps(steps, frame_time, "output.fps"));
        }
        self.set_target_time(ctx, target);
        let mut stats = AdvanceStats {
            time: start.time,
            ..Default::default()
        };
        let mut progress = Progress::new();
        while self.time() < target {
            // A long frame stops between batches on a signal, not only at the frame's end.
            if crate::interrupt::requested() {
                return Err(crate::interrupt::Interrupted.into());
            }
            let before = *self.stepping.last_state();
            let batch = self.stepping.batch_len(target, self.params.dt_min);
            let read = self.run_steps(ctx, batch, None)?;
            if read.state.step == before.step && read.state.time == before.time {
                // Nothing happened: the step state and the target disagree.
                break;
            }
            stats = AdvanceStats::between(&start, &read);
            if progress.due() && self.time() < target {
                log_progress(frame, target, &start, &read.state, progress.elapsed());
            }
        }
        let end = *self.stepping.last_state();
        let warnings = guard::frame_check(&start, &end, &self.params, &mut self.warned)?;
        for w in &warnings {
            log::warn!("{w}");
        }
        self.warnings.extend(warnings);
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
        let queued = &rest[..rest.len().min(QUEUED_TARGETS)];
        Stepping::write_targets(ctx, &self.buffers.state, first, queued);
        self.stepping.begin_batch(ctx, &self.buffers.state);
        self.encode_steps(encoder, steps, None);
    }

    /// The step state, reduction and live count buffers (and their sizes), for an
    /// asynchronous readback: [`Self::accept_state`] takes their bytes concatenated.
    pub fn state_sources(&self) -> [(&wgpu::Buffer, u64); 3] {
        [
            (&self.buffers.state, StateReadback::STATE_BYTES as u64),
            (&self.buffers.reduce, StateReadback::REDUCE_BYTES as u64),
            (&self.particles.live, LIVE_BYTES),
        ]
    }

    /// Takes a step state read back asynchronously: time, iteration recording, live count,
    /// blow-up check.
    pub fn accept_state(&mut self, bytes: &[u8]) -> Result<StepState, SimError> {
        let read = StateReadback::parse(bytes)?;
        self.stepping.accept(read, &self.params)
    }

    /// The step state as last read back.
    pub fn last_state(&self) -> &StepState {
        self.stepping.last_state()
    }

    /// Runs `steps` steps towards `target` in one batch (no intermediate readback) and
    /// returns the step state before and after. Fails when the run blew up.
    pub fn run_batch(
        &mut self,
        ctx: &GpuContext,
        steps: u32,
        target: f32,
        timer: Option<&mut GpuTimer>,
    ) -> Result<(StepState, StepState), SimError> {
        let before = *self.stepping.last_state();
        self.set_target_time(ctx, target);
        let after = self.run_steps(ctx, steps, timer)?;
        Ok((before, after.state))
    }

    /// Reads the whole particle state back (tests, export): the live count, then that many
    /// particles.
    pub fn snapshot(&self, ctx: &GpuContext) -> Result<Snapshot, SimError> {
        let n = self.read_live_count(ctx)?;
        let a = &self.particles;
        let b = &self.buffers;
        let [position, velocity, fields] = <[Vec<Vec4>; 3]>::try_from(read_elements::<Vec4>(
            ctx,
            &[&a.position, &a.velocity, &b.fields],
            n,
        )?)
        .expect("three buffers read");
        let [concentration, temperature] = <[Vec<f32>; 2]>::try_from(read_elements::<f32>(
            ctx,
            &[&a.concentration, &a.temperature],
            n,
        )?)
        .expect("two buffers read");
        let jd = read_elements::<[u32; 2]>(ctx, &[&b.jd], n)?.remove(0);
        Ok(Snapshot::decode(
            RawParticles {
                position,
                velocity,
                concentration,
                temperature,
                fields,
                jd,
            },
            self.params.spacing,
        ))
    }
}

/// The passes of one SPH step in [`GpuSolver::encode_steps`]'s order, each recordable alone
/// with [`GpuSolver::encode_step_phase`] (`sphlux bench evaporation` times them one by one;
/// [`PHASES`] names the GPU timer's passes, which hold the first two together).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SphPhase {
    /// CFL Δt from the last step's maxima, and the indirect dispatch arguments.
    TimeStep,
    /// The neighbour grid: count, scan, scatter, sort, reorder.
    Grid,
    /// Density and the surface measure (the neighbour search of the step).
    Density,
    /// Non-pressure forces (viscosity, surface tension, adhesion, diffusion, heat) and the
    /// rigid bodies.
    Forces,
    /// The PCISPH pressure iterations.
    Pressure,
    /// Time integration and the step state.
    Integrate,
}

impl SphPhase {
    pub const ALL: [SphPhase; 6] = [
        SphPhase::TimeStep,
        SphPhase::Grid,
        SphPhase::Density,
        SphPhase::Forces,
        SphPhase::Pressure,
        SphPhase::Integrate,
    ];

    pub fn name(self) -> &'static str {
        match self {
            SphPhase::TimeStep => "time step",
            SphPhase::Grid => "grid",
            SphPhase::Density => "density",
            SphPhase::Forces => "non-pressure",
            SphPhase::Pressure => "pcisph",
            SphPhase::Integrate => "integrate",
        }
    }
}

impl GpuSolver {
    /// Records `phase` of one step alone, as [`Self::encode_steps`] records it (recording every
    /// phase of [`SphPhase::ALL`] in order between [`Self::begin_phased_step`] and
    /// [`Self::end_phased_step`] is one step). The attached extensions are not recorded.
    pub fn encode_step_phase(&self, phase: SphPhase, encoder: &mut wgpu::CommandEncoder) {
        let p = &self.passes;
        let args = &self.buffers.args;
        let mut c = encoder
            .begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some(phase.name()),
                timestamp_writes: None,
            })
            .forget_lifetime();
        match phase {
            SphPhase::TimeStep => p.time_step.encode(&mut c),
            SphPhase::Grid => p.grid.encode(&mut c, args),
            SphPhase::Density => {
                p.density.encode(&mut c, args);
                p.surface.encode(&mut c, args);
            }
            SphPhase::Forces => {
                p.forces.encode(&mut c, args);
                if let Some(rigid) = &p.rigid {
                    rigid.encode(&mut c, args);
                }
            }
            SphPhase::Pressure => {
                let iterations = self
                    .stepping
                    .recorded_iterations()
                    .min(self.params.max_iterations);
                p.pressure.encode(&mut c, args, iterations);
            }
            SphPhase::Integrate => p.integrate.encode(&mut c, args),
        }
    }

    /// Begins a step recorded phase by phase ([`Self::encode_step_phase`]) towards `target`,
    /// as a batch of [`Self::run_batch`] begins.
    pub fn begin_phased_step(&mut self, ctx: &GpuContext, target: f32) {
        self.set_target_time(ctx, target);
        self.stepping.begin_batch(ctx, &self.buffers.state);
    }

    /// Ends a step begun with [`Self::begin_phased_step`] once its phases are submitted: reads
    /// the step state back and takes it, as a batch ends (but no extension's
    /// [`StepExtension::after_batch`] runs). Fails when the run blew up.
    pub fn end_phased_step(&mut self, ctx: &GpuContext) -> Result<StepState, SimError> {
        let read = self.read_state(ctx)?;
        ctx.check_errors()?;
        self.stepping.accept(read, &self.params)
    }
}
