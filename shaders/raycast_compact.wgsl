// Volume ray casting, step 6 (Sec. 5.5.1): keep only the non-empty cells. `mark` flags them
// (one extra zero at the end), the scan turns the flags into compact indices, and `gather`
// lists each non-empty cell's dense index at its compact index. Cells of a bundle are
// contiguous in the dense order, so bundle b owns the compact range
// [compact[b · M_z], compact[(b + 1) · M_z]): its first and last non-empty cell.
//!include common/raycast.wgsl

@group(0) @binding(0) var<uniform> params: RaycastParams;
@group(0) @binding(1) var<storage, read> frame: FrameInfo;
@group(0) @binding(2) var<storage, read> cells: array<u32>;
@group(0) @binding(3) var<storage, read_write> compact: array<u32>;
@group(0) @binding(4) var<storage, read_write> cell_list: array<u32>;
@group(0) @binding(5) var<storage, read_write> counters: FrameCounters;

//!include common/raycast_cells.wgsl

@compute @workgroup_size(RC_WG)
fn mark(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let c = gid.x + gid.y * groups.x * RC_WG;
    if c > frame.cell_count {
        return;
    }
    var flag = 0u;
    if c < frame.cell_count {
        let r = rc_cell_range(c);
        flag = select(0u, 1u, r.x < r.y);
    }
    compact[c] = flag;
}

@compute @workgroup_size(RC_WG)
fn gather(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let c = gid.x + gid.y * groups.x * RC_WG;
    if c == 0u {
        // The scan ends with the total.
        counters.non_empty_cells = compact[frame.cell_count];
    }
    if c >= frame.cell_count {
        return;
    }
    let r = rc_cell_range(c);
    if r.x < r.y {
        cell_list[compact[c]] = c;
    }
}
