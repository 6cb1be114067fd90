// Particle condensation, step 4 of 4: every texel of an emitting footprint gives its share,
// m_t <- m_t * keep (keep = 1 - w m0 / M, or 0 when the footprint gave all it held), so the
// footprint loses exactly the emitted particle's mass and no texel goes below 0.
//!include common/phase_emit.wgsl

@group(0) @binding(0) var<uniform> emit: EmitParams;
// The seed whose footprint holds each texel (0xffffffff: none).
@group(0) @binding(1) var<storage, read> texel_seed: array<u32>;
@group(0) @binding(2) var<storage, read> decision: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> texel_mass: array<f32>;

@compute @workgroup_size(WG)
fn take_mass(@builtin(global_invocation_id) gid: vec3<u32>) {
    let t = gid.x;
    if t >= emit.texel_count {
        return;
    }
    let s = texel_seed[t];
    if s >= emit.seed_count {
        return;
    }
    let d = decision[s];
    if d.w > 0.5 {
        texel_mass[t] = texel_mass[t] * d.y;
    }
}
