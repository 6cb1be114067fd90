// Declarations shared by the volume ray-casting passes (dissertation ch. 5). Rust twins:
// src/render/raycast/gpu_types.rs (keep in sync; tests/shaders.rs compares the layouts).
// Included through `//!include common/raycast.wgsl`.
//
// View space is right-handed with the camera looking down −z; "depth" is −z. Samples lie at
// logarithmically spaced depths s_i = near · (far / near)^(i / N) (Eq. 5.8), on rays through
// pixel centres, so the cells of the perspective grid (Eq. 5.6, 5.7) are aligned with the rays.

struct RaycastParams {
    // World to view space.
    view: mat4x4<f32>,
    // Image size in pixels and ray bundles per row and column (M_x, M_y).
    size: vec2<u32>,
    bundles: vec2<u32>,
    // tan of half the horizontal and vertical field of view.
    tan_half: vec2<f32>,
    // Kernel support radius h of the rendered particles, and 1 / h².
    h: f32,
    inv_h2: f32,
    // Radius the grid assigns particles with: h, or max(h, h_s) with the surface.
    grid_h: f32,
    // Depth cells (M_z) the grid buffers hold at most.
    max_depth_cells: u32,
    // Particle–cell pairs the pair buffer holds.
    pair_capacity: u32,
    // Nearest depth drawn (the camera's near plane).
    near_clip: f32,
    // Relative depth step per sample: ln(1 + pixel angle / sampling rate).
    log_step: f32,
    // Quantity: 0 concentration, 1 temperature, 2 speed, 3 material; mapped to [0, 1] through
    // (Q − range_min) · range_scale.
    quantity: u32,
    range_min: f32,
    range_scale: f32,
    // Absorption per metre where the transfer function's opacity is 1.
    absorption: f32,
    // Adaptive sampling (Sec. 5.3–5.4): E_I (0 = off), E_relax, and RC_* flags.
    error_tolerance: f32,
    relax: f32,
    flags: u32,
    // Linear background behind the volume (the error bound covers I + T · background).
    background: vec3<f32>,
    _pad0: f32,
    // Iso-surface (RC_SURFACE): linear colour, support radius h_s and 1 / h_s², the iso value
    // of the raw sum Σ V W, opacity; the light direction in (x, y, depth) coordinates.
    surface_color: vec3<f32>,
    surface_h: f32,
    light: vec3<f32>,
    surface_inv_h2: f32,
    surface_iso: f32,
    surface_opacity: f32,
    ambient: f32,
    specular: f32,
}

// The RC_* flag bits of RaycastParams.flags, RC_SUPER_PIXEL, RC_WG, RC_PAIR_NEXT/INDEX,
// RC_MIN_COVERAGE, TF_SIZE, BUNDLE and SAMPLES come from the prelude, generated from
// render::raycast::gpu_types (see the doc comment of each there).

// Per-frame values found on the GPU (sph-style: no readback between passes).
struct FrameInfo {
    // Depth range of the particles' supports, fitted every frame.
    near: f32,
    far: f32,
    // ln(far / near).
    log_ratio: f32,
    // Depth cells M_z this frame and samples per ray N = M_z · D_z.
    depth_cells: u32,
    samples: u32,
    // Cells in the dense index range (M_x · M_y · M_z), and the 512-blocks of the scans over
    // them (one entry more: the total).
    cell_count: u32,
    scan_blocks: u32,
    _pad: u32,
}

// The march's per-dispatch loop budget (render::raycast::march), which the analysis honours too.
struct MarchParams {
    // Loop iterations one invocation may spend per cast (u32 max: unbounded).
    budget: u32,
    // Dispatches recorded this frame; the last counts the bundles it leaves unfinished.
    dispatches: u32,
    // RC_MARCH_SPILL where `spill` has room for every ray.
    flags: u32,
    _pad: u32,
}

// Atomics of the frame, reset by the clear pass.
struct FrameCounters {
    // Smallest and largest support depth (positive floats as bits).
    depth_min: atomic<u32>,
    depth_max: atomic<u32>,
    // Particle–cell pairs wanted this frame (more than pair_capacity means: grow and redo).
    pairs: atomic<u32>,
    // Work of the ray casting, independent of the machine: samples per ray summed over the
    // bundles (times D_xy² = samples evaluated), and particles read into the bundle caches.
    bundle_samples: atomic<u32>,
    particle_reads: atomic<u32>,
    // Non-empty cells of the frame (written by raycast_compact's gather), so one small
    // readback tells whether the analysis buffers were large enough.
    non_empty_cells: u32,
    // The march (raycast_march.wgsl): bundles unfinished after the frame's last dispatch (with
    // the RC_MARCH_NEED_SPILL, RC_MARCH_OVER_BUDGET and RC_ANALYSIS_OVER_BUDGET bits), and the
    // dispatches it wants.
    march_unfinished: atomic<u32>,
    march_dispatches: atomic<u32>,
}


// A particle–cell pair is the particle index with this bit set where the particle overlaps
// the next depth cell of the bundle too (Sec. 5.5.2: in a merged cell those references are
// redundant, the next cell holds them).

// Linear cell index C = (C_y · M_x + C_x) · M_z + C_z (Eq. 5.6 with the bundle row-major, so
// that the cells of a ray bundle are contiguous and in depth order).
fn rc_cell_index(bundle: vec2<u32>, cz: u32, depth_cells: u32) -> u32 {
    return (bundle.y * params.bundles.x + bundle.x) * depth_cells + cz;
}

// Depth of sample i (Eq. 5.8), i in [0, N].
fn rc_sample_depth(i: f32, f: FrameInfo) -> f32 {
    return f.near * exp(f.log_ratio * i / f32(f.samples));
}

// A sample lies inside the fluid where Σ V_j (1 − r²/h²)³ exceeds this (a full neighbourhood
// sums to about 5): without it the corrected-SPH quotient jumps from nothing to a full sample at
// the very edge of a lone particle's support, where f32 and f64 round differently.

// Unnormalised poly6 (1 − r²/h²)³: the corrected-SPH quotient of Eq. 3.12 cancels the constant.
fn rc_kernel(r2: f32) -> f32 {
    let q = 1.0 - r2 * params.inv_h2;
    if q <= 0.0 {
        return 0.0;
    }
    return q * q * q;
}
