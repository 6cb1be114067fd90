//! The adaptive ray casting of Sec. 5.3–5.4 (Alg. 5.1) on the CPU, one whole frame: the
//! reference that the GPU passes are tested against (tests/raycast_gpu.rs), and the place
//! where the error bound is proved on small inputs (tests/raycast_adaptive.rs).
//!
//! Per cell of the perspective grid the error analysis ([`super::analysis`], Sec. 5.3.1–5.3.2);
//! per ray bundle the greedy back-to-front choice of levels ([`super::greedy`], Sec. 5.3.4,
//! with the relaxed estimate of Sec. 5.4.1 and super-pixels of Sec. 5.4.2, 5.4.3); then every
//! ray sampled at its cells' levels with merged cells ([`super::march::merged_cells`],
//! Sec. 5.5.2). The GPU runs the same steps as raycast_analyse, raycast_greedy and
//! raycast_march.

use glam::{Mat4, Vec3, Vec4};

use super::analysis::{analyse_cell, ray_dir, Cell, Local};
use super::gpu_types::{FrameInfo, RaycastParams};
use super::greedy::choose_levels;
use super::reference::frame_info;
use crate::render::transfer::transfer_at;

pub use super::analysis::{AdaptiveSettings, Bounds};
pub use super::greedy::CellChoice;
pub use super::march::merged_cells;
pub use crate::render::transfer::TransferBounds;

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
    let depth_at =
        |i: u32| f.near as f64 * (f.log_ratio as f64 * i as f64 / f.samples as f64).exp();
    let h = params.h as f64;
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
            let (bounds, l_max): (Vec<Vec<Bounds>>, Vec<u32>) = cells
                .iter()
                .map(|cell| {
                    analyse_cell(
                        params,
                        bundle,
                        (bx, by),
                        samples_per_cell,
                        cell,
                        &local,
                        &tf_bounds,
                        settings,
                        &depth_at,
                        bg,
                    )
                })
                .unzip();
            // Alg. 5.1 lines 14–16: the greedy choice, back to front.
            let choice = choose_levels(&bounds, &l_max, settings, bg);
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
