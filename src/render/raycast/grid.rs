//! The sparse perspective grid, built on the GPU every frame (Sec. 5.5.1): particles to view
//! space and the depth range (raycast_prepare), near, far and M_z (raycast_frame), the
//! particle–cell pairs by count, scan and scatter (raycast_grid, raycast_scan), and the list of
//! non-empty cells (raycast_compact with raycast_scan). CPU twin: `cell_box` and the grid of
//! [`super::adaptive::render_adaptive`], `frame_info` in [`super::reference`].

use super::gpu_types::RC_WG;
use crate::gpu::live::dispatch_for;
use crate::gpu::pass::{storage_read, storage_rw, uniform, BoundKernel, Shader};
use crate::gpu::{Constant, GpuContext, LiveArgs, ShaderError};
use crate::sim::gpu_types::SCAN_BLOCK;
use crate::sim::ParticleBuffers;

/// A storage buffer of at least 16 bytes that tests can read back.
pub(super) fn storage(ctx: &GpuContext, label: &str, bytes: u64) -> wgpu::Buffer {
    ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: bytes.max(16),
        usage: wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_DST
            | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    })
}

/// The buffers of the grid, which the later passes read.
pub(super) struct GridBuffers {
    /// The frame's atomics ([`super::gpu_types::FrameCounters`]).
    pub counters: wgpu::Buffer,
    /// [`super::gpu_types::FrameInfo`].
    pub frame: wgpu::Buffer,
    /// Per cell its particle count, then (after the scan and the scatter) its end in `pairs`;
    /// one entry more than cells: the scans end with the total.
    pub cells: wgpu::Buffer,
    pub block_sums: wgpu::Buffer,
    /// Per cell its index among the non-empty cells (the scan of their flags, and the total).
    pub compact: wgpu::Buffer,
    /// Per non-empty cell its dense index.
    pub cell_list: wgpu::Buffer,
    /// Per particle: view-space (x, y, depth) and the quantity mapped to [0, 1]; its volume.
    pub view_particles: wgpu::Buffer,
    pub view_volume: wgpu::Buffer,
    /// Particle–cell pairs sorted by cell.
    pub pairs: wgpu::Buffer,
}

impl GridBuffers {
    /// Room for `cells` cells, `particles` particles and `pairs` pairs.
    pub fn new(ctx: &GpuContext, cells: u64, particles: u64, pairs: u32) -> Self {
        Self {
            counters: storage(ctx, "raycast counters", 32),
            frame: storage(ctx, "raycast frame", 32),
            cells: storage(ctx, "raycast cells", (cells + 1) * 4),
            block_sums: storage(
                ctx,
                "raycast scan blocks",
                (cells + 1).div_ceil(SCAN_BLOCK as u64) * 4,
            ),
            compact: storage(ctx, "raycast compact index", (cells + 1) * 4),
            cell_list: storage(ctx, "raycast cell list", cells * 4),
            view_particles: storage(ctx, "raycast view particles", particles * 16),
            view_volume: storage(ctx, "raycast view volume", particles * 4),
            pairs: storage(ctx, "raycast pairs", pairs as u64 * 4),
        }
    }

    pub fn all(&self) -> [&wgpu::Buffer; 9] {
        [
            &self.counters,
            &self.frame,
            &self.cells,
            &self.block_sums,
            &self.compact,
            &self.cell_list,
            &self.view_particles,
            &self.view_volume,
            &self.pairs,
        ]
    }
}

/// The exclusive prefix sum of common/scan.wgsl over one array of the frame's cells plus one.
struct Scan {
    block_totals: BoundKernel,
    scan_totals: BoundKernel,
    scan_blocks: BoundKernel,
}

impl Scan {
    fn new(
        ctx: &GpuContext,
        shader: &Shader,
        frame: &wgpu::Buffer,
        data: &wgpu::Buffer,
        block_sums: &wgpu::Buffer,
    ) -> Result<Self, ShaderError> {
        let with_data = [
            storage_read("frame"),
            storage_rw("data"),
            storage_rw("block_sums"),
        ];
        let buffers = [("frame", frame), ("data", data), ("block_sums", block_sums)];
        Ok(Self {
            block_totals: shader
                .compute(ctx, "block_totals", &with_data)?
                .bind(ctx, &buffers)?,
            scan_totals: shader
                .compute(
                    ctx,
                    "scan_totals",
                    &[storage_read("frame"), storage_rw("block_sums")],
                )?
                .bind(ctx, &[("frame", frame), ("block_sums", block_sums)])?,
            scan_blocks: shader
                .compute(ctx, "scan_blocks", &with_data)?
                .bind(ctx, &buffers)?,
        })
    }

    /// `blocks` blocks of SCAN_BLOCK entries: enough for the largest grid the buffers hold.
    fn encode(&self, pass: &mut wgpu::ComputePass<'_>, blocks: u32) {
        self.block_totals.dispatch(pass, blocks, 1, 1);
        self.scan_totals.dispatch(pass, 1, 1, 1);
        self.scan_blocks.dispatch(pass, blocks, 1, 1);
    }
}

/// The grid passes of one frame, bound to their buffers.
pub(super) struct GridPass {
    /// Indirect dispatch arguments of the per-particle passes, from the live particle count.
    live: LiveArgs,
    clear: BoundKernel,
    prepare: BoundKernel,
    frame_info: BoundKernel,
    count: BoundKernel,
    cell_scan: Scan,
    scatter: BoundKernel,
    mark: BoundKernel,
    compact_scan: Scan,
    gather: BoundKernel,
}

impl GridPass {
    pub fn new(
        ctx: &GpuContext,
        constants: &[Constant],
        params: &wgpu::Buffer,
        march_params: &wgpu::Buffer,
        particles: &ParticleBuffers,
        fields: &wgpu::Buffer,
        b: &GridBuffers,
    ) -> Result<Self, ShaderError> {
        let prepare = Shader::new(ctx, "raycast_prepare.wgsl", constants)?;
        let frame = Shader::new(ctx, "raycast_frame.wgsl", constants)?;
        let grid = Shader::new(ctx, "raycast_grid.wgsl", constants)?;
        let scan = Shader::new(ctx, "raycast_scan.wgsl", constants)?;
        let compact = Shader::new(ctx, "raycast_compact.wgsl", constants)?;
        let live = &particles.live;
        Ok(Self {
            live: LiveArgs::new(ctx, "raycast live particles", live, RC_WG, 0)?,
            clear: prepare
                .compute(
                    ctx,
                    "clear",
                    &[
                        uniform("params"),
                        storage_rw("counters"),
                        storage_rw("cells"),
                    ],
                )?
                .bind(
                    ctx,
                    &[
                        ("params", params),
                        ("counters", &b.counters),
                        ("cells", &b.cells),
                    ],
                )?,
            prepare: prepare
                .compute(
                    ctx,
                    "prepare",
                    &[
                        uniform("params"),
                        storage_rw("counters"),
                        storage_read("positions"),
                        storage_read("velocities"),
                        storage_read("concentration"),
                        storage_read("temperature"),
                        storage_rw("view_particles"),
                        storage_rw("view_volume"),
                        storage_read("fields"),
                        storage_read("live"),
                    ],
                )?
                .bind(
                    ctx,
                    &[
                        ("params", params),
                        ("counters", &b.counters),
                        ("positions", &particles.position),
                        ("velocities", &particles.velocity),
                        ("concentration", &particles.concentration),
                        ("temperature", &particles.temperature),
                        ("view_particles", &b.view_particles),
                        ("view_volume", &b.view_volume),
                        ("fields", fields),
                        ("live", live),
                    ],
                )?,
            frame_info: frame
                .compute(
                    ctx,
                    "frame_info",
                    &[
                        uniform("params"),
                        storage_rw("counters"),
                        storage_rw("frame"),
                    ],
                )?
                .bind(
                    ctx,
                    &[
                        ("params", params),
                        ("counters", &b.counters),
                        ("frame", &b.frame),
                    ],
                )?,
            count: grid
                .compute(
                    ctx,
                    "count",
                    &[
                        uniform("params"),
                        storage_rw("counters"),
                        storage_read("frame"),
                        storage_rw("cells"),
                        storage_read("view_particles"),
                        storage_read("live"),
                        uniform("march_params"),
                    ],
                )?
                .bind(
                    ctx,
                    &[
                        ("params", params),
                        ("counters", &b.counters),
                        ("frame", &b.frame),
                        ("cells", &b.cells),
                        ("view_particles", &b.view_particles),
                        ("live", live),
                        ("march_params", march_params),
                    ],
                )?,
            cell_scan: Scan::new(ctx, &scan, &b.frame, &b.cells, &b.block_sums)?,
            scatter: grid
                .compute(
                    ctx,
                    "scatter",
                    &[
                        uniform("params"),
                        storage_read("frame"),
                        storage_rw("cells"),
                        storage_read("view_particles"),
                        storage_rw("pairs"),
                        storage_read("live"),
                    ],
                )?
                .bind(
                    ctx,
                    &[
                        ("params", params),
                        ("frame", &b.frame),
                        ("cells", &b.cells),
                        ("view_particles", &b.view_particles),
                        ("pairs", &b.pairs),
                        ("live", live),
                    ],
                )?,
            mark: compact
                .compute(
                    ctx,
                    "mark",
                    &[
                        uniform("params"),
                        storage_read("frame"),
                        storage_read("cells"),
                        storage_rw("compact"),
                    ],
                )?
                .bind(
                    ctx,
                    &[
                        ("params", params),
                        ("frame", &b.frame),
                        ("cells", &b.cells),
                        ("compact", &b.compact),
                    ],
                )?,
            compact_scan: Scan::new(ctx, &scan, &b.frame, &b.compact, &b.block_sums)?,
            gather: compact
                .compute(
                    ctx,
                    "gather",
                    &[
                        uniform("params"),
                        storage_read("frame"),
                        storage_read("cells"),
                        storage_rw("compact"),
                        storage_rw("cell_list"),
                        storage_rw("counters"),
                    ],
                )?
                .bind(
                    ctx,
                    &[
                        ("params", params),
                        ("frame", &b.frame),
                        ("cells", &b.cells),
                        ("compact", &b.compact),
                        ("cell_list", &b.cell_list),
                        ("counters", &b.counters),
                    ],
                )?,
        })
    }

    /// Records the grid of a frame whose dense cell range holds at most `cells` cells. The
    /// per-particle passes run over the live particles (indirect dispatch); the per-cell ones
    /// over every cell the buffers hold plus the total, and read this frame's count from
    /// `frame`.
    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, cells: u32) {
        let [cx, cy, _] = dispatch_for(cells + 1, RC_WG);
        let blocks = (cells + 1).div_ceil(SCAN_BLOCK);
        self.live.encode(pass);
        self.clear.dispatch(pass, cx, cy, 1);
        self.live.dispatch(pass, &self.prepare);
        self.frame_info.dispatch(pass, 1, 1, 1);
        self.live.dispatch(pass, &self.count);
        self.cell_scan.encode(pass, blocks);
        self.live.dispatch(pass, &self.scatter);
        self.mark.dispatch(pass, cx, cy, 1);
        self.compact_scan.encode(pass, blocks);
        self.gather.dispatch(pass, cx, cy, 1);
    }
}
