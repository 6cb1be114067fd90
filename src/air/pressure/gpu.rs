//! stub
use crate::gpu::Constant;
pub const SHADERS: &[(&str, &str)] = &[];
pub const GPU_CONSTANTS: &[Constant] = &[];
pub struct Projection;
pub struct ProjectionOptions;
pub struct GpuPressureReport;
