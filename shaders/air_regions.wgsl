// Null space of the pressure operator per closed air region (src/air/pressure/mod.rs, module
// comment): each closed region (no path through air to an open face) has its own constant
// null space and compatibility condition sum_region rhs = 0, so the mean of the right-hand side
// is removed per region before the solve (air_divergence.wgsl `remove_mean` reads the means
// these passes leave) and the mean of phi per region after it (`region_shift`).
//
// The regions are labelled once at set-up from the static solid cells (Regions::closed); the
// cells of every closed region are listed region by region, each region's list padded with
// AIR_REGION_NONE to whole chunks of AIR_WG cells, so that a chunk belongs to one region:
// `region_partials` sums each chunk with a fixed-order tree, `region_means` sums each
// region's chunks in a fixed order (strided per thread, then a tree): two runs are
// bit-identical, no atomics. Only solvable cells (diagonal > 0) count. CPU twin:
// pressure::remove_region_means.
//!include common/air.wgsl
//!include common/air_cg.wgsl

// Kept in sync with RegionConfigGpu in src/air/gpu/projection.rs.
struct AirRegionConfig {
    region_count: u32,
    chunk_count: u32,
    cell_count: u32,
    _pad0: u32,
}

@group(0) @binding(0) var<uniform> regions: AirRegionConfig;
@group(0) @binding(1) var<storage, read> coef: array<vec4<f32>>;
// The values whose means are taken (rhs r, or phi), shifted in place by region_shift.
@group(0) @binding(2) var<storage, read_write> values: array<f32>;
// Cell indices, region by region, chunks of AIR_WG (padding AIR_REGION_NONE).
@group(0) @binding(3) var<storage, read> region_cells: array<u32>;
// Per chunk: (sum, solvable cells).
@group(0) @binding(4) var<storage, read_write> chunk_sums: array<vec2<f32>>;
// region_chunks[r] .. region_chunks[r + 1]: the chunks of region r.
@group(0) @binding(5) var<storage, read> region_chunks: array<u32>;
@group(0) @binding(6) var<storage, read_write> region_mean: array<f32>;
// Per cell: its closed region or AIR_REGION_NONE.
@group(0) @binding(7) var<storage, read> region_of: array<u32>;

var<workgroup> chunk_tree: array<vec2<f32>, AIR_WG>;
var<workgroup> region_tree: array<vec2<f32>, AIR_CG_CONTROL_THREADS>;

// One workgroup per chunk.
@compute @workgroup_size(AIR_WG)
fn region_partials(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) t: u32,
) {
    let chunk = air_cg_group(wg, nwg);
    if chunk >= regions.chunk_count {
        return;
    }
    let c = region_cells[chunk * AIR_WG + t];
    var v = vec2<f32>(0.0);
    if c != AIR_REGION_NONE && coef[c].w > 0.0 {
        v = vec2<f32>(values[c], 1.0);
    }
    chunk_tree[t] = v;
    workgroupBarrier();
    for (var o = AIR_WG / 2u; o > 0u; o = o / 2u) {
        if t < o {
            chunk_tree[t] += chunk_tree[t + o];
        }
        workgroupBarrier();
    }
    if t == 0u {
        chunk_sums[chunk] = chunk_tree[0];
    }
}

// One workgroup per closed region: its mean over its solvable cells (0 without any).
@compute @workgroup_size(AIR_CG_CONTROL_THREADS)
fn region_means(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) t: u32,
) {
    let r = wg.x + wg.y * nwg.x;
    if r >= regions.region_count {
        return;
    }
    var s = vec2<f32>(0.0);
    for (var k = region_chunks[r] + t; k < region_chunks[r + 1u]; k += AIR_CG_CONTROL_THREADS) {
        s += chunk_sums[k];
    }
    region_tree[t] = s;
    workgroupBarrier();
    for (var o = AIR_CG_CONTROL_THREADS / 2u; o > 0u; o = o / 2u) {
        if t < o {
            region_tree[t] += region_tree[t + o];
        }
        workgroupBarrier();
    }
    if t == 0u {
        let total = region_tree[0];
        region_mean[r] = select(0.0, total.x / total.y, total.y > 0.0);
    }
}

// values -= its region's mean, on the solvable cells of closed regions (one thread per cell).
@compute @workgroup_size(AIR_WG)
fn region_shift(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) t: u32,
) {
    let c = air_cg_thread(wg, nwg, t);
    if c >= regions.cell_count {
        return;
    }
    let r = region_of[c];
    if r != AIR_REGION_NONE && coef[c].w > 0.0 {
        values[c] = values[c] - region_mean[r];
    }
}
