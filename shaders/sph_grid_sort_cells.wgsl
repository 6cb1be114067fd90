// Neighbour grid, step 4: insertion sort of each cell's particle indices (cells hold a few
// dozen particles), making the in-cell order independent of the atomic scatter's order.
//!include common/sph.wgsl

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read> cells: array<u32>;
@group(0) @binding(2) var<storage, read_write> sorted_index: array<u32>;

@compute @workgroup_size(WG)
fn sort_cells(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let c = linear_id(gid, groups);
    if c >= params.cell_count {
        return;
    }
    var begin = 0u;
    if c > 0u {
        begin = cells[c - 1u];
    }
    let end = cells[c];
    for (var k = begin + 1u; k < end; k = k + 1u) {
        let v = sorted_index[k];
        var m = k;
        while m > begin && sorted_index[m - 1u] > v {
            sorted_index[m] = sorted_index[m - 1u];
            m = m - 1u;
        }
        sorted_index[m] = v;
    }
}
