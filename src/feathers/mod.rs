//! Stream feathers (dissertation ch. 6): advective and diffusive concentration fluxes of the SPH
//! fluid at any position, their decompositions into a transported concentration and a
//! transport velocity, and streamlines traced through them.
//!
//! - [`flux`]: j_a with corrected SPH (Eq. 6.12), j_d at particles (Eq. 6.13) interpolated with
//!   corrected SPH (Eq. 6.14);
//! - [`decompose`]: mean diffusive velocity (Einstein, Eq. 6.6, bounded by v_d^max), maximum
//!   velocity decomposition (Eq. 6.7), unified mean ("total", Eq. 6.8) and unified maximum
//!   velocity fluxes (Eq. 6.9–6.11);
//! - [`trace`]: RK4 streamlines with a fixed step and duration (the CPU reference of the GPU
//!   tracer);
//! - [`gpu`]: the GPU tracer, all seeds in parallel through the solver's neighbour grid
//!   (shaders/feathers_trace.wgsl); the tubes, arrows and barbs are drawn by
//!   `render::feathers` (shaders/feathers_draw.wgsl).

pub mod barbs;
pub mod decompose;
pub mod flux;
pub mod gpu;
pub mod gpu_types;
pub mod trace;
