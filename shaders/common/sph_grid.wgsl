// Neighbour iteration over the uniform grid (cell size h). A pass that includes this declares
// `params` and `cells` (cells[c] is the end of cell c in the sorted order). The three cells of one grid
// row (x − 1 … x + 1) are contiguous in the sorted order, so 27 cells are 9 ranges.

// The sorted-order range [x, y) of the fluid particles in row (c.x − 1 … c.x + 1, c.y + dy, c.z + dz).
fn fluid_row(c: vec3<i32>, dy: i32, dz: i32) -> vec2<u32> {
    let dims = vec3<i32>(params.grid_dims);
    let y = c.y + dy;
    let z = c.z + dz;
    if y < 0 || z < 0 || y >= dims.y || z >= dims.z {
        return vec2<u32>(0u, 0u);
    }
    let first = cell_index(vec3<i32>(max(c.x - 1, 0), y, z), params.grid_dims);
    let last = cell_index(vec3<i32>(min(c.x + 1, dims.x - 1), y, z), params.grid_dims);
    var begin = 0u;
    if first > 0u {
        begin = cells[first - 1u];
    }
    return vec2<u32>(begin, cells[last]);
}

fn cell_of(p: vec3<f32>) -> vec3<i32> {
    return cell_coord(p, params.grid_origin, params.h, params.grid_dims);
}
