// Indirect dispatch and draw arguments from a live element count on the GPU, so that the
// stages that loop over particles follow a count the GPU may change (condensation adds
// particles, evaporation removes them) without a CPU round trip. CPU twin:
// `gpu::live::dispatch_for` / `draw_for` in src/gpu/live.rs.

// Keep in sync with `LiveArgsParams` in src/gpu/live.rs.
struct LiveArgsParams {
    // Threads per workgroup of the dispatch the arguments are for.
    workgroup: u32,
    // Vertices per instance of the draw (one instance per element).
    vertices: u32,
    // Offsets (in u32) of the dispatch (x, y, z) and draw (vertices, instances, first vertex,
    // first instance) arguments in `args`.
    dispatch_offset: u32,
    draw_offset: u32,
}

@group(0) @binding(0) var<uniform> live_args: LiveArgsParams;
// The live count: the first word of the buffer (ParticleBuffers::live).
@group(0) @binding(1) var<storage, read> live: array<u32>;
@group(0) @binding(2) var<storage, read_write> args: array<u32>;

@compute @workgroup_size(1)
fn write_args() {
    let n = live[0];
    // At most MAX_GROUPS_PER_DIMENSION workgroups per dimension: split into rows. An empty
    // count dispatches nothing.
    let groups = (n + live_args.workgroup - 1u) / live_args.workgroup;
    var x = groups;
    var y = 1u;
    if groups > MAX_GROUPS_PER_DIMENSION {
        x = MAX_GROUPS_PER_DIMENSION;
        y = (groups + MAX_GROUPS_PER_DIMENSION - 1u) / MAX_GROUPS_PER_DIMENSION;
    }
    if groups == 0u {
        y = 0u;
    }
    let d = live_args.dispatch_offset;
    args[d] = x;
    args[d + 1u] = y;
    args[d + 2u] = 1u;
    let r = live_args.draw_offset;
    args[r] = live_args.vertices;
    args[r + 1u] = n;
    args[r + 2u] = 0u;
    args[r + 3u] = 0u;
}
