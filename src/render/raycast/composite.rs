//! The last step of a volume frame: the ray-cast image (I.rgb, T) composited over what the
//! frame drew before (shaders/raycast_composite.wgsl): out = I + T · dst.

use super::gpu_types;
use crate::gpu::pass::{storage_read, uniform, BindGroups, PassLayout, Shader};
use crate::gpu::{GpuContext, ShaderError};

/// out = C + T · dst, the target's alpha kept: a pass that returns its emitted light C in rgb
/// and its transmittance T in alpha lays itself over what the frame holds. The volume's
/// composite and the air (`render::air`) both blend so.
pub const EMISSION_OVER_TRANSMITTANCE: wgpu::BlendState = wgpu::BlendState {
    color: wgpu::BlendComponent {
        src_factor: wgpu::BlendFactor::One,
        dst_factor: wgpu::BlendFactor::SrcAlpha,
        operation: wgpu::BlendOperation::Add,
    },
    alpha: wgpu::BlendComponent {
        src_factor: wgpu::BlendFactor::Zero,
        dst_factor: wgpu::BlendFactor::One,
        operation: wgpu::BlendOperation::Add,
    },
};

/// The composite pipeline with its explicit layout (one per renderer; the bind group follows
/// the image buffer).
pub(super) struct CompositePipeline {
    layout: PassLayout,
    pipeline: wgpu::RenderPipeline,
}

impl CompositePipeline {
    pub fn new(
        ctx: &GpuContext,
        color_format: wgpu::TextureFormat,
        depth_format: wgpu::TextureFormat,
    ) -> Result<Self, ShaderError> {
        // The composite reads no bundle- or sample-dependent constant: one variant serves all.
        let shader = Shader::new(
            ctx,
            "raycast_composite.wgsl",
            &gpu_types::wgsl_constants(gpu_types::DEFAULT_BUNDLE, gpu_types::DEFAULT_SAMPLES),
        )?;
        let layout = shader.layout(
            ctx,
            &["vs_main", "fs_main"],
            wgpu::ShaderStages::VERTEX_FRAGMENT,
            &[uniform("params"), storage_read("image")],
        )?;
        let pipeline = ctx
            .device
            .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("raycast composite"),
                layout: Some(&layout.pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &shader.module,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[],
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: depth_format,
                    depth_write_enabled: Some(false),
                    depth_compare: Some(wgpu::CompareFunction::Always),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &shader.module,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    // out = I + T · dst.
                    targets: &[Some(wgpu::ColorTargetState {
                        format: color_format,
                        blend: Some(EMISSION_OVER_TRANSMITTANCE),
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            });
        Ok(Self { layout, pipeline })
    }

    /// The bind groups for `image` (of the frame whose parameters are in `params`).
    pub fn bind(
        &self,
        ctx: &GpuContext,
        params: &wgpu::Buffer,
        image: &wgpu::Buffer,
    ) -> Result<BindGroups, ShaderError> {
        self.layout
            .bind_buffers(ctx, &[("params", params), ("image", image)])
    }

    /// Draws the full-screen triangle with `groups`.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>, groups: &BindGroups) {
        pass.set_pipeline(&self.pipeline);
        groups.set_render(pass);
        pass.draw(0..3, 0..1);
    }
}
