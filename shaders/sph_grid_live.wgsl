// Neighbour grid, between the scatter and the reorder (one thread): the new live count. The
// count and scatter passes skip dead particles (position.w <= 0: merged away or fully
// evaporated, design note §2.11), so the exclusive scan packs the survivors into slots
// 0 .. survivors, in cell order and by index within a cell; the end of the last cell is their
// number. The live count and the per-particle dispatch arguments of every later pass of the
// step follow it (no readback). Changes nothing in a skipped step (StepState::stepping = 0:
// the grid is not rebuilt then), so such a step keeps the count and any particles appended
// since the last grid build. Dispatched directly: it writes the indirect arguments.
//!include common/sph.wgsl

@group(0) @binding(0) var<uniform> params: SimParams;
// cells[c] = end of cell c in the sorted order (after the scatter).
@group(0) @binding(1) var<storage, read> cells: array<u32>;
// ParticleBuffers::live: the count in the first word.
@group(0) @binding(2) var<storage, read_write> live: array<u32>;
@group(0) @binding(3) var<storage, read_write> args: array<u32>;
@group(0) @binding(4) var<storage, read> state: StepState;

fn set_args(slot: u32, g: vec2<u32>) {
    args[slot] = g.x;
    args[slot + 1u] = g.y;
    args[slot + 2u] = 1u;
}

@compute @workgroup_size(1)
fn live_count() {
    if state.stepping == 0u {
        return;
    }
    let survivors = cells[params.cell_count - 1u];
    live[0] = survivors;
    let groups = particle_groups(survivors);
    set_args(ARGS_PARTICLES, groups);
    set_args(ARGS_PREDICT, groups);
    set_args(ARGS_ACCEL, groups);
}
