// The pressure CG's scalar steps, one workgroup each: add up the per-workgroup partials in a
// fixed order (strided per thread, then a tree), update the CG scalars and decide when to
// stop. Once the solve stops (||r|| <= tol ||b|| after an update, the iterations recorded or
// allowed are spent, or there is nothing to solve) it zeroes the x count of every indirect
// dispatch block (one per multigrid level), so the remaining recorded iterations dispatch
// nothing, without a CPU readback: the mechanism of sph_pcisph_control.wgsl. Direct
// dispatches: `done` makes them return. CPU twin: multigrid::solve_pcg.
//!include common/air.wgsl
//!include common/air_cg.wgsl

@group(0) @binding(0) var<uniform> params: AirParams;
@group(0) @binding(1) var<uniform> config: AirCgConfig;
@group(0) @binding(2) var<storage, read> partials: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> state: AirCgState;
@group(1) @binding(0) var<storage, read_write> args: array<u32>;

var<workgroup> sums: array<vec4<f32>, AIR_CG_CONTROL_THREADS>;
var<workgroup> done_shared: u32;

// The sum of all partials, in the same order every run; valid in thread 0.
fn total(t: u32) -> vec4<f32> {
    var s = vec4<f32>(0.0);
    for (var k = t; k < config.partial_count; k += AIR_CG_CONTROL_THREADS) {
        s += partials[k];
    }
    sums[t] = s;
    workgroupBarrier();
    for (var o = AIR_CG_CONTROL_THREADS / 2u; o > 0u; o = o / 2u) {
        if t < o {
            sums[t] += sums[t + o];
        }
        workgroupBarrier();
    }
    return sums[0];
}

fn is_done(t: u32) -> bool {
    if t == 0u {
        done_shared = state.done;
    }
    return workgroupUniformLoad(&done_shared) != 0u;
}

fn stop(converged: bool) {
    state.done = 1u;
    state.converged = u32(converged);
    for (var l = 0u; l < config.level_count; l++) {
        args[l * AIR_CG_ARGS_STRIDE] = 0u;
    }
}

// After `divergence`: the solvable cells and whether no air cell touches an open face (for
// the report; the means removed are per closed region, air_regions.wgsl).
@compute @workgroup_size(AIR_CG_CONTROL_THREADS)
fn control_mean(@builtin(local_invocation_index) t: u32) {
    let s = total(t);
    if t == 0u {
        state.recorded = config.recorded;
        state.solvable = s.y;
        state.singular = u32(s.z == 0.0);
    }
}

// After `remove_mean`: ||b||^2; stop at once when it is zero or no iteration is allowed.
@compute @workgroup_size(AIR_CG_CONTROL_THREADS)
fn control_start(@builtin(local_invocation_index) t: u32) {
    let s = total(t);
    if t == 0u {
        state.bb = s.x;
        state.rr = s.x;
        if s.x <= 0.0 {
            stop(true);
        } else if params.pressure_max_iterations == 0u || config.recorded == 0u {
            state.relative_residual = 1.0;
            stop(false);
        }
    }
}

// After `matvec`: alpha = r.z / p.q.
@compute @workgroup_size(AIR_CG_CONTROL_THREADS)
fn control_alpha(@builtin(local_invocation_index) t: u32) {
    if is_done(t) {
        return;
    }
    let s = total(t);
    if t == 0u {
        if s.x <= 0.0 {
            // No descent direction left (breakdown at round-off level).
            stop(false);
        } else {
            state.alpha = state.rz / s.x;
        }
    }
}

// After `update`: count the iteration, test ||r|| <= tol ||b||.
@compute @workgroup_size(AIR_CG_CONTROL_THREADS)
fn control_check(@builtin(local_invocation_index) t: u32) {
    if is_done(t) {
        return;
    }
    let s = total(t);
    if t == 0u {
        let iteration = state.iteration + 1u;
        state.iteration = iteration;
        state.rr = s.x;
        state.relative_residual = sqrt(s.x / state.bb);
        let converged = sqrt(s.x) <= params.pressure_tolerance * sqrt(state.bb);
        let last = iteration >= min(params.pressure_max_iterations, config.recorded);
        if converged || last {
            stop(converged);
        }
    }
}

// After `dot_rz`: beta = r.z (new) / r.z (old); the first direction (iteration 0) only
// stores r.z.
@compute @workgroup_size(AIR_CG_CONTROL_THREADS)
fn control_beta(@builtin(local_invocation_index) t: u32) {
    if is_done(t) {
        return;
    }
    let s = total(t);
    if t == 0u {
        if state.iteration > 0u {
            state.beta = s.x / state.rz;
        }
        state.rz = s.x;
    }
}
