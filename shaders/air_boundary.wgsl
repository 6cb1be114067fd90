// Air step, Alg. 4.1 line 8, "enforce boundary conditions": every face of one axis that is not
// free (see air_forces.wgsl) gets its boundary velocity: closed domain walls 0; a face touching
// a solid cell 0 (rigid bodies are at rest, so neither air nor liquid crosses them); between
// air (or the outside of an open face) and a liquid or inlet cell, that cell's velocity along
// the face normal; between two liquid/inlet cells the mean of theirs. Free faces are left
// alone. Afterwards u.n = 0.0 exactly at solid faces and closed walls (design note G2).
// One invocation per face of the bound axis; f64 twin: air::reference::forces::enforce_boundary.
//!include common/air.wgsl

// Kept in sync with FaceAxisGpu in src/air/gpu/forces.rs.
struct FaceAxis {
    axis: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> grid: AirGrid;
@group(0) @binding(1) var<uniform> face_axis: FaceAxis;
@group(0) @binding(2) var<storage, read> kind: array<u32>;
@group(0) @binding(3) var<storage, read> cell_velocity: array<vec4<f32>>;
// The face velocities of the bound axis.
@group(0) @binding(4) var<storage, read_write> velocity: array<f32>;

@compute @workgroup_size(AIR_WG)
fn boundary(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let a = face_axis.axis;
    let fd = air_face_dims(grid, a);
    let f = gid.x + gid.y * groups.x * AIR_WG;
    if f >= fd.x * fd.y * fd.z {
        return;
    }
    let ijk = air_face_coords(grid, a, f);
    let n = grid.dims[a];
    var lo = ijk;
    lo[a] = ijk[a] - 1u;
    // Per side: 0 outside the grid through an open face (behaves as air), 1 air, 2 solid or a
    // closed wall, 3 liquid or inlet (moving).
    var side_kind = array<u32, 2>(0u, 0u);
    var side_cell = array<u32, 2>(0u, 0u);
    for (var s = 0u; s < 2u; s = s + 1u) {
        let inside = select(ijk[a] < n, ijk[a] > 0u, s == 0u);
        if !inside {
            side_kind[s] = select(2u, 0u, air_face_is_open(grid, 2u * a + s));
            continue;
        }
        let c = air_cell_index(grid, select(ijk, lo, s == 0u));
        side_cell[s] = c;
        let k = kind[c];
        if k == CELL_AIR {
            side_kind[s] = 1u;
        } else if k == CELL_SOLID {
            side_kind[s] = 2u;
        } else {
            side_kind[s] = 3u;
        }
    }
    let s0 = side_kind[0];
    let s1 = side_kind[1];
    // Free: air on both sides, or air and the outside of an open face.
    if (s0 <= 1u && s1 <= 1u) && (s0 == 1u || s1 == 1u) {
        return;
    }
    var u = 0.0;
    if s0 == 2u || s1 == 2u {
        u = 0.0;
    } else if s0 == 3u && s1 == 3u {
        u = 0.5 * (cell_velocity[side_cell[0]][a] + cell_velocity[side_cell[1]][a]);
    } else if s0 == 3u {
        u = cell_velocity[side_cell[0]][a];
    } else if s1 == 3u {
        u = cell_velocity[side_cell[1]][a];
    }
    velocity[f] = u;
}
