//! The window's surface and the canvas the frame is drawn into before it is copied there.

use std::sync::Arc;

use winit::window::Window;

use super::canvas::{BlitRenderer, Canvas};
use crate::gpu::GpuContext;

pub struct SurfaceState {
    pub window: Arc<Window>,
    pub surface: wgpu::Surface<'static>,
    pub config: wgpu::SurfaceConfiguration,
    pub vsync: bool,
    pub blit: BlitRenderer,
    /// The frame at window size: scene, then panels.
    pub canvas: Canvas,
    /// The scene at `view.render_scale` of the canvas, when below 1.
    pub scaled: Option<Canvas>,
}

pub fn present_mode(vsync: bool, caps: &wgpu::SurfaceCapabilities) -> wgpu::PresentMode {
    if vsync {
        wgpu::PresentMode::AutoVsync
    } else if caps.present_modes.contains(&wgpu::PresentMode::Immediate) {
        wgpu::PresentMode::Immediate
    } else {
        wgpu::PresentMode::AutoNoVsync
    }
}

impl SurfaceState {
    /// The window size in pixels.
    pub fn size(&self) -> (u32, u32) {
        (self.config.width, self.config.height)
    }

    pub fn resize(&mut self, ctx: &GpuContext, width: u32, height: u32) {
        self.config.width = width.max(1);
        self.config.height = height.max(1);
        self.surface.configure(&ctx.device, &self.config);
    }

    /// Follows `view.vsync` and the window size (the canvas is remade at a new size; true
    /// then).
    pub fn follow(&mut self, ctx: &GpuContext, vsync: bool) -> bool {
        if self.vsync != vsync {
            self.vsync = vsync;
            let caps = self.surface.get_capabilities(&ctx.adapter);
            self.config.present_mode = present_mode(vsync, &caps);
            self.surface.configure(&ctx.device, &self.config);
        }
        let size = self.size();
        if self.canvas.size != size {
            self.canvas = self.blit.canvas(ctx, size);
            return true;
        }
        false
    }

    /// The view the scene is drawn into at `render_scale` of the window, and its size.
    pub fn scene_target(
        &mut self,
        ctx: &GpuContext,
        render_scale: f32,
    ) -> (wgpu::TextureView, (u32, u32)) {
        let size = self.size();
        let scale = render_scale.clamp(0.1, 1.0);
        let scene_size = (
            ((size.0 as f32 * scale).round() as u32).max(1),
            ((size.1 as f32 * scale).round() as u32).max(1),
        );
        if scene_size == size {
            self.scaled = None;
        } else if self.scaled.as_ref().is_none_or(|c| c.size != scene_size) {
            self.scaled = Some(self.blit.canvas(ctx, scene_size));
        }
        let view = self.scaled.as_ref().map_or(&self.canvas.view, |c| &c.view);
        (view.clone(), scene_size)
    }

    /// Scales the scene up onto the canvas when it was drawn smaller.
    pub fn upscale(&self, encoder: &mut wgpu::CommandEncoder) {
        if let Some(scaled) = &self.scaled {
            self.blit.upscale(encoder, scaled, &self.canvas.view);
        }
    }

    /// The surface texture to present, or `None` for this frame (reconfigured when outdated).
    pub fn acquire(&mut self, ctx: &GpuContext) -> anyhow::Result<Option<wgpu::SurfaceTexture>> {
        Ok(match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(f)
            | wgpu::CurrentSurfaceTexture::Suboptimal(f) => Some(f),
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface.configure(&ctx.device, &self.config);
                None
            }
            wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => None,
            other => {
                return Err(crate::gpu::GpuError::Runtime(format!(
                    "cannot draw to the window: {other:?}. Update the GPU driver or run with \
                     --headless."
                ))
                .into())
            }
        })
    }

    /// Copies the canvas onto the surface texture `frame`.
    pub fn blit_to(&self, encoder: &mut wgpu::CommandEncoder, frame: &wgpu::SurfaceTexture) {
        let view = frame.texture.create_view(&wgpu::TextureViewDescriptor {
            format: Some(frame.texture.format().add_srgb_suffix()),
            ..Default::default()
        });
        self.blit.draw(encoder, &self.canvas, &view);
    }
}
