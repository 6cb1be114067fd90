// Neighbour grid, step 1 of the counting sort: clear the cell counters, then count the
// particles per cell (atomic increments). Dead particles (position.w <= 0, design note §2.11)
// are not counted: the grid, and after sph_grid_live.wgsl the live count, hold the survivors
// only. Followed by sph_scan.wgsl and sph_grid_scatter.wgsl.
//!include common/sph.wgsl

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read_write> cells: array<atomic<u32>>;
@group(0) @binding(2) var<storage, read> position: array<vec4<f32>>;
// The live particle count (first word of ParticleBuffers::live): the bound of this pass.
@group(0) @binding(3) var<storage, read> live: array<u32>;

@compute @workgroup_size(WG)
fn clear(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let c = linear_id(gid, groups);
    if c < params.cell_count {
        atomicStore(&cells[c], 0u);
    }
}

@compute @workgroup_size(WG)
fn count(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = linear_id(gid, groups);
    if i >= live[0] {
        return;
    }
    let p = position[i];
    if p.w <= 0.0 {
        return;
    }
    let c = cell_index(cell_coord(p.xyz, params.grid_origin, params.h, params.grid_dims), params.grid_dims);
    atomicAdd(&cells[c], 1u);
}
