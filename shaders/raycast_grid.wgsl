// Volume ray casting, steps 3 and 5 (Sec. 5.5.1): particle–cell pairs of the sparse perspective
// grid. Each particle is assigned to every cell its support box overlaps: `count` adds it to
// the cells' counts, the scan turns counts into starts, and `scatter` writes the particle into
// the pair list sorted by cell (cells[c] ends as the end of cell c). Cells nothing overlaps
// stay empty and are skipped by the ray caster; frustum culling comes for free.
//!include common/raycast.wgsl

@group(0) @binding(0) var<uniform> params: RaycastParams;
@group(0) @binding(1) var<storage, read_write> counters: FrameCounters;
@group(0) @binding(2) var<storage, read> frame: FrameInfo;
@group(0) @binding(3) var<storage, read_write> cells: array<atomic<u32>>;
@group(0) @binding(4) var<storage, read> view_particles: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read_write> pairs: array<u32>;
// The live particle count in the first word (ParticleBuffers::live).
@group(0) @binding(6) var<storage, read> live: array<u32>;
// The loop budget of one invocation (llvmpipe's limit, render::raycast::march).
@group(0) @binding(7) var<uniform> march_params: MarchParams;

// BUNDLE (ray bundle size D_xy in pixels, per pipeline variant) comes from the prelude.

struct CellBox {
    lo: vec3<u32>,
    hi: vec3<u32>,
    empty: bool,
}

// Pixel column / row of view-space (x, y) at depth d (pixel centres at integer + 0.5).
fn pixel_x(x: f32, d: f32) -> f32 {
    return (x / (d * params.tan_half.x) + 1.0) * 0.5 * f32(params.size.x);
}

fn pixel_y(y: f32, d: f32) -> f32 {
    return (1.0 - y / (d * params.tan_half.y)) * 0.5 * f32(params.size.y);
}

// Depth cell of depth d (Eq. 5.7, C_z).
fn depth_cell(d: f32) -> i32 {
    return i32(floor(f32(frame.depth_cells) * log(d / frame.near) / frame.log_ratio));
}

// The cells that the box [x ± h] × [y ± h] × [depth ± h] overlaps. x / d is monotonic in d for
// either sign of x, so the extremes lie at the nearest and farthest depth.
fn cell_box(i: u32) -> CellBox {
    var b: CellBox;
    b.empty = true;
    let p = view_particles[i];
    let h = params.grid_h;
    if frame.depth_cells == 0u || p.z + h <= frame.near || p.z - h >= frame.far {
        return b;
    }
    let d0 = max(p.z - h, frame.near);
    let d1 = min(p.z + h, frame.far);
    let x_lo = min(pixel_x(p.x - h, d0), pixel_x(p.x - h, d1));
    let x_hi = max(pixel_x(p.x + h, d0), pixel_x(p.x + h, d1));
    // Rows grow downwards: y + h gives the smallest row.
    let y_lo = min(pixel_y(p.y + h, d0), pixel_y(p.y + h, d1));
    let y_hi = max(pixel_y(p.y - h, d0), pixel_y(p.y - h, d1));
    let w = f32(params.size.x);
    let ht = f32(params.size.y);
    if x_hi < 0.0 || y_hi < 0.0 || x_lo > w || y_lo > ht {
        return b;
    }
    let bmax = vec2<i32>(params.bundles) - vec2<i32>(1);
    let bx0 = clamp(i32(floor(x_lo / f32(BUNDLE))), 0, bmax.x);
    let bx1 = clamp(i32(floor(x_hi / f32(BUNDLE))), 0, bmax.x);
    let by0 = clamp(i32(floor(y_lo / f32(BUNDLE))), 0, bmax.y);
    let by1 = clamp(i32(floor(y_hi / f32(BUNDLE))), 0, bmax.y);
    let zmax = i32(frame.depth_cells) - 1;
    let cz0 = clamp(depth_cell(d0), 0, zmax);
    let cz1 = clamp(depth_cell(d1), 0, zmax);
    b.lo = vec3<u32>(u32(bx0), u32(by0), u32(cz0));
    b.hi = vec3<u32>(u32(bx1), u32(by1), u32(cz1));
    b.empty = false;
    return b;
}

@compute @workgroup_size(RC_WG)
fn count(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = gid.x + gid.y * groups.x * RC_WG;
    if i >= live[0] {
        return;
    }
    let b = cell_box(i);
    if b.empty {
        return;
    }
    let n = b.hi - b.lo + vec3<u32>(1u);
    atomicAdd(&counters.pairs, n.x * n.y * n.z);
    // Loop bound (here and in `scatter`): the support box's cells, n_y (1 + n_x (1 + n_z)) + 1
    // iterations, large only for a particle next to the camera; beyond the budget the loops
    // would stop early on llvmpipe, so the host is told (an error naming the camera).
    let budget = march_params.budget;
    if budget != 0xffffffffu && (n.y > budget || n.x > budget || n.z > budget
        || n.y * (1u + n.x * (1u + n.z)) + 1u > budget) {
        atomicOr(&counters.march_unfinished, RC_GRID_OVER_BUDGET);
    }
    for (var y = b.lo.y; y <= b.hi.y; y++) {
        for (var x = b.lo.x; x <= b.hi.x; x++) {
            for (var z = b.lo.z; z <= b.hi.z; z++) {
                atomicAdd(&cells[rc_cell_index(vec2<u32>(x, y), z, frame.depth_cells)], 1u);
            }
        }
    }
}

@compute @workgroup_size(RC_WG)
fn scatter(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = gid.x + gid.y * groups.x * RC_WG;
    if i >= live[0] {
        return;
    }
    let b = cell_box(i);
    if b.empty {
        return;
    }
    for (var y = b.lo.y; y <= b.hi.y; y++) {
        for (var x = b.lo.x; x <= b.hi.x; x++) {
            for (var z = b.lo.z; z <= b.hi.z; z++) {
                let slot = atomicAdd(&cells[rc_cell_index(vec2<u32>(x, y), z, frame.depth_cells)], 1u);
                if slot < params.pair_capacity {
                    pairs[slot] = i | select(0u, RC_PAIR_NEXT, z < b.hi.z);
                }
            }
        }
    }
}
