// Volume ray casting, step 2 (one thread): the frame's depth range and depth resolution. The
// depth step per sample follows the lateral pixel size, so cells are about as deep as they are
// wide (Fraedrich et al. 2010); M_z is capped by the grid buffers.
//!include common/raycast.wgsl

@group(0) @binding(0) var<uniform> params: RaycastParams;
@group(0) @binding(1) var<storage, read_write> counters: FrameCounters;
@group(0) @binding(2) var<storage, read_write> frame: FrameInfo;

// SAMPLES (samples per cell along the ray, D_z) comes from the prelude.
@compute @workgroup_size(1)
fn frame_info() {
    let near = bitcast<f32>(atomicLoad(&counters.depth_min));
    let far = bitcast<f32>(atomicLoad(&counters.depth_max));
    var f: FrameInfo;
    f.near = near;
    f.far = far;
    f.depth_cells = 0u;
    if far > near && near > 0.0 {
        f.log_ratio = log(far / near);
        let wanted = u32(ceil(f.log_ratio / (params.log_step * f32(SAMPLES))));
        f.depth_cells = clamp(wanted, 1u, params.max_depth_cells);
    }
    f.samples = f.depth_cells * SAMPLES;
    f.cell_count = params.bundles.x * params.bundles.y * f.depth_cells;
    // One more entry than cells: the scans end with the total.
    f.scan_blocks = (f.cell_count + 1u + SCAN_BLOCK - 1u) / SCAN_BLOCK;
    frame = f;
}
