//! `#[repr(C)]` twins of the stream feather structs in shaders/common/feathers.wgsl and
//! shaders/feathers_trace.wgsl (keep in sync; tests/shaders.rs checks sizes and offsets). The
//! draw's parameters are the renderer's (`render::feathers::DrawParams`).

use bytemuck::{Pod, Zeroable};

/// One traced point (`StreamVertex` in common/feathers.wgsl).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct StreamVertex {
    pub position: [f32; 3],
    /// Transported concentration c of the traced flux.
    pub concentration: f32,
    /// Transport velocity v of the traced flux.
    pub velocity: [f32; 3],
    /// Integration time since the seed (s).
    pub time: f32,
    /// j_a and j_d at the point.
    pub advective: [f32; 3],
    pub _pad0: f32,
    pub diffusive: [f32; 3],
    pub _pad1: f32,
}

/// `TraceParams` in feathers_trace.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct TraceParams {
    pub seed_center: [f32; 3],
    pub seed_count: u32,
    /// The plane's first axis times its width, and the second times its height.
    pub seed_u: [f32; 3],
    pub resolution_x: u32,
    pub seed_v: [f32; 3],
    pub resolution_y: u32,
    pub step: f32,
    pub steps: u32,
    /// `FLUX_*` of common/feathers.wgsl ([`super::decompose::FluxKind`] in order).
    pub kind: u32,
    pub max_diffusive_speed: f32,
    pub stagnation_speed: f32,
    pub min_coverage: f32,
    pub _pad0: f32,
    pub _pad1: f32,
}

/// Threads per workgroup of the trace passes.
pub const FEATHER_WG: u32 = 64;
