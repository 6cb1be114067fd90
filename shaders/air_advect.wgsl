// Semi-Lagrangian advection of the air (Alg. 4.1 line 9; Eq. 4.1, 4.2; [Sta99]): every free
// face's velocity component and every air cell's T_c and rho_c are fetched from the RK2
// (midpoint) backtrace x - dtau u(x - dtau/2 u(x)), trilinearly, into scratch buffers; the
// conservation correction (air_conserve.wgsl) then writes the scalars back. The f64 twin is
// src/air/reference/transport.rs (same formulas; its module comment gives the choices:
// what a backtrace into a solid, liquid or inlet cell samples, the clamping).
//
// Positions are in grid units g = (x - origin) / dx: cell centre (i+1/2, j+1/2, k+1/2), the
// x face (i, j, k) at (i, j+1/2, k+1/2).

//!include common/air.wgsl

@group(0) @binding(0) var<uniform> grid: AirGrid;
@group(0) @binding(1) var<storage, read> dt: array<f32>;
@group(0) @binding(2) var<storage, read> kind: array<u32>;
@group(0) @binding(3) var<storage, read> vel_x: array<f32>;
@group(0) @binding(4) var<storage, read> vel_y: array<f32>;
@group(0) @binding(5) var<storage, read> vel_z: array<f32>;
@group(0) @binding(6) var<storage, read> temperature: array<f32>;
@group(0) @binding(7) var<storage, read> vapour: array<f32>;
@group(1) @binding(0) var<storage, read_write> new_vel_x: array<f32>;
@group(1) @binding(1) var<storage, read_write> new_vel_y: array<f32>;
@group(1) @binding(2) var<storage, read_write> new_vel_z: array<f32>;
@group(1) @binding(3) var<storage, read_write> new_temperature: array<f32>;
@group(1) @binding(4) var<storage, read_write> new_vapour: array<f32>;

fn tr_velocity_at(axis: u32, f: u32) -> f32 {
    switch axis {
        case 0u: { return vel_x[f]; }
        case 1u: { return vel_y[f]; }
        default: { return vel_z[f]; }
    }
}

// Lower node, upper node (as f32 pair in x, y) and fraction (z) of sample coordinate q on n
// nodes, clamped to the outermost nodes (zero gradient beyond).
fn tr_bracket(q: f32, n: u32) -> vec3<f32> {
    let qc = clamp(q, 0.0, f32(n - 1u));
    let i0 = min(u32(floor(qc)), max(n, 2u) - 2u);
    let i1 = min(i0 + 1u, n - 1u);
    return vec3<f32>(f32(i0), f32(i1), qc - f32(i0));
}

// Trilinear sample of the `axis` face component at g.
fn tr_sample_face(axis: u32, g: vec3<f32>) -> f32 {
    let d = air_face_dims(grid, axis);
    var q = g - vec3<f32>(0.5);
    q[axis] = g[axis];
    let bx = tr_bracket(q.x, d.x);
    let by = tr_bracket(q.y, d.y);
    let bz = tr_bracket(q.z, d.z);
    var sum = 0.0;
    for (var c = 0u; c < 8u; c++) {
        let sx = c & 1u;
        let sy = (c >> 1u) & 1u;
        let sz = c >> 2u;
        let i = u32(select(bx.x, bx.y, sx == 1u));
        let j = u32(select(by.x, by.y, sy == 1u));
        let k = u32(select(bz.x, bz.y, sz == 1u));
        let w = select(1.0 - bx.z, bx.z, sx == 1u) * select(1.0 - by.z, by.z, sy == 1u)
            * select(1.0 - bz.z, bz.z, sz == 1u);
        sum += w * tr_velocity_at(axis, air_face_index(grid, axis, vec3<u32>(i, j, k)));
    }
    return sum;
}

fn tr_sample_velocity(g: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(tr_sample_face(0u, g), tr_sample_face(1u, g), tr_sample_face(2u, g));
}

// RK2 midpoint backtrace over s = dtau/dx, each point clamped to the grid box.
fn tr_backtrace(g: vec3<f32>, s: f32) -> vec3<f32> {
    let hi = vec3<f32>(grid.dims);
    let mid = clamp(g - 0.5 * s * tr_sample_velocity(g), vec3<f32>(0.0), hi);
    return clamp(g - s * tr_sample_velocity(mid), vec3<f32>(0.0), hi);
}

// A backtrace may sample air and inlet cells (inlets feed the air); solid and liquid cells
// hold no air values.
fn tr_is_source(k: u32) -> bool {
    return k == CELL_AIR || k == CELL_INLET;
}

// Trilinear sample of (T_c, rho_c) at g over the source cells, weights renormalised; `own`
// where none of the eight cells is a source.
fn tr_sample_scalars(g: vec3<f32>, own: vec2<f32>) -> vec2<f32> {
    let q = g - vec3<f32>(0.5);
    let bx = tr_bracket(q.x, grid.dims.x);
    let by = tr_bracket(q.y, grid.dims.y);
    let bz = tr_bracket(q.z, grid.dims.z);
    var sum = vec2<f32>(0.0);
    var weight = 0.0;
    for (var c = 0u; c < 8u; c++) {
        let sx = c & 1u;
        let sy = (c >> 1u) & 1u;
        let sz = c >> 2u;
        let i = u32(select(bx.x, bx.y, sx == 1u));
        let j = u32(select(by.x, by.y, sy == 1u));
        let k = u32(select(bz.x, bz.y, sz == 1u));
        let cell = air_cell_index(grid, vec3<u32>(i, j, k));
        if tr_is_source(kind[cell]) {
            let w = select(1.0 - bx.z, bx.z, sx == 1u) * select(1.0 - by.z, by.z, sy == 1u)
                * select(1.0 - bz.z, bz.z, sz == 1u);
            sum += w * vec2<f32>(temperature[cell], vapour[cell]);
            weight += w;
        }
    }
    if weight > 0.0 {
        return sum / weight;
    }
    return own;
}

fn tr_is_air(c: vec3<u32>) -> bool {
    return kind[air_cell_index(grid, c)] == CELL_AIR;
}

// pressure::face_is_free: between two air cells, or between an air cell and an open face.
fn tr_face_is_free(axis: u32, f: vec3<u32>) -> bool {
    let n = grid.dims[axis];
    var lo = f;
    lo[axis] = lo[axis] - 1u;
    if f[axis] == 0u {
        return air_face_is_open(grid, axis * 2u) && tr_is_air(f);
    }
    if f[axis] == n {
        return air_face_is_open(grid, axis * 2u + 1u) && tr_is_air(lo);
    }
    return tr_is_air(lo) && tr_is_air(f);
}

fn tr_linear_id(wg: vec3<u32>, nwg: vec3<u32>, lid: u32) -> u32 {
    return (wg.x + wg.y * nwg.x) * AIR_WG + lid;
}

// One thread per face of all three axes (x faces, then y, then z).
@compute @workgroup_size(AIR_WG)
fn advect_faces(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let id = tr_linear_id(wg, nwg, lid);
    let nz = grid.dims.x * grid.dims.y * (grid.dims.z + 1u);
    var axis = 0u;
    var f = id;
    if f >= grid.face_count_x {
        f -= grid.face_count_x;
        axis = 1u;
        if f >= grid.face_count_y {
            f -= grid.face_count_y;
            axis = 2u;
            if f >= nz {
                return;
            }
        }
    }
    let fc = air_face_coords(grid, axis, f);
    var value = tr_velocity_at(axis, f);
    if tr_face_is_free(axis, fc) {
        var g = vec3<f32>(fc) + vec3<f32>(0.5);
        g[axis] -= 0.5;
        let src = tr_backtrace(g, dt[0] / grid.dx);
        value = tr_sample_face(axis, src);
    }
    switch axis {
        case 0u: { new_vel_x[f] = value; }
        case 1u: { new_vel_y[f] = value; }
        default: { new_vel_z[f] = value; }
    }
}

// One thread per cell: air cells fetch T_c and rho_c from the backtrace, the others copy.
@compute @workgroup_size(AIR_WG)
fn advect_cells(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let c = tr_linear_id(wg, nwg, lid);
    if c >= grid.cell_count {
        return;
    }
    var value = vec2<f32>(temperature[c], vapour[c]);
    if kind[c] == CELL_AIR {
        let g = vec3<f32>(air_cell_coords(grid, c)) + vec3<f32>(0.5);
        value = tr_sample_scalars(tr_backtrace(g, dt[0] / grid.dx), value);
    }
    new_temperature[c] = value.x;
    new_vapour[c] = value.y;
}
