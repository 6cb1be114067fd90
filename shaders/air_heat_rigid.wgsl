// Heat exchange, the dynamic solids' side (Eq. 4.8 in the energy-conserving form; Alg. 4.1
// line 13 "(rigid) particles <-> grid"; design note 2.2, 2.3): as air_heat_particles.wgsl for
// the boundary particles of solids with a dynamic temperature (capacity m_k C_k > 0; A_k =
// rigid_area on the air-facing layers, 0 deeper inside, A33): the pair flows with the air cells
// of its trilinear stencil from the old T_c and its own T_k, with s = min(s_k, s_c) as the cell
// side (air_heat_cells.wgsl) uses, so every pair is exactly antisymmetric. Updates T_k in the
// solver's boundary_thermal in place (only its own entry). Fixed walls are skipped
// (thermostats: infinite capacity).
//!include common/air.wgsl

@group(0) @binding(0) var<uniform> grid: AirGrid;
@group(0) @binding(1) var<uniform> heat: HeatParams;
@group(0) @binding(2) var<storage, read> dt: array<f32>;
@group(0) @binding(3) var<storage, read> kind: array<u32>;
@group(0) @binding(4) var<storage, read> air_temperature: array<f32>;
@group(0) @binding(5) var<storage, read> limits: array<f32>;
// Packed positions (common/sph_boundary_grid.wgsl), (m_k C_k, air-facing), (T_k, kappa_k).
@group(0) @binding(6) var<storage, read> boundary: array<vec2<u32>>;
@group(0) @binding(7) var<storage, read> boundary_rigid: array<vec2<f32>>;
@group(0) @binding(8) var<storage, read_write> boundary_thermal: array<vec2<f32>>;

// common/air_heat.wgsl's helpers read these; this pass uses none of them, but WGSL needs the
// names declared. (Never bound to data: only `heat_stencil`, `heat_u`, `heat_limit` and
// `heat_pair_flow` are called, which read `grid`, `heat` and `kind`.)
var<private> position: array<vec4<f32>, 1>;
var<private> velocity: array<vec4<f32>, 1>;
var<private> fields: array<vec4<f32>, 1>;

//!include common/air_heat.wgsl

// As boundary_position in common/sph_boundary_grid.wgsl.
fn rigid_position(b: u32) -> vec3<f32> {
    let w = boundary[b];
    let q = vec3<u32>(w.x & 0x1fffffu, (w.x >> 21u) | ((w.y & 0x3ffu) << 11u), w.y >> 10u);
    return heat.boundary_origin + vec3<f32>(q) * heat.boundary_step;
}

@compute @workgroup_size(AIR_WG)
fn heat_rigid(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let k = gid.x + gid.y * groups.x * AIR_WG;
    if k >= heat.rigid_count {
        return;
    }
    let rigid = boundary_rigid[k];
    let capacity = rigid.x;
    if !(capacity > 0.0) {
        return;
    }
    let th = boundary_thermal[k];
    let ua = heat_u(th.y) * (heat.rigid_area * rigid.y);
    let st = heat_stencil(rigid_position(k));
    if !(st.air_sum > 0.0) || !(ua > 0.0) {
        return;
    }
    let step = dt[0];
    let s_k = heat_limit(capacity, ua, step);
    var gain = 0.0;
    for (var n = 0u; n < 8u; n++) {
        let o = heat_corner(n);
        let w = heat_corner_weight(st, o);
        let c = heat_corner_cell(st, o);
        if w > 0.0 && c >= 0 {
            let s = min(s_k, limits[c]);
            gain += heat_pair_flow(ua, w, st.air_sum, s, air_temperature[c], th.x);
        }
    }
    boundary_thermal[k].x = th.x + step * gain / capacity;
}
