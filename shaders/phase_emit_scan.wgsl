// Particle condensation, step 2 of 4: the emitting seeds' slots, an exclusive prefix sum of
// the 0/1 flags in seed order (common/scan.wgsl; integer sums, so deterministic).
//!include common/phase_emit.wgsl

@group(0) @binding(0) var<uniform> emit: EmitParams;
@group(0) @binding(1) var<storage, read_write> data: array<u32>;
@group(0) @binding(2) var<storage, read_write> block_sums: array<u32>;

fn scan_len() -> u32 {
    return emit.seed_count;
}

fn scan_block_count() -> u32 {
    return emit.scan_blocks;
}

//!include common/scan.wgsl
