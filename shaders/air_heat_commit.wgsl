// The cell side's new T_c becomes the air's (after the particle side has read the old one).
//!include common/air.wgsl

@group(0) @binding(0) var<uniform> grid: AirGrid;
@group(0) @binding(1) var<storage, read> next: array<f32>;
@group(0) @binding(2) var<storage, read_write> air_temperature: array<f32>;

@compute @workgroup_size(AIR_WG)
fn heat_commit(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let c = gid.x + gid.y * groups.x * AIR_WG;
    if c >= grid.cell_count {
        return;
    }
    air_temperature[c] = next[c];
}
