// Start of a step (one thread): the CFL time step Δt = min(λv h / v_max, λa √(h / a_max))
// (Eq. 2.13) within the limits and the time left to the frame's target, and the indirect
// dispatch arguments of the step's passes: all zero once the target is reached or the run
// has failed, so extra recorded steps cost nothing. The per-particle arguments follow the live
// particle count, so a pass that changes it needs no CPU round trip.
//!include common/sph.wgsl

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read_write> state: StepState;
@group(0) @binding(2) var<storage, read_write> reduce: Reduce;
// The live particle count (first word of ParticleBuffers::live): the per-particle dispatch
// arguments follow it.
@group(0) @binding(3) var<storage, read> live: array<u32>;
@group(1) @binding(0) var<storage, read_write> args: array<u32>;

fn set_args(slot: u32, x: u32, y: u32) {
    args[slot] = x;
    args[slot + 1u] = y;
    args[slot + 2u] = 1u;
}

@compute @workgroup_size(1)
fn time_step() {
    // The last step's clamps; when the previous dispatch started a step (its integrate pass
    // has run), a step that clamped every live particle extends the runaway streak.
    let clamped = atomicExchange(&reduce.clamped, 0u);
    state.clamped_total = state.clamped_total + clamped;
    if state.stepping != 0u {
        if clamped >= max(live[0], 1u) {
            state.clamped_streak = state.clamped_streak + 1u;
            state.all_clamped_steps = state.all_clamped_steps + 1u;
        } else {
            state.clamped_streak = 0u;
        }
    }
    let bad = atomicLoad(&reduce.bad);
    if bad != 0u && state.failure == 0u {
        state.failure = bad;
        state.failed_step = state.step;
    }
    // A streak of steps that clamp every particle is counted, not stopped: fluid resting on
    // the domain's edge in a scene without a container (the `tiny` scene) does that for good.
    if state.target_time - state.time <= 0.0 {
        // Live stepping: on to the next queued frame time.
        for (var i = 0u; i < 4u; i++) {
            if state.next_targets[i] > state.time {
                state.target_time = state.next_targets[i];
                break;
            }
        }
    }
    let remaining = state.target_time - state.time;
    if state.failure != 0u || remaining <= 0.0 {
        for (var k = 0u; k < ARGS_WORDS; k++) {
            args[k] = 0u;
        }
        state.stepping = 0u;
        state.done = 1u;
        return;
    }
    let v_max = bitcast<f32>(atomicLoad(&reduce.v_max));
    let a_max = bitcast<f32>(atomicLoad(&reduce.a_max));
    var dt = params.dt_max * state.dt_scale;
    if v_max > 0.0 {
        dt = min(dt, params.cfl_velocity * params.h / v_max);
    }
    if a_max > 0.0 {
        dt = min(dt, params.cfl_acceleration * sqrt(params.h / a_max));
    }
    // Pinned: the CFL condition or the density error (dt_scale at its floor) wants less than
    // dt_min. A fixed step (dt_min = dt_max) is the user's choice, never pinned.
    let pinned = params.dt_min < params.dt_max && dt <= params.dt_min * 1.001;
    dt = max(dt, params.dt_min);
    // Spread the time left evenly over the steps it needs, so the last step before a frame is
    // never tiny: PCISPH removes the remaining compression within one step, and a tiny step
    // would turn that into a huge velocity.
    // (A remainder within 0.1 % of one step is one step: rounding of the accumulated time.)
    let steps_left = ceil(remaining / dt - 1e-3);
    if steps_left <= 1.0 {
        dt = remaining;
        state.time = state.target_time;
    } else {
        dt = remaining / steps_left;
        state.time = state.time + dt;
    }
    state.dt = dt;
    state.v_max = v_max;
    state.a_max = a_max;
    state.stepping = 1u;
    state.step = state.step + 1u;
    state.total_iterations = state.total_iterations + state.iteration;
    state.last_iterations = state.iteration;
    state.iteration = 0u;
    state.done = 0u;
    if pinned {
        state.pinned_streak = state.pinned_streak + 1u;
        state.pinned_steps = state.pinned_steps + 1u;
        if state.pinned_streak >= RUNAWAY_STEPS && state.failure == 0u {
            state.failure = FAILURE_PINNED;
            state.failed_step = state.step;
        }
    } else {
        state.pinned_streak = 0u;
    }
    atomicStore(&reduce.v_max, 0u);
    atomicStore(&reduce.a_max, 0u);
    atomicStore(&reduce.err_max, 0u);
    let particles = particle_groups(live[0]);
    set_args(ARGS_PARTICLES, particles.x, particles.y);
    set_args(ARGS_CELLS, params.cell_groups_x, params.cell_groups_y);
    set_args(ARGS_SCAN, params.scan_blocks, 1u);
    set_args(ARGS_ONE, 1u, 1u);
    set_args(ARGS_PREDICT, particles.x, particles.y);
    set_args(ARGS_ACCEL, particles.x, particles.y);
    // The dynamic solids' heat passes (sph_rigid_rates, sph_rigid_commit): one thread per
    // boundary particle, none without a dynamic solid.
    var rigid = vec2<u32>(0u, 0u);
    if params.rigid_stable_dt > 0.0 {
        rigid = particle_groups(params.boundary_count);
    }
    set_args(ARGS_RIGID, rigid.x, rigid.y);
}
