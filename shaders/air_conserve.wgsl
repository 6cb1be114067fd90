// The conservation correction after semi-Lagrangian advection (design note A10): SL advection
// does not conserve the vapour; the total over the air cells after the step must be the total
// before plus the upwind inflow minus the outflow through open faces and inlet cells. Three
// entry points, no float atomics, every sum in a fixed order (two GPU runs are bit-identical):
//   conserve_partials: per workgroup of TR_REDUCE_WG cells, tree sums of the per-cell terms;
//   conserve_total:    one workgroup sums the partials (fixed strided order, then a tree) and
//                      writes the report and the correction's coefficients;
//   conserve_apply:    adds each air cell's share of the defect and writes T_c and rho_c back
//                      into AirBuffers (every other cell: the scratch copy of its old value).
// The f64 twin and the reasons for the weights: src/air/reference/transport.rs (`conserve`).
//
// Channels: 0 rho_c, 1 T_c. Per channel and partial, TR_TERMS words:
//   0 before, 1 after, 2 delta = sum(new - old), 3 sum |new - old|,
//   4 sum min(|new - old|, max(new, 0)), 5 inflow, 6 outflow, 7 air cells.
// The report (TR_REPORT_WORDS per channel): 0 before, 1 after, 2 inflow, 3 outflow,
//   4 target, 5 correction (the defect), 6 coefficient k, 7 mode (0: k |change|-weighted,
//   1: k per cell, 2: no air cell, 3: k min(|change|, new)-weighted).

//!include common/air.wgsl

@group(0) @binding(0) var<uniform> grid: AirGrid;
@group(0) @binding(1) var<storage, read> dt: array<f32>;
@group(0) @binding(2) var<storage, read> kind: array<u32>;
@group(0) @binding(3) var<storage, read> vel_x: array<f32>;
@group(0) @binding(4) var<storage, read> vel_y: array<f32>;
@group(0) @binding(5) var<storage, read> vel_z: array<f32>;
@group(0) @binding(6) var<storage, read> new_temperature: array<f32>;
@group(0) @binding(7) var<storage, read> new_vapour: array<f32>;
@group(1) @binding(0) var<storage, read_write> temperature: array<f32>;
@group(1) @binding(1) var<storage, read_write> vapour: array<f32>;
@group(1) @binding(2) var<storage, read_write> partials: array<f32>;
@group(1) @binding(3) var<storage, read_write> report: array<f32>;

const TR_WORDS: u32 = 2u * TR_TERMS;

var<workgroup> tr_sum: array<array<f32, TR_WORDS>, TR_REDUCE_WG>;

fn tr_velocity_at(axis: u32, f: u32) -> f32 {
    switch axis {
        case 0u: { return vel_x[f]; }
        case 1u: { return vel_y[f]; }
        default: { return vel_z[f]; }
    }
}

// (inflow, outflow) of air cell c for the old values (T_c, rho_c): upwind u.n dtau/dx through
// the faces to the outside of an open domain face (zero gradient: the outside holds the
// cell's own value) and to inlet cells (the inlet's value). Solid and liquid cells and closed
// walls carry nothing. Returns (inflow T, outflow T, inflow rho, outflow rho).
fn tr_cell_flux(c: u32, old: vec2<f32>, s: f32) -> vec4<f32> {
    let cc = air_cell_coords(grid, c);
    var flux = vec4<f32>(0.0);
    for (var side = 0u; side < 6u; side++) {
        let axis = side / 2u;
        let up = (side & 1u) == 1u;
        var face = cc;
        if up {
            face[axis] += 1u;
        }
        let u = tr_velocity_at(axis, air_face_index(grid, axis, face));
        let un = select(-u, u, up);
        var upstream = old;
        if (!up && cc[axis] == 0u) || (up && cc[axis] + 1u == grid.dims[axis]) {
            if !air_face_is_open(grid, side) {
                continue;
            }
        } else {
            var nb = cc;
            if up {
                nb[axis] += 1u;
            } else {
                nb[axis] -= 1u;
            }
            let n = air_cell_index(grid, nb);
            if kind[n] != CELL_INLET {
                continue;
            }
            upstream = vec2<f32>(temperature[n], vapour[n]);
        }
        if un > 0.0 {
            flux.y += un * s * old.x;
            flux.w += un * s * old.y;
        } else {
            flux.x -= un * s * upstream.x;
            flux.z -= un * s * upstream.y;
        }
    }
    return flux;
}

fn tr_linear_group(wg: vec3<u32>, nwg: vec3<u32>) -> u32 {
    return wg.x + wg.y * nwg.x;
}

// The correction's weights of one air cell: (|change|, min(|change|, max(new, 0))).
fn tr_weights(old: f32, nv: f32) -> vec2<f32> {
    let change = abs(nv - old);
    return vec2<f32>(change, min(change, max(nv, 0.0)));
}

@compute @workgroup_size(TR_REDUCE_WG)
fn conserve_partials(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let group = tr_linear_group(wg, nwg);
    let c = group * TR_REDUCE_WG + lid;
    for (var q = 0u; q < TR_WORDS; q++) {
        tr_sum[lid][q] = 0.0;
    }
    if c < grid.cell_count && kind[c] == CELL_AIR {
        let old = vec2<f32>(temperature[c], vapour[c]);
        let nv = vec2<f32>(new_temperature[c], new_vapour[c]);
        let flux = tr_cell_flux(c, old, dt[0] / grid.dx);
        // Channel 0: rho_c.
        let wv = tr_weights(old.y, nv.y);
        tr_sum[lid][0] = old.y;
        tr_sum[lid][1] = nv.y;
        tr_sum[lid][2] = nv.y - old.y;
        tr_sum[lid][3] = wv.x;
        tr_sum[lid][4] = wv.y;
        tr_sum[lid][5] = flux.z;
        tr_sum[lid][6] = flux.w;
        tr_sum[lid][7] = 1.0;
        // Channel 1: T_c (no positivity to keep: word 4 = word 3).
        let wt = tr_weights(old.x, nv.x);
        tr_sum[lid][TR_TERMS + 0u] = old.x;
        tr_sum[lid][TR_TERMS + 1u] = nv.x;
        tr_sum[lid][TR_TERMS + 2u] = nv.x - old.x;
        tr_sum[lid][TR_TERMS + 3u] = wt.x;
        tr_sum[lid][TR_TERMS + 4u] = wt.x;
        tr_sum[lid][TR_TERMS + 5u] = flux.x;
        tr_sum[lid][TR_TERMS + 6u] = flux.y;
        tr_sum[lid][TR_TERMS + 7u] = 1.0;
    }
    workgroupBarrier();
    // Pairwise tree: a fixed order, and O(log n) rounding growth instead of O(n).
    for (var stride = TR_REDUCE_WG / 2u; stride > 0u; stride /= 2u) {
        if lid < stride {
            for (var q = 0u; q < TR_WORDS; q++) {
                tr_sum[lid][q] += tr_sum[lid + stride][q];
            }
        }
        workgroupBarrier();
    }
    if lid == 0u {
        for (var q = 0u; q < TR_WORDS; q++) {
            partials[group * TR_WORDS + q] = tr_sum[0][q];
        }
    }
}

@compute @workgroup_size(TR_REDUCE_WG)
fn conserve_total(@builtin(local_invocation_index) lid: u32) {
    let groups = (grid.cell_count + TR_REDUCE_WG - 1u) / TR_REDUCE_WG;
    var acc: array<f32, TR_WORDS>;
    for (var q = 0u; q < TR_WORDS; q++) {
        acc[q] = 0.0;
    }
    // Thread t sums partials t, t + TR_REDUCE_WG, ... in order.
    for (var p = lid; p < groups; p += TR_REDUCE_WG) {
        for (var q = 0u; q < TR_WORDS; q++) {
            acc[q] += partials[p * TR_WORDS + q];
        }
    }
    for (var q = 0u; q < TR_WORDS; q++) {
        tr_sum[lid][q] = acc[q];
    }
    workgroupBarrier();
    for (var stride = TR_REDUCE_WG / 2u; stride > 0u; stride /= 2u) {
        if lid < stride {
            for (var q = 0u; q < TR_WORDS; q++) {
                tr_sum[lid][q] += tr_sum[lid + stride][q];
            }
        }
        workgroupBarrier();
    }
    if lid < 2u {
        let b = lid * TR_TERMS;
        let before = tr_sum[0][b + 0u];
        let after = tr_sum[0][b + 1u];
        let delta = tr_sum[0][b + 2u];
        let inflow = tr_sum[0][b + 5u];
        let outflow = tr_sum[0][b + 6u];
        let cells = tr_sum[0][b + 7u];
        // The defect from the sum of the changes, not from after - before: f32 keeps it to
        // the accuracy of the change instead of that of the (much larger) total.
        let defect = inflow - outflow - delta;
        let positive = lid == 0u && defect < 0.0;
        let weight = select(tr_sum[0][b + 3u], tr_sum[0][b + 4u], positive);
        var k = 0.0;
        var mode = 2.0;
        if weight > 0.0 {
            k = defect / weight;
            mode = select(0.0, 3.0, positive);
        } else if cells > 0.0 {
            k = defect / cells;
            mode = 1.0;
        }
        let r = lid * TR_REPORT_WORDS;
        report[r + 0u] = before;
        report[r + 1u] = after;
        report[r + 2u] = inflow;
        report[r + 3u] = outflow;
        report[r + 4u] = before + inflow - outflow;
        report[r + 5u] = defect;
        report[r + 6u] = k;
        report[r + 7u] = mode;
    }
}

// The corrected value of one air cell for channel ch (report row r).
fn tr_corrected(r: u32, old: f32, nv: f32) -> f32 {
    let k = report[r + 6u];
    let mode = report[r + 7u];
    let w = tr_weights(old, nv);
    if mode == 0.0 {
        return nv + k * w.x;
    }
    if mode == 3.0 {
        return nv + k * w.y;
    }
    if mode == 1.0 {
        return nv + k;
    }
    return nv;
}

@compute @workgroup_size(AIR_WG)
fn conserve_apply(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let c = tr_linear_group(wg, nwg) * AIR_WG + lid;
    if c >= grid.cell_count {
        return;
    }
    var t = new_temperature[c];
    var v = new_vapour[c];
    if kind[c] == CELL_AIR {
        v = tr_corrected(0u, vapour[c], v);
        t = tr_corrected(TR_REPORT_WORDS, temperature[c], t);
    }
    temperature[c] = t;
    vapour[c] = v;
}
