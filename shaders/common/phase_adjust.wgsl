// Types and functions of the particle adjustment passes (phase_adjust_*.wgsl; design note
// §2.11, Eq. 4.12). CPU twin: src/phase/adjust/reference.rs.

// Keep in sync with `AdjustParamsGpu` in src/phase/adjust/gpu.rs.
struct AdjustParams {
    // The neighbour grid the particles are listed in (the SPH step's): origin, cell edge h,
    // cells along x, y, z.
    grid_origin: vec3<f32>,
    h: f32,
    grid_dims: vec3<u32>,
    cell_count: u32,
    // Neighbour radius of a proposal [m] (≤ h).
    radius: f32,
    // |w_i − w_j| above which unequal particles redistribute.
    threshold: f32,
    // 0: the passes do nothing.
    enabled: u32,
    _pad: u32,
}

// The particle of thread `gid` in a 2-D dispatch of ADJUST_WG-thread workgroups.
fn adjust_thread(gid: vec3<u32>, groups: vec3<u32>) -> u32 {
    return gid.x + gid.y * groups.x * ADJUST_WG;
}

fn adjust_material(v: vec4<f32>) -> u32 {
    return bitcast<u32>(v.w);
}
