//! The window draws every frame into a canvas texture of its size, exactly as headless output
//! draws into its offscreen target, and then copies the canvas onto the surface. Screenshots
//! and recordings read the canvas (asynchronously), so they hold what the window shows.

use crate::gpu::pass::{sampler, texture_2d};
use crate::gpu::{BindGroups, GpuContext, PassLayout, Shader, ShaderError};
use crate::render::OFFSCREEN_FORMAT;

pub struct Canvas {
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
    pub size: (u32, u32),
    bind_groups: BindGroups,
}

/// Copies the canvas onto the surface, and scales a smaller scene image up into the canvas
/// (`shaders/blit.wgsl`).
pub struct BlitRenderer {
    pipeline: wgpu::RenderPipeline,
    upscale: wgpu::RenderPipeline,
    layout: PassLayout,
    sampler: wgpu::Sampler,
}

/// The blit shader's bindings (checked against `shaders/blit.wgsl` when the pipeline is made).
const SOURCE: &str = "source";
const SAMPLER: &str = "linear_sampler";

impl BlitRenderer {
    /// For a surface viewed as `surface_format`.
    pub fn new(ctx: &GpuContext, surface_format: wgpu::TextureFormat) -> Result<Self, ShaderError> {
        let shader = Shader::new(ctx, "blit.wgsl", &[])?;
        let layout = shader.layout(
            ctx,
            &["vs_main", "fs_main", "fs_upscale"],
            wgpu::ShaderStages::VERTEX_FRAGMENT,
            &[texture_2d(SOURCE), sampler(SAMPLER)],
        )?;
        let module = &shader.module;
        let make = |entry: &str, format: wgpu::TextureFormat| {
            ctx.device
                .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                    label: Some("blit"),
                    layout: Some(&layout.pipeline_layout),
                    vertex: wgpu::VertexState {
                        module,
                        entry_point: Some("vs_main"),
                        compilation_options: Default::default(),
                        buffers: &[],
                    },
                    primitive: Default::default(),
                    depth_stencil: None,
                    multisample: Default::default(),
                    fragment: Some(wgpu::FragmentState {
                        module,
                        entry_point: Some(entry),
                        compilation_options: Default::default(),
                        targets: &[Some(format.into())],
                    }),
                    multiview_mask: None,
                    cache: None,
                })
        };
        let pipeline = make("fs_main", surface_format);
        let upscale = make("fs_upscale", OFFSCREEN_FORMAT);
        let sampler = ctx.device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("upscale"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        Ok(Self {
            pipeline,
            upscale,
            layout,
            sampler,
        })
    }

    /// A canvas of `size` pixels (in the offscreen format, readable and copyable).
    pub fn canvas(&self, ctx: &GpuContext, size: (u32, u32)) -> Canvas {
        let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("window canvas"),
            size: wgpu::Extent3d {
                width: size.0.max(1),
                height: size.1.max(1),
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: OFFSCREEN_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&Default::default());
        let bind_groups = self
            .layout
            .bind_groups(
                ctx,
                &[
                    (SOURCE, wgpu::BindingResource::TextureView(&view)),
                    (SAMPLER, wgpu::BindingResource::Sampler(&self.sampler)),
                ],
            )
            // Both names are constants, checked against the shader in `new`.
            .expect("the blit bindings were checked when the pipeline was made");
        Canvas {
            texture,
            view,
            size,
            bind_groups,
        }
    }

    /// Records the copy of `canvas` onto `target` (the surface).
    pub fn draw(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        canvas: &Canvas,
        target: &wgpu::TextureView,
    ) {
        self.pass(encoder, &self.pipeline, canvas, target);
    }

    /// Records `scene` (smaller) scaled up bilinearly over all of `target` (the canvas).
    pub fn upscale(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Canvas,
        target: &wgpu::TextureView,
    ) {
        self.pass(encoder, &self.upscale, scene, target);
    }

    fn pass(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        pipeline: &wgpu::RenderPipeline,
        source: &Canvas,
        target: &wgpu::TextureView,
    ) {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("blit"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(pipeline);
        source.bind_groups.set_render(&mut pass);
        pass.draw(0..3, 0..1);
    }
}
