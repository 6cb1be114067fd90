// Volume ray casting, adaptive step 1 (Alg. 5.1 lines 1–13): the sampling error analysis of one
// non-empty cell per thread. Lateral quantity bounds per sampling depth (Sec. 5.3.1: every
// particle of the cell within h in depth), transfer-function bounds from the 2-D table
// (colour and κ over every value interval), cell bounds for every level l (Sec. 5.3.2: the
// union of the full-rate and the level-l interval composites, so both values lie inside), and
// l_max. A sample that some ray of the bundle may find empty (its coverage Σ V W is not
// provably above the march's threshold over the bundle's whole footprint at that depth) gets
// the bounds [0, ·] for radiance and [·, 1] for transparency, so the bound also holds where rays
// cross empty space. Cells with surface particles stay at level 0 (the thesis) unless
// RC_ADAPT_SURFACE lets them adapt under those bounds. CPU twin: `analyse_cell` in
// src/render/raycast/analysis.rs.
//!include common/raycast.wgsl
//
// Loop bounds: D_z (set-up), the cell's pairs × (D_z + 1) (quantity bounds), (log2 D_z + 1) ×
// (D_z + 1) (levels). A cell whose bound exceeds the march's loop budget (llvmpipe's limit,
// render::raycast::march) is not analysed: it gets unbounded bounds and level 0, so the march
// samples it at full rate (exact, slower) and the greedy keeps the cells in front of it exact
// as well, and RC_ANALYSIS_OVER_BUDGET tells the host.

@group(0) @binding(0) var<uniform> params: RaycastParams;
@group(0) @binding(1) var<storage, read> frame: FrameInfo;
@group(0) @binding(2) var<storage, read> cells: array<u32>;
@group(0) @binding(3) var<storage, read> pairs: array<u32>;
@group(0) @binding(4) var<storage, read> view_particles: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read> compact: array<u32>;
@group(0) @binding(6) var<storage, read> cell_list: array<u32>;
// (colour_min rgb, κ_min), (colour_max rgb, κ_max) at 2 (lo · TF_SIZE + hi).
@group(0) @binding(7) var<storage, read> tf_bounds: array<vec4<f32>>;
// The solver's fields (q = φ / d in z: the surface test).
@group(0) @binding(8) var<storage, read> fields: array<vec4<f32>>;
// Per analysed cell, LEVELS bounds of (lo rgb, T lo), (hi rgb, T hi).
@group(0) @binding(9) var<storage, read_write> cell_bounds: array<vec4<f32>>;
// Per analysed cell: l_max | surface << 8.
@group(0) @binding(10) var<storage, read_write> cell_info: array<u32>;
@group(0) @binding(11) var<storage, read> view_volume: array<f32>;

//!include common/raycast_cells.wgsl

// SAMPLES = D_z and BUNDLE = D_xy come from the prelude (per pipeline variant); the levels
// are 0 … log2 D_z.
const LEVELS: u32 = firstTrailingBit(SAMPLES) + 1u;

struct Bounds {
    lo: vec3<f32>,
    t_lo: f32,
    hi: vec3<f32>,
    t_hi: f32,
}

fn then(front: Bounds, back: Bounds) -> Bounds {
    var b: Bounds;
    b.lo = front.lo + front.t_lo * back.lo;
    b.hi = front.hi + front.t_hi * back.hi;
    b.t_lo = front.t_lo * back.t_lo;
    b.t_hi = front.t_hi * back.t_hi;
    return b;
}

fn empty_bounds() -> Bounds {
    return Bounds(vec3<f32>(0.0), 1.0, vec3<f32>(0.0), 1.0);
}

fn width(b: Bounds) -> f32 {
    let w = b.hi - b.lo + (b.t_hi - b.t_lo) * params.background;
    return max(w.x, max(w.y, w.z));
}

// A sample of path length [len_lo, len_hi] whose colour and κ lie in (c_lo, k_lo)…(c_hi, k_hi).
fn sample_bounds(lo: vec4<f32>, hi: vec4<f32>, len_lo: f32, len_hi: f32, may_be_empty: bool) -> Bounds {
    var b: Bounds;
    b.lo = lo.rgb * (1.0 - exp(-lo.a * len_lo));
    b.hi = hi.rgb * (1.0 - exp(-hi.a * len_hi));
    b.t_lo = exp(-hi.a * len_hi);
    b.t_hi = exp(-lo.a * len_lo);
    if may_be_empty {
        b.lo = vec3<f32>(0.0);
        b.t_hi = 1.0;
    }
    return b;
}

fn ray_length(pixel: vec2<f32>) -> f32 {
    let ndc = (pixel + vec2<f32>(0.5)) / vec2<f32>(params.size) * 2.0 - vec2<f32>(1.0);
    return length(vec3<f32>(ndc * params.tan_half, 1.0));
}

// Shortest and longest path length per unit depth over the rays of bundle b.
fn ray_length_range(b: vec2<u32>) -> vec2<f32> {
    let p0 = vec2<f32>(b * BUNDLE);
    let p1 = min(p0 + vec2<f32>(f32(BUNDLE - 1u)), vec2<f32>(params.size) - vec2<f32>(1.0));
    var hi = max(max(ray_length(p0), ray_length(p1)), max(ray_length(vec2<f32>(p0.x, p1.y)), ray_length(vec2<f32>(p1.x, p0.y))));
    let size = vec2<f32>(params.size);
    let n0 = ((p0 + vec2<f32>(0.5)) / size * 2.0 - vec2<f32>(1.0)) * params.tan_half;
    let n1 = ((p1 + vec2<f32>(0.5)) / size * 2.0 - vec2<f32>(1.0)) * params.tan_half;
    let lo_x = select(select(0.0, max(n0.x, n1.x), max(n0.x, n1.x) < 0.0), min(n0.x, n1.x), min(n0.x, n1.x) > 0.0);
    let lo_y = select(select(0.0, max(n0.y, n1.y), max(n0.y, n1.y) < 0.0), min(n0.y, n1.y), min(n0.y, n1.y) > 0.0);
    // Rounding margin: the bound must hold for every ray.
    return vec2<f32>(sqrt(lo_x * lo_x + lo_y * lo_y + 1.0) * (1.0 - 1e-6), hi * (1.0 + 1e-6));
}

// View-space (x, y) per unit depth of the bundle's first and last pixel-centre rays, as
// (x_min, y_min, x_max, y_max): at depth s the bundle's rays cross the rectangle s · that.
fn footprint(b: vec2<u32>) -> vec4<f32> {
    let size = vec2<f32>(params.size);
    let p0 = vec2<f32>(b * BUNDLE);
    let p1 = min(p0 + vec2<f32>(f32(BUNDLE - 1u)), size - vec2<f32>(1.0));
    let n0 = ((p0 + vec2<f32>(0.5)) / size * 2.0 - vec2<f32>(1.0)) * params.tan_half;
    let n1 = ((p1 + vec2<f32>(0.5)) / size * 2.0 - vec2<f32>(1.0)) * params.tan_half;
    // Rows grow downwards: view y = −ndc.y · tan.
    return vec4<f32>(min(n0.x, n1.x), min(-n0.y, -n1.y), max(n0.x, n1.x), max(-n0.y, -n1.y));
}

@group(0) @binding(12) var<uniform> march_params: MarchParams;
@group(0) @binding(13) var<storage, read_write> counters: FrameCounters;

// Particles with q = φ / d above this count as surface here: the solver flags q > −0.5; the
// renderer widens the band, since a missed surface particle lets a super-pixel spread fluid
// over empty space.
const SURFACE_Q: f32 = -0.8;

@compute @workgroup_size(RC_WG)
fn analyse(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let idx = gid.x + gid.y * groups.x * RC_WG;
    let total = min(compact[frame.cell_count], arrayLength(&cell_info));
    if idx >= total {
        return;
    }
    let f = frame;
    let c = cell_list[idx];
    let bundle_index = c / f.depth_cells;
    let cz = c % f.depth_cells;
    let bundle = vec2<u32>(bundle_index % params.bundles.x, bundle_index / params.bundles.x);
    let range = rc_cell_range(c);
    let budget = march_params.budget;
    let pair_count = min(range.y - range.x, budget);
    if budget != 0xffffffffu
        && 2u * (SAMPLES + 1u) + pair_count * (SAMPLES + 1u) + LEVELS * (SAMPLES + 1u) + 2u > budget {
        for (var l = 0u; l < LEVELS; l++) {
            cell_bounds[2u * (idx * LEVELS + l)] = vec4<f32>(0.0);
            cell_bounds[2u * (idx * LEVELS + l) + 1u] = vec4<f32>(vec3<f32>(1e30), 1.0);
        }
        cell_info[idx] = 0u;
        atomicOr(&counters.march_unfinished, RC_ANALYSIS_OVER_BUDGET);
        return;
    }
    var q_lo: array<f32, SAMPLES>;
    var q_hi: array<f32, SAMPLES>;
    var depth: array<f32, SAMPLES>;
    // A lower bound of Σ V W over the bundle's rays at each sample depth.
    var coverage: array<f32, SAMPLES>;
    for (var k = 0u; k < SAMPLES; k++) {
        q_lo[k] = 2.0;
        q_hi[k] = -1.0;
        depth[k] = rc_sample_depth(f32(cz * SAMPLES + k), f);
        coverage[k] = 0.0;
    }
    let foot = footprint(bundle);
    let end_depth = rc_sample_depth(f32(cz * SAMPLES + SAMPLES), f);
    var surface = false;
    let h = params.h;
    for (var j = range.x; j < range.y; j++) {
        let pj = pairs[j] & RC_PAIR_INDEX;
        let p = view_particles[pj];
        let vol = view_volume[pj];
        surface = surface || fields[pj].z > SURFACE_Q;
        for (var k = 0u; k < SAMPLES; k++) {
            let s = depth[k];
            if abs(p.z - s) < h {
                q_lo[k] = min(q_lo[k], p.w);
                q_hi[k] = max(q_hi[k], p.w);
                // The kernel at the footprint's farthest corner from the particle.
                let dx = max(abs(foot.x * s - p.x), abs(foot.z * s - p.x));
                let dy = max(abs(foot.y * s - p.y), abs(foot.w * s - p.y));
                let dz = s - p.z;
                coverage[k] += vol * rc_kernel(dx * dx + dy * dy + dz * dz);
            }
        }
    }
    let detect = (params.flags & RC_SURFACE_DETECTION) != 0u;
    let lens = ray_length_range(bundle);
    let n = f32(TF_SIZE - 1u);
    var l_max = 0u;
    var exceeded = false;
    for (var l = 0u; l < LEVELS; l++) {
        let span = 1u << l;
        var fine = empty_bounds();
        var coarse = empty_bounds();
        for (var k = 0u; k < SAMPLES; k++) {
            if q_lo[k] > q_hi[k] {
                continue;
            }
            let lo = u32(floor(clamp(q_lo[k], 0.0, 1.0) * n));
            let hi = min(max(u32(ceil(clamp(q_hi[k], 0.0, 1.0) * n)), lo), TF_SIZE - 1u);
            let t = 2u * (lo * TF_SIZE + hi);
            let b_lo = tf_bounds[t];
            let b_hi = tf_bounds[t + 1u];
            var next = end_depth;
            if k + 1u < SAMPLES {
                next = depth[k + 1u];
            }
            let ds = next - depth[k];
            // Twice the threshold: a margin for rounding in the march's sums.
            let widen = detect && coverage[k] <= 2.0 * RC_MIN_COVERAGE;
            fine = then(fine, sample_bounds(b_lo, b_hi, ds * lens.x, ds * lens.y, widen));
            if k % span == 0u {
                var span_end = end_depth;
                if k + span < SAMPLES {
                    span_end = depth[k + span];
                }
                let dl = span_end - depth[k];
                coarse = then(coarse, sample_bounds(b_lo, b_hi, dl * lens.x, dl * lens.y, widen));
            }
        }
        var b = fine;
        if l > 0u {
            b.lo = min(fine.lo, coarse.lo);
            b.hi = max(fine.hi, coarse.hi);
            b.t_lo = min(fine.t_lo, coarse.t_lo);
            b.t_hi = max(fine.t_hi, coarse.t_hi);
            if !exceeded && width(b) <= params.error_tolerance {
                l_max = l;
            } else {
                exceeded = true;
            }
        }
        cell_bounds[2u * (idx * LEVELS + l)] = vec4<f32>(b.lo, b.t_lo);
        cell_bounds[2u * (idx * LEVELS + l) + 1u] = vec4<f32>(b.hi, b.t_hi);
    }
    if surface && detect && (params.flags & RC_ADAPT_SURFACE) == 0u {
        l_max = 0u;
    }
    cell_info[idx] = l_max | (select(0u, 1u, surface) << 8u);
}
