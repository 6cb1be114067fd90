// Dispatch arguments of the per-particle heat passes (one thread, every step): one thread per
// live particle, and one per boundary particle when some solid is dynamic (air_heat_rigid),
// none when the air step is skipped (AirBuffers::args zero), so that a skipped step changes
// nothing.
//!include common/air.wgsl

// AirBuffers::args (AIR_ARGS_ONE is zero when the step is skipped).
@group(0) @binding(0) var<storage, read> air_args: array<u32>;
// The live particle count in the first word.
@group(0) @binding(1) var<storage, read> live: array<u32>;
@group(0) @binding(2) var<storage, read_write> heat_args: array<u32>;
// Particles of dynamic solids in the first word (HeatParamsGpu::rigid_count; 0 = none).
@group(0) @binding(3) var<storage, read> rigid_count: array<u32>;

// (x, y, 1) for `n` threads, (0, 0, 0) for none.
fn heat_groups(n: u32, at: u32) {
    let groups = (n + AIR_WG - 1u) / AIR_WG;
    let x = min(groups, HEAT_MAX_GROUPS);
    var y = 0u;
    if x > 0u {
        y = (groups + x - 1u) / x;
    }
    heat_args[at] = x;
    heat_args[at + 1u] = y;
    heat_args[at + 2u] = select(0u, 1u, x > 0u);
}

@compute @workgroup_size(1)
fn heat_args_main() {
    var particles = live[0];
    var rigid = rigid_count[0];
    if air_args[AIR_ARGS_ONE] == 0u {
        particles = 0u;
        rigid = 0u;
    }
    heat_groups(particles, 0u);
    // The dynamic solids' side (air_heat_rigid.wgsl) at word 4.
    heat_groups(rigid, 4u);
}
