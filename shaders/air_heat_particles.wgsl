// Heat exchange, the particle side (Eq. 4.8 in the energy-conserving form; Alg. 4.1 line 13):
// each particle sums the pair flows with the air cells of its trilinear stencil, from the old
// T_c (air_temperature: the cell side wrote the new one elsewhere) and its own T before this
// phase, with s = min(s_i, s_c) as the cell side uses. Updates the solver's state A
// temperature in place (only its own entry).
//!include common/air.wgsl

@group(0) @binding(0) var<uniform> grid: AirGrid;
@group(0) @binding(1) var<uniform> heat: HeatParams;
@group(0) @binding(2) var<storage, read> dt: array<f32>;
@group(0) @binding(3) var<storage, read> kind: array<u32>;
@group(0) @binding(4) var<storage, read> air_temperature: array<f32>;
@group(0) @binding(5) var<storage, read> limits: array<f32>;
@group(0) @binding(6) var<storage, read> position: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read> velocity: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read> fields: array<vec4<f32>>;
@group(0) @binding(9) var<storage, read_write> temperature: array<f32>;
@group(0) @binding(10) var<storage, read> live: array<u32>;

//!include common/air_heat.wgsl

@compute @workgroup_size(AIR_WG)
fn heat_particles(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = gid.x + gid.y * groups.x * AIR_WG;
    if i >= live[0] {
        return;
    }
    let st = heat_stencil(position[i].xyz);
    let ua = heat_ua(i);
    if !(st.air_sum > 0.0) || !(ua > 0.0) {
        return;
    }
    let step = dt[0];
    let capacity = heat_particle_capacity(i);
    let s_i = heat_limit(capacity, ua, step);
    let ti = temperature[i];
    var gain = 0.0;
    for (var n = 0u; n < 8u; n++) {
        let o = heat_corner(n);
        let w = heat_corner_weight(st, o);
        let c = heat_corner_cell(st, o);
        if w > 0.0 && c >= 0 {
            let s = min(s_i, limits[c]);
            gain += heat_pair_flow(ua, w, st.air_sum, s, air_temperature[c], ti);
        }
    }
    temperature[i] = ti + step * gain / capacity;
}
