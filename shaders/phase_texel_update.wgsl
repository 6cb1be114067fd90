// Alg. 4.2 lines 18-20 (design note 2.7 step 3), one thread per texel:
// m_t += sum_c alpha_tc C^_t w^cond_c - E^_t, kept in [0, m^max_t] (the bounds hold up to f32
// rounding of that sum; the clamp only removes the rounding).
//!include common/air.wgsl

@group(0) @binding(0) var<uniform> phase: PhaseParams;
@group(0) @binding(1) var<storage, read> texel_max_mass: array<f32>;
@group(0) @binding(2) var<storage, read_write> texel_mass: array<f32>;
@group(0) @binding(3) var<storage, read> stencil_cells: array<u32>;
@group(0) @binding(4) var<storage, read> stencil_weights: array<f32>;
@group(0) @binding(5) var<storage, read> texel_flux: array<vec2<f32>>;
@group(0) @binding(6) var<storage, read> cell_factor: array<f32>;

//!include common/phase.wgsl

@compute @workgroup_size(PHASE_WG)
fn texel_update(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let t = phase_thread(gid, groups, PHASE_WG);
    if t >= phase.texel_count {
        return;
    }
    let f = texel_flux[t];
    var received = 0.0;
    var covered = 0.0;
    for (var k = 0u; k < 8u; k++) {
        let w = stencil_weights[8u * t + k];
        if w > 0.0 {
            received += w * f.y * cell_factor[stencil_cells[8u * t + k]];
            covered += w;
        }
    }
    if !(covered > 0.0) {
        return;
    }
    let m = texel_mass[t] - f.x + received;
    texel_mass[t] = clamp(m, 0.0, max(texel_max_mass[t], texel_mass[t]));
}
