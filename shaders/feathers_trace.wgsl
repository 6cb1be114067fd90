// Stream feathers, step 1 (dissertation Sec. 6.3–6.5): one thread per seed of the planar seed
// grid traces a streamline through the chosen flux by classic RK4 with a fixed step and
// duration, all seeds in parallel (over several dispatches, see `seed`). The fluxes at any position come from the solver's particles
// through its neighbour grid, with corrected SPH (Eq. 3.12): the advective flux
// j_a = c(x) v(x) (Eq. 6.12) and the diffusive flux j_d(x) = Σ j_d,j V_j Ŵ_j (Eq. 6.14) of
// the per-particle j_d of the transport pass (Eq. 6.13). A line ends where a stage leaves the
// fluid (Σ V W below the coverage limit) or where it stagnates. CPU reference:
// src/feathers/trace.rs (with flux.rs and decompose.rs).
//!include common/kernels.wgsl
//!include common/sph.wgsl
//!include common/feathers_line.wgsl

// The solver's parameters, grid and its cell-ordered state of the last step (GpuSolver::
// flux_sources).
@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<uniform> feather: TraceParams;
@group(0) @binding(2) var<storage, read> cells: array<u32>;
@group(0) @binding(3) var<storage, read> position: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> velocity: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read> concentration: array<f32>;
@group(0) @binding(6) var<storage, read> fields: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read> jd: array<vec2<u32>>;
// seed_count × (steps + 1) points, and the number of points of each line.
@group(0) @binding(8) var<storage, read_write> points: array<StreamVertex>;
@group(0) @binding(9) var<storage, read_write> lengths: array<u32>;
// The draw lists: the point slot of every tube segment's first point and of every barb point,
// appended per line, and the two indirect draws (tubes at 0..4, barbs at 4..8; the instance
// counts at 1 and 5 start at 0) so that the draw touches only what was traced.
@group(0) @binding(10) var<storage, read_write> segments: array<u32>;
@group(0) @binding(11) var<storage, read_write> barb_points: array<u32>;
@group(0) @binding(12) var<storage, read_write> draw_args: array<atomic<u32>, 8>;
// What the lookups read of each particle, gathered once per trace by `prepare`: position and
// volume V = w v ρ0 / ρ (Eq. 3.11), velocity and concentration, decoded j_d. One 48-byte read
// per neighbour instead of five buffers, a material lookup and a decode.
struct FluxParticle {
    position_volume: vec4<f32>,
    velocity_concentration: vec4<f32>,
    diffusive: vec4<f32>,
}
@group(0) @binding(13) var<storage, read_write> flux_particles: array<FluxParticle>;
// The live particle count in the first word (ParticleBuffers::live), not the solver's
// `params.particle_count`: a GPU pass may change it.
@group(0) @binding(14) var<storage, read> live: array<u32>;

//!include common/sph_grid.wgsl
//!include common/sph_volume.wgsl

// The fields at one position (FluxSample in src/feathers/flux.rs); inside = 0 outside the
// fluid (a u32: structs with bool members were mishandled by llvmpipe).
struct Flux {
    inside: u32,
    concentration: f32,
    velocity: vec3<f32>,
    advective: vec3<f32>,
    diffusive: vec3<f32>,
}

fn sample_flux(x: vec3<f32>) -> Flux {
    var out: Flux;
    out.inside = 0u;
    let q = floor((x - params.grid_origin) / params.h);
    if any(q < vec3<f32>(0.0)) || any(q >= vec3<f32>(params.grid_dims)) {
        return out;
    }
    let c = vec3<i32>(q);
    let h2 = params.h * params.h;
    // Σ V (h² − r²)³: poly6 without its constant, which cancels in corrected SPH (it only
    // scales the coverage test).
    var sum_w = 0.0;
    var sum_c = 0.0;
    var sum_v = vec3<f32>(0.0);
    var sum_jd = vec3<f32>(0.0);
    for (var dz = -1; dz <= 1; dz++) {
        for (var dy = -1; dy <= 1; dy++) {
            let range = fluid_row_near(x, c, dy, dz);
            for (var j = range.x; j < range.y; j++) {
                let p = flux_particles[j];
                let d = x - p.position_volume.xyz;
                let r2 = dot(d, d);
                if r2 >= h2 {
                    continue;
                }
                let a = h2 - r2;
                let w = p.position_volume.w * a * a * a;
                sum_w += w;
                sum_c += w * p.velocity_concentration.w;
                sum_v += w * p.velocity_concentration.xyz;
                sum_jd += w * p.diffusive.xyz;
            }
        }
    }
    if sum_w * (315.0 / (64.0 * PI * pow9(params.h))) < feather.min_coverage {
        return out;
    }
    out.inside = 1u;
    out.concentration = sum_c / sum_w;
    out.velocity = sum_v / sum_w;
    out.advective = out.concentration * out.velocity;
    out.diffusive = sum_jd / sum_w;
    return out;
}

fn normalize_or_zero(v: vec3<f32>) -> vec3<f32> {
    let l = length(v);
    if l > 0.0 {
        return v / l;
    }
    return vec3<f32>(0.0);
}

// Mean diffusive velocity (Eq. 6.6), bounded by v_d^max: (c, v) with c v = j_d.
fn diffusive_mean(j_d: vec3<f32>, c: f32, v_max: f32) -> vec4<f32> {
    var v = vec3<f32>(0.0);
    if c > 0.0 {
        v = j_d / c;
    }
    let speed = length(v);
    var vel = v;
    if c <= 0.0 && dot(j_d, j_d) > 0.0 {
        vel = normalize_or_zero(j_d) * v_max;
    } else if speed > v_max {
        vel = v * (v_max / speed);
    }
    let s = length(vel);
    var conc = c;
    if s > 0.0 {
        conc = length(j_d) / s;
    }
    return vec4<f32>(conc, vel);
}

// Maximum velocity decomposition (Eq. 6.7).
fn diffusive_max(j_d: vec3<f32>, v_max: f32) -> vec4<f32> {
    return vec4<f32>(length(j_d) / v_max, normalize_or_zero(j_d) * v_max);
}

// Eq. 6.11: the concentration carried by v_m.
fn unified_max_concentration(c_a: f32, v_a: vec3<f32>, c_d: f32, v_d: vec3<f32>, v_m: vec3<f32>) -> f32 {
    let m = normalize_or_zero(v_m);
    let wa = max(dot(normalize_or_zero(v_a), m), 0.0) * length(v_a);
    let wd = max(dot(normalize_or_zero(v_d), m), 0.0) * length(v_d);
    if wa + wd > 0.0 {
        return (wa * c_a + wd * c_d) / (wa + wd);
    }
    return 0.5 * (c_a + c_d);
}

// The traced flux as (c, v) (decompose in src/feathers/decompose.rs).
fn decompose(f: Flux) -> vec4<f32> {
    let v_max = feather.max_diffusive_speed;
    let c = f.concentration;
    switch feather.kind {
        case FLUX_DIFFUSIVE_MEAN: {
            return diffusive_mean(f.diffusive, c, v_max);
        }
        case FLUX_DIFFUSIVE_MAX: {
            return diffusive_max(f.diffusive, v_max);
        }
        case FLUX_UNIFIED_MEAN: {
            // Eq. 6.8: j_t = c (v_a + v_d^mean).
            let d = diffusive_mean(f.diffusive, c, v_max);
            return vec4<f32>(c, f.velocity + d.yzw);
        }
        case FLUX_UNIFIED_MAX: {
            let d = diffusive_max(f.diffusive, v_max);
            let v_m = f.velocity + d.yzw;
            return vec4<f32>(unified_max_concentration(c, f.velocity, d.x, d.yzw, v_m), v_m);
        }
        default: {
            return vec4<f32>(c, f.velocity);
        }
    }
}

fn store(slot: u32, x: vec3<f32>, f: Flux, t: vec4<f32>, time: f32) {
    var p: StreamVertex;
    p.position = x;
    p.concentration = t.x;
    p.velocity = t.yzw;
    p.time = time;
    p.advective = f.advective;
    p._pad0 = 0.0;
    p.diffusive = f.diffusive;
    p._pad1 = 0.0;
    points[slot] = p;
}

// common/feathers_line.wgsl's hooks: the decomposed flux the line follows (Eq. 6.8–6.14).
fn line_velocity(x: vec3<f32>) -> vec4<f32> {
    let f = sample_flux(x);
    if f.inside == 0u {
        return vec4<f32>(0.0);
    }
    return vec4<f32>(decompose(f).yzw, 1.0);
}

fn line_store(slot: u32, x: vec3<f32>, time: f32) -> vec4<f32> {
    let f = sample_flux(x);
    if f.inside == 0u {
        return vec4<f32>(0.0);
    }
    let t = decompose(f);
    store(slot, x, f, t, time);
    return vec4<f32>(t.yzw, 1.0);
}

// Gathers each particle's lookup data (one thread per particle).
@compute @workgroup_size(FEATHER_WG)
fn prepare(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let j = gid.x + gid.y * groups.x * FEATHER_WG;
    if j >= live[0] {
        return;
    }
    var p: FluxParticle;
    p.position_volume = vec4<f32>(position[j].xyz, volume(j));
    p.velocity_concentration = vec4<f32>(velocity[j].xyz, concentration[j]);
    p.diffusive = vec4<f32>(decode_flux(jd[j]), 0.0);
    flux_particles[j] = p;
}

// The first point of every line (the seed, if it lies in the fluid).
@compute @workgroup_size(FEATHER_WG)
fn seed(@builtin(global_invocation_id) gid: vec3<u32>) {
    seed_line(gid.x);
}

// A line is traced over several dispatches: `seed` starts every line, each `advance` takes
// up to STEPS_PER_DISPATCH RK4 steps of every running line, `finish` appends the draw lists.
@compute @workgroup_size(FEATHER_WG)
fn advance(@builtin(global_invocation_id) gid: vec3<u32>) {
    advance_line(gid.x);
}

// Ends every line and appends its segments and barb points to the draw lists.
@compute @workgroup_size(FEATHER_WG)
fn finish(@builtin(global_invocation_id) gid: vec3<u32>) {
    let s = gid.x;
    if s >= feather.seed_count {
        return;
    }
    let count = lengths[s] & ~RUNNING;
    lengths[s] = count;
    let base = s * (feather.steps + 1u);
    if count >= 2u {
        let first = atomicAdd(&draw_args[1], count - 1u);
        for (var k = 0u; k + 1u < count; k++) {
            segments[first + k] = base + k;
        }
    }
    let barbs = (count + BARB_EVERY - 2u) / BARB_EVERY;
    if barbs > 0u {
        let first = atomicAdd(&draw_args[5], barbs);
        for (var b = 0u; b < barbs; b++) {
            barb_points[first + b] = base + 1u + b * BARB_EVERY;
        }
    }
}
