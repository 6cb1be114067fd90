//! (placeholder: filled by the transport work)

use crate::gpu::Constant;

/// The WGSL files of these passes (registered in `gpu::shaders::TABLES`).
pub const SHADERS: &[(&str, &str)] = &[];

/// Constants of these passes (composed into every `air_*.wgsl` prelude).
pub const CONSTANTS: &[Constant] = &[];
