//! `#[repr(C)]` twins of the structs in shaders/common/raycast.wgsl (keep in sync;
//! tests/shaders.rs checks sizes and offsets).

use bytemuck::{Pod, Zeroable};

use crate::gpu::Constant;

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct RaycastParams {
    pub view: [[f32; 4]; 4],
    pub size: [u32; 2],
    pub bundles: [u32; 2],
    pub tan_half: [f32; 2],
    pub h: f32,
    pub inv_h2: f32,
    /// Radius the grid assigns particles with: h, or max(h, h_s) with the surface.
    pub grid_h: f32,
    pub max_depth_cells: u32,
    pub pair_capacity: u32,
    pub near_clip: f32,
    pub log_step: f32,
    pub quantity: u32,
    pub range_min: f32,
    pub range_scale: f32,
    pub absorption: f32,
    pub error_tolerance: f32,
    pub relax: f32,
    pub flags: u32,
    pub background: [f32; 3],
    pub _pad0: f32,
    /// Iso-surface (RC_SURFACE): linear colour, support radius h_s and 1 / h_s², the iso value
    /// of the raw sum Σ V W, opacity; the light direction in (x, y, depth) coordinates.
    pub surface_color: [f32; 3],
    pub surface_h: f32,
    pub light: [f32; 3],
    pub surface_inv_h2: f32,
    pub surface_iso: f32,
    pub surface_opacity: f32,
    pub ambient: f32,
    pub specular: f32,
}

/// `RaycastParams::flags` bits (RC_* in common/raycast.wgsl).
pub const RC_SUPER_PIXELS: u32 = 1;
pub const RC_GREEDY: u32 = 2;
pub const RC_SURFACE_DETECTION: u32 = 4;
pub const RC_DIAGNOSTIC_CELLS: u32 = 8;
pub const RC_DIAGNOSTIC_ERROR: u32 = 256;
pub const RC_MERGE_CELLS: u32 = 16;
pub const RC_ADAPT_SURFACE: u32 = 32;
pub const RC_VOLUME: u32 = 64;
pub const RC_SURFACE: u32 = 128;
/// Stop each ray at the depth in the clip buffer (stream feather tubes).
pub const RC_CLIP: u32 = 512;
/// Bit of a particle–cell pair: the particle overlaps the next cell along the ray too.
pub const RC_PAIR_NEXT: u32 = 1 << 31;
/// The other particle index bits of a pair.
pub const RC_PAIR_INDEX: u32 = !RC_PAIR_NEXT;
/// Cell choice for a super-pixel (levels are 0 … log2 D_z).
pub const RC_SUPER_PIXEL: u32 = 255;
/// Threads per workgroup of the per-particle, per-cell and per-bundle passes.
pub const RC_WG: u32 = 64;
/// Default ray bundle size D_xy and samples per cell D_z (settings render.volume).
pub const DEFAULT_BUNDLE: u32 = 8;
pub const DEFAULT_SAMPLES: u32 = 16;

/// The WGSL prelude of the ray-casting passes for bundle size D_xy = `bundle` and D_z =
/// `samples` samples per cell (one pipeline variant per pair). The scan constants come from
/// the solver's list, whose scan the ray caster shares (common/scan.wgsl).
pub fn wgsl_constants(bundle: u32, samples: u32) -> Vec<Constant> {
    let scan = crate::sim::gpu_types::WGSL_CONSTANTS
        .iter()
        .filter(|c| c.name.starts_with("SCAN_"));
    scan.copied()
        .chain([
            Constant::u32("RC_SUPER_PIXELS", RC_SUPER_PIXELS),
            Constant::u32("RC_GREEDY", RC_GREEDY),
            Constant::u32("RC_SURFACE_DETECTION", RC_SURFACE_DETECTION),
            Constant::u32("RC_DIAGNOSTIC_CELLS", RC_DIAGNOSTIC_CELLS),
            Constant::u32("RC_DIAGNOSTIC_ERROR", RC_DIAGNOSTIC_ERROR),
            Constant::u32("RC_MERGE_CELLS", RC_MERGE_CELLS),
            Constant::u32("RC_ADAPT_SURFACE", RC_ADAPT_SURFACE),
            Constant::u32("RC_VOLUME", RC_VOLUME),
            Constant::u32("RC_SURFACE", RC_SURFACE),
            Constant::u32("RC_CLIP", RC_CLIP),
            Constant::u32("RC_PAIR_NEXT", RC_PAIR_NEXT),
            Constant::u32("RC_PAIR_INDEX", RC_PAIR_INDEX),
            Constant::u32("RC_SUPER_PIXEL", RC_SUPER_PIXEL),
            Constant::u32("RC_WG", RC_WG),
            Constant::u32("RC_MARCH_SPILL", RC_MARCH_SPILL),
            Constant::u32("RC_MARCH_NEED_SPILL", RC_MARCH_NEED_SPILL),
            Constant::u32("RC_MARCH_OVER_BUDGET", RC_MARCH_OVER_BUDGET),
            Constant::u32("RC_ANALYSIS_OVER_BUDGET", RC_ANALYSIS_OVER_BUDGET),
            Constant::u32("RC_GRID_OVER_BUDGET", RC_GRID_OVER_BUDGET),
            Constant::u32("RC_MARCH_MAX_DISPATCHES", RC_MARCH_MAX_DISPATCHES),
            Constant::f32("RC_MIN_COVERAGE", super::MIN_COVERAGE as f32),
            Constant::u32("TF_SIZE", crate::render::transfer::TF_SIZE as u32),
            Constant::u32("BUNDLE", bundle),
            Constant::u32("SAMPLES", samples),
        ])
        .collect()
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct FrameInfo {
    pub near: f32,
    pub far: f32,
    pub log_ratio: f32,
    pub depth_cells: u32,
    pub samples: u32,
    pub cell_count: u32,
    pub scan_blocks: u32,
    pub _pad: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct FrameCounters {
    pub depth_min: u32,
    pub depth_max: u32,
    pub pairs: u32,
    pub bundle_samples: u32,
    pub particle_reads: u32,
    pub non_empty_cells: u32,
    /// Ray bundles the march left unfinished after the frame's last dispatch (the frame is
    /// rendered again with more), in the bits below [`RC_MARCH_FLAGS`], with the
    /// [`RC_MARCH_NEED_SPILL`], [`RC_MARCH_OVER_BUDGET`], [`RC_ANALYSIS_OVER_BUDGET`] and [`RC_GRID_OVER_BUDGET`]
    /// bits.
    pub march_unfinished: u32,
    /// The dispatches the march wants (from the unfinished bundles' remaining cells).
    pub march_dispatches: u32,
}

/// The march's per-frame parameters (`MarchParams` in raycast_march.wgsl): each dispatch
/// spends at most `budget` loop iterations per invocation and cast (u32::MAX: unbounded, one
/// dispatch), `dispatches` are recorded.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct MarchParams {
    pub budget: u32,
    pub dispatches: u32,
    /// [`RC_MARCH_SPILL`] where the spill buffer has room for every ray.
    pub flags: u32,
    pub _pad: u32,
}

/// `MarchParams::flags`: the spill buffer holds the partial sums of every ray, so a cell too
/// dense for one dispatch is read in chunks over several.
pub const RC_MARCH_SPILL: u32 = 1;
/// `FrameCounters::march_unfinished` bit: some cell needs the spill buffer.
pub const RC_MARCH_NEED_SPILL: u32 = 1 << 31;
/// `FrameCounters::march_unfinished` bit: some chunk of a cell (D_xy² particles with their
/// samples, and the cell's surface normal) alone exceeded the budget.
pub const RC_MARCH_OVER_BUDGET: u32 = 1 << 30;
/// `FrameCounters::march_unfinished` bit: some cell was too dense for the error analysis within
/// the budget and is rendered at full rate.
pub const RC_ANALYSIS_OVER_BUDGET: u32 = 1 << 29;
/// `FrameCounters::march_unfinished` bit: some particle's support box covers more grid cells
/// than one invocation of the grid's count and scatter may loop over.
pub const RC_GRID_OVER_BUDGET: u32 = 1 << 28;
/// The flag bits of `FrameCounters::march_unfinished`.
pub const RC_MARCH_FLAGS: u32 =
    RC_MARCH_NEED_SPILL | RC_MARCH_OVER_BUDGET | RC_ANALYSIS_OVER_BUDGET | RC_GRID_OVER_BUDGET;
/// Most dispatches the march records for one frame.
pub const RC_MARCH_MAX_DISPATCHES: u32 = 4096;
