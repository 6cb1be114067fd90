//! The neighbour grid (Alg. 3.1: the neighbourhood search): a uniform grid of cell size h
//! over the domain, rebuilt each step by a counting sort. `sph_grid_count` (clear, count),
//! `sph_scan` (exclusive prefix sum), `sph_grid_scatter`, `sph_grid_sort_cells`
//! (deterministic in-cell order), `sph_grid_live` (the new live count), `sph_reorder`
//! (state A → cell-ordered working copy B).
//!
//! Dead particles (`position.w <= 0`: merged away, fully evaporated; design note §2.11) are
//! dropped here: the count and scatter passes skip them, so the survivors fill slots
//! 0 .. survivors (by cell, then by index within a cell), `sph_grid_live` writes their number as
//! the live count and the per-particle dispatch arguments of the rest of the step, and the
//! reorder gathers only them. The integrate pass writes state A back in this order, so after
//! the step A holds the compacted set (what renderers, snapshots and the exporter read).

use glam::{IVec3, UVec3, Vec3};

use super::buffers::SolverBuffers;
use super::{shader, SimError};
use crate::gpu::pass::{storage_read, storage_rw, uniform};
use crate::gpu::{BoundKernel, GpuContext, ShaderError};
use crate::sim::gpu_types::args;
use crate::sim::setup::SolverParams;
use crate::sim::ParticleBuffers;

/// Most cells the grid may have.
pub const MAX_CELLS: u64 = 64 << 20;

/// The grid's geometry: cells of size h from the domain's lower corner.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NeighbourGrid {
    pub origin: Vec3,
    /// Cell size = support radius h.
    pub h: f32,
    pub dims: UVec3,
    pub cell_count: u32,
}

impl NeighbourGrid {
    /// The grid over the domain (which already has a margin of 2h); fails above
    /// [`MAX_CELLS`] cells.
    pub fn over_domain(p: &SolverParams) -> Result<Self, SimError> {
        let h = p.h as f32;
        let origin = p.domain_min.as_vec3();
        let extent = (p.domain_max - p.domain_min).as_vec3();
        let dims = (extent / h).ceil().as_uvec3().max(UVec3::ONE);
        let cell_count = dims.x as u64 * dims.y as u64 * dims.z as u64;
        if cell_count > MAX_CELLS {
            return Err(SimError::Setup(format!(
                "the neighbour grid would have {cell_count} cells ({}×{}×{}); shrink the scene or \
                 increase simulation.particle_spacing",
                dims.x, dims.y, dims.z
            )));
        }
        Ok(Self {
            origin,
            h,
            dims,
            cell_count: cell_count as u32,
        })
    }

    /// The cell holding `q` (clamped to the grid), as `cell_of` in common/sph_grid.wgsl.
    pub fn cell_of(&self, q: Vec3) -> u32 {
        let c = ((q - self.origin) / self.h)
            .floor()
            .as_ivec3()
            .clamp(IVec3::ZERO, self.dims.as_ivec3() - 1);
        c.x as u32 + self.dims.x * (c.y as u32 + self.dims.y * c.z as u32)
    }
}

/// The passes that rebuild the grid and reorder the particles into it.
pub struct GridPasses {
    clear: BoundKernel,
    count: BoundKernel,
    block_totals: BoundKernel,
    scan_totals: BoundKernel,
    scan_blocks: BoundKernel,
    scatter: BoundKernel,
    sort_cells: BoundKernel,
    live_count: BoundKernel,
    reorder: BoundKernel,
}

impl GridPasses {
    pub fn new(
        ctx: &GpuContext,
        b: &SolverBuffers,
        a: &ParticleBuffers,
    ) -> Result<Self, ShaderError> {
        let count_shader = shader(ctx, "sph_grid_count.wgsl")?;
        let clear = count_shader
            .compute(ctx, "clear", &[uniform("params"), storage_rw("cells")])?
            .bind(ctx, &[("params", &b.params), ("cells", &b.cells)])?;
        let count = count_shader
            .compute(
                ctx,
                "count",
                &[
                    uniform("params"),
                    storage_rw("cells"),
                    storage_read("position"),
                    storage_read("live"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("params", &b.params),
                    ("cells", &b.cells),
                    ("position", &a.position),
                    ("live", &a.live),
                ],
            )?;
        let scan = shader(ctx, "sph_scan.wgsl")?;
        let scan_bindings = [
            uniform("params"),
            storage_rw("data"),
            storage_rw("block_sums"),
        ];
        let scan_buffers = [
            ("params", &b.params),
            ("data", &b.cells),
            ("block_sums", &b.block_sums),
        ];
        let block_totals = scan
            .compute(ctx, "block_totals", &scan_bindings)?
            .bind(ctx, &scan_buffers)?;
        // scan_totals works on the block sums alone.
        let scan_totals = scan
            .compute(
                ctx,
                "scan_totals",
                &[uniform("params"), storage_rw("block_sums")],
            )?
            .bind(ctx, &[("params", &b.params), ("block_sums", &b.block_sums)])?;
        let scan_blocks = scan
            .compute(ctx, "scan_blocks", &scan_bindings)?
            .bind(ctx, &scan_buffers)?;
        // The sorted index lives in the j_d buffer (see SolverBuffers::jd).
        let scatter = shader(ctx, "sph_grid_scatter.wgsl")?
            .compute(
                ctx,
                "scatter",
                &[
                    uniform("params"),
                    storage_rw("cells"),
                    storage_read("position"),
                    storage_rw("sorted_index"),
                    storage_read("live"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("params", &b.params),
                    ("cells", &b.cells),
                    ("position", &a.position),
                    ("sorted_index", &b.jd),
                    ("live", &a.live),
                ],
            )?;
        let sort_cells = shader(ctx, "sph_grid_sort_cells.wgsl")?
            .compute(
                ctx,
                "sort_cells",
                &[
                    uniform("params"),
                    storage_read("cells"),
                    storage_rw("sorted_index"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("params", &b.params),
                    ("cells", &b.cells),
                    ("sorted_index", &b.jd),
                ],
            )?;
        let live_count = shader(ctx, "sph_grid_live.wgsl")?
            .compute(
                ctx,
                "live_count",
                &[
                    uniform("params"),
                    storage_read("cells"),
                    storage_rw("live"),
                    storage_rw("args"),
                    storage_read("state"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("params", &b.params),
                    ("cells", &b.cells),
                    ("live", &a.live),
                    ("args", &b.args),
                    ("state", &b.state),
                ],
            )?;
        let s = &b.sorted;
        let reorder = shader(ctx, "sph_reorder.wgsl")?
            .compute(
                ctx,
                "reorder",
                &[
                    storage_read("sorted_index"),
                    storage_read("a_position"),
                    storage_read("a_velocity"),
                    storage_read("a_concentration"),
                    storage_read("a_temperature"),
                    storage_rw("b_position"),
                    storage_rw("b_velocity"),
                    storage_rw("b_concentration"),
                    storage_rw("b_temperature"),
                    storage_read("live"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("sorted_index", &b.jd),
                    ("a_position", &a.position),
                    ("a_velocity", &a.velocity),
                    ("a_concentration", &a.concentration),
                    ("a_temperature", &a.temperature),
                    ("b_position", &s.position),
                    ("b_velocity", &s.velocity),
                    ("b_concentration", &s.concentration),
                    ("b_temperature", &s.temperature),
                    ("live", &a.live),
                ],
            )?;
        Ok(Self {
            clear,
            count,
            block_totals,
            scan_totals,
            scan_blocks,
            scatter,
            sort_cells,
            live_count,
            reorder,
        })
    }

    /// Records the grid build and the reorder; dispatch sizes come from `indirect` (the
    /// time-step pass's arguments, which `sph_grid_live` updates to the survivors' count).
    pub fn encode(&self, c: &mut wgpu::ComputePass<'_>, indirect: &wgpu::Buffer) {
        self.clear.dispatch_indirect(c, indirect, args::CELLS);
        self.count.dispatch_indirect(c, indirect, args::PARTICLES);
        self.block_totals.dispatch_indirect(c, indirect, args::SCAN);
        self.scan_totals.dispatch_indirect(c, indirect, args::ONE);
        self.scan_blocks.dispatch_indirect(c, indirect, args::SCAN);
        self.scatter.dispatch_indirect(c, indirect, args::PARTICLES);
        self.sort_cells.dispatch_indirect(c, indirect, args::CELLS);
        // Direct: it writes `indirect` (and reads the step flag itself).
        self.live_count.dispatch(c, 1, 1, 1);
        self.reorder.dispatch_indirect(c, indirect, args::PARTICLES);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(min: [f64; 3], max: [f64; 3], h: f64) -> SolverParams {
        let settings = crate::settings::parse_settings(
            "[[fluids]]\nshape = { kind = \"box\", min = [0, 0, 0], max = [0.1, 0.1, 0.1] }\n",
            "grid.toml",
            "grid",
        )
        .unwrap();
        let mut p = SolverParams::from_settings(&settings);
        p.domain_min = min.into();
        p.domain_max = max.into();
        p.h = h;
        p
    }

    #[test]
    fn the_grid_covers_the_domain_in_cells_of_h() {
        // Binary fractions, so that the cell counts are exact.
        let g =
            NeighbourGrid::over_domain(&params([-1.0, 0.0, 0.0], [0.75, 0.5, 0.25], 0.25)).unwrap();
        assert_eq!(g.dims, UVec3::new(7, 2, 1));
        assert_eq!(g.cell_count, 14);
        assert_eq!(g.cell_of(Vec3::new(-1.0, 0.0, 0.0)), 0);
        assert_eq!(g.cell_of(Vec3::new(0.7, 0.3, 0.0)), 6 + 7);
        // Outside: clamped to the nearest cell.
        assert_eq!(g.cell_of(Vec3::new(9.0, -9.0, 9.0)), 6);
        let too_big = NeighbourGrid::over_domain(&params([0.0; 3], [100.0; 3], 0.01));
        assert!(matches!(too_big, Err(SimError::Setup(_))));
    }
}
