//! GPU plumbing shared by every pass: adapter and device, readback, timing, shader sources.

mod context;
mod readback;
mod timing;

pub use context::{AdapterSummary, GpuContext, GpuError, GpuOptions};
pub use readback::{read_buffer, read_texture_rgba8, ReadbackError};
pub use timing::{GpuTimer, PassTiming};

/// WGSL sources of every pass, compiled in. Keep in sync with the files in `shaders/`
/// (the naga test validates each file there).
pub mod shaders {
    pub const PARTICLES: &str = include_str!("../../shaders/particles.wgsl");
    pub const BOUNDS: &str = include_str!("../../shaders/bounds.wgsl");
}

/// Creates a shader module from WGSL source.
pub fn shader_module(device: &wgpu::Device, label: &str, source: &str) -> wgpu::ShaderModule {
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    })
}
