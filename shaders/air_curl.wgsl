// Air step, Alg. 4.1 line 8, vorticity confinement [FSJ01] part 1: omega = curl u at every
// cell centre (FSJ01 Eq. 10), from the face velocities averaged to the centres and central
// differences (one-sided at the grid's edge, 0 along an axis of one cell). One invocation per
// cell; f64 twin: air::reference::forces::curl.
//!include common/air.wgsl

@group(0) @binding(0) var<uniform> grid: AirGrid;
@group(0) @binding(1) var<storage, read> velocity_x: array<f32>;
@group(0) @binding(2) var<storage, read> velocity_y: array<f32>;
@group(0) @binding(3) var<storage, read> velocity_z: array<f32>;
// xyz: omega [1/s]; w: |omega|.
@group(0) @binding(4) var<storage, read_write> omega: array<vec4<f32>>;

// Each component the mean of the cell's two faces on its axis.
fn centre_velocity(c: vec3<u32>) -> vec3<f32> {
    let x = 0.5 * (velocity_x[air_face_index(grid, 0u, c)]
        + velocity_x[air_face_index(grid, 0u, c + vec3<u32>(1u, 0u, 0u))]);
    let y = 0.5 * (velocity_y[air_face_index(grid, 1u, c)]
        + velocity_y[air_face_index(grid, 1u, c + vec3<u32>(0u, 1u, 0u))]);
    let z = 0.5 * (velocity_z[air_face_index(grid, 2u, c)]
        + velocity_z[air_face_index(grid, 2u, c + vec3<u32>(0u, 0u, 1u))]);
    return vec3<f32>(x, y, z);
}

// d(centre velocity)/dx_b at cell c.
fn derivative(c: vec3<u32>, b: u32) -> vec3<f32> {
    let n = grid.dims[b];
    if n < 2u {
        return vec3<f32>(0.0);
    }
    var lo = c;
    var hi = c;
    if c[b] > 0u {
        lo[b] = c[b] - 1u;
    }
    if c[b] + 1u < n {
        hi[b] = c[b] + 1u;
    }
    let span = f32(hi[b] - lo[b]) * grid.dx;
    return (centre_velocity(hi) - centre_velocity(lo)) * (1.0 / span);
}

@compute @workgroup_size(AIR_WG)
fn curl(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let c = gid.x + gid.y * groups.x * AIR_WG;
    if c >= grid.cell_count {
        return;
    }
    let ijk = air_cell_coords(grid, c);
    let dx = derivative(ijk, 0u);
    let dy = derivative(ijk, 1u);
    let dz = derivative(ijk, 2u);
    let w = vec3<f32>(dy.z - dz.y, dz.x - dx.z, dx.y - dy.x);
    omega[c] = vec4<f32>(w, length(w));
}
