// The boundary particles' grid (same cells as the fluid grid, sorted once at set-up). A pass
// that includes this declares `params`, `boundary_cells` and `boundary` (positions as 3 × 21
// bits in a vec2<u32>), and includes common/sph_grid.wgsl first (for the row spans).

// Decodes a boundary position: 8 bytes instead of 12 (about 0.4 µm steps for a 1 m scene).
fn boundary_position(b: u32) -> vec3<f32> {
    let w = boundary[b];
    let q = vec3<u32>(w.x & 0x1fffffu, (w.x >> 21u) | ((w.y & 0x3ffu) << 11u), w.y >> 10u);
    return params.boundary_origin + vec3<f32>(q) * params.boundary_step;
}

// The range [x, y) of the boundary particles in the cells of `span`.
fn boundary_range(span: vec2<u32>) -> vec2<u32> {
    if span.x > span.y {
        return vec2<u32>(0u, 0u);
    }
    var begin = 0u;
    if span.x > 0u {
        begin = boundary_cells[span.x - 1u];
    }
    return vec2<u32>(begin, boundary_cells[span.y]);
}

fn boundary_row(c: vec3<i32>, dy: i32, dz: i32) -> vec2<u32> {
    return boundary_range(row_span(c, dy, dz));
}

fn boundary_row_near(p: vec3<f32>, c: vec3<i32>, dy: i32, dz: i32) -> vec2<u32> {
    return boundary_range(row_span_near(p, c, dy, dz));
}
