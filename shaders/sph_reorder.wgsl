// Neighbour grid, step 5: gather the particle state into cell order (the working copy B), so
// that neighbours are close in memory. The material index travels in velocity.w.
// sorted_index lives in the j_d buffer, which is free until the forces pass.
//!include common/sph.wgsl

// Declared for common/sph.wgsl; the reorder reads no parameter, so its layout has no `params`.
@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read> sorted_index: array<u32>;
@group(0) @binding(2) var<storage, read> a_position: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> a_velocity: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> a_concentration: array<f32>;
@group(0) @binding(5) var<storage, read> a_temperature: array<f32>;
@group(0) @binding(6) var<storage, read_write> b_position: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read_write> b_velocity: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read_write> b_concentration: array<f32>;
@group(0) @binding(9) var<storage, read_write> b_temperature: array<f32>;
// The live particle count (first word of ParticleBuffers::live): the bound of this pass, the
// survivors' count since sph_grid_live.wgsl (dead particles are left behind here).
@group(0) @binding(10) var<storage, read> live: array<u32>;

@compute @workgroup_size(WG)
fn reorder(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let k = linear_id(gid, groups);
    if k >= live[0] {
        return;
    }
    let src = sorted_index[k];
    b_position[k] = a_position[src];
    b_velocity[k] = a_velocity[src];
    b_concentration[k] = a_concentration[src];
    b_temperature[k] = a_temperature[src];
}
