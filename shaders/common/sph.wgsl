// Declarations shared by the SPH passes (dissertation ch. 3). Rust twins: src/sim/gpu_types.rs
// (keep in sync; tests/shaders.rs compares sizes and offsets). Included through
// `//!include common/sph.wgsl`.

// MAX_MATERIALS, WG (threads per workgroup of the per-particle and per-cell passes), BODY_*
// (bits of SimParams.body_flags), ARGS_* (u32 offsets of the indirect dispatch arguments,
// ARGS_WORDS of them in all), MAX_GROUPS_PER_DIMENSION and FAILURE_* come from the prelude:
// sim::gpu_types::WGSL_CONSTANTS.

struct Material {
    rest_density: f32,
    // Artificial kinematic viscosity ν (Eq. 3.15) times the lattice factor K
    // (setup::viscosity_factor).
    viscosity: f32,
    // Surface tension γ (Eq. 3.16) and adhesion β (Akinci et al. 2013).
    surface_tension: f32,
    adhesion: f32,
    // Diffusivity D (Eq. 3.19), heat conductivity κ and capacity C (Eq. 3.20).
    diffusivity: f32,
    heat_conductivity: f32,
    heat_capacity: f32,
    _pad: f32,
}

struct SimParams {
    grid_origin: vec3<f32>,
    // Support radius h = grid cell size.
    h: f32,
    grid_dims: vec3<u32>,
    cell_count: u32,
    domain_min: vec3<f32>,
    // Rest volume v of a full particle (calibrated so that n = 1 in a resting lattice).
    rest_volume: f32,
    domain_max: vec3<f32>,
    spacing: f32,
    gravity: vec3<f32>,
    // The particle count at upload. The solver's passes follow the live count instead (the
    // `live` buffer, ParticleBuffers::live), which a GPU pass may change.
    particle_count: u32,
    boundary_count: u32,
    // PCISPH: stop when the average compression is below eta, after min and at most max
    // iterations.
    eta: f32,
    min_iterations: u32,
    max_iterations: u32,
    dt_min: f32,
    dt_max: f32,
    cfl_velocity: f32,
    cfl_acceleration: f32,
    // PCISPH scaling δ·Δt² (δ = delta_dt2 / Δt²).
    delta_dt2: f32,
    // Speeds above this mean the run exploded.
    speed_limit: f32,
    material_count: u32,
    // Workgroups of the particle dispatch (x·y) at upload; the PCISPH control pass derives
    // the partial-sum count from the live count (particle_groups).
    partial_count: u32,
    // Blocks of 512 cells in the prefix scan.
    scan_blocks: u32,
    // Workgroups per row of the 2-D particle (at upload; the time-step pass follows the live
    // count) and cell dispatches.
    particle_groups_x: u32,
    particle_groups_y: u32,
    cell_groups_x: u32,
    cell_groups_y: u32,
    // Makes the pressure gradient exact for linear fields on the rest lattice.
    pressure_gradient_scale: f32,
    // Largest compression a step may end with; above it the next steps are shorter (adaptive
    // time stepping for PCISPH after Ihmsen et al. 2010).
    max_density_error: f32,
    // 1 when some wall conducts heat (then boundary_thermal holds [T, κ] per boundary
    // particle; otherwise it is a placeholder and walls are adiabatic).
    boundary_conducts: u32,
    // Boundary positions are stored as 21-bit fixed point: origin + q · step per axis.
    boundary_origin: vec3<f32>,
    boundary_step: f32,
    // Body forces and the dye inlet (settings: simulation.central_gravity, .stirrer,
    // .dye_source), each on when its BODY_* bit is set in body_flags. The stirrer axis is a
    // unit vector.
    central_center: vec3<f32>,
    central_strength: f32,
    stirrer_center: vec3<f32>,
    stirrer_strength: f32,
    stirrer_axis: vec3<f32>,
    stirrer_radius: f32,
    dye_center: vec3<f32>,
    dye_radius: f32,
    central_softening: f32,
    dye_value: f32,
    body_flags: u32,
    // tau of setup::rigid_stable_dt: pair flows of dynamic solid particles are scaled by
    // min(1, tau / dt); 0 when no boundary's temperature is dynamic.
    rigid_stable_dt: f32,
    materials: array<Material, MAX_MATERIALS>,
}

// Step bookkeeping, written by the time-step and PCISPH control passes only.
struct StepState {
    dt: f32,
    // Simulated time at the end of the current step, and the time to advance to.
    time: f32,
    target_time: f32,
    // PCISPH iterations of the current step so far.
    iteration: u32,
    avg_error: f32,
    max_error: f32,
    // 1 once the current step's pressure solve has converged (or the step is skipped).
    done: u32,
    // Steps taken since the start.
    step: u32,
    total_iterations: u32,
    last_iterations: u32,
    // 0 = fine, else a FAILURE_* code (non-finite state, speed above the limit, a runaway).
    failure: u32,
    failed_step: u32,
    clamped_total: u32,
    // Largest speed and acceleration the last time step was derived from.
    v_max: f32,
    a_max: f32,
    stepping: u32,
    // PCISPH iterations recorded per step in the current batch (written by the CPU): a solve
    // still above η when they run out ends there and counts as capped.
    recorded_iterations: u32,
    capped_steps: u32,
    // Most iterations any step took since the CPU last reset it.
    peak_iterations: u32,
    // Factor on the largest time step, lowered when a step ends too compressed.
    dt_scale: f32,
    // Live stepping (the window): the frame times to go on to, in order, once `target_time`
    // is reached; entries not after `time` are ignored (0 = none). Each frame is stepped to
    // exactly as headless output steps to it.
    next_targets: array<f32, 4>,
    // Runaway guards: steps in a row up to the last, and in all, with Δt pinned at dt_min
    // (the CFL condition or the density error wanted less), with the pressure solve ended at
    // max iterations above RUNAWAY_ERROR η, and with every live particle clamped.
    pinned_streak: u32,
    pinned_steps: u32,
    unconverged_streak: u32,
    unconverged_steps: u32,
    clamped_streak: u32,
    all_clamped_steps: u32,
}

// Atomic reductions of one step (maxima of non-negative floats as their bit patterns).
struct Reduce {
    v_max: atomic<u32>,
    a_max: atomic<u32>,
    clamped: atomic<u32>,
    bad: atomic<u32>,
    err_max: atomic<u32>,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}


// Workgroups (x, y) of a 2-D dispatch of WG-thread workgroups over n particles: rows of at
// most MAX_GROUPS_PER_DIMENSION, nothing for none. CPU twin: gpu::live::dispatch_for.
fn particle_groups(n: u32) -> vec2<u32> {
    let groups = (n + WG - 1u) / WG;
    if groups == 0u {
        return vec2<u32>(0u, 0u);
    }
    if groups > MAX_GROUPS_PER_DIMENSION {
        return vec2<u32>(MAX_GROUPS_PER_DIMENSION, (groups + MAX_GROUPS_PER_DIMENSION - 1u) / MAX_GROUPS_PER_DIMENSION);
    }
    return vec2<u32>(groups, 1u);
}

// Linear thread index of a 2-D dispatch of WG-thread workgroups.
fn linear_id(gid: vec3<u32>, groups: vec3<u32>) -> u32 {
    return gid.x + gid.y * groups.x * WG;
}

fn cell_coord(p: vec3<f32>, origin: vec3<f32>, h: f32, dims: vec3<u32>) -> vec3<i32> {
    let q = vec3<i32>(floor((p - origin) / h));
    return clamp(q, vec3<i32>(0), vec3<i32>(dims) - vec3<i32>(1));
}

fn cell_index(c: vec3<i32>, dims: vec3<u32>) -> u32 {
    return u32(c.x) + dims.x * (u32(c.y) + dims.y * u32(c.z));
}

fn is_finite(x: f32) -> bool {
    return (bitcast<u32>(x) & 0x7f800000u) != 0x7f800000u;
}

// The free-surface test of sph_normals.wgsl, from the stored distance q = φ / d to the surface
// (Eq. 3.17, d half a spacing): the surface δ function and the surface flag.
fn surface_delta(q: f32) -> f32 {
    if q < 0.0 {
        return (1.0 + q) / (0.5 * params.spacing);
    }
    return 0.0;
}

fn is_surface(q: f32) -> bool {
    return q > -0.5;
}

// A vector in 8 bytes: its length as f32 bits and its direction octahedrally encoded in two
// 16-bit snorms (about 5e-5 rad). Rust twin: sim::snapshot::decode_flux.
fn encode_flux(v: vec3<f32>) -> vec2<u32> {
    let m = length(v);
    if !(m > 0.0) {
        return vec2<u32>(0u, 0u);
    }
    let n = v / (abs(v.x) + abs(v.y) + abs(v.z));
    var e = n.xy;
    if n.z < 0.0 {
        let s = select(vec2<f32>(-1.0), vec2<f32>(1.0), n.xy >= vec2<f32>(0.0));
        e = (vec2<f32>(1.0) - abs(n.yx)) * s;
    }
    return vec2<u32>(bitcast<u32>(m), pack2x16snorm(e));
}

// Inverse of encode_flux (Rust twin: sim::snapshot::decode_flux).
fn decode_flux(w: vec2<u32>) -> vec3<f32> {
    let m = bitcast<f32>(w.x);
    if !(m > 0.0) {
        return vec3<f32>(0.0);
    }
    let e = unpack2x16snorm(w.y);
    var n = vec3<f32>(e, 1.0 - abs(e.x) - abs(e.y));
    if n.z < 0.0 {
        let s = select(vec2<f32>(-1.0), vec2<f32>(1.0), e >= vec2<f32>(0.0));
        n = vec3<f32>((vec2<f32>(1.0) - abs(e.yx)) * s, n.z);
    }
    return m * normalize(n);
}

fn harmonic(a: f32, b: f32) -> f32 {
    if a + b > 0.0 {
        return 2.0 * a * b / (a + b);
    }
    return 0.0;
}

// Acceleration at x from the central gravity (softened point mass, Plummer:
// a = −G d / (|d|² + ε²)^{3/2}) and the stirrer (tangential, |a| = strength · 4q(1 − q) at
// q = |r⊥| / R < 1), not the uniform gravity. Rust twin: setup::BodyForces::acceleration.
fn body_acceleration(x: vec3<f32>) -> vec3<f32> {
    var a = vec3<f32>(0.0);
    if (params.body_flags & BODY_CENTRAL) != 0u {
        let d = x - params.central_center;
        let eps = params.central_softening;
        let r2 = dot(d, d) + eps * eps;
        a -= (params.central_strength / (r2 * sqrt(r2))) * d;
    }
    if (params.body_flags & BODY_STIRRER) != 0u {
        let d = x - params.stirrer_center;
        let axis = params.stirrer_axis;
        let perp = d - dot(d, axis) * axis;
        let q = length(perp) / params.stirrer_radius;
        if q < 1.0 {
            a += (params.stirrer_strength * 4.0 * (1.0 - q) / params.stirrer_radius) * cross(axis, perp);
        }
    }
    return a;
}
