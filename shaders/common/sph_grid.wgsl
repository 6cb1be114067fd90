// Neighbour iteration over the uniform grid (cell size h). A pass that includes this declares
// `params` and `cells` (cells[c] is the end of cell c in the sorted order). The three cells of
// one grid row (x − 1 … x + 1) are contiguous in the sorted order, so 27 cells are 9 ranges.

// Cell indices [x, y] of row (c.x − 1 … c.x + 1, c.y + dy, c.z + dz); x > y: none.
fn row_span(c: vec3<i32>, dy: i32, dz: i32) -> vec2<u32> {
    let dims = vec3<i32>(params.grid_dims);
    let y = c.y + dy;
    let z = c.z + dz;
    if y < 0 || z < 0 || y >= dims.y || z >= dims.z {
        return vec2<u32>(1u, 0u);
    }
    return vec2<u32>(
        cell_index(vec3<i32>(max(c.x - 1, 0), y, z), params.grid_dims),
        cell_index(vec3<i32>(min(c.x + 1, dims.x - 1), y, z), params.grid_dims),
    );
}

// row_span without the cells whose box lies farther than h from p. Those cells only add zeros
// to every sum, so leaving them out changes no result and skips about a quarter of the
// candidates. p must lie in cell c (not for predicted positions).
fn row_span_near(p: vec3<f32>, c: vec3<i32>, dy: i32, dz: i32) -> vec2<u32> {
    let dims = vec3<i32>(params.grid_dims);
    let y = c.y + dy;
    let z = c.z + dz;
    if y < 0 || z < 0 || y >= dims.y || z >= dims.z {
        return vec2<u32>(1u, 0u);
    }
    let lo = params.grid_origin + vec3<f32>(vec3<i32>(c.x, y, z)) * params.h;
    let hi = lo + vec3<f32>(params.h);
    let d = max(max(lo - p, p - hi), vec3<f32>(0.0));
    // A margin far above rounding, so that no cell with a particle inside h is left out.
    let h2 = params.h * params.h * 1.0001;
    let yz = d.y * d.y + d.z * d.z;
    if yz >= h2 {
        return vec2<u32>(1u, 0u);
    }
    var x0 = max(c.x - 1, 0);
    var x1 = min(c.x + 1, dims.x - 1);
    let gap_lo = max(p.x - lo.x, 0.0);
    let gap_hi = max(hi.x - p.x, 0.0);
    if x0 < c.x && gap_lo * gap_lo + yz >= h2 {
        x0 = c.x;
    }
    if x1 > c.x && gap_hi * gap_hi + yz >= h2 {
        x1 = c.x;
    }
    return vec2<u32>(
        cell_index(vec3<i32>(x0, y, z), params.grid_dims),
        cell_index(vec3<i32>(x1, y, z), params.grid_dims),
    );
}

// The sorted-order range [x, y) of the fluid particles in the cells of `span`.
fn fluid_range(span: vec2<u32>) -> vec2<u32> {
    if span.x > span.y {
        return vec2<u32>(0u, 0u);
    }
    var begin = 0u;
    if span.x > 0u {
        begin = cells[span.x - 1u];
    }
    return vec2<u32>(begin, cells[span.y]);
}

fn fluid_row(c: vec3<i32>, dy: i32, dz: i32) -> vec2<u32> {
    return fluid_range(row_span(c, dy, dz));
}

fn fluid_row_near(p: vec3<f32>, c: vec3<i32>, dy: i32, dz: i32) -> vec2<u32> {
    return fluid_range(row_span_near(p, c, dy, dz));
}

fn cell_of(p: vec3<f32>) -> vec3<i32> {
    return cell_coord(p, params.grid_origin, params.h, params.grid_dims);
}
