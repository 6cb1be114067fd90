// Particle evaporation, the cell side (design note 2.8), one thread per cell: gathers
// sum_i alpha_ic E^_i over the particles of the SPH cells within one air cell of its centre
// (the sorted order: a gather, no float atomics, deterministic), alpha_ic as the particle side
// computes it (phase_stencil of the same position), and adds it to rho_c with the per-cell
// f32 residual of phase_texel_cell_update.wgsl.
//!include common/air.wgsl

@group(0) @binding(0) var<uniform> air_grid: AirGrid;
@group(0) @binding(1) var<uniform> phase: PhaseParams;
@group(0) @binding(2) var<uniform> sph: PhaseSphGrid;
@group(0) @binding(3) var<storage, read_write> air_vapour: array<f32>;
@group(0) @binding(4) var<storage, read_write> vapour_residual: array<f32>;
@group(0) @binding(5) var<storage, read> cells: array<u32>;
@group(0) @binding(6) var<storage, read> position: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read> live: array<u32>;
@group(0) @binding(8) var<storage, read> evaporated: array<f32>;
// Cell kinds: only air cells take vapour (common/phase_air_cells.wgsl).
@group(0) @binding(9) var<storage, read> air_kind: array<u32>;

//!include common/phase.wgsl
//!include common/phase_air_cells.wgsl

fn sph_cell(p: vec3<f32>) -> vec3<i32> {
    let q = vec3<i32>(floor((p - sph.origin) / sph.h));
    return clamp(q, vec3<i32>(0), vec3<i32>(sph.dims) - vec3<i32>(1));
}

// Sorted-order range [x, y) of SPH cells lo..hi of row (y, z).
fn sph_row(lo: i32, hi: i32, y: i32, z: i32) -> vec2<u32> {
    let d = sph.dims;
    let a = u32(lo) + d.x * (u32(y) + d.y * u32(z));
    let b = u32(hi) + d.x * (u32(y) + d.y * u32(z));
    var begin = 0u;
    if a > 0u {
        begin = cells[a - 1u];
    }
    return vec2<u32>(min(begin, live[0]), min(cells[b], live[0]));
}

@compute @workgroup_size(AIR_WG)
fn evap_cells(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let c = phase_thread(gid, groups, AIR_WG);
    if c >= air_grid.cell_count || air_kind[c] != CELL_AIR {
        return;
    }
    let cc = vec3<i32>(air_cell_coords(air_grid, c));
    let centre = air_cell_centre(air_grid, vec3<u32>(cc));
    // The particles are listed in the SPH cells of this step's start, but their stencils are
    // taken where the step moved them (less than h: the CFL condition): one SPH cell more on
    // every side, or a particle that crossed out of the range loses its vapour (the total
    // water then dropped in steps of ~1e-6 of the scene's water).
    let lo = max(sph_cell(centre - vec3<f32>(air_grid.dx)) - vec3<i32>(1), vec3<i32>(0));
    let hi = min(
        sph_cell(centre + vec3<f32>(air_grid.dx)) + vec3<i32>(1),
        vec3<i32>(sph.dims) - vec3<i32>(1),
    );
    var gain = 0.0;
    for (var z = lo.z; z <= hi.z; z++) {
        for (var y = lo.y; y <= hi.y; y++) {
            let r = sph_row(lo.x, hi.x, y, z);
            for (var j = r.x; j < r.y; j++) {
                let e = evaporated[j];
                if e > 0.0 {
                    let st = phase_air_stencil(air_grid, position[j].xyz);
                    gain += phase_weight_for(st, cc) * e;
                }
            }
        }
    }
    if gain > 0.0 {
        let r = phase_compensated_add(air_vapour[c], gain / phase.cell_volume + vapour_residual[c], select(0.0, 1.0, phase.cell_volume > 0.0));
        air_vapour[c] = r.x;
        vapour_residual[c] = r.y;
    }
}
