// One multigrid V-cycle, the preconditioner of the pressure CG (z = M^-1 r): red-black
// Gauss-Seidel smoothing on one level (`smooth_first` from z = 0, `smooth_red`,
// `smooth_black`), `restrict` (coarse b = sum of the children's residuals b - A z, P^T) and
// `prolong` (z += the parent's correction on every active child, P). The CPU records the
// sweeps in palindromic order (red-black pairs down, black-red pairs up), which makes the
// cycle a symmetric operator. Each thread writes only its own cell and reads only the other
// colour or the other level: deterministic. CPU twin: multigrid::v_cycle.
//!include common/air.wgsl
//!include common/air_cg.wgsl

@group(0) @binding(0) var<uniform> level: AirMgLevel;
// Smoothing: this level's operator, right-hand side and iterate.
@group(0) @binding(1) var<storage, read> coef: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> b: array<f32>;
@group(0) @binding(3) var<storage, read_write> z: array<f32>;
// Transfers (level = the coarse one): the fine level's operator, b and z, the coarse b and z.
@group(0) @binding(4) var<storage, read> fine_coef: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read> fine_b: array<f32>;
@group(0) @binding(6) var<storage, read> fine_z_in: array<f32>;
@group(0) @binding(7) var<storage, read_write> coarse_b: array<f32>;
@group(0) @binding(8) var<storage, read> coarse_z: array<f32>;
@group(0) @binding(9) var<storage, read_write> fine_z: array<f32>;

// (b + sum_n c_n z_n) / d at cell i: the Gauss-Seidel value.
fn gauss_seidel(i: u32) -> f32 {
    let d = level.dims;
    let c = air_mg_coords(d, i);
    let e = coef[i];
    var s = b[i];
    for (var a = 0u; a < 3u; a++) {
        if c[a] + 1u < d[a] {
            var n = c;
            n[a] = n[a] + 1u;
            s += e[a] * z[air_mg_index(d, n)];
        }
        if c[a] > 0u {
            var n = c;
            n[a] = n[a] - 1u;
            let j = air_mg_index(d, n);
            s += coef[j][a] * z[j];
        }
    }
    return s / e.w;
}

fn sweep(i: u32, colour: u32) {
    if i >= level.cell_count {
        return;
    }
    if air_mg_colour(air_mg_coords(level.dims, i)) == colour && coef[i].w > 0.0 {
        z[i] = gauss_seidel(i);
    }
}

// The first red sweep from z = 0 (red: b / d, black and inactive cells: 0), so no clear pass.
@compute @workgroup_size(AIR_WG)
fn smooth_first(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) t: u32,
) {
    let i = air_cg_thread(wg, nwg, t);
    if i >= level.cell_count {
        return;
    }
    let e = coef[i];
    var v = 0.0;
    if air_mg_colour(air_mg_coords(level.dims, i)) == 0u && e.w > 0.0 {
        v = b[i] / e.w;
    }
    z[i] = v;
}

@compute @workgroup_size(AIR_WG)
fn smooth_red(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) t: u32,
) {
    sweep(air_cg_thread(wg, nwg, t), 0u);
}

@compute @workgroup_size(AIR_WG)
fn smooth_black(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) t: u32,
) {
    sweep(air_cg_thread(wg, nwg, t), 1u);
}

// (A z)_f on the fine level.
fn fine_apply(f: vec3<u32>) -> f32 {
    let d = level.fine_dims;
    let i = air_mg_index(d, f);
    let e = fine_coef[i];
    var s = e.w * fine_z_in[i];
    for (var a = 0u; a < 3u; a++) {
        if f[a] + 1u < d[a] {
            var n = f;
            n[a] = n[a] + 1u;
            s -= e[a] * fine_z_in[air_mg_index(d, n)];
        }
        if f[a] > 0u {
            var n = f;
            n[a] = n[a] - 1u;
            let j = air_mg_index(d, n);
            s -= fine_coef[j][a] * fine_z_in[j];
        }
    }
    return s;
}

// One thread per coarse cell: the sum of its active children's residuals, in a fixed order.
@compute @workgroup_size(AIR_WG)
fn restrict_residual(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) t: u32,
) {
    let i = air_cg_thread(wg, nwg, t);
    if i >= level.cell_count {
        return;
    }
    let cc = air_mg_coords(level.dims, i);
    var s = 0.0;
    for (var o = 0u; o < 8u; o++) {
        let f = 2u * cc + vec3<u32>(o & 1u, (o >> 1u) & 1u, o >> 2u);
        if any(f >= level.fine_dims) {
            continue;
        }
        let j = air_mg_index(level.fine_dims, f);
        if fine_coef[j].w > 0.0 {
            s += fine_b[j] - fine_apply(f);
        }
    }
    coarse_b[i] = s;
}

// One thread per fine cell: add the parent's correction to an active cell.
@compute @workgroup_size(AIR_WG)
fn prolong(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) t: u32,
) {
    let i = air_cg_thread(wg, nwg, t);
    if i >= level.fine_count {
        return;
    }
    if fine_coef[i].w > 0.0 {
        let f = air_mg_coords(level.fine_dims, i);
        fine_z[i] = fine_z[i] + coarse_z[air_mg_index(level.dims, f / 2u)];
    }
}
