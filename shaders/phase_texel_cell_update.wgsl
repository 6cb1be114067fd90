// Alg. 4.2 lines 21-23 (design note 2.7 step 4), one thread per cell: over the cell's texel
// list (a gather, deterministic) m_c -= sum_t alpha_tc (C^_t w^cond_c - E^_t), written into
// the air's rho_c = m_c / V_c.
//
// Precision (design note 2.7): one step moves 1e-7...1e-4 of a cell's vapour, at f32's
// resolution (2^-24), so a plain rho_c += delta loses up to half an ulp of rho_c per step. With
// phase.compensate = 1 the cell keeps that rounding in vapour_residual (Kahan/Fast2Sum) and adds
// it with the next step's delta, so what is lost is bounded by one ulp per cell instead of
// growing with the steps (figures: docs/phase.md, tests/phase_exchange.rs).
//!include common/air.wgsl

@group(0) @binding(0) var<uniform> air_grid: AirGrid;
@group(0) @binding(1) var<uniform> phase: PhaseParams;
@group(0) @binding(2) var<storage, read_write> air_vapour: array<f32>;
@group(0) @binding(3) var<storage, read_write> vapour_residual: array<f32>;
@group(0) @binding(4) var<storage, read> cell_start: array<u32>;
@group(0) @binding(5) var<storage, read> cell_texel: array<u32>;
@group(0) @binding(6) var<storage, read> cell_weight: array<f32>;
@group(0) @binding(7) var<storage, read> texel_flux: array<vec2<f32>>;
@group(0) @binding(8) var<storage, read> cell_factor: array<f32>;

//!include common/phase.wgsl

@compute @workgroup_size(AIR_WG)
fn texel_cell_update(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let c = phase_thread(gid, groups, AIR_WG);
    if c >= air_grid.cell_count {
        return;
    }
    let begin = cell_start[c];
    let end = cell_start[c + 1u];
    if begin == end {
        return;
    }
    let w_c = cell_factor[c];
    var delta = 0.0;
    for (var k = begin; k < end; k++) {
        let f = texel_flux[cell_texel[k]];
        delta += cell_weight[k] * (f.y * w_c - f.x);
    }
    let d_rho = -delta / phase.cell_volume;
    let rho = air_vapour[c];
    if phase.compensate == 1u {
        let r = phase_compensated_add(rho, d_rho + vapour_residual[c], select(0.0, 1.0, phase.cell_volume > 0.0));
        air_vapour[c] = r.x;
        vapour_residual[c] = r.y;
    } else {
        air_vapour[c] = max(rho + d_rho, 0.0);
    }
}
