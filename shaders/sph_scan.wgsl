// Neighbour grid, step 2: exclusive prefix sum of the cell counts (common/scan.wgsl).
//!include common/sph.wgsl

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read_write> data: array<u32>;
@group(0) @binding(2) var<storage, read_write> block_sums: array<u32>;

fn scan_len() -> u32 {
    return params.cell_count;
}

fn scan_block_count() -> u32 {
    return params.scan_blocks;
}

//!include common/scan.wgsl
