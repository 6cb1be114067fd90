//! Evaporation and condensation (ch. 4 Sec. 4.4): the coupling of the water's phases between
//! the air's vapour (ρ_c on the air grid, [`crate::air`]), the liquid particles and the water
//! held by the rigid surfaces' texels.
//!
//! - [`model`]: the rate of one surface (Eq. 4.6) and its split into evaporation and
//!   condensation (Eq. 4.10, 4.11), f64; WGSL twin `shaders/common/phase.wgsl`;
//! - [`exchange`]: Alg. 4.2, texels ↔ cells, the f64 reference of the `phase_texel_*` passes;
//! - [`particles`]: evaporation of liquid particles into the cells (Sec. 4.4.3), the f64
//!   reference of the `phase_evap_*` passes;
//! - [`gpu`]: those passes on the GPU.

pub mod exchange;
pub mod gpu;
pub mod model;
pub mod particles;

pub use model::PhaseParams;

/// Every constant a `phase_*.wgsl` pass may use: the air's (the passes read its grid) and the
/// phase passes' own.
pub fn wgsl_constants() -> Vec<crate::gpu::Constant> {
    let mut all = crate::air::wgsl_constants();
    all.extend_from_slice(gpu::CONSTANTS);
    all
}
