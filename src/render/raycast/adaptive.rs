//! The sampling error analysis and adaptive ray casting of Sec. 5.3–5.4 (Alg. 5.1) on the CPU:
//! the reference that the GPU version will be tested against, and the place where the bound is
//! proved on small inputs.
//!
//! Per cell of the perspective grid: lateral quantity bounds per sampling depth (Sec. 5.3.1),
//! transfer-function bounds from a 2-D table (Fig. 5.4), cell bounds for every sampling level
//! (Sec. 5.3.2) and l_max; surface cells are held at level 0. Per ray bundle: the greedy
//! back-to-front choice of levels (Sec. 5.3.4), with the relaxed estimate (Sec. 5.4.1) and
//! super-pixels (Sec. 5.4.2, 5.4.3).
//!
//! A sample of length Δs adds c(Q) (1 − e^(−κ(Q) Δs)) and transmits e^(−κ(Q) Δs) (exact for a
//! constant Q over the sample, so coarse samples of a uniform region are exact). Bounds of a
//! cell at level l contain both the full-rate value of every ray of the bundle and the value
//! sampled at level l: they are the union of the interval composite (Eq. 5.4) of the D_z fine
//! samples and of the D_z / 2^l coarse ones, each sample bounded through the transfer-function
//! bounds over its lateral quantity bounds. Surface cells, which rays may cross through empty
//! space, get the lower radiance bound 0 and the upper transparency bound 1. The greedy choice
//! bounds the error of a set of changed cells as explained there (E_relax = 0: strict).

use glam::{Mat4, Vec3, Vec4};

use super::gpu_types::{FrameInfo, RaycastParams};
use super::reference::{frame_info, transfer_at};
use super::TF_SIZE;

/// The error-analysis settings (render.volume.* once on the GPU).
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

/// Min and max of colour and absorption κ of the transfer function over every interval of
/// table nodes [lo, hi] (the 2-D lookup texture of Sec. 5.3.1). A sample's radiance
/// c (1 − e^(−κ Δs)) grows with c and with κ, so these bound it.
pub struct TransferBounds {
    /// [colour_min rgb, κ_min, colour_max rgb, κ_max] at lo · TF_SIZE + hi.
    table: Vec<[f32; 8]>,
}

impl TransferBounds {
    pub fn new(transfer: &[[f32; 4]], absorption: f32) -> Self {
        let value = |i: usize| {
            let t = transfer[i];
            [t[0], t[1], t[2], t[3] * absorption]
        };
        let mut table = vec![[0.0f32; 8]; TF_SIZE * TF_SIZE];
        for lo in 0..TF_SIZE {
            let mut acc = {
                let v = value(lo);
                [v[0], v[1], v[2], v[3], v[0], v[1], v[2], v[3]]
            };
            for hi in lo..TF_SIZE {
                let v = value(hi);
                for c in 0..4 {
                    acc[c] = acc[c].min(v[c]);
                    acc[4 + c] = acc[4 + c].max(v[c]);
                }
                table[lo * TF_SIZE + hi] = acc;
            }
        }
        Self { table }
    }

    /// [colour_min rgb, κ_min, colour_max rgb, κ_max] over Q in [q_lo, q_hi] (values in
    /// [0, 1]); the table is interpolated linearly, so the nodes around the interval bound it.
    /// The whole table, [colour_min rgb, κ_min, colour_max rgb, κ_max] at lo · TF_SIZE + hi.
    pub fn entries(&self) -> &[[f32; 8]] {
        &self.table
    }

    pub fn over(&self, q_lo: f32, q_hi: f32) -> [f32; 8] {
        let n = (TF_SIZE - 1) as f32;
        let lo = (q_lo.clamp(0.0, 1.0) * n).floor() as usize;
        let hi = ((q_hi.clamp(0.0, 1.0) * n).ceil() as usize).max(lo);
        self.table[lo * TF_SIZE + hi.min(TF_SIZE - 1)]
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

/// How a cell is rendered.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CellChoice {
    /// D_z / 2^l samples per ray.
    Level(u32),
    /// The mean of the level-0 bounds for every pixel, no sampling.
    SuperPixel,
}

/// The result of one adaptive frame.
pub struct AdaptiveFrame {
    pub info: FrameInfo,
    /// Final linear pixels I + T · background (rgb) and T.
    pub image: Vec<[f32; 4]>,
    /// Samples evaluated, and what the full rate evaluates (rays × samples of non-empty cells).
    pub samples: u64,
    pub full_samples: u64,
    /// Particles read into the bundle caches with cell merging (Sec. 5.5.2), and without it
    /// (every sampled cell reads all its particles). Super-pixels read none.
    pub particle_reads: u64,
    pub unmerged_reads: u64,
    /// Per non-empty cell: (bundle, depth cell, choice, surface cell).
    pub cells: Vec<(u32, u32, CellChoice, bool)>,
}

struct Cell {
    cz: u32,
    particles: Vec<u32>,
    surface: bool,
}

/// View-space particles: (x, y, depth), normalised quantity, volume.
struct Local {
    p: Vec3,
    q: f32,
    vol: f32,
}

/// The cells of bundle (bx, by) that particle `p`'s support box overlaps, as in
/// shaders/raycast_grid.wgsl (f32, same formulas).
fn cell_box(params: &RaycastParams, f: &FrameInfo, bundle: u32, p: Vec3) -> Option<[u32; 6]> {
    // The grid's radius: h, or max(h, h_s) with the iso-surface.
    let h = if params.grid_h > 0.0 {
        params.grid_h
    } else {
        params.h
    };
    if f.depth_cells == 0 || p.z + h <= f.near || p.z - h >= f.far {
        return None;
    }
    let (w, ht) = (params.size[0] as f32, params.size[1] as f32);
    let px = |x: f32, d: f32| (x / (d * params.tan_half[0]) + 1.0) * 0.5 * w;
    let py = |y: f32, d: f32| (1.0 - y / (d * params.tan_half[1])) * 0.5 * ht;
    let d0 = (p.z - h).max(f.near);
    let d1 = (p.z + h).min(f.far);
    let x_lo = px(p.x - h, d0).min(px(p.x - h, d1));
    let x_hi = px(p.x + h, d0).max(px(p.x + h, d1));
    let y_lo = py(p.y + h, d0).min(py(p.y + h, d1));
    let y_hi = py(p.y - h, d0).max(py(p.y - h, d1));
    if x_hi < 0.0 || y_hi < 0.0 || x_lo > w || y_lo > ht {
        return None;
    }
    let b = bundle as f32;
    let bx = |v: f32, max: u32| ((v / b).floor() as i32).clamp(0, max as i32 - 1) as u32;
    let cz = |d: f32| {
        ((f.depth_cells as f32 * (d / f.near).ln() / f.log_ratio).floor() as i32)
            .clamp(0, f.depth_cells as i32 - 1) as u32
    };
    Some([
        bx(x_lo, params.bundles[0]),
        bx(x_hi, params.bundles[0]),
        bx(y_lo, params.bundles[1]),
        bx(y_hi, params.bundles[1]),
        cz(d0),
        cz(d1),
    ])
}

/// Renders a frame adaptively. `surface[j]`: particle j lies at the free surface.
#[allow(clippy::too_many_arguments)]
pub fn render_adaptive(
    params: &RaycastParams,
    samples_per_cell: u32,
    bundle: u32,
    transfer: &[[f32; 4]],
    particles: &[Vec4],
    quantity: &[f32],
    surface: &[bool],
    settings: &AdaptiveSettings,
    background: [f32; 3],
) -> AdaptiveFrame {
    let f = frame_info(params, samples_per_cell, particles);
    let view = Mat4::from_cols_array_2d(&params.view);
    let local: Vec<Local> = particles
        .iter()
        .zip(quantity)
        .map(|(p, &raw)| {
            let v = view * p.truncate().extend(1.0);
            Local {
                p: Vec3::new(v.x, v.y, -v.z),
                q: ((raw - params.range_min) * params.range_scale).clamp(0.0, 1.0),
                vol: p.w,
            }
        })
        .collect();
    let (mx, my) = (params.bundles[0], params.bundles[1]);
    let (w, ht) = (params.size[0] as usize, params.size[1] as usize);
    let bg = background.map(|c| c as f64);
    let mut frame = AdaptiveFrame {
        info: f,
        image: vec![[background[0], background[1], background[2], 1.0]; w * ht],
        samples: 0,
        full_samples: 0,
        particle_reads: 0,
        unmerged_reads: 0,
        cells: Vec::new(),
    };
    if f.depth_cells == 0 {
        return frame;
    }
    // The perspective grid: particles per (bundle, depth cell).
    let mut grid: Vec<Vec<Vec<u32>>> =
        vec![vec![Vec::new(); f.depth_cells as usize]; (mx * my) as usize];
    for (j, l) in local.iter().enumerate() {
        if let Some([x0, x1, y0, y1, z0, z1]) = cell_box(params, &f, bundle, l.p) {
            for by in y0..=y1 {
                for bx in x0..=x1 {
                    for cz in z0..=z1 {
                        grid[(by * mx + bx) as usize][cz as usize].push(j as u32);
                    }
                }
            }
        }
    }
    let tf_bounds = TransferBounds::new(transfer, params.absorption);
    let levels = samples_per_cell.trailing_zeros();
    let depth_at =
        |i: u32| f.near as f64 * (f.log_ratio as f64 * i as f64 / f.samples as f64).exp();
    let h = params.h as f64;
    let e_i = settings.error_tolerance as f64;
    for by in 0..my {
        for bx in 0..mx {
            let b = by * mx + bx;
            let cells: Vec<Cell> = grid[b as usize]
                .iter()
                .enumerate()
                .filter(|(_, ps)| !ps.is_empty())
                .map(|(cz, ps)| Cell {
                    cz: cz as u32,
                    surface: ps.iter().any(|&j| surface[j as usize]),
                    particles: ps.clone(),
                })
                .collect();
            if cells.is_empty() {
                continue;
            }
            // Alg. 5.1 lines 1–13: cell bounds per level and l_max.
            let mut bounds: Vec<Vec<Bounds>> = Vec::with_capacity(cells.len());
            let mut l_max: Vec<u32> = Vec::with_capacity(cells.len());
            for cell in &cells {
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
                        let may_be_empty =
                            settings.surface_detection && coverage <= 2.0 * super::MIN_COVERAGE;
                        (lo <= hi).then(|| (tf_bounds.over(lo, hi), may_be_empty))
                    })
                    .collect();
                let dir_len = dir_len_range(params, bx, by, bundle);
                let cell_levels: Vec<Bounds> = (0..=levels)
                    .map(|l| level_bounds(&samples, l, first, &depth_at, dir_len))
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
                bounds.push(cell_levels);
                l_max.push(lm);
            }
            // Greedy optimisation (Sec. 5.3.4, 5.4.3), back to front. The error of a choice is
            // bounded by swapping one changed cell at a time: cell c changes a pixel by at most
            // T⊤(front) · (w(I_c) + w(T_c) · B⊤(back)), with T⊤(front) the upper transparency of
            // the cells in front (at any levels) and B⊤(back) the upper radiance behind it,
            // background included. Unchanged cells add nothing, so their lateral variation is
            // not charged (a tighter strict bound than compositing whole intervals).
            let n = cells.len();
            // Upper transparency in front of each cell, every cell at level 0 (later choices
            // for the front cells are checked when their turn comes).
            let mut t_front = vec![1.0f64; n + 1];
            for c in 0..n {
                t_front[c + 1] = t_front[c] * bounds[c][0].t_hi;
            }
            let mut choice = vec![CellChoice::Level(0); n];
            // Behind the current cell: upper radiance (with the background) and the error of the
            // changes already made there, relative to the entry of that part.
            let mut back_hi = bg;
            let mut back_error = [0.0f64; 3];
            let relax = settings.relax as f64;
            for c in (0..n).rev() {
                let level0 = bounds[c][0];
                // Candidates: (own error per channel, bounds after the choice, choice).
                let own = |b: &Bounds, relaxed: bool, scale: f64| -> [f64; 3] {
                    std::array::from_fn(|ch| {
                        let (mut wi, mut wt) = (b.hi[ch] - b.lo[ch], b.t_hi - b.t_lo);
                        // The relaxed estimate (Sec. 5.4.1) leaves out E_relax of the level-0
                        // width, i.e. of the lateral variation.
                        if relaxed {
                            wi = (wi - relax * (level0.hi[ch] - level0.lo[ch])).max(0.0);
                            wt = (wt - relax * (level0.t_hi - level0.t_lo)).max(0.0);
                        }
                        scale * (wi + wt * back_hi[ch])
                    })
                };
                let mut candidates: Vec<([f64; 3], Bounds, CellChoice)> =
                    vec![([0.0; 3], level0, CellChoice::Level(0))];
                for l in 1..=l_max[c] {
                    let b = bounds[c][l as usize];
                    candidates.push((own(&b, true, 1.0), b, CellChoice::Level(l)));
                }
                if settings.super_pixels {
                    // The mean of the level-0 bounds is within half their width of every ray.
                    candidates.push((own(&level0, false, 0.5), level0, CellChoice::SuperPixel));
                }
                let total = |cand: &([f64; 3], Bounds, CellChoice)| -> f64 {
                    (0..3)
                        .map(|ch| t_front[c] * (cand.0[ch] + cand.1.t_hi * back_error[ch]))
                        .fold(0.0, f64::max)
                };
                let chosen = if settings.greedy {
                    // The fastest candidate whose bound stays within E_I.
                    let mut pick = candidates[0];
                    for cand in &candidates {
                        if total(cand) < e_i {
                            pick = *cand;
                        }
                    }
                    pick
                } else {
                    // "No greedy": every cell at its own l_max.
                    candidates[l_max[c] as usize]
                };
                choice[c] = chosen.2;
                for ch in 0..3 {
                    back_error[ch] = chosen.0[ch] + chosen.1.t_hi * back_error[ch];
                    back_hi[ch] = chosen.1.hi[ch] + chosen.1.t_hi * back_hi[ch];
                }
            }
            // Particle reads with cell merging: each particle of a merged cell once (the GPU
            // drops the redundant references by a flag bit; here, by the set union).
            for group in merged_cells(&choice, samples_per_cell) {
                let mut union: Vec<u32> = group
                    .clone()
                    .flat_map(|c| cells[c].particles.iter().copied())
                    .collect();
                frame.unmerged_reads += union.len() as u64;
                union.sort_unstable();
                union.dedup();
                frame.particle_reads += union.len() as u64;
            }
            // Render the bundle.
            for ly in 0..bundle {
                for lx in 0..bundle {
                    let (px, py) = (bx * bundle + lx, by * bundle + ly);
                    if px as usize >= w || py as usize >= ht {
                        continue;
                    }
                    let dir = ray_dir(params, px, py);
                    let (mut rad, mut tr) = ([0.0f64; 3], 1.0f64);
                    for (c, cell) in cells.iter().enumerate() {
                        frame.full_samples += samples_per_cell as u64;
                        match choice[c] {
                            CellChoice::SuperPixel => {
                                let b = &bounds[c][0];
                                for (ch, r) in rad.iter_mut().enumerate() {
                                    *r += tr * 0.5 * (b.lo[ch] + b.hi[ch]);
                                }
                                tr *= 0.5 * (b.t_lo + b.t_hi);
                            }
                            CellChoice::Level(l) => {
                                let step = 1u32 << l;
                                let first = cell.cz * samples_per_cell;
                                for m in (0..samples_per_cell).step_by(step as usize) {
                                    frame.samples += 1;
                                    let s = depth_at(first + m);
                                    let ds = (depth_at(first + m + step) - s) * dir.length();
                                    let x = dir * s;
                                    let (mut qv, mut vw) = (0.0f64, 0.0f64);
                                    for &j in &cell.particles {
                                        let l = &local[j as usize];
                                        let d = x - l.p.as_dvec3();
                                        let k = 1.0 - d.length_squared() / (h * h);
                                        if k > 0.0 {
                                            let wk = l.vol as f64 * k * k * k;
                                            qv += wk * l.q as f64;
                                            vw += wk;
                                        }
                                    }
                                    if vw > super::MIN_COVERAGE {
                                        let (rgb, kappa) = transfer_at(
                                            transfer,
                                            params.absorption as f64,
                                            qv / vw,
                                        );
                                        let alpha = 1.0 - (-kappa * ds).exp();
                                        for ch in 0..3 {
                                            rad[ch] += tr * rgb[ch] * alpha;
                                        }
                                        tr *= 1.0 - alpha;
                                    }
                                }
                            }
                        }
                    }
                    frame.image[py as usize * w + px as usize] = [
                        (rad[0] + tr * bg[0]) as f32,
                        (rad[1] + tr * bg[1]) as f32,
                        (rad[2] + tr * bg[2]) as f32,
                        tr as f32,
                    ];
                }
            }
            for (c, cell) in cells.iter().enumerate() {
                frame.cells.push((b, cell.cz, choice[c], cell.surface));
            }
        }
    }
    frame
}

/// Cell merging (Sec. 5.5.2) over a bundle's non-empty cells, front to back: the sampled cells
/// grouped into merged cells. A cell at level l ≥ 1 starts a group that the following cells at
/// levels ≥ 1 join while the group's samples (D_z / 2^l per cell) fit in D_z, so a merged cell
/// keeps D_z samples, each at its own cell's positions; level-0 cells stay alone; super-pixels
/// are not sampled and belong to no group. (The thesis merges aligned pairs level by level;
/// this run-length rule merges the same pairs and also unaligned runs.) Same rule as
/// shaders/raycast_march.wgsl.
pub fn merged_cells(choices: &[CellChoice], samples_per_cell: u32) -> Vec<std::ops::Range<usize>> {
    let mut groups = Vec::new();
    let mut c = 0;
    while c < choices.len() {
        let CellChoice::Level(l) = choices[c] else {
            c += 1;
            continue;
        };
        let mut used = samples_per_cell >> l;
        let mut end = c + 1;
        if l > 0 {
            while let Some(&CellChoice::Level(next)) = choices.get(end) {
                if next == 0 || used + (samples_per_cell >> next) > samples_per_cell {
                    break;
                }
                used += samples_per_cell >> next;
                end += 1;
            }
        }
        groups.push(c..end);
        c = end;
    }
    groups
}

/// The full-rate image composited over `background`, from the brute-force reference, in the
/// same form as [`AdaptiveFrame::image`].
pub fn over_background(image: &[[f32; 4]], background: [f32; 3]) -> Vec<[f32; 4]> {
    image
        .iter()
        .map(|p| {
            [
                p[0] + p[3] * background[0],
                p[1] + p[3] * background[1],
                p[2] + p[3] * background[2],
                p[3],
            ]
        })
        .collect()
}

/// The ray through pixel (px, py) in (x, y, depth) coordinates, per unit depth.
fn ray_dir(params: &RaycastParams, px: u32, py: u32) -> glam::DVec3 {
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
