// Alg. 4.2 lines 15-17 (design note 2.7 step 2, A5), one thread per cell: over the cell's
// static texel list (CSR, ascending texel order: a gather, deterministic)
// w^cond_c = clamp((m_c + sum_t alpha_tc E^_t) / sum_t alpha_tc C^_t, 0, 1), 1 without demand.
//!include common/air.wgsl

@group(0) @binding(0) var<uniform> air_grid: AirGrid;
@group(0) @binding(1) var<uniform> phase: PhaseParams;
@group(0) @binding(2) var<storage, read> air_vapour: array<f32>;
@group(0) @binding(3) var<storage, read> vapour_residual: array<f32>;
@group(0) @binding(4) var<storage, read> cell_start: array<u32>;
@group(0) @binding(5) var<storage, read> cell_texel: array<u32>;
@group(0) @binding(6) var<storage, read> cell_weight: array<f32>;
@group(0) @binding(7) var<storage, read> texel_flux: array<vec2<f32>>;
@group(0) @binding(8) var<storage, read_write> cell_factor: array<f32>;

//!include common/phase.wgsl

@compute @workgroup_size(AIR_WG)
fn texel_cell_balance(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let c = phase_thread(gid, groups, AIR_WG);
    if c >= air_grid.cell_count {
        return;
    }
    var gain = 0.0;
    var demand = 0.0;
    for (var k = cell_start[c]; k < cell_start[c + 1u]; k++) {
        let f = texel_flux[cell_texel[k]];
        gain += cell_weight[k] * f.x;
        demand += cell_weight[k] * f.y;
    }
    let m_c = (air_vapour[c] + vapour_residual[c]) * phase.cell_volume;
    cell_factor[c] = phase_balance_factor(m_c + gain, demand);
}
