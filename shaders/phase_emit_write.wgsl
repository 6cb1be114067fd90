// Particle condensation, step 3 of 4: each emitting seed whose slot fits in the room left
// below the particle capacity writes its append request (sph_append.wgsl takes them at the
// end of the step); a seed without room keeps its water for a later step (decision.w = 0, so
// phase_emit_take leaves its texels alone and no water is lost). The last seed's thread
// writes the request count.
//!include common/phase_emit.wgsl

// Kept in sync with AppendRequest in src/sim/gpu/append.rs (sph_append.wgsl).
struct AppendRequest {
    position: vec4<f32>,
    velocity: vec3<f32>,
    material: u32,
    temperature: f32,
    concentration: f32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> emit: EmitParams;
@group(0) @binding(1) var<storage, read> seeds: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> decision: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> slots: array<u32>;
// ParticleBuffers::live: [count, capacity, 0, 0].
@group(0) @binding(4) var<storage, read> live: array<u32>;
@group(0) @binding(5) var<storage, read_write> requests: array<AppendRequest>;
@group(0) @binding(6) var<storage, read_write> request_count: array<u32>;

@compute @workgroup_size(WG)
fn write_requests(@builtin(global_invocation_id) gid: vec3<u32>) {
    let s = gid.x;
    if s >= emit.seed_count {
        return;
    }
    let room = live[1] - min(live[0], live[1]);
    let count = min(room, arrayLength(&requests));
    let d = decision[s];
    if d.w > 0.5 {
        if slots[s] < count {
            var r: AppendRequest;
            r.position = vec4<f32>(seeds[s].xyz, d.x);
            r.velocity = vec3<f32>(0.0);
            r.material = emit.material;
            r.temperature = d.z;
            r.concentration = 0.0;
            requests[slots[s]] = r;
        } else {
            decision[s] = vec4<f32>(0.0, 1.0, 0.0, 0.0);
        }
    }
    if s == emit.seed_count - 1u {
        let wanted = slots[s] + select(0u, 1u, d.w > 0.5);
        request_count[0] = min(wanted, count);
    }
}
