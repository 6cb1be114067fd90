// The second half of the projection (Alg. 4.1 line 11): u -= (phi_hi - phi_lo) / dx on every
// free face (between two air cells, or between an air cell and an open domain face, where
// phi = 0), one thread per face of all three axes. Other faces keep their boundary velocity.
// CPU twin: subtract_gradient.
//!include common/air.wgsl
//!include common/air_cg.wgsl

@group(0) @binding(0) var<uniform> grid: AirGrid;
@group(0) @binding(1) var<storage, read> kind: array<u32>;
@group(0) @binding(2) var<storage, read> phi: array<f32>;
@group(0) @binding(3) var<storage, read_write> velocity_x: array<f32>;
@group(0) @binding(4) var<storage, read_write> velocity_y: array<f32>;
@group(0) @binding(5) var<storage, read_write> velocity_z: array<f32>;

@compute @workgroup_size(AIR_WG)
fn project(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) t: u32,
) {
    var f = air_cg_thread(wg, nwg, t);
    let fz = grid.dims.x * grid.dims.y * (grid.dims.z + 1u);
    var axis = 0u;
    if f >= grid.face_count_x {
        f -= grid.face_count_x;
        axis = 1u;
        if f >= grid.face_count_y {
            f -= grid.face_count_y;
            axis = 2u;
            if f >= fz {
                return;
            }
        }
    }
    let c = air_face_coords(grid, axis, f);
    let n = grid.dims[axis];
    // phi of the cells below (lo) and above (hi) the face; outside an open face phi = 0.
    var lo = 0.0;
    var hi = 0.0;
    var free = false;
    if c[axis] == 0u {
        free = air_face_is_open(grid, 2u * axis) && kind[air_cell_index(grid, c)] == CELL_AIR;
        hi = phi[air_cell_index(grid, c)];
    } else if c[axis] == n {
        var m = c;
        m[axis] = n - 1u;
        free = air_face_is_open(grid, 2u * axis + 1u) && kind[air_cell_index(grid, m)] == CELL_AIR;
        lo = phi[air_cell_index(grid, m)];
    } else {
        var m = c;
        m[axis] = c[axis] - 1u;
        let a = air_cell_index(grid, m);
        let b = air_cell_index(grid, c);
        free = kind[a] == CELL_AIR && kind[b] == CELL_AIR;
        lo = phi[a];
        hi = phi[b];
    }
    if !free {
        return;
    }
    let g = (hi - lo) / grid.dx;
    if axis == 0u {
        velocity_x[f] = velocity_x[f] - g;
    } else if axis == 1u {
        velocity_y[f] = velocity_y[f] - g;
    } else {
        velocity_z[f] = velocity_z[f] - g;
    }
}
