//! GPU plumbing shared by every pass: adapter and device, readback, timing, shader sources.

mod context;
pub mod live;
pub mod pass;
mod readback;
pub mod shaders;
mod timing;

pub use context::{AdapterListing, AdapterSummary, GpuContext, GpuError, GpuOptions};
pub use live::LiveArgs;
pub use pass::{BindGroups, Binding, BindingKind, BoundKernel, ComputeKernel, PassLayout, Shader};
pub use readback::{read_buffer, read_buffers, read_texture_rgba8, AsyncReadback, ReadbackError};
pub use shaders::{Constant, ShaderError};
pub use timing::{GpuTimer, PassTiming};

/// Creates a shader module from WGSL source.
pub fn shader_module(device: &wgpu::Device, label: &str, source: &str) -> wgpu::ShaderModule {
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    })
}
