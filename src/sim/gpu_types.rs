//! `#[repr(C)]` twins of the WGSL structs in `shaders/common/sph.wgsl` (keep in sync;
//! `tests/shaders.rs` compares sizes and member offsets with naga's layout).

use bytemuck::{Pod, Zeroable};

use crate::gpu::live::MAX_GROUPS_PER_DIMENSION;
use crate::gpu::Constant;

/// Most fluid materials a scene may define (`MAX_MATERIALS` in WGSL).
pub const MAX_MATERIALS: usize = 8;
/// Threads per workgroup of the per-particle and per-cell passes (`WG` in WGSL).
pub const WORKGROUP: u32 = 64;
/// Cells per block of the prefix scan (`BLOCK` in sph_scan.wgsl).
pub const SCAN_BLOCK: u32 = 512;

/// Byte offsets of the indirect dispatch arguments (`ARGS_*` in WGSL, times 4).
pub mod args {
    pub const PARTICLES: u64 = 0;
    pub const CELLS: u64 = 12;
    pub const SCAN: u64 = 24;
    pub const ONE: u64 = 36;
    pub const PREDICT: u64 = 48;
    pub const ACCEL: u64 = 60;
    /// One thread per boundary particle when some solid's temperature is dynamic (design
    /// note §2.3), else none.
    pub const RIGID: u64 = 72;
    pub const BYTES: u64 = 84;
    /// `u32` words of the arguments (WGSL indexes them as words).
    pub const WORDS: u32 = (BYTES / WORD) as u32;
    /// Bytes per argument word.
    pub const WORD: u64 = 4;
}

/// Bits of `SimParams::body_flags` (`BODY_*` in WGSL).
pub mod body {
    pub const CENTRAL: u32 = 1;
    pub const STIRRER: u32 = 2;
    pub const DYE: u32 = 4;
}

/// Threads of the PCISPH control pass, which reduces the per-workgroup error sums.
pub const CONTROL_THREADS: u32 = 256;

/// Why a run stopped (`ReduceGpu::bad`, `StepState::failure`; `FAILURE_*` in WGSL).
pub mod failure {
    /// A position, velocity, concentration or temperature became non-finite.
    pub const NON_FINITE: u32 = 1;
    /// A particle moved faster than `SimParams::speed_limit`.
    pub const TOO_FAST: u32 = 2;
    /// The CFL condition or the density error wanted a time step below `dt_min` for
    /// [`super::RUNAWAY_STEPS`] steps in a row.
    pub const PINNED: u32 = 3;
    /// The pressure solve ended above [`super::RUNAWAY_ERROR`] η at the maximum iterations
    /// for [`super::RUNAWAY_STEPS`] steps in a row.
    pub const UNCONVERGED: u32 = 4;
    /// Every live particle was clamped to the domain: the class of the `clamped_*` counters.
    /// Only warned about (the domain's edge holds the fluid like a wall), never set as a
    /// failure.
    pub const ALL_CLAMPED: u32 = 5;
}

/// Consecutive runaway steps (pinned Δt, unconverged far above η, every particle clamped)
/// that stop a run on the GPU (`RUNAWAY_STEPS` in WGSL). 100 steps are ten frames at the
/// default Δt max and 30 fps, 1 ms at the default Δt min; no built-in scene has a single
/// such step (measured, tests/runaway.rs).
pub const RUNAWAY_STEPS: u32 = 100;

/// A pressure solve that ends at the maximum iterations with a mean density error above this
/// many η is counted as unconverged (`RUNAWAY_ERROR` in WGSL): 10 η = 10 % compression at the
/// default η.
pub const RUNAWAY_ERROR: f32 = 10.0;

/// The constants above as the WGSL prelude of every SPH pass declares them
/// (`gpu::shaders`): the shaders use these names and declare none of them.
pub const WGSL_CONSTANTS: &[Constant] = &[
    Constant::u32("MAX_MATERIALS", MAX_MATERIALS as u32),
    Constant::u32("WG", WORKGROUP),
    Constant::u32("SCAN_BLOCK", SCAN_BLOCK),
    Constant::u32("SCAN_THREADS", SCAN_BLOCK / 2),
    Constant::u32("CONTROL_THREADS", CONTROL_THREADS),
    Constant::u32("BODY_CENTRAL", body::CENTRAL),
    Constant::u32("BODY_STIRRER", body::STIRRER),
    Constant::u32("BODY_DYE", body::DYE),
    Constant::u32("FAILURE_NON_FINITE", failure::NON_FINITE),
    Constant::u32("FAILURE_TOO_FAST", failure::TOO_FAST),
    Constant::u32("FAILURE_PINNED", failure::PINNED),
    Constant::u32("FAILURE_UNCONVERGED", failure::UNCONVERGED),
    Constant::u32("FAILURE_ALL_CLAMPED", failure::ALL_CLAMPED),
    Constant::u32("RUNAWAY_STEPS", RUNAWAY_STEPS),
    Constant::f32("RUNAWAY_ERROR", RUNAWAY_ERROR),
    // WGSL indexes the arguments as u32 words.
    Constant::u32("ARGS_PARTICLES", (args::PARTICLES / args::WORD) as u32),
    Constant::u32("ARGS_CELLS", (args::CELLS / args::WORD) as u32),
    Constant::u32("ARGS_SCAN", (args::SCAN / args::WORD) as u32),
    Constant::u32("ARGS_ONE", (args::ONE / args::WORD) as u32),
    Constant::u32("ARGS_RIGID", (args::RIGID / args::WORD) as u32),
    Constant::u32("ARGS_PREDICT", (args::PREDICT / args::WORD) as u32),
    Constant::u32("ARGS_ACCEL", (args::ACCEL / args::WORD) as u32),
    Constant::u32("ARGS_WORDS", args::WORDS),
    // The 2-D split of the per-particle dispatches that follow the live count.
    Constant::u32("MAX_GROUPS_PER_DIMENSION", MAX_GROUPS_PER_DIMENSION),
];

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct MaterialGpu {
    pub rest_density: f32,
    pub viscosity: f32,
    pub surface_tension: f32,
    pub adhesion: f32,
    pub diffusivity: f32,
    pub heat_conductivity: f32,
    pub heat_capacity: f32,
    pub _pad: f32,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct SimParams {
    pub grid_origin: [f32; 3],
    pub h: f32,
    pub grid_dims: [u32; 3],
    pub cell_count: u32,
    pub domain_min: [f32; 3],
    pub rest_volume: f32,
    pub domain_max: [f32; 3],
    pub spacing: f32,
    pub gravity: [f32; 3],
    /// The particle count at upload; the solver's passes follow the live count on the GPU
    /// (`ParticleBuffers::live`) instead.
    pub particle_count: u32,
    pub boundary_count: u32,
    pub eta: f32,
    pub min_iterations: u32,
    pub max_iterations: u32,
    pub dt_min: f32,
    pub dt_max: f32,
    pub cfl_velocity: f32,
    pub cfl_acceleration: f32,
    pub delta_dt2: f32,
    pub speed_limit: f32,
    pub material_count: u32,
    /// Workgroups of the particle dispatch at upload (the passes derive theirs from the live
    /// count).
    pub partial_count: u32,
    pub scan_blocks: u32,
    /// The particle dispatch at upload (the time-step pass follows the live count).
    pub particle_groups_x: u32,
    pub particle_groups_y: u32,
    pub cell_groups_x: u32,
    pub cell_groups_y: u32,
    pub pressure_gradient_scale: f32,
    pub max_density_error: f32,
    pub boundary_conducts: u32,
    pub boundary_origin: [f32; 3],
    pub boundary_step: f32,
    pub central_center: [f32; 3],
    pub central_strength: f32,
    pub stirrer_center: [f32; 3],
    pub stirrer_strength: f32,
    pub stirrer_axis: [f32; 3],
    pub stirrer_radius: f32,
    pub dye_center: [f32; 3],
    pub dye_radius: f32,
    pub central_softening: f32,
    pub dye_value: f32,
    /// `body_flags` bits ([`body`]): which body forces and the dye inlet are on.
    pub body_flags: u32,
    /// τ of `setup::rigid_stable_dt` [s]: pair flows of dynamic solid particles are scaled by
    /// min(1, τ/Δτ); 0 when no boundary's temperature is dynamic.
    pub rigid_stable_dt: f32,
    pub materials: [MaterialGpu; MAX_MATERIALS],
}

/// Step bookkeeping the GPU keeps (read back once per frame).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct StepState {
    pub dt: f32,
    pub time: f32,
    pub target_time: f32,
    pub iteration: u32,
    pub avg_error: f32,
    pub max_error: f32,
    pub done: u32,
    pub step: u32,
    pub total_iterations: u32,
    pub last_iterations: u32,
    pub failure: u32,
    pub failed_step: u32,
    pub clamped_total: u32,
    pub v_max: f32,
    pub a_max: f32,
    pub stepping: u32,
    pub recorded_iterations: u32,
    pub capped_steps: u32,
    pub peak_iterations: u32,
    pub dt_scale: f32,
    /// Frame times to go on to once `target_time` is reached (live stepping; 0 = none).
    pub next_targets: [f32; 4],
    /// Steps in a row up to the last one, and steps in all, whose time step was pinned at
    /// `dt_min` (the CFL condition or the density error wanted less).
    pub pinned_streak: u32,
    pub pinned_steps: u32,
    /// Steps in a row, and in all, whose pressure solve ended at the maximum iterations with a
    /// mean density error above [`RUNAWAY_ERROR`] η.
    pub unconverged_streak: u32,
    pub unconverged_steps: u32,
    /// Steps in a row, and in all, in which every live particle was clamped to the domain.
    pub clamped_streak: u32,
    pub all_clamped_steps: u32,
}

/// Atomic per-step reductions (`Reduce` in WGSL; maxima as f32 bit patterns).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct ReduceGpu {
    pub v_max: u32,
    pub a_max: u32,
    pub clamped: u32,
    pub bad: u32,
    pub err_max: u32,
    pub _pad0: u32,
    pub _pad1: u32,
    pub _pad2: u32,
}

/// Splits `groups` workgroups (at least one) into a 2-D dispatch (at most
/// [`MAX_GROUPS_PER_DIMENSION`] per dimension).
pub fn dispatch_2d(groups: u32) -> (u32, u32) {
    let groups = groups.max(1);
    if groups <= MAX_GROUPS_PER_DIMENSION {
        (groups, 1)
    } else {
        (
            MAX_GROUPS_PER_DIMENSION,
            groups.div_ceil(MAX_GROUPS_PER_DIMENSION),
        )
    }
}
