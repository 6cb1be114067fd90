// Dispatch arguments of the per-particle heat pass (one thread, every step): one thread per
// live particle, none when the air step is skipped (AirBuffers::args zero), so that a skipped
// step changes nothing.
//!include common/air.wgsl

// AirBuffers::args (AIR_ARGS_ONE is zero when the step is skipped).
@group(0) @binding(0) var<storage, read> air_args: array<u32>;
// The live particle count in the first word.
@group(0) @binding(1) var<storage, read> live: array<u32>;
@group(0) @binding(2) var<storage, read_write> heat_args: array<u32>;

@compute @workgroup_size(1)
fn heat_args_main() {
    var groups = (live[0] + AIR_WG - 1u) / AIR_WG;
    if air_args[AIR_ARGS_ONE] == 0u {
        groups = 0u;
    }
    let x = min(groups, HEAT_MAX_GROUPS);
    var y = 0u;
    if x > 0u {
        y = (groups + x - 1u) / x;
    }
    heat_args[0] = x;
    heat_args[1] = y;
    heat_args[2] = select(0u, 1u, x > 0u);
}
