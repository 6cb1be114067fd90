// Alg. 4.2 Phase 1 and the texels' half of Phase 2 (Sec. 4.4.2, design note 2.7 step 1), one
// thread per texel: the rate r_t (Eq. 4.6) from T_t, the interpolated p_c(x_t) = sum_c
// alpha_tc rho_c R_w T_c,K over the texel's stencil (A6) and the air speed |u(x_t)| (A7);
// E_t = max(r_t, 0) dt (Eq. 4.10), C_t = max(-A a (p_sat - p_c), 0) dt (Eq. 4.11, 0 for a
// recently wetted texel, A15); writes (E^_t, C^_t) = (w^eva_t E_t, w^cond_t C_t) with
// w^eva_t = min(m_t / E_t, 1), w^cond_t = min((m^max_t - m_t) / C_t, 1).
//!include common/air.wgsl

@group(0) @binding(0) var<uniform> air_grid: AirGrid;
@group(0) @binding(1) var<uniform> phase: PhaseParams;
@group(0) @binding(2) var<storage, read> dt: array<f32>;
@group(0) @binding(3) var<storage, read> air_temperature: array<f32>;
@group(0) @binding(4) var<storage, read> air_vapour: array<f32>;
@group(0) @binding(5) var<storage, read> air_velocity_x: array<f32>;
@group(0) @binding(6) var<storage, read> air_velocity_y: array<f32>;
@group(0) @binding(7) var<storage, read> air_velocity_z: array<f32>;
// Unused here; air_sample.wgsl's cell sampling names it.
@group(0) @binding(8) var<storage, read> air_kind: array<u32>;
// (x, y, z, A_t) per texel.
@group(0) @binding(9) var<storage, read> texel_position: array<vec4<f32>>;
@group(0) @binding(10) var<storage, read> texel_max_mass: array<f32>;
@group(0) @binding(11) var<storage, read> texel_temperature: array<f32>;
@group(0) @binding(12) var<storage, read> texel_wetted: array<u32>;
@group(0) @binding(13) var<storage, read> texel_mass: array<f32>;
// 8 (cell, alpha) per texel, unused slots alpha = 0.
@group(0) @binding(14) var<storage, read> stencil_cells: array<u32>;
@group(0) @binding(15) var<storage, read> stencil_weights: array<f32>;
@group(0) @binding(16) var<storage, read_write> texel_flux: array<vec2<f32>>;

//!include common/air_sample.wgsl

@compute @workgroup_size(PHASE_WG)
fn texel_estimate(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let t = phase_thread(gid, groups, PHASE_WG);
    if t >= phase.texel_count {
        return;
    }
    var p_c = 0.0;
    var covered = 0.0;
    for (var k = 0u; k < 8u; k++) {
        let w = stencil_weights[8u * t + k];
        if w > 0.0 {
            let c = stencil_cells[8u * t + k];
            p_c += w * phase_vapour_pressure(air_vapour[c], air_temperature[c]);
            covered += w;
        }
    }
    if !(covered > 0.0) {
        texel_flux[t] = vec2<f32>(0.0);
        return;
    }
    let x = texel_position[t];
    let step = dt[0];
    let t_s = texel_temperature[t];
    let speed = length(air_velocity_at(x.xyz));
    let e = phase_evaporation_rate(phase.a, phase.b, x.w, speed, t_s, p_c) * step;
    var c = 0.0;
    if texel_wetted[t] == 0u {
        c = phase_condensation_rate(phase.a, x.w, t_s, p_c) * step;
    }
    let m = texel_mass[t];
    let room = max(texel_max_mass[t] - m, 0.0);
    // Limited: exactly what the texel holds / has room for.
    var e_hat = e;
    if phase_balance_factor(m, e) < 1.0 {
        e_hat = m;
    }
    var c_hat = c;
    if phase_balance_factor(room, c) < 1.0 {
        c_hat = room;
    }
    texel_flux[t] = vec2<f32>(e_hat, c_hat);
}
