// Appending particles (design note §2.11; condensation, Sec. 4.4.3): new particles from a
// request buffer go after the live ones, in request order, up to the capacity. `plan` (one
// thread) takes the request count, accepts what fits (the rest is dropped and counted, so the
// host can warn), moves the live count on and writes the dispatch arguments of `append` (one
// thread per accepted request). Runs between steps (after the integrate pass of one, before
// the time-step pass of the next), when state A holds the particles and nothing else.
//!include common/sph.wgsl

// Keep in sync with `AppendRequest` in src/sim/gpu/append.rs.
struct AppendRequest {
    // xyz position [m], w mass weight in (0, 1].
    position: vec4<f32>,
    velocity: vec3<f32>,
    material: u32,
    temperature: f32,
    concentration: f32,
    _pad0: u32,
    _pad1: u32,
}

// Keep in sync with `AppendCounters` in src/sim/gpu/append.rs.
struct AppendCounters {
    // Index of the first appended particle and the requests accepted, of the last plan.
    base: u32,
    accepted: u32,
    // Since the pass was made: particles appended, requests dropped (no room left).
    appended_total: u32,
    dropped_total: u32,
}

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read> requests: array<AppendRequest>;
// The requests to take in the first word (written by the producer; zeroed when taken).
@group(0) @binding(2) var<storage, read_write> request_count: array<u32>;
// ParticleBuffers::live: [count, capacity, 0, 0].
@group(0) @binding(3) var<storage, read_write> live: array<u32>;
@group(0) @binding(4) var<storage, read_write> counters: AppendCounters;
@group(0) @binding(5) var<storage, read_write> append_args: array<u32>;
@group(0) @binding(6) var<storage, read> plan_counters: AppendCounters;
@group(0) @binding(7) var<storage, read_write> position: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read_write> velocity: array<vec4<f32>>;
@group(0) @binding(9) var<storage, read_write> temperature: array<f32>;
@group(0) @binding(10) var<storage, read_write> concentration: array<f32>;
// The solver's (ρ, p, q, A): a new particle starts at rest density, at the surface (q = 0),
// until the next step computes its own.
@group(0) @binding(11) var<storage, read_write> fields: array<vec4<f32>>;

@compute @workgroup_size(1)
fn plan() {
    // More requests than the buffer holds are a producer's bug: those beyond it are dropped.
    let n = request_count[0];
    let held = min(n, arrayLength(&requests));
    let count = live[0];
    let capacity = live[1];
    let room = capacity - min(count, capacity);
    let accepted = min(held, room);
    counters.base = count;
    counters.accepted = accepted;
    counters.appended_total = counters.appended_total + accepted;
    counters.dropped_total = counters.dropped_total + (n - accepted);
    live[0] = count + accepted;
    request_count[0] = 0u;
    let groups = particle_groups(accepted);
    append_args[0] = groups.x;
    append_args[1] = groups.y;
    append_args[2] = select(0u, 1u, accepted > 0u);
}

@compute @workgroup_size(WG)
fn append(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let k = linear_id(gid, groups);
    if k >= plan_counters.accepted {
        return;
    }
    let r = requests[k];
    let i = plan_counters.base + k;
    position[i] = r.position;
    velocity[i] = vec4<f32>(r.velocity, bitcast<f32>(r.material));
    temperature[i] = r.temperature;
    concentration[i] = r.concentration;
    let m = min(r.material, MAX_MATERIALS - 1u);
    fields[i] = vec4<f32>(params.materials[m].rest_density, 0.0, 0.0, 0.0);
}
