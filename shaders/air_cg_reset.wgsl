// Start of a pressure solve (one thread, every air step): the CG's own indirect arguments
// (one block per multigrid level) from their full values, and the solve's state cleared;
// or, when the SPH step is skipped (AirBuffers::args zero, air_step_args.wgsl), every block
// zeroed and the state (the last solve's report) left as it is. It reads the step flag
// rather than being an encoder copy, so a skipped step changes no air buffer.
//!include common/air.wgsl
//!include common/air_cg.wgsl

@group(0) @binding(0) var<uniform> config: AirCgConfig;
@group(0) @binding(1) var<storage, read> air_args: array<u32>;
@group(0) @binding(2) var<storage, read> args_full: array<u32>;
@group(0) @binding(3) var<storage, read_write> args: array<u32>;
@group(0) @binding(4) var<storage, read_write> state: AirCgState;

@compute @workgroup_size(1)
fn cg_reset() {
    let stepping = air_args[AIR_ARGS_ONE] != 0u;
    for (var k = 0u; k < config.level_count * AIR_CG_ARGS_STRIDE; k++) {
        args[k] = select(0u, args_full[k], stepping);
    }
    if stepping {
        state = AirCgState();
    }
}
