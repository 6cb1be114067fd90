// Particle evaporation (Sec. 4.4.3, Alg. 4.1 line 15; design note 2.8, A7, A18), one thread per
// live particle: r_i = A_i (a + b |u(x_i) - v_i|)(p_sat(T_i) - p_c(x_i)) with the calibrated
// area A_i = fields.w / c_A, E_i = max(r_i, 0) dt (no condensation onto particles);
// w^eva_i = min(w_i m0 / E_i, 1), E^_i = w^eva_i E_i, w_i <- w_i - E^_i / m0; below
// min_weight the rest w_i m0 goes too and w_i = 0 (dead: dropped by the next grid build).
// Writes E^_i to `evaporated` (gathered by phase_evap_cells) and w_i in place.
//!include common/air.wgsl

@group(0) @binding(0) var<uniform> air_grid: AirGrid;
@group(0) @binding(1) var<uniform> phase: PhaseParams;
@group(0) @binding(2) var<storage, read> dt: array<f32>;
@group(0) @binding(3) var<storage, read> air_temperature: array<f32>;
@group(0) @binding(4) var<storage, read> air_vapour: array<f32>;
@group(0) @binding(5) var<storage, read> air_velocity_x: array<f32>;
@group(0) @binding(6) var<storage, read> air_velocity_y: array<f32>;
@group(0) @binding(7) var<storage, read> air_velocity_z: array<f32>;
// Cell kinds: only air cells take vapour (common/phase_air_cells.wgsl).
@group(0) @binding(8) var<storage, read> air_kind: array<u32>;
// Sorted SPH state: position and mass weight (w updated), velocity, (rho, p, q, A), T.
@group(0) @binding(9) var<storage, read_write> position: array<vec4<f32>>;
@group(0) @binding(10) var<storage, read> velocity: array<vec4<f32>>;
@group(0) @binding(11) var<storage, read> fields: array<vec4<f32>>;
@group(0) @binding(12) var<storage, read> temperature: array<f32>;
@group(0) @binding(13) var<storage, read> live: array<u32>;
@group(0) @binding(14) var<storage, read_write> evaporated: array<f32>;

//!include common/air_sample.wgsl
//!include common/phase_air_cells.wgsl

@compute @workgroup_size(PHASE_WG)
fn evap_particles(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = phase_thread(gid, groups, PHASE_WG);
    if i >= live[0] {
        return;
    }
    let x = position[i];
    let area = max(fields[i].w, 0.0) * phase.area_scale;
    let st = phase_air_stencil(air_grid, x.xyz);
    if !(x.w > 0.0) || !(area > 0.0) || !(st.sum > 0.0) {
        evaporated[i] = 0.0;
        return;
    }
    var p_c = 0.0;
    for (var n = 0u; n < 8u; n++) {
        let o = phase_corner(n);
        let c = phase_corner_cell(air_grid, st, o);
        let w = phase_corner_weight(st, o);
        if w > 0.0 && c >= 0 && air_kind[c] == CELL_AIR {
            p_c += (w / st.sum) * phase_vapour_pressure(air_vapour[c], air_temperature[c]);
        }
    }
    let speed = length(air_velocity_at(x.xyz) - velocity[i].xyz);
    let e = phase_evaporation_rate(phase.a, phase.b, area, speed, temperature[i], p_c) * dt[0];
    if !(e > 0.0) {
        evaporated[i] = 0.0;
        return;
    }
    let m0 = phase.particle_mass;
    let held = x.w * m0;
    var e_hat = e;
    if phase_balance_factor(held, e) < 1.0 {
        e_hat = held;
    }
    var w = x.w - e_hat / m0;
    if w < phase.min_weight {
        e_hat = held;
        w = 0.0;
    }
    // The cells get exactly what the particle lost: w rounds to f32, so the loss is
    // (x.w − w) m0 (exact in f32 for w ≥ x.w / 2, Sterbenz), not e_hat. Without this the total
    // water drifted 2e-5 over 2 s of a drop evaporating (every step rounds w by up to half an
    // ulp, 6e-8 of w, against a loss of ~1e-4 of w).
    evaporated[i] = (x.w - w) * m0;
    position[i] = vec4<f32>(x.xyz, w);
}
