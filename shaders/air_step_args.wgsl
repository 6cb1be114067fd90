// Start of an air step (one thread, after the SPH step it follows): Δτ and the air passes'
// indirect dispatch arguments from the SPH step state. A skipped SPH step (past the frame's
// target, or failed: StepState::stepping = 0) zeroes every argument, so recorded steps that do
// not run cost the air nothing and change nothing, as for the SPH passes (sph_time_step.wgsl).
//!include common/air.wgsl

// The SPH solver's StepState, read as words (STEP_DT_WORD, STEP_STEPPING_WORD).
@group(0) @binding(0) var<storage, read> step_state: array<u32>;
// The arguments of a step that runs (air::gpu_types::step_args, written once at set-up).
@group(0) @binding(1) var<storage, read> template_args: array<u32>;
@group(0) @binding(2) var<storage, read_write> args: array<u32>;
@group(0) @binding(3) var<storage, read_write> dt: array<f32>;

@compute @workgroup_size(1)
fn step_args() {
    let stepping = step_state[STEP_STEPPING_WORD] != 0u;
    dt[0] = select(0.0, bitcast<f32>(step_state[STEP_DT_WORD]), stepping);
    for (var k = 0u; k < AIR_ARGS_WORDS; k++) {
        args[k] = select(0u, template_args[k], stepping);
    }
}
