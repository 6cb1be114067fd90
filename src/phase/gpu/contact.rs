//! The wetting history on the GPU (Sec. 4.2.3, 4.4.3; design note §2.10):
//! `shaders/phase_texel_contact.wgsl`, one thread per texel gathering the liquid particles of
//! the 27 SPH cells around it; the twin is [`crate::phase::contact::contact_step`] (f64).

use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

use crate::gpu::pass::{storage_read, storage_rw, uniform};
use crate::gpu::{BoundKernel, GpuContext, Shader, ShaderError};
use crate::sim::gpu::CouplingSources;
use crate::sim::gpu_types::{WGSL_CONSTANTS, WORKGROUP};

/// Kept in sync with `ContactParams` in `shaders/phase_texel_contact.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct ContactParamsGpu {
    pub texel_count: u32,
    /// A liquid particle closer than this touches the texel [m].
    pub radius: f32,
    /// Seconds a touched texel stays wetted.
    pub wetting_time: f32,
    pub _pad0: u32,
}

/// The pass, bound to one solver's sorted particles and one atlas's texels.
pub struct TexelContactPass {
    kernel: BoundKernel,
    params: wgpu::Buffer,
    groups: [u32; 3],
    texel_count: u32,
    radius: f32,
}

/// The texel buffers the contact pass reads and writes.
pub struct ContactTexels<'a> {
    /// `vec4<f32>` (x, y, z, A_t) per texel.
    pub position: &'a wgpu::Buffer,
    /// `f32` time of the last liquid contact [s], updated in place.
    pub last_contact: &'a wgpu::Buffer,
    /// `u32` 1 = wetted, written.
    pub wetted: &'a wgpu::Buffer,
    pub texel_count: u32,
}

impl TexelContactPass {
    /// Contact within `radius` of a texel; a contact wets it for `wetting_time` seconds.
    pub fn new(
        ctx: &GpuContext,
        sources: &CouplingSources<'_>,
        texels: &ContactTexels<'_>,
        radius: f32,
        wetting_time: f32,
    ) -> Result<Self, ShaderError> {
        let params = ctx
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("texel contact params"),
                contents: bytemuck::bytes_of(&ContactParamsGpu {
                    texel_count: texels.texel_count,
                    radius,
                    wetting_time,
                    _pad0: 0,
                }),
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            });
        let kernel = Shader::new(ctx, "phase_texel_contact.wgsl", WGSL_CONSTANTS)?
            .compute(
                ctx,
                "texel_contact_main",
                &[
                    uniform("params"),
                    uniform("contact"),
                    storage_read("state"),
                    storage_read("texel_position"),
                    storage_read("cells"),
                    storage_read("sorted_position"),
                    storage_rw("texel_contact"),
                    storage_rw("texel_wetted"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("params", sources.params),
                    ("contact", &params),
                    ("state", sources.state),
                    ("texel_position", texels.position),
                    ("cells", sources.cells),
                    ("sorted_position", sources.sorted_position),
                    ("texel_contact", texels.last_contact),
                    ("texel_wetted", texels.wetted),
                ],
            )?;
        Ok(Self {
            kernel,
            params,
            groups: crate::gpu::live::dispatch_for(texels.texel_count, WORKGROUP),
            texel_count: texels.texel_count,
            radius,
        })
    }

    /// A live edit of the wetting time (from the next recorded step on).
    pub fn set_wetting_time(&self, ctx: &GpuContext, wetting_time: f32) {
        let p = ContactParamsGpu {
            texel_count: self.texel_count,
            radius: self.radius,
            wetting_time,
            _pad0: 0,
        };
        ctx.queue
            .write_buffer(&self.params, 0, bytemuck::bytes_of(&p));
    }

    /// Records the pass into `pass` (nothing without texels).
    pub fn record(&self, pass: &mut wgpu::ComputePass<'_>) {
        if self.texel_count > 0 {
            let [x, y, z] = self.groups;
            self.kernel.dispatch(pass, x, y, z);
        }
    }
}
