//! Thread-coherent ray casting of ray bundles through the grid (Alg. 5.2), at full rate or at
//! the greedy pass's levels with merged cells (Sec. 5.5.2) and super-pixels, with the
//! iso-surface (Sec. 5.6) and the stream feathers' clip depth. GPU pass:
//! shaders/raycast_march.wgsl ([`MarchPass`]); CPU twins: [`super::reference::render`] (full
//! rate), [`super::adaptive::render_adaptive`] with [`merged_cells`] (adaptive).

use super::analysis::AnalysisPass;
use super::gpu_types::{MarchParams, RaycastParams};
use super::greedy::{CellChoice, GreedyPass};
use super::grid::{storage, GridBuffers};
use crate::gpu::pass::{storage_read, storage_rw, uniform, BoundKernel, Shader};
use crate::gpu::{Constant, GpuContext, ShaderError};

/// Loop iterations one march invocation may spend per dispatch on llvmpipe, which ends every
/// loop of an invocation, silently, once all its loops together have run 65 535 iterations
/// (`LP_MAX_TGSI_LOOP_ITERATIONS`, per SIMD group of 8 lanes). The shader counts upper
/// bounds; the margin covers the few iterations it does not count (the spill store, at most
/// D_z + 1).
pub const SOFTWARE_LOOP_BUDGET: u32 = 60_000;

/// The march's budget on this adapter: [`SOFTWARE_LOOP_BUDGET`] on a CPU (software) adapter,
/// unbounded (one dispatch, as before the split) on real GPUs, which have no such limit.
pub fn loop_budget(ctx: &GpuContext) -> u32 {
    if ctx.adapter.get_info().device_type == wgpu::DeviceType::Cpu {
        SOFTWARE_LOOP_BUDGET
    } else {
        u32::MAX
    }
}

/// Room of the march's state between dispatches.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct MarchState {
    /// Casts per invocation: 2 with the error heat map (adaptive and full rate), else 1.
    pub casts: u32,
    /// Per-ray state for more than one dispatch (a bounded budget).
    pub rays: bool,
    /// Per-ray partial sums, for cells read in chunks over several dispatches.
    pub spill: bool,
}

/// The march pass and the image it writes: (I.rgb, T) per pixel.
pub(super) struct MarchPass {
    march: BoundKernel,
    pub image: wgpu::Buffer,
    /// Per bundle and cast where the march stands (`MarchBundle`, 32 bytes), cleared before
    /// every frame.
    pub bundle_state: wgpu::Buffer,
    /// Bytes of the per-ray state and spill buffers.
    ray_bytes: u64,
}

/// Bytes of `MarchBundle` and `MarchRay` in raycast_march.wgsl.
const BUNDLE_STATE_BYTES: u64 = 32;
const RAY_STATE_BYTES: u64 = 32;

/// What the march reads besides the grid and the error analysis.
pub(super) struct MarchInputs<'a> {
    pub params: &'a wgpu::Buffer,
    /// [`MarchParams`].
    pub march_params: &'a wgpu::Buffer,
    /// The transfer-function table (`transfer_table`).
    pub transfer: &'a wgpu::Buffer,
    /// Per pixel the nearest feather's depth (read where RC_CLIP is set).
    pub clip: &'a wgpu::Buffer,
    /// D_xy, D_z and the room for the state between dispatches.
    pub bundle: u32,
    pub samples: u32,
    pub state: MarchState,
}

impl MarchPass {
    pub fn new(
        ctx: &GpuContext,
        constants: &[Constant],
        size: (u32, u32),
        inputs: &MarchInputs<'_>,
        grid: &GridBuffers,
        analysis: &AnalysisPass,
        greedy: &GreedyPass,
    ) -> Result<Self, ShaderError> {
        let (bundle, samples, state) = (inputs.bundle, inputs.samples, inputs.state);
        let image = storage(ctx, "raycast image", size.0 as u64 * size.1 as u64 * 16);
        let bundles = size.0.div_ceil(bundle) as u64 * size.1.div_ceil(bundle) as u64;
        let rays = bundles * (bundle * bundle) as u64 * state.casts as u64;
        let bundle_state = storage(
            ctx,
            "raycast march bundles",
            bundles * state.casts as u64 * BUNDLE_STATE_BYTES,
        );
        let ray_bytes = if state.rays {
            rays * RAY_STATE_BYTES
        } else {
            RAY_STATE_BYTES
        };
        let ray_state = storage(ctx, "raycast march rays", ray_bytes);
        let spill_bytes = if state.spill {
            rays * 3 * samples as u64 * 4
        } else {
            16
        };
        let spill = storage(ctx, "raycast march spill", spill_bytes);
        let shader = Shader::new(ctx, "raycast_march.wgsl", constants)?;
        let march = shader
            .compute(
                ctx,
                "march",
                &[
                    uniform("params"),
                    storage_read("frame"),
                    storage_read("cells"),
                    storage_read("pairs"),
                    storage_read("view_particles"),
                    storage_read("view_volume"),
                    storage_read("transfer"),
                    storage_rw("image"),
                    storage_rw("counters"),
                    storage_read("compact"),
                    storage_read("cell_list"),
                    storage_read("cell_choice"),
                    storage_read("cell_bounds"),
                    storage_read("tube_depth"),
                    uniform("march_params"),
                    storage_rw("bundle_state"),
                    storage_rw("ray_state"),
                    storage_rw("spill"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("params", inputs.params),
                    ("frame", &grid.frame),
                    ("cells", &grid.cells),
                    ("pairs", &grid.pairs),
                    ("view_particles", &grid.view_particles),
                    ("view_volume", &grid.view_volume),
                    ("transfer", inputs.transfer),
                    ("image", &image),
                    ("counters", &grid.counters),
                    ("compact", &grid.compact),
                    ("cell_list", &grid.cell_list),
                    ("cell_choice", &greedy.cell_choice),
                    ("cell_bounds", &analysis.cell_bounds),
                    ("tube_depth", inputs.clip),
                    ("march_params", inputs.march_params),
                    ("bundle_state", &bundle_state),
                    ("ray_state", &ray_state),
                    ("spill", &spill),
                ],
            )?;
        Ok(Self {
            march,
            image,
            bundle_state,
            ray_bytes: ray_bytes + spill_bytes,
        })
    }

    /// Bytes of the image and the state between dispatches.
    pub fn bytes(&self) -> u64 {
        self.image.size() + self.bundle_state.size() + self.ray_bytes
    }

    /// One workgroup per ray bundle, `march.dispatches` times: each dispatch goes on where
    /// the last left each bundle (the bundle state was cleared before the frame).
    pub fn encode(
        &self,
        pass: &mut wgpu::ComputePass<'_>,
        params: &RaycastParams,
        march: &MarchParams,
    ) {
        for _ in 0..march.dispatches.max(1) {
            self.march
                .dispatch(pass, params.bundles[0], params.bundles[1], 1);
        }
    }
}

/// The diagnostic heat map's colour (linear RGB) of an error relative to E_I, as `error_heat`
/// in shaders/raycast_march.wgsl: black → red → yellow → white at 1, magenta above.
pub fn error_heat(x: f32) -> [f32; 3] {
    if x > 1.0 {
        return [1.0, 0.0, 1.0];
    }
    [3.0 * x, 3.0 * x - 1.0, 3.0 * x - 2.0].map(|c| c.clamp(0.0, 1.0))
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
