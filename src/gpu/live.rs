//! A live element count on the GPU and the indirect arguments that follow it
//! (shaders/live_args.wgsl): the per-particle dispatches and the particle draw read the count
//! from a buffer, so a GPU pass can change it (particles that appear or vanish, ch. 4) without
//! a CPU round trip.

use super::pass::{storage_read, storage_rw, uniform, BoundKernel, Shader};
use super::shaders::{Constant, ShaderError};
use super::GpuContext;

/// Most workgroups per dispatch dimension (WebGPU's limit); larger dispatches split into rows.
pub const MAX_GROUPS_PER_DIMENSION: u32 = 65_535;

/// The prelude of live_args.wgsl.
pub const WGSL_CONSTANTS: &[Constant] = &[Constant::u32(
    "MAX_GROUPS_PER_DIMENSION",
    MAX_GROUPS_PER_DIMENSION,
)];

/// Parameters of one argument block (`LiveArgsParams` in live_args.wgsl).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct LiveArgsParams {
    pub workgroup: u32,
    pub vertices: u32,
    pub dispatch_offset: u32,
    pub draw_offset: u32,
}

/// The (x, y, z) workgroups of a dispatch over `n` elements at `workgroup` threads each,
/// split into rows of at most [`MAX_GROUPS_PER_DIMENSION`] (CPU twin of live_args.wgsl).
pub fn dispatch_for(n: u32, workgroup: u32) -> [u32; 3] {
    let groups = n.div_ceil(workgroup);
    if groups == 0 {
        [0, 0, 1]
    } else if groups <= MAX_GROUPS_PER_DIMENSION {
        [groups, 1, 1]
    } else {
        [
            MAX_GROUPS_PER_DIMENSION,
            groups.div_ceil(MAX_GROUPS_PER_DIMENSION),
            1,
        ]
    }
}

/// The draw arguments (vertices, instances, first vertex, first instance) of one instance of
/// `vertices` vertices per element.
pub fn draw_for(n: u32, vertices: u32) -> [u32; 4] {
    [vertices, n, 0, 0]
}

/// Indirect arguments written from a live count: a dispatch for `workgroup`-thread
/// workgroups at byte [`LiveArgs::DISPATCH_OFFSET`] and a draw of `vertices` vertices per
/// element at [`LiveArgs::DRAW_OFFSET`].
pub struct LiveArgs {
    pub args: wgpu::Buffer,
    write: BoundKernel,
}

impl LiveArgs {
    pub const DISPATCH_OFFSET: u64 = 0;
    pub const DRAW_OFFSET: u64 = 16;

    /// Arguments that follow the count in the first word of `count`.
    pub fn new(
        ctx: &GpuContext,
        label: &str,
        count: &wgpu::Buffer,
        workgroup: u32,
        vertices: u32,
    ) -> Result<Self, ShaderError> {
        let shader = Shader::new(ctx, "live_args.wgsl", WGSL_CONSTANTS)?;
        let kernel = shader.compute(
            ctx,
            "write_args",
            &[
                uniform("live_args"),
                storage_read("live"),
                storage_rw("args"),
            ],
        )?;
        let params = LiveArgsParams {
            workgroup: workgroup.max(1),
            vertices,
            dispatch_offset: (Self::DISPATCH_OFFSET / 4) as u32,
            draw_offset: (Self::DRAW_OFFSET / 4) as u32,
        };
        let params_buf = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: std::mem::size_of::<LiveArgsParams>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        ctx.queue
            .write_buffer(&params_buf, 0, bytemuck::bytes_of(&params));
        let args = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: 32,
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::INDIRECT
                | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let write = kernel.bind(
            ctx,
            &[("live_args", &params_buf), ("live", count), ("args", &args)],
        )?;
        Ok(Self { args, write })
    }

    /// Records the pass that writes the arguments from the current count.
    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>) {
        self.write.dispatch(pass, 1, 1, 1);
    }

    /// Dispatches `kernel` over the live elements (after [`Self::encode`]).
    pub fn dispatch(&self, pass: &mut wgpu::ComputePass<'_>, kernel: &BoundKernel) {
        kernel.dispatch_indirect(pass, &self.args, Self::DISPATCH_OFFSET);
    }

    /// Draws one instance per live element (after [`Self::encode`]).
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>) {
        pass.draw_indirect(&self.args, Self::DRAW_OFFSET);
    }
}
