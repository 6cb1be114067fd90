// Diffusion of heat and vapour in the air (Alg. 4.1 line 10; Eq. 2.8 and 2.6 without their
// advective terms, design note A11): dT/dtau = a_air lap T, drho_c/dtau = D_v lap rho_c on
// the air cells, explicit in flux form (the flux through a face leaves one cell and enters the
// other, so the sum over a closed box is conserved), sub-stepped with
// lambda = dtau_sub D / dx^2 <= TR_DIFFUSE_MAX_LAMBDA (explicit 3-D diffusion is stable below
// 1/6). Faces to solid and liquid cells, closed walls and open faces carry no flux (zero
// gradient); inlet cells are fixed values.
//
// dtau lives on the GPU (the SPH step's), so the number of sub-steps is decided there:
// diffuse_control writes lambda per channel and the indirect arguments of
// TR_DIFFUSE_MAX_PAIRS pairs of diffuse_step dispatches (AirBuffers -> scratch, scratch ->
// AirBuffers), zero workgroups for the pairs not needed. The f64 twin:
// src/air/reference/transport.rs (`diffusion_plan`, `diffuse`).

//!include common/air.wgsl

@group(0) @binding(0) var<uniform> grid: AirGrid;
@group(0) @binding(1) var<uniform> params: AirParams;
@group(0) @binding(2) var<storage, read> dt: array<f32>;
@group(0) @binding(3) var<storage, read> kind: array<u32>;
@group(0) @binding(4) var<storage, read> src_temperature: array<f32>;
@group(0) @binding(5) var<storage, read> src_vapour: array<f32>;
// AirBuffers::args: AIR_ARGS_ONE is zero when the SPH step is skipped (air_step_args.wgsl).
@group(0) @binding(6) var<storage, read> air_args: array<u32>;
@group(1) @binding(0) var<storage, read_write> dst_temperature: array<f32>;
@group(1) @binding(1) var<storage, read_write> dst_vapour: array<f32>;
// Words: 0 lambda T (f32 bits), 1 lambda rho (f32 bits), 2 sub-steps, 3 limited (0 / 1).
@group(1) @binding(2) var<storage, read_write> plan: array<u32>;
// TR_DIFFUSE_MAX_PAIRS dispatch arguments (x, y, z).
@group(1) @binding(3) var<storage, read_write> args: array<u32>;

@compute @workgroup_size(1)
fn diffuse_control() {
    // A skipped step: no sub-step runs and the plan (the last step's report) stays as it is.
    if air_args[AIR_ARGS_ONE] == 0u {
        for (var p = 0u; p < 3u * TR_DIFFUSE_MAX_PAIRS; p++) {
            args[p] = 0u;
        }
        return;
    }
    let scale = max(dt[0] / (grid.dx * grid.dx), 0.0);
    let lambda = max(vec2<f32>(params.heat_diffusivity, params.vapour_diffusivity) * scale,
        vec2<f32>(0.0));
    let needed = ceil(max(lambda.x, lambda.y) / TR_DIFFUSE_MAX_LAMBDA);
    let pairs_needed = max(ceil(needed * 0.5), 1.0);
    // (A NaN dtau fails every comparison and ends up as one pair of lambda 0.)
    let limited = pairs_needed > f32(TR_DIFFUSE_MAX_PAIRS);
    var pairs = 1u;
    if limited {
        pairs = TR_DIFFUSE_MAX_PAIRS;
    } else if pairs_needed >= 1.0 {
        pairs = u32(pairs_needed);
    }
    let substeps = 2u * pairs;
    var sub = min(lambda / f32(substeps), vec2<f32>(TR_DIFFUSE_MAX_LAMBDA));
    sub = select(vec2<f32>(0.0), sub, sub == sub);
    plan[0] = bitcast<u32>(sub.x);
    plan[1] = bitcast<u32>(sub.y);
    plan[2] = substeps;
    plan[3] = select(0u, 1u, limited);
    // Workgroups of one sub-step, in rows of at most TR_MAX_GROUPS (gpu::live::dispatch_for).
    let groups = (grid.cell_count + AIR_WG - 1u) / AIR_WG;
    var gx = groups;
    var gy = 1u;
    if groups > TR_MAX_GROUPS {
        gx = TR_MAX_GROUPS;
        gy = (groups + TR_MAX_GROUPS - 1u) / TR_MAX_GROUPS;
    }
    for (var p = 0u; p < TR_DIFFUSE_MAX_PAIRS; p++) {
        args[3u * p + 0u] = select(0u, gx, p < pairs);
        args[3u * p + 1u] = gy;
        args[3u * p + 2u] = 1u;
    }
}

fn tr_is_source(k: u32) -> bool {
    return k == CELL_AIR || k == CELL_INLET;
}

@compute @workgroup_size(AIR_WG)
fn diffuse_step(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let c = (wg.x + wg.y * nwg.x) * AIR_WG + lid;
    if c >= grid.cell_count {
        return;
    }
    let own = vec2<f32>(src_temperature[c], src_vapour[c]);
    var value = own;
    if kind[c] == CELL_AIR {
        let cc = air_cell_coords(grid, c);
        var sum = vec2<f32>(0.0);
        for (var side = 0u; side < 6u; side++) {
            let axis = side / 2u;
            let up = (side & 1u) == 1u;
            if (!up && cc[axis] == 0u) || (up && cc[axis] + 1u == grid.dims[axis]) {
                continue;
            }
            var nb = cc;
            if up {
                nb[axis] += 1u;
            } else {
                nb[axis] -= 1u;
            }
            let n = air_cell_index(grid, nb);
            if tr_is_source(kind[n]) {
                sum += vec2<f32>(src_temperature[n], src_vapour[n]) - own;
            }
        }
        let lambda = vec2<f32>(bitcast<f32>(plan[0]), bitcast<f32>(plan[1]));
        value = own + lambda * sum;
    }
    dst_temperature[c] = value.x;
    dst_vapour[c] = value.y;
}
