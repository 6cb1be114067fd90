// PCISPH, step 2 of an iteration (one workgroup): add up the per-workgroup errors in a fixed
// order, count the iteration and decide convergence (average compression below η after at
// least min iterations, or max iterations reached). Once converged it zeroes the indirect
// dispatch arguments of the remaining predict and acceleration passes, so the GPU skips them
// without a CPU readback. The CPU records fewer iterations than the maximum when recent
// steps needed fewer (empty dispatches still cost time on some drivers); a step that runs out
// of recorded iterations is counted, and the next batch records the maximum.
//!include common/sph.wgsl

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read_write> state: StepState;
@group(0) @binding(2) var<storage, read> partials: array<f32>;
@group(0) @binding(3) var<storage, read_write> reduce: Reduce;
// The live particle count (first word of ParticleBuffers::live): the partial sums and the
// average error follow it.
@group(0) @binding(4) var<storage, read> live: array<u32>;
@group(1) @binding(0) var<storage, read_write> args: array<u32>;

var<workgroup> sums: array<f32, CONTROL_THREADS>;
var<workgroup> done_shared: u32;

@compute @workgroup_size(CONTROL_THREADS)
fn control(@builtin(local_invocation_index) t: u32) {
    if t == 0u {
        done_shared = state.done;
    }
    let done = workgroupUniformLoad(&done_shared);
    if done != 0u {
        // The last iteration's acceleration has run; skip the ones after it.
        if t == 0u {
            args[ARGS_ACCEL] = 0u;
        }
        return;
    }
    // One partial sum per workgroup of the predict dispatch, which follows the live count.
    let groups = particle_groups(live[0]);
    let partial_count = groups.x * groups.y;
    var s = 0.0;
    for (var k = t; k < partial_count; k += CONTROL_THREADS) {
        s += partials[k];
    }
    sums[t] = s;
    workgroupBarrier();
    for (var o = CONTROL_THREADS / 2u; o > 0u; o = o / 2u) {
        if t < o {
            sums[t] += sums[t + o];
        }
        workgroupBarrier();
    }
    if t == 0u {
        let iteration = state.iteration + 1u;
        let avg = sums[0] / f32(max(live[0], 1u));
        state.iteration = iteration;
        state.avg_error = avg;
        state.max_error = bitcast<f32>(atomicExchange(&reduce.err_max, 0u));
        let converged = iteration >= params.min_iterations && avg < params.eta;
        let last = iteration >= min(params.max_iterations, state.recorded_iterations);
        if converged || last {
            state.done = 1u;
            args[ARGS_PREDICT] = 0u;
            state.peak_iterations = max(state.peak_iterations, iteration);
            if !converged && iteration < params.max_iterations {
                state.capped_steps = state.capped_steps + 1u;
            }
            // Runaway guard: all iterations spent and still far above η. A capped step (fewer
            // iterations recorded than the maximum) neither extends nor breaks the streak.
            if !converged && iteration >= params.max_iterations && avg > RUNAWAY_ERROR * params.eta {
                state.unconverged_streak = state.unconverged_streak + 1u;
                state.unconverged_steps = state.unconverged_steps + 1u;
                if state.unconverged_streak >= RUNAWAY_STEPS && state.failure == 0u {
                    state.failure = FAILURE_UNCONVERGED;
                    state.failed_step = state.step;
                }
            } else if converged || iteration >= params.max_iterations {
                state.unconverged_streak = 0u;
            }
            // Adaptive time step (Ihmsen et al. 2010): a step that ends more compressed than
            // allowed halves the following steps; steps well below the limit let them grow
            // back.
            if state.max_error > params.max_density_error {
                state.dt_scale = max(0.5 * state.dt_scale, params.dt_min / params.dt_max);
            } else if state.max_error < 0.5 * params.max_density_error {
                state.dt_scale = min(1.05 * state.dt_scale, 1.0);
            }
        }
    }
}
