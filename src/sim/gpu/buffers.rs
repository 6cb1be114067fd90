//! The solver's own GPU buffers (the particle state A is [`crate::sim::ParticleBuffers`]).
//! Per-particle buffers are sized for the capacity, once.

use super::boundary::{BoundaryBuffers, SortedBoundary};
use super::storage_buffer;
use crate::gpu::live::dispatch_for;
use crate::gpu::GpuContext;
use crate::sim::gpu_types::{args, ReduceGpu, SimParams, StepState, WORKGROUP};

/// The cell-ordered working copy of the particle state (state B): the state at the start of
/// the step, gathered into cell order by the reorder pass, that every neighbour sum reads.
pub struct SortedState {
    /// `vec4<f32>`: position, mass weight.
    pub position: wgpu::Buffer,
    /// `vec4<f32>`: velocity, material index bits.
    pub velocity: wgpu::Buffer,
    /// `f32`.
    pub concentration: wgpu::Buffer,
    /// `f32`.
    pub temperature: wgpu::Buffer,
}

pub struct SolverBuffers {
    /// [`SimParams`] (uniform): grid, constants, materials, body forces.
    pub params: wgpu::Buffer,
    /// [`StepState`]: time, Δt, PCISPH progress, failure. Written by the time-step and PCISPH
    /// control passes (and by the CPU: targets, recorded iterations), read back once per batch.
    pub state: wgpu::Buffer,
    /// [`ReduceGpu`]: the step's atomic maxima (speed, acceleration, error), clamp count and
    /// blow-up code.
    pub reduce: wgpu::Buffer,
    /// Indirect dispatch arguments of the step's passes (byte offsets in [`args`]), written by
    /// the time-step pass from the live count and zeroed by the control pass on convergence.
    pub args: wgpu::Buffer,
    /// One PCISPH error sum per workgroup of the predict dispatch (room for the capacity).
    pub partials: wgpu::Buffer,
    /// cells[c]: the particle count of cell c, then its first slot, then the end of cell c in
    /// the sorted order (what the neighbour loops read).
    pub cells: wgpu::Buffer,
    /// Block totals, then block offsets, of the prefix scan over `cells`.
    pub block_sums: wgpu::Buffer,
    pub boundary: BoundaryBuffers,
    pub sorted: SortedState,
    /// (ρ, p, q = φ/d, A) per particle, cell order.
    pub fields: wgpu::Buffer,
    /// j_d per particle, packed (common/sph.wgsl `encode_flux`). From the scatter to the
    /// reorder it holds the grid's sorted index instead: j_d is only written later in the step
    /// (4 bytes per particle saved).
    pub jd: wgpu::Buffer,
}

/// Entries of the PCISPH partial-sum buffer for up to `capacity` particles.
pub fn partial_capacity(capacity: u32) -> u32 {
    let [x, y, _] = dispatch_for(capacity, WORKGROUP);
    (x * y).max(1)
}

impl SolverBuffers {
    /// Allocates the buffers for `capacity` particles and uploads the parameters, the initial
    /// step state and reductions, and the boundary.
    pub fn new(
        ctx: &GpuContext,
        params: &SimParams,
        capacity: u32,
        boundary: &SortedBoundary,
        state: &StepState,
        reduce: &ReduceGpu,
    ) -> Self {
        let none = wgpu::BufferUsages::empty();
        let buffer = |label: &str, bytes: u64| storage_buffer(ctx, label, bytes, none);
        let cap = capacity as u64;
        let params_buf = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("sph params"),
            size: std::mem::size_of::<SimParams>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        ctx.queue
            .write_buffer(&params_buf, 0, bytemuck::bytes_of(params));
        let state_buf = buffer("sph step state", std::mem::size_of::<StepState>() as u64);
        ctx.queue
            .write_buffer(&state_buf, 0, bytemuck::bytes_of(state));
        let reduce_buf = buffer("sph reduce", std::mem::size_of::<ReduceGpu>() as u64);
        ctx.queue
            .write_buffer(&reduce_buf, 0, bytemuck::bytes_of(reduce));
        let cells = params.cell_count as u64 * 4;
        Self {
            params: params_buf,
            state: state_buf,
            reduce: reduce_buf,
            args: storage_buffer(
                ctx,
                "sph indirect args",
                args::BYTES,
                wgpu::BufferUsages::INDIRECT,
            ),
            partials: buffer("sph partial sums", partial_capacity(capacity) as u64 * 4),
            cells: buffer("sph cells", cells),
            block_sums: buffer("sph scan block sums", params.scan_blocks as u64 * 4),
            boundary: boundary.upload(ctx),
            sorted: SortedState {
                position: buffer("sph sorted position", cap * 16),
                velocity: buffer("sph sorted velocity", cap * 16),
                concentration: buffer("sph sorted concentration", cap * 4),
                temperature: buffer("sph sorted temperature", cap * 4),
            },
            fields: buffer("sph fields", cap * 16),
            jd: buffer("sph jd", cap * 8),
        }
    }

    /// Bytes of all these buffers.
    pub fn bytes(&self) -> u64 {
        let b = &self.boundary;
        let s = &self.sorted;
        [
            &self.params,
            &self.state,
            &self.reduce,
            &self.args,
            &self.partials,
            &self.cells,
            &self.block_sums,
            &b.packed,
            &b.volume,
            &b.cells,
            &b.thermal,
            &s.position,
            &s.velocity,
            &s.concentration,
            &s.temperature,
            &self.fields,
            &self.jd,
        ]
        .iter()
        .map(|b| b.size())
        .sum()
    }

    /// Bytes of the grid: fluid and boundary cells and the scan's block sums.
    pub fn grid_bytes(&self) -> u64 {
        self.cells.size() + self.boundary.cells.size() + self.block_sums.size()
    }
}
