// Air step, Alg. 4.1 line 8, "add forces": u += dtau (a_buoy + f) on every free face of one
// axis (free: between two air cells, or between an air cell and an open domain face; see
// air::pressure::face_is_free). a_buoy is Eq. 4.3 in its implementation form (design note A2,
// AirParams::alpha): a = (alpha (rho - rho_amb) - beta (T - T_amb)) g_hat, from the mean T_c
// and rho_c of the face's two cells (the one inside at an open face); f is the vorticity
// confinement of air_confine.wgsl averaged the same way. Non-free faces are left alone
// (air_boundary.wgsl sets them). One invocation per face of the bound axis; f64 twin:
// air::reference::forces::apply_forces.
//!include common/air.wgsl

// Kept in sync with FaceAxisGpu in src/air/gpu/forces.rs.
struct FaceAxis {
    axis: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> grid: AirGrid;
@group(0) @binding(1) var<uniform> params: AirParams;
@group(0) @binding(2) var<uniform> face_axis: FaceAxis;
// Word 0: dtau [s].
@group(0) @binding(3) var<storage, read> dt: array<f32>;
@group(0) @binding(4) var<storage, read> kind: array<u32>;
@group(0) @binding(5) var<storage, read> temperature: array<f32>;
@group(0) @binding(6) var<storage, read> vapour: array<f32>;
@group(0) @binding(7) var<storage, read> confinement: array<vec4<f32>>;
// The face velocities of the bound axis.
@group(0) @binding(8) var<storage, read_write> velocity: array<f32>;

@compute @workgroup_size(AIR_WG)
fn forces(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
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
    let has_lo = ijk[a] > 0u;
    let has_hi = ijk[a] < n;
    var c0 = 0u;
    var c1 = 0u;
    if has_lo && has_hi {
        c0 = air_cell_index(grid, lo);
        c1 = air_cell_index(grid, ijk);
        if kind[c0] != CELL_AIR || kind[c1] != CELL_AIR {
            return;
        }
    } else if has_hi {
        // The domain's lower face of this axis: free when open and the cell inside is air.
        c0 = air_cell_index(grid, ijk);
        c1 = c0;
        if !air_face_is_open(grid, 2u * a) || kind[c0] != CELL_AIR {
            return;
        }
    } else {
        c0 = air_cell_index(grid, lo);
        c1 = c0;
        if !air_face_is_open(grid, 2u * a + 1u) || kind[c0] != CELL_AIR {
            return;
        }
    }
    // The mean of two cells, or the one cell's value at an open face (0.5 (v + v) = v).
    let t = 0.5 * (temperature[c0] + temperature[c1]);
    let rho = 0.5 * (vapour[c0] + vapour[c1]);
    let conf = 0.5 * (confinement[c0][a] + confinement[c1][a]);
    let g = params.gravity;
    let len = length(g);
    var buoy = 0.0;
    if len > 0.0 {
        buoy = (g[a] / len)
            * (params.alpha * (rho - params.ambient_vapour)
                - params.beta * (t - params.ambient_temperature));
    }
    velocity[f] = velocity[f] + dt[0] * (buoy + conf);
}
