// Heat exchange, the cell side (Eq. 4.9 in the energy-conserving form; Alg. 4.1 line 13): each
// air cell gathers the pair flows of the particles whose trilinear stencil holds it, over the
// SPH cells within one air cell of its centre in the solver's sorted order (a gather, no float
// atomics: deterministic). Rigid particles of walls at a fixed temperature (thermostats, design
// note 2.2) take part from the static boundary grid; their side is not updated. First its stability bound s_c from sum U A alpha, then the flows
// with s = min(s_j, s_c). Writes the new T_c to `next` (committed by air_heat_commit after the
// particle side has read the old one) and s_c to `limits` (the particle side's partner bound).
//!include common/air.wgsl

@group(0) @binding(0) var<uniform> grid: AirGrid;
@group(0) @binding(1) var<uniform> heat: HeatParams;
@group(0) @binding(2) var<storage, read> dt: array<f32>;
@group(0) @binding(3) var<storage, read> kind: array<u32>;
@group(0) @binding(4) var<storage, read> air_temperature: array<f32>;
@group(0) @binding(5) var<storage, read_write> next: array<f32>;
@group(0) @binding(6) var<storage, read_write> limits: array<f32>;
@group(0) @binding(7) var<storage, read> cells: array<u32>;
@group(0) @binding(8) var<storage, read> position: array<vec4<f32>>;
@group(0) @binding(9) var<storage, read> velocity: array<vec4<f32>>;
@group(0) @binding(10) var<storage, read> fields: array<vec4<f32>>;
@group(0) @binding(11) var<storage, read> temperature: array<f32>;
@group(0) @binding(12) var<storage, read> live: array<u32>;
// The solver's boundary particles (common/sph_boundary_grid.wgsl) and their (T, kappa); read
// only when heat.rigid is 1.
@group(0) @binding(13) var<storage, read> boundary_cells: array<u32>;
@group(0) @binding(14) var<storage, read> boundary: array<vec2<u32>>;
@group(0) @binding(15) var<storage, read> boundary_thermal: array<vec2<f32>>;
// (m_k C_k, air-facing) per boundary particle when some solid is dynamic (heat.rigid_count >
// 0, design note 2.3): capacity 0 = a thermostat.
@group(0) @binding(16) var<storage, read> boundary_rigid: array<vec2<f32>>;

//!include common/air_heat.wgsl

fn sph_cell(p: vec3<f32>) -> vec3<i32> {
    let q = vec3<i32>(floor((p - heat.sph_origin) / heat.h));
    return clamp(q, vec3<i32>(0), vec3<i32>(heat.sph_dims) - vec3<i32>(1));
}

// Sorted-order range [x, y) of SPH cells lo.x..hi.x of row (y, z).
fn sph_row(lo: i32, hi: i32, y: i32, z: i32) -> vec2<u32> {
    let d = heat.sph_dims;
    let a = u32(lo) + d.x * (u32(y) + d.y * u32(z));
    let b = u32(hi) + d.x * (u32(y) + d.y * u32(z));
    var begin = 0u;
    if a > 0u {
        begin = cells[a - 1u];
    }
    return vec2<u32>(begin, min(cells[b], live[0]));
}

// As boundary_position in common/sph_boundary_grid.wgsl.
fn heat_boundary_position(b: u32) -> vec3<f32> {
    let w = boundary[b];
    let q = vec3<u32>(w.x & 0x1fffffu, (w.x >> 21u) | ((w.y & 0x3ffu) << 11u), w.y >> 10u);
    return heat.boundary_origin + vec3<f32>(q) * heat.boundary_step;
}

// Boundary-order range [x, y) of SPH cells lo.x..hi.x of row (y, z).
fn rigid_row(lo: i32, hi: i32, y: i32, z: i32) -> vec2<u32> {
    if heat.rigid == 0u {
        return vec2<u32>(0u, 0u);
    }
    let d = heat.sph_dims;
    let a = u32(lo) + d.x * (u32(y) + d.y * u32(z));
    let b = u32(hi) + d.x * (u32(y) + d.y * u32(z));
    var begin = 0u;
    if a > 0u {
        begin = boundary_cells[a - 1u];
    }
    return vec2<u32>(begin, boundary_cells[b]);
}

// U_b A_b of boundary particle b (A = rigid_area, times the air-facing flag of a dynamic
// solid's particle: A33) and its capacity (0: a thermostat, infinite).
fn rigid_ua(b: u32) -> vec2<f32> {
    var area = heat.rigid_area;
    var capacity = 0.0;
    if heat.rigid_count > 0u {
        let r = boundary_rigid[b];
        area = heat.rigid_area * r.y;
        capacity = r.x;
    }
    return vec2<f32>(heat_u(boundary_thermal[b].y) * area, capacity);
}

// alpha_jc of particle j's stencil for cell cc (0 when cc is not in it).
fn heat_weight_for(st: HeatStencil, cc: vec3<i32>) -> f32 {
    let o = cc - st.base;
    if any(o < vec3<i32>(0)) || any(o > vec3<i32>(1)) {
        return 0.0;
    }
    return heat_corner_weight(st, o);
}

@compute @workgroup_size(AIR_WG)
fn heat_cells(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let c = gid.x + gid.y * groups.x * AIR_WG;
    if c >= grid.cell_count {
        return;
    }
    let tc = air_temperature[c];
    if kind[c] != CELL_AIR {
        next[c] = tc;
        limits[c] = 1.0;
        return;
    }
    let step = dt[0];
    let cc = vec3<i32>(air_cell_coords(grid, c));
    let centre = air_cell_centre(grid, vec3<u32>(cc));
    let lo = sph_cell(centre - vec3<f32>(grid.dx));
    let hi = sph_cell(centre + vec3<f32>(grid.dx));
    // s_c from sum_j U_j A_j alpha_jc.
    var rate = 0.0;
    for (var z = lo.z; z <= hi.z; z++) {
        for (var y = lo.y; y <= hi.y; y++) {
            let r = sph_row(lo.x, hi.x, y, z);
            for (var j = r.x; j < r.y; j++) {
                let st = heat_stencil(position[j].xyz);
                let w = heat_weight_for(st, cc);
                if w > 0.0 && st.air_sum > 0.0 {
                    rate += heat_ua(j) * (w / st.air_sum);
                }
            }
            let rb = rigid_row(lo.x, hi.x, y, z);
            for (var b = rb.x; b < rb.y; b++) {
                let st = heat_stencil(heat_boundary_position(b));
                let w = heat_weight_for(st, cc);
                if w > 0.0 && st.air_sum > 0.0 {
                    rate += rigid_ua(b).x * (w / st.air_sum);
                }
            }
        }
    }
    let s_c = heat_limit(heat.cell_capacity, rate, step);
    var gain = 0.0;
    for (var z = lo.z; z <= hi.z; z++) {
        for (var y = lo.y; y <= hi.y; y++) {
            let r = sph_row(lo.x, hi.x, y, z);
            for (var j = r.x; j < r.y; j++) {
                let st = heat_stencil(position[j].xyz);
                let w = heat_weight_for(st, cc);
                let ua = heat_ua(j);
                if w > 0.0 && st.air_sum > 0.0 && ua > 0.0 {
                    let s = min(heat_limit(heat_particle_capacity(j), ua, step), s_c);
                    gain -= heat_pair_flow(ua, w, st.air_sum, s, tc, temperature[j]);
                }
            }
            // Thermostats: s_b = 1 (infinite capacity), so s = s_c; a dynamic solid's
            // particle has its own bound (as air_heat_rigid.wgsl computes it).
            let rb = rigid_row(lo.x, hi.x, y, z);
            for (var b = rb.x; b < rb.y; b++) {
                let st = heat_stencil(heat_boundary_position(b));
                let w = heat_weight_for(st, cc);
                let th = boundary_thermal[b];
                let uc = rigid_ua(b);
                let ua = uc.x;
                if w > 0.0 && st.air_sum > 0.0 && ua > 0.0 {
                    var s = s_c;
                    if uc.y > 0.0 {
                        s = min(heat_limit(uc.y, ua, step), s_c);
                    }
                    gain -= heat_pair_flow(ua, w, st.air_sum, s, tc, th.x);
                }
            }
        }
    }
    next[c] = tc + step * gain / heat.cell_capacity;
    limits[c] = s_c;
}
