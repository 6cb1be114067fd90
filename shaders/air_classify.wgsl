// Air step, Alg. 4.1 line 7: classify every air cell (src/air/gpu/classify.rs; f64 twin:
// air::reference::forces::classify). Solid where a rigid body is (static mask from set-up);
// else Inlet where an inlet holds the cell centre (the first one wins; the cell takes the
// inlet's velocity, T_c and rho_c); else Liquid where at least one fluid particle lies in the
// cell's k^3 SPH cells (the cell's boundary velocity is their mean velocity); else Air.
// Reads the SPH solver's own buffers (cell ends, sorted velocities), so it runs without a
// readback. One invocation per air cell; no atomics, the sum runs in sorted order.
//!include common/air.wgsl

// Kept in sync with ClassifyParamsGpu in src/air/gpu/classify.rs.
struct ClassifyParams {
    // Cells of the SPH neighbour grid (size h, same origin as the air grid).
    sph_dims: vec3<u32>,
    _pad: u32,
}

@group(0) @binding(0) var<uniform> grid: AirGrid;
@group(0) @binding(1) var<uniform> params: AirParams;
@group(0) @binding(2) var<uniform> classify_params: ClassifyParams;
@group(0) @binding(3) var<storage, read> inlets: array<AirInlet>;
@group(0) @binding(4) var<storage, read> solid: array<u32>;
// sph_cells[c]: end of SPH cell c in the sorted order (SolverBuffers::cells after the scan).
@group(0) @binding(5) var<storage, read> sph_cells: array<u32>;
// SortedState::velocity: velocity, material bits.
@group(0) @binding(6) var<storage, read> sorted_velocity: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read_write> kind: array<u32>;
@group(0) @binding(8) var<storage, read_write> cell_velocity: array<vec4<f32>>;
@group(0) @binding(9) var<storage, read_write> temperature: array<f32>;
@group(0) @binding(10) var<storage, read_write> vapour: array<f32>;

@compute @workgroup_size(AIR_WG)
fn classify(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let c = gid.x + gid.y * groups.x * AIR_WG;
    if c >= grid.cell_count {
        return;
    }
    if solid[c] != 0u {
        kind[c] = CELL_SOLID;
        cell_velocity[c] = vec4<f32>(0.0);
        return;
    }
    let ijk = air_cell_coords(grid, c);
    let centre = air_cell_centre(grid, ijk);
    for (var n = 0u; n < params.inlet_count; n = n + 1u) {
        let inlet = inlets[n];
        if air_inlet_contains(inlet, centre, grid.dx) {
            kind[c] = CELL_INLET;
            cell_velocity[c] = vec4<f32>(inlet.velocity, 0.0);
            temperature[c] = inlet.temperature;
            vapour[c] = inlet.vapour;
            return;
        }
    }
    // The k^3 SPH cells as k^2 rows of k cells, each row one contiguous sorted range
    // (clamped at the SPH grid's end).
    let sd = classify_params.sph_dims;
    let lo = ijk * grid.k;
    let hi = min(lo + vec3<u32>(grid.k), sd);
    var sum = vec3<f32>(0.0);
    var count = 0u;
    if lo.x < hi.x {
        for (var sz = lo.z; sz < hi.z; sz = sz + 1u) {
            for (var sy = lo.y; sy < hi.y; sy = sy + 1u) {
                let first = lo.x + sd.x * (sy + sd.y * sz);
                let last = hi.x - 1u + sd.x * (sy + sd.y * sz);
                var begin = 0u;
                if first > 0u {
                    begin = sph_cells[first - 1u];
                }
                let end = sph_cells[last];
                for (var p = begin; p < end; p = p + 1u) {
                    sum = sum + sorted_velocity[p].xyz;
                }
                count = count + (end - begin);
            }
        }
    }
    if count > 0u {
        kind[c] = CELL_LIQUID;
        cell_velocity[c] = vec4<f32>(sum / f32(count), 0.0);
    } else {
        kind[c] = CELL_AIR;
        cell_velocity[c] = vec4<f32>(0.0);
    }
}
