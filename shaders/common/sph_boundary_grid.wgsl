// The boundary particles' grid (same cells as the fluid grid, sorted once at set-up). A pass
// that includes this declares `params` and `boundary_cells`, and includes common/sph_grid.wgsl
// first.

fn boundary_row(c: vec3<i32>, dy: i32, dz: i32) -> vec2<u32> {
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
        begin = boundary_cells[first - 1u];
    }
    return vec2<u32>(begin, boundary_cells[last]);
}

// boundary_row restricted to the cells that can hold neighbours of p (see near_row).
fn boundary_row_near(p: vec3<f32>, c: vec3<i32>, dy: i32, dz: i32) -> vec2<u32> {
    let x = near_row(p, c, dy, dz);
    if x.x > x.y {
        return vec2<u32>(0u, 0u);
    }
    let first = cell_index(vec3<i32>(x.x, c.y + dy, c.z + dz), params.grid_dims);
    let last = cell_index(vec3<i32>(x.y, c.y + dy, c.z + dz), params.grid_dims);
    var begin = 0u;
    if first > 0u {
        begin = boundary_cells[first - 1u];
    }
    return vec2<u32>(begin, boundary_cells[last]);
}
