//! The sampling error analysis of Sec. 5.3–5.4 (Alg. 5.1 lines 1–13): per non-empty cell of
//! the perspective grid, lateral quantity bounds per sampling depth (Sec. 5.3.1), colour and
//! absorption bounds from the transfer function's 2-D table ([`TransferBounds`], Fig. 5.4),
//! cell bounds for every sampling level (Sec. 5.3.2) and l_max; surface cells are held at
//! level 0. GPU pass: shaders/raycast_analyse.wgsl ([`AnalysisPass`]); its CPU twin is
//! [`analyse_cell`], which [`super::adaptive::render_adaptive`] runs.
//!
//! A sample of length Δs adds c(Q) (1 − e^(−κ(Q) Δs)) and transmits e^(−κ(Q) Δs) (exact for a
//! constant Q over the sample, so coarse samples of a uniform region are exact). Bounds of a
//! cell at level l contain both the full-rate value of every ray of the bundle and the value
//! sampled at level l: they are the union of the interval composite (Eq. 5.4) of the D_z fine
//! samples and of the D_z / 2^l coarse ones, each sample bounded through the transfer-function
//! bounds over its lateral quantity bounds. Surface cells, which rays may cross through empty
//! space, get the lower radiance bound 0 and the upper transparency bound 1.

use glam::Vec3;

use super::gpu_types::{RaycastParams, RC_WG};
use super::grid::{storage, GridBuffers};
use crate::gpu::live::dispatch_for;
use crate::gpu::pass::{storage_read, storage_rw, uniform, BoundKernel, Shader};
use crate::gpu::{Constant, GpuContext, ShaderError};
use crate::render::transfer::TransferBounds;

/// The error-analysis settings (render.volume.* on the GPU, through [`RaycastParams`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptiveSettings {
    /// Screen-space error tolerance E_I.
    pub error_tolerance: f32,
    /// E_relax in [0, 1]: 0 = strict bound.
    pub relax: f32,
    pub super_pixels: bool,
    /// false = every cell at its own l_max (the thesis's "No greedy alg." row).
    pub greedy: bool,
    /// Empty-space bounds for samples a ray may find empty; cells with surface particles at
    /// level 0 unless `adapt_surface_cells`.
    pub surface_detection: bool,
    pub adapt_surface_cells: bool,
}

/// Bytes of the bounds of one cell at one level: (lo rgb, T lo) and (hi rgb, T hi).
const BOUNDS_BYTES: u64 = 32;

/// Sampling levels 0 … log2 D_z of `samples` samples per cell.
pub(super) fn levels(samples: u32) -> u32 {
    samples.trailing_zeros() + 1
}

/// Most cells whose bounds fit in one binding of this adapter, for `samples` per cell.
pub(super) fn most_cells(ctx: &GpuContext, samples: u32) -> u32 {
    let limits = ctx.device.limits();
    let binding = limits
        .max_storage_buffer_binding_size
        .min(limits.max_buffer_size);
    (binding / (levels(samples) as u64 * BOUNDS_BYTES)).min(u32::MAX as u64) as u32
}

/// The analysis pass (shaders/raycast_analyse.wgsl) and what it writes: per analysed cell
/// its bounds at every level and `l_max | surface << 8`.
pub(super) struct AnalysisPass {
    analyse: BoundKernel,
    pub cell_bounds: wgpu::Buffer,
    pub cell_info: wgpu::Buffer,
    cell_capacity: u32,
}

impl AnalysisPass {
    /// Room for the first `cell_capacity` non-empty cells (the rest are rendered at full rate).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        ctx: &GpuContext,
        constants: &[Constant],
        samples: u32,
        cell_capacity: u32,
        (params, march_params): (&wgpu::Buffer, &wgpu::Buffer),
        grid: &GridBuffers,
        transfer_bounds: &wgpu::Buffer,
        fields: &wgpu::Buffer,
    ) -> Result<Self, ShaderError> {
        let cc = cell_capacity as u64;
        let cell_bounds = storage(
            ctx,
            "raycast cell bounds",
            cc * levels(samples) as u64 * BOUNDS_BYTES,
        );
        let cell_info = storage(ctx, "raycast cell info", cc * 4);
        let shader = Shader::new(ctx, "raycast_analyse.wgsl", constants)?;
        let analyse = shader
            .compute(
                ctx,
                "analyse",
                &[
                    uniform("params"),
                    storage_read("frame"),
                    storage_read("cells"),
                    storage_read("pairs"),
                    storage_read("view_particles"),
                    storage_read("compact"),
                    storage_read("cell_list"),
                    storage_read("tf_bounds"),
                    storage_read("fields"),
                    storage_rw("cell_bounds"),
                    storage_rw("cell_info"),
                    storage_read("view_volume"),
                    uniform("march_params"),
                    storage_rw("counters"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("params", params),
                    ("frame", &grid.frame),
                    ("cells", &grid.cells),
                    ("pairs", &grid.pairs),
                    ("view_particles", &grid.view_particles),
                    ("compact", &grid.compact),
                    ("cell_list", &grid.cell_list),
                    ("tf_bounds", transfer_bounds),
                    ("fields", fields),
                    ("cell_bounds", &cell_bounds),
                    ("cell_info", &cell_info),
                    ("view_volume", &grid.view_volume),
                    ("march_params", march_params),
                    ("counters", &grid.counters),
                ],
            )?;
        Ok(Self {
            analyse,
            cell_bounds,
            cell_info,
            cell_capacity,
        })
    }

    /// One thread per analysed cell (those beyond this frame's count return at once).
    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>) {
        let [x, y, _] = dispatch_for(self.cell_capacity, RC_WG);
        self.analyse.dispatch(pass, x, y, 1);
    }

    pub fn bytes(&self) -> u64 {
        self.cell_bounds.size() + self.cell_info.size()
    }
}

/// Radiance and transparency intervals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    pub lo: [f64; 3],
    pub hi: [f64; 3],
    pub t_lo: f64,
    pub t_hi: f64,
}

impl Bounds {
    /// Nothing: no radiance, full transparency.
    pub const EMPTY: Bounds = Bounds {
        lo: [0.0; 3],
        hi: [0.0; 3],
        t_lo: 1.0,
        t_hi: 1.0,
    };

    /// `self` in front of `back` (Eq. 5.4; all terms non-negative, so bounds compose bound-wise).
    pub fn then(&self, back: &Bounds) -> Bounds {
        Bounds {
            lo: std::array::from_fn(|c| self.lo[c] + self.t_lo * back.lo[c]),
            hi: std::array::from_fn(|c| self.hi[c] + self.t_hi * back.hi[c]),
            t_lo: self.t_lo * back.t_lo,
            t_hi: self.t_hi * back.t_hi,
        }
    }

    /// Largest error of a final pixel I + T · background within these bounds.
    pub fn width(&self, background: [f64; 3]) -> f64 {
        (0..3)
            .map(|c| self.hi[c] - self.lo[c] + (self.t_hi - self.t_lo) * background[c])
            .fold(0.0, f64::max)
    }
}

/// View-space particles: (x, y, depth), normalised quantity, volume.
pub(super) struct Local {
    pub p: Vec3,
    pub q: f32,
    pub vol: f32,
}

/// A non-empty cell of a ray bundle: its depth index, its particles, and whether one of them
/// lies at the free surface.
pub(super) struct Cell {
    pub cz: u32,
    pub particles: Vec<u32>,
    pub surface: bool,
}

/// The bounds of `cell` of bundle (bx, by) at every level 0 … log2 D_z, and its l_max: the
/// coarsest level whose bounds (and those of every finer level) are within E_I (Alg. 5.1
/// lines 1–13). As shaders/raycast_analyse.wgsl, in f64.
#[allow(clippy::too_many_arguments)]
pub(super) fn analyse_cell(
    params: &RaycastParams,
    bundle: u32,
    (bx, by): (u32, u32),
    samples_per_cell: u32,
    cell: &Cell,
    local: &[Local],
    tf_bounds: &TransferBounds,
    settings: &AdaptiveSettings,
    depth_at: &dyn Fn(u32) -> f64,
    bg: [f64; 3],
) -> (Vec<Bounds>, u32) {
    let h = params.h as f64;
    let e_i = settings.error_tolerance as f64;
    let levels = samples_per_cell.trailing_zeros();
    let dz = samples_per_cell;
    let first = cell.cz * dz;
    // The rectangle the bundle's rays cross at unit depth (pixel centres).
    let foot = footprint(params, bx, by, bundle);
    // Sample bounds at level 0: [e_lo rgb, κ_lo, e_hi rgb, κ_hi] and whether some
    // ray may find the sample empty, or None (no particle reaches its depth).
    let samples: Vec<Option<([f32; 8], bool)>> = (0..dz)
        .map(|k| {
            let s = depth_at(first + k);
            let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
            // A lower bound of Σ V W over the footprint: each particle's kernel
            // at the footprint's farthest corner.
            let mut coverage = 0.0f64;
            for &j in &cell.particles {
                let l = &local[j as usize];
                let p = l.p.as_dvec3();
                if (p.z - s).abs() < h {
                    lo = lo.min(l.q);
                    hi = hi.max(l.q);
                    let dx = (foot[0] * s - p.x).abs().max((foot[2] * s - p.x).abs());
                    let dy = (foot[1] * s - p.y).abs().max((foot[3] * s - p.y).abs());
                    let r2 = dx * dx + dy * dy + (s - p.z) * (s - p.z);
                    let q = 1.0 - r2 / (h * h);
                    if q > 0.0 {
                        coverage += l.vol as f64 * q * q * q;
                    }
                }
            }
            let may_be_empty = settings.surface_detection && coverage <= 2.0 * super::MIN_COVERAGE;
            (lo <= hi).then(|| (tf_bounds.over(lo, hi), may_be_empty))
        })
        .collect();
    let dir_len = dir_len_range(params, bx, by, bundle);
    let cell_levels: Vec<Bounds> = (0..=levels)
        .map(|l| level_bounds(&samples, l, first, depth_at, dir_len))
        .collect();
    let mut lm = 0;
    for (l, cb) in cell_levels.iter().enumerate().skip(1) {
        if cb.width(bg) > e_i {
            break;
        }
        lm = l as u32;
    }
    // The thesis holds surface cells at level 0; without surface detection it treats
    // them like bulk ones.
    if cell.surface && settings.surface_detection && !settings.adapt_surface_cells {
        lm = 0;
    }
    (cell_levels, lm)
}

/// The ray through pixel (px, py) in (x, y, depth) coordinates, per unit depth.
pub(super) fn ray_dir(params: &RaycastParams, px: u32, py: u32) -> glam::DVec3 {
    let ndc_x = (px as f64 + 0.5) / params.size[0] as f64 * 2.0 - 1.0;
    let ndc_y = (py as f64 + 0.5) / params.size[1] as f64 * 2.0 - 1.0;
    glam::DVec3::new(
        ndc_x * params.tan_half[0] as f64,
        -ndc_y * params.tan_half[1] as f64,
        -1.0,
    )
    .with_z(1.0)
}

/// The rectangle [x_min, y_min, x_max, y_max] that the pixel-centre rays of bundle (bx, by)
/// cross at unit depth (the analysis's coverage test; `footprint` in raycast_analyse.wgsl).
fn footprint(params: &RaycastParams, bx: u32, by: u32, bundle: u32) -> [f64; 4] {
    let x1 = (bx * bundle + bundle - 1).min(params.size[0] - 1);
    let y1 = (by * bundle + bundle - 1).min(params.size[1] - 1);
    let (a, b) = (
        ray_dir(params, bx * bundle, by * bundle),
        ray_dir(params, x1, y1),
    );
    [a.x.min(b.x), a.y.min(b.y), a.x.max(b.x), a.y.max(b.y)]
}

/// Shortest and longest path length per unit depth over the rays of a bundle: they bound every
/// sample's Δs. (|dir| is convex in the pixel position, so the longest lies at a corner; the
/// shortest is bounded below by the distance of the bundle's pixel box to the image centre.)
fn dir_len_range(params: &RaycastParams, bx: u32, by: u32, bundle: u32) -> (f64, f64) {
    let (x0, x1) = (
        bx * bundle,
        (bx * bundle + bundle - 1).min(params.size[0] - 1),
    );
    let (y0, y1) = (
        by * bundle,
        (by * bundle + bundle - 1).min(params.size[1] - 1),
    );
    let mut hi: f64 = 0.0;
    for (px, py) in [(x0, y0), (x1, y0), (x0, y1), (x1, y1)] {
        hi = hi.max(ray_dir(params, px, py).length());
    }
    let (a, b) = (ray_dir(params, x0, y0), ray_dir(params, x1, y1));
    let nearest = |lo: f64, hi: f64| {
        if lo > 0.0 {
            lo
        } else if hi < 0.0 {
            hi
        } else {
            0.0
        }
    };
    let dx = nearest(a.x.min(b.x), a.x.max(b.x));
    let dy = nearest(a.y.min(b.y), a.y.max(b.y));
    ((dx * dx + dy * dy + 1.0).sqrt(), hi)
}

/// Bounds of one sample of length [len_lo, len_hi] whose colour and κ lie in `v`
/// ([colour_min rgb, κ_min, colour_max rgb, κ_max]); `may_be_empty`: some rays may find no
/// particle there (then they add nothing).
fn sample_bounds(v: &[f32; 8], len_lo: f64, len_hi: f64, may_be_empty: bool) -> Bounds {
    let (k_lo, k_hi) = (v[3] as f64, v[7] as f64);
    Bounds {
        lo: if may_be_empty {
            [0.0; 3]
        } else {
            std::array::from_fn(|c| v[c] as f64 * (1.0 - (-k_lo * len_lo).exp()))
        },
        hi: std::array::from_fn(|c| v[4 + c] as f64 * (1.0 - (-k_hi * len_hi).exp())),
        t_lo: (-k_hi * len_hi).exp(),
        t_hi: if may_be_empty {
            1.0
        } else {
            (-k_lo * len_lo).exp()
        },
    }
}

/// Cell bounds at level `l`: the union of the full-rate composite of the D_z samples and the
/// composite of the D_z / 2^l samples taken at level l (each of the span's length), every
/// sample bounded by its own lateral bounds (see the module comment). Path lengths vary
/// slightly across the bundle: [depth step · len_lo, depth step · len_hi].
fn level_bounds(
    samples: &[Option<([f32; 8], bool)>],
    l: u32,
    first: u32,
    depth_at: &dyn Fn(u32) -> f64,
    (len_lo, len_hi): (f64, f64),
) -> Bounds {
    let dz = samples.len() as u32;
    let composite = |span: u32| {
        let mut acc = Bounds::EMPTY;
        let mut m = 0;
        while m < dz {
            // A sample whose depth no particle of the cell reaches is empty on every ray.
            if let Some((v, may_be_empty)) = &samples[m as usize] {
                let depth = depth_at(first + m + span) - depth_at(first + m);
                acc = acc.then(&sample_bounds(
                    v,
                    depth * len_lo,
                    depth * len_hi,
                    *may_be_empty,
                ));
            }
            m += span;
        }
        acc
    };
    let fine = composite(1);
    if l == 0 {
        return fine;
    }
    let coarse = composite(1 << l);
    Bounds {
        lo: std::array::from_fn(|c| fine.lo[c].min(coarse.lo[c])),
        hi: std::array::from_fn(|c| fine.hi[c].max(coarse.hi[c])),
        t_lo: fine.t_lo.min(coarse.t_lo),
        t_hi: fine.t_hi.max(coarse.t_hi),
    }
}
