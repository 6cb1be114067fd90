// Volume ray casting, steps 4 and 6: exclusive prefix sum (common/scan.wgsl) over this frame's
// M_x · M_y · M_z cells plus one, whose prefix is the total: of the cell counts, and of the
// non-empty flags.
//!include common/raycast.wgsl

@group(0) @binding(0) var<storage, read> frame: FrameInfo;
@group(0) @binding(1) var<storage, read_write> data: array<u32>;
@group(0) @binding(2) var<storage, read_write> block_sums: array<u32>;
// Declared for the shared helpers of common/raycast.wgsl; no entry point here reads it.
@group(0) @binding(3) var<uniform> params: RaycastParams;

fn scan_len() -> u32 {
    return frame.cell_count + 1u;
}

fn scan_block_count() -> u32 {
    return frame.scan_blocks;
}

//!include common/scan.wgsl
