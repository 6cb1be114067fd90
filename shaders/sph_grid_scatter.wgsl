// Neighbour grid, step 3: each particle takes a slot in its cell (cells[c] starts as the
// cell's first slot and ends as its end), then each cell sorts its slots by particle index so
// that the order, and every sum over neighbours, is the same from run to run. Dead particles
// (position.w <= 0) take no slot, as in the count pass.
//!include common/sph.wgsl

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read_write> cells: array<atomic<u32>>;
@group(0) @binding(2) var<storage, read> position: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> sorted_index: array<u32>;
// The live particle count (first word of ParticleBuffers::live): the bound of this pass.
@group(0) @binding(4) var<storage, read> live: array<u32>;

@compute @workgroup_size(WG)
fn scatter(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = linear_id(gid, groups);
    if i >= live[0] {
        return;
    }
    let p = position[i];
    if p.w <= 0.0 {
        return;
    }
    let c = cell_index(cell_coord(p.xyz, params.grid_origin, params.h, params.grid_dims), params.grid_dims);
    let slot = atomicAdd(&cells[c], 1u);
    sorted_index[slot] = i;
}
