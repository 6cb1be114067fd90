// The advected face velocities (air_advect.wgsl `advect_faces`, into scratch) become the air's:
// one thread per face of all three axes, in the order of advect_faces. A kernel rather than an
// encoder copy so that it is an indirect dispatch through AirBuffers::args and does nothing
// when the SPH step is skipped (air_step_args.wgsl): a skipped step changes no air buffer.
//!include common/air.wgsl

@group(0) @binding(0) var<uniform> grid: AirGrid;
@group(0) @binding(1) var<storage, read> new_vel_x: array<f32>;
@group(0) @binding(2) var<storage, read> new_vel_y: array<f32>;
@group(0) @binding(3) var<storage, read> new_vel_z: array<f32>;
@group(0) @binding(4) var<storage, read_write> vel_x: array<f32>;
@group(0) @binding(5) var<storage, read_write> vel_y: array<f32>;
@group(0) @binding(6) var<storage, read_write> vel_z: array<f32>;

@compute @workgroup_size(AIR_WG)
fn commit_faces(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    var f = (wg.x + wg.y * nwg.x) * AIR_WG + lid;
    let nz = grid.dims.x * grid.dims.y * (grid.dims.z + 1u);
    if f < grid.face_count_x {
        vel_x[f] = new_vel_x[f];
        return;
    }
    f -= grid.face_count_x;
    if f < grid.face_count_y {
        vel_y[f] = new_vel_y[f];
        return;
    }
    f -= grid.face_count_y;
    if f < nz {
        vel_z[f] = new_vel_z[f];
    }
}
