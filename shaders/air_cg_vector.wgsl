// The per-cell vector operations of the pressure CG on the finest level, each leaving one
// partial sum per workgroup (fixed-order tree) for air_cg_control.wgsl where it needs a dot
// product. Dispatched indirectly: the control pass zeroes their arguments once the solve
// stops. CPU twin: multigrid::solve_pcg.
//!include common/air.wgsl
//!include common/air_cg.wgsl

@group(0) @binding(0) var<uniform> level: AirMgLevel;
@group(0) @binding(1) var<storage, read> coef: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> state: AirCgState;
@group(0) @binding(3) var<storage, read_write> partials: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> p_in: array<f32>;
@group(0) @binding(5) var<storage, read_write> q: array<f32>;
@group(0) @binding(6) var<storage, read> q_in: array<f32>;
@group(0) @binding(7) var<storage, read_write> x: array<f32>;
@group(0) @binding(8) var<storage, read_write> r: array<f32>;
@group(0) @binding(9) var<storage, read> r_in: array<f32>;
@group(0) @binding(10) var<storage, read> z_in: array<f32>;
@group(0) @binding(11) var<storage, read_write> p: array<f32>;

var<workgroup> sums: array<vec4<f32>, AIR_WG>;

fn reduce_store(t: u32, group: u32, v: vec4<f32>) {
    sums[t] = v;
    workgroupBarrier();
    for (var o = AIR_WG / 2u; o > 0u; o = o / 2u) {
        if t < o {
            sums[t] += sums[t + o];
        }
        workgroupBarrier();
    }
    if t == 0u {
        partials[group] = sums[0];
    }
}

// q = A p, partial p.q (line 1 of a CG iteration).
@compute @workgroup_size(AIR_WG)
fn matvec(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) t: u32,
) {
    let i = air_cg_thread(wg, nwg, t);
    var v = vec4<f32>(0.0);
    if i < level.cell_count {
        let d = level.dims;
        let c = air_mg_coords(d, i);
        let e = coef[i];
        var s = e.w * p_in[i];
        for (var a = 0u; a < 3u; a++) {
            if c[a] + 1u < d[a] {
                var n = c;
                n[a] = n[a] + 1u;
                s -= e[a] * p_in[air_mg_index(d, n)];
            }
            if c[a] > 0u {
                var n = c;
                n[a] = n[a] - 1u;
                let j = air_mg_index(d, n);
                s -= coef[j][a] * p_in[j];
            }
        }
        q[i] = s;
        v.x = p_in[i] * s;
    }
    reduce_store(t, air_cg_group(wg, nwg), v);
}

// x += alpha p, r -= alpha q, partial r.r.
@compute @workgroup_size(AIR_WG)
fn update(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) t: u32,
) {
    let i = air_cg_thread(wg, nwg, t);
    var v = vec4<f32>(0.0);
    if i < level.cell_count {
        let alpha = state.alpha;
        x[i] = x[i] + alpha * p_in[i];
        let ri = r[i] - alpha * q_in[i];
        r[i] = ri;
        v.x = ri * ri;
    }
    reduce_store(t, air_cg_group(wg, nwg), v);
}

// Partial r.z (z = M^-1 r; z is r itself without a preconditioner).
@compute @workgroup_size(AIR_WG)
fn dot_rz(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) t: u32,
) {
    let i = air_cg_thread(wg, nwg, t);
    var v = vec4<f32>(0.0);
    if i < level.cell_count {
        v.x = r_in[i] * z_in[i];
    }
    reduce_store(t, air_cg_group(wg, nwg), v);
}

// p = z + beta p (p = z on the first direction: p holds no number yet).
@compute @workgroup_size(AIR_WG)
fn update_p(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) t: u32,
) {
    let i = air_cg_thread(wg, nwg, t);
    if i >= level.cell_count {
        return;
    }
    if state.iteration == 0u {
        p[i] = z_in[i];
    } else {
        p[i] = z_in[i] + state.beta * p[i];
    }
}
