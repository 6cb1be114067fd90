// The operator of every multigrid level, rebuilt each solve from the cell kinds (they change
// every step). Per cell: (c+x, c+y, c+z, diagonal), (A z)_c = d_c z_c - sum_n c_cn z_n.
// `coef_fine`: the finest level, the operator of src/air/pressure/mod.rs (coupling 1 between
// two air cells, one diagonal unit per open face). `coef_coarse`: a coarse level from the
// next finer one, AIR_MG_COARSE_SCALE x the Galerkin product P^T A P of piecewise-constant
// prolongation (src/air/pressure/multigrid.rs explains the halving). CPU twin:
// multigrid::finest_level, multigrid::coarsen.
//!include common/air.wgsl
//!include common/air_cg.wgsl

@group(0) @binding(0) var<uniform> grid: AirGrid;
@group(0) @binding(1) var<storage, read> kind: array<u32>;
@group(0) @binding(2) var<storage, read_write> coef: array<vec4<f32>>;
@group(0) @binding(3) var<uniform> level: AirMgLevel;
@group(0) @binding(4) var<storage, read> fine_coef: array<vec4<f32>>;

@compute @workgroup_size(AIR_WG)
fn coef_fine(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) t: u32,
) {
    let c = air_cg_thread(wg, nwg, t);
    if c >= grid.cell_count {
        return;
    }
    var e = vec4<f32>(0.0);
    if kind[c] == CELL_AIR {
        let p = vec3<i32>(air_cell_coords(grid, c));
        let n = vec3<i32>(grid.dims);
        for (var a = 0u; a < 3u; a++) {
            for (var up = 0u; up < 2u; up++) {
                var q = p;
                q[a] = q[a] + select(-1, 1, up == 1u);
                if q[a] < 0 || q[a] >= n[a] {
                    if air_face_is_open(grid, 2u * a + up) {
                        e.w += 1.0;
                    }
                } else if kind[air_cell_index(grid, vec3<u32>(q))] == CELL_AIR {
                    e.w += 1.0;
                    if up == 1u {
                        e[a] = 1.0;
                    }
                }
            }
        }
    }
    coef[c] = e;
}

// Sum of the fine couplings along `a` from the fine cells at index `start` along a, over the
// (at most 2 x 2) children of coarse cell `cc` in the other two axes.
fn crossing(cc: vec3<u32>, a: u32, start: u32) -> f32 {
    let fd = level.fine_dims;
    var s = 0.0;
    for (var o1 = 0u; o1 < 2u; o1++) {
        for (var o2 = 0u; o2 < 2u; o2++) {
            var f = 2u * cc + vec3<u32>(0u);
            let b1 = (a + 1u) % 3u;
            let b2 = (a + 2u) % 3u;
            f[a] = start;
            f[b1] = f[b1] + o1;
            f[b2] = f[b2] + o2;
            if f[b1] < fd[b1] && f[b2] < fd[b2] {
                s += fine_coef[air_mg_index(fd, f)][a];
            }
        }
    }
    return s;
}

@compute @workgroup_size(AIR_WG)
fn coef_coarse(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) t: u32,
) {
    let i = air_cg_thread(wg, nwg, t);
    if i >= level.cell_count {
        return;
    }
    let cc = air_mg_coords(level.dims, i);
    let fd = level.fine_dims;
    var e = vec4<f32>(0.0);
    var couplings = 0.0;
    for (var a = 0u; a < 3u; a++) {
        // To +a: from the last child along a, when the next aggregate exists.
        let last = min(2u * cc[a] + 1u, fd[a] - 1u);
        if last + 1u < fd[a] {
            e[a] = AIR_MG_COARSE_SCALE * crossing(cc, a, last);
        }
        couplings += e[a];
        // To -a: the -a neighbour's +a coupling, from the fine cells just below this
        // aggregate (recomputed here: another thread writes it).
        if cc[a] > 0u {
            couplings += AIR_MG_COARSE_SCALE * crossing(cc, a, 2u * cc[a] - 1u);
        }
    }
    // The children's Dirichlet parts: diagonal minus their six couplings.
    var dirichlet = 0.0;
    for (var o = 0u; o < 8u; o++) {
        let f = 2u * cc + vec3<u32>(o & 1u, (o >> 1u) & 1u, o >> 2u);
        if any(f >= fd) {
            continue;
        }
        let fe = fine_coef[air_mg_index(fd, f)];
        var d = fe.w - fe.x - fe.y - fe.z;
        for (var a = 0u; a < 3u; a++) {
            if f[a] > 0u {
                var m = f;
                m[a] = m[a] - 1u;
                d -= fine_coef[air_mg_index(fd, m)][a];
            }
        }
        dirichlet += d;
    }
    e.w = couplings + AIR_MG_COARSE_SCALE * dirichlet;
    coef[i] = e;
}
