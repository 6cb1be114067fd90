//! The panels drawn over a rendered frame: egui tessellated and painted by egui-wgpu into the
//! same canvas the scene went to (window and headless `--ui` alike).

use crate::gpu::GpuContext;

pub struct UiOverlay {
    renderer: egui_wgpu::Renderer,
}

impl UiOverlay {
    /// For targets of `format` (egui-wgpu picks its sRGB-aware shader from it).
    pub fn new(ctx: &GpuContext, format: wgpu::TextureFormat) -> Self {
        Self {
            renderer: egui_wgpu::Renderer::new(&ctx.device, format, Default::default()),
        }
    }

    /// Records egui's output `full` over `view` (of `size` pixels); returns command buffers
    /// egui needs submitted before `encoder`.
    pub fn draw(
        &mut self,
        ctx: &GpuContext,
        egui_ctx: &egui::Context,
        encoder: &mut wgpu::CommandEncoder,
        view: &wgpu::TextureView,
        size: (u32, u32),
        mut full: egui::FullOutput,
    ) -> Vec<wgpu::CommandBuffer> {
        let prims = egui_ctx.tessellate(std::mem::take(&mut full.shapes), full.pixels_per_point);
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: [size.0, size.1],
            pixels_per_point: full.pixels_per_point,
        };
        for (id, deltas) in &full.textures_delta.set {
            for delta in deltas {
                self.renderer
                    .update_texture(&ctx.device, &ctx.queue, *id, delta);
            }
        }
        let extra = self
            .renderer
            .update_buffers(&ctx.device, &ctx.queue, encoder, &prims, &screen);
        {
            let mut pass = encoder
                .begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("egui"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view,
                        depth_slice: None,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Load,
                            store: wgpu::StoreOp::Store,
                        },
                    })],
                    depth_stencil_attachment: None,
                    timestamp_writes: None,
                    occlusion_query_set: None,
                    multiview_mask: None,
                })
                .forget_lifetime();
            self.renderer.render(&mut pass, &prims, &screen);
        }
        for id in &full.textures_delta.free {
            self.renderer.free_texture(id);
        }
        // Applied above; egui checks (in debug builds) that no delta is dropped unhandled.
        full.textures_delta.clear();
        extra
    }
}
