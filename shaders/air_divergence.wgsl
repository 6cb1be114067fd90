// The right-hand side of the pressure solve (src/air/pressure/mod.rs): `divergence` writes
// rhs_c = -dx^2 (div u)_c on solvable air cells (diagonal > 0: at least one free face; 0
// elsewhere), starts phi at 0 and leaves per-workgroup partial sums (rhs, solvable cells,
// cells touching an open face) for air_cg_control.wgsl `control_mean`; `remove_mean` then
// subtracts from the solvable cells of each closed air region that region's mean (computed by
// air_regions.wgsl from this rhs) and leaves partials of r.r. CPU twin: right_hand_side.
//!include common/air.wgsl
//!include common/air_cg.wgsl

@group(0) @binding(0) var<uniform> grid: AirGrid;
@group(0) @binding(1) var<storage, read> coef: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> velocity_x: array<f32>;
@group(0) @binding(3) var<storage, read> velocity_y: array<f32>;
@group(0) @binding(4) var<storage, read> velocity_z: array<f32>;
@group(0) @binding(5) var<storage, read_write> r: array<f32>;
@group(0) @binding(6) var<storage, read_write> x: array<f32>;
@group(0) @binding(7) var<storage, read_write> partials: array<vec4<f32>>;
// Per cell its closed region (AIR_REGION_NONE: none), per region the mean of its rhs.
@group(0) @binding(8) var<storage, read> region_of: array<u32>;
@group(0) @binding(9) var<storage, read> region_mean: array<f32>;

var<workgroup> sums: array<vec4<f32>, AIR_WG>;

// Fixed-order tree sum over the workgroup; thread 0 stores it as the group's partial.
fn reduce_store(t: u32, group: u32, v: vec4<f32>) {
    sums[t] = v;
    workgroupBarrier();
    for (var o = AIR_WG / 2u; o > 0u; o = o / 2u) {
        if t < o {
            sums[t] += sums[t + o];
        }
        workgroupBarrier();
    }
    if t == 0u {
        partials[group] = sums[0];
    }
}

@compute @workgroup_size(AIR_WG)
fn divergence(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) t: u32,
) {
    let c = air_cg_thread(wg, nwg, t);
    var v = vec4<f32>(0.0);
    if c < grid.cell_count {
        var rhs = 0.0;
        if coef[c].w > 0.0 {
            let p = air_cell_coords(grid, c);
            let dx = velocity_x[air_face_index(grid, 0u, p + vec3<u32>(1u, 0u, 0u))]
                - velocity_x[air_face_index(grid, 0u, p)];
            let dy = velocity_y[air_face_index(grid, 1u, p + vec3<u32>(0u, 1u, 0u))]
                - velocity_y[air_face_index(grid, 1u, p)];
            let dz = velocity_z[air_face_index(grid, 2u, p + vec3<u32>(0u, 0u, 1u))]
                - velocity_z[air_face_index(grid, 2u, p)];
            // -dx^2 (div u) with (div u) = sum / dx.
            rhs = -grid.dx * (dx + dy + dz);
            var open = 0.0;
            for (var a = 0u; a < 3u; a++) {
                if (p[a] == 0u && air_face_is_open(grid, 2u * a))
                    || (p[a] + 1u == grid.dims[a] && air_face_is_open(grid, 2u * a + 1u)) {
                    open = 1.0;
                }
            }
            v = vec4<f32>(rhs, 1.0, open, 0.0);
        }
        r[c] = rhs;
        x[c] = 0.0;
    }
    reduce_store(t, air_cg_group(wg, nwg), v);
}

@compute @workgroup_size(AIR_WG)
fn remove_mean(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) t: u32,
) {
    let c = air_cg_thread(wg, nwg, t);
    var v = vec4<f32>(0.0);
    if c < grid.cell_count {
        var value = r[c];
        let region = region_of[c];
        if coef[c].w > 0.0 && region != AIR_REGION_NONE {
            value -= region_mean[region];
            r[c] = value;
        }
        v.x = value * value;
    }
    reduce_store(t, air_cg_group(wg, nwg), v);
}
