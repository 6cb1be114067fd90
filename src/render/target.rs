//! Offscreen render target for headless output and tests.

use crate::gpu::{read_texture_rgba8, GpuContext, ReadbackError};

/// sRGB so that shaders write linear light and the PNG holds sRGB bytes, as on a window surface.
pub const OFFSCREEN_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

pub struct OffscreenTarget {
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
    pub size: (u32, u32),
}

impl OffscreenTarget {
    pub fn new(ctx: &GpuContext, width: u32, height: u32) -> Self {
        let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("offscreen target"),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: OFFSCREEN_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&Default::default());
        Self {
            texture,
            view,
            size: (width, height),
        }
    }

    /// The rendered image (blocks until the GPU is done).
    pub fn read(&self, ctx: &GpuContext) -> Result<image::RgbaImage, ReadbackError> {
        let bytes = read_texture_rgba8(ctx, &self.texture)?;
        Ok(image::RgbaImage::from_raw(self.size.0, self.size.1, bytes)
            .expect("readback has width*height*4 bytes"))
    }
}
