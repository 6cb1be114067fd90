//! The greedy choice of sampling levels per ray bundle (Alg. 5.1 lines 14–16, Sec. 5.3.4,
//! with the relaxed estimate of Sec. 5.4.1 and super-pixels of Sec. 5.4.2, 5.4.3). GPU pass:
//! shaders/raycast_greedy.wgsl ([`GreedyPass`]); its CPU twin is [`choose_levels`].

use super::analysis::{AdaptiveSettings, AnalysisPass, Bounds};
use super::gpu_types::{RaycastParams, RC_WG};
use super::grid::{storage, GridBuffers};
use crate::gpu::live::dispatch_for;
use crate::gpu::pass::{storage_read, storage_rw, uniform, BoundKernel, Shader};
use crate::gpu::{Constant, GpuContext, ShaderError};

/// How a cell is rendered.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CellChoice {
    /// D_z / 2^l samples per ray.
    Level(u32),
    /// The mean of the level-0 bounds for every pixel, no sampling.
    SuperPixel,
}

/// The greedy pass and its choice per analysed cell (a level, or `RC_SUPER_PIXEL`).
pub(super) struct GreedyPass {
    greedy: BoundKernel,
    pub cell_choice: wgpu::Buffer,
}

impl GreedyPass {
    pub fn new(
        ctx: &GpuContext,
        constants: &[Constant],
        cell_capacity: u32,
        params: &wgpu::Buffer,
        grid: &GridBuffers,
        analysis: &AnalysisPass,
    ) -> Result<Self, ShaderError> {
        let cell_choice = storage(ctx, "raycast cell choice", cell_capacity as u64 * 4);
        let shader = Shader::new(ctx, "raycast_greedy.wgsl", constants)?;
        let greedy = shader
            .compute(
                ctx,
                "greedy",
                &[
                    uniform("params"),
                    storage_read("frame"),
                    storage_read("compact"),
                    storage_read("cell_bounds"),
                    storage_read("cell_info"),
                    storage_rw("cell_choice"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("params", params),
                    ("frame", &grid.frame),
                    ("compact", &grid.compact),
                    ("cell_bounds", &analysis.cell_bounds),
                    ("cell_info", &analysis.cell_info),
                    ("cell_choice", &cell_choice),
                ],
            )?;
        Ok(Self {
            greedy,
            cell_choice,
        })
    }

    /// One thread per ray bundle of the frame described by `params`.
    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, params: &RaycastParams) {
        let [x, y, _] = dispatch_for(params.bundles[0] * params.bundles[1], RC_WG);
        self.greedy.dispatch(pass, x, y, 1);
    }
}

/// The choice for each non-empty cell of one bundle, front to back, from its `bounds` at every
/// level and its `l_max` (as shaders/raycast_greedy.wgsl, in f64), over `bg` (linear).
///
/// Greedy optimisation (Sec. 5.3.4, 5.4.3), back to front. The error of a choice is bounded by
/// swapping one changed cell at a time: cell c changes a pixel by at most
/// T⊤(front) · (w(I_c) + w(T_c) · B⊤(back)), with T⊤(front) the upper transparency of the cells
/// in front (at any levels) and B⊤(back) the upper radiance behind it, background included.
/// Unchanged cells add nothing, so their lateral variation is not charged (a tighter strict
/// bound than compositing whole intervals; E_relax = 0: strict).
pub(super) fn choose_levels(
    bounds: &[Vec<Bounds>],
    l_max: &[u32],
    settings: &AdaptiveSettings,
    bg: [f64; 3],
) -> Vec<CellChoice> {
    let e_i = settings.error_tolerance as f64;
    let n = bounds.len();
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
    choice
}
