// The particle range of a perspective-grid cell once the scatter has run (cells[c] is the end
// of cell c). A pass that includes this declares `params` and `cells: array<u32>`.

fn rc_cell_range(c: u32) -> vec2<u32> {
    var begin = 0u;
    if c > 0u {
        begin = min(cells[c - 1u], params.pair_capacity);
    }
    return vec2<u32>(begin, min(cells[c], params.pair_capacity));
}
