//! The phase transitions of ch. 4 (Sec. 4.2.3, 4.4): evaporation and condensation between the
//! air's vapour (ρ_c on the air grid, [`crate::air`]), the liquid particles and the water films
//! held by the rigid surfaces' texels, and the particles that appear, shrink, merge and vanish.
//!
//! - [`model`]: the rate of one surface (Eq. 4.6) and its split into evaporation and
//!   condensation (Eq. 4.10, 4.11), f64; WGSL twin `shaders/common/phase.wgsl`;
//! - [`exchange`]: Alg. 4.2, texels ↔ cells, the f64 reference of the `phase_texel_*` passes;
//! - [`particles`]: evaporation of liquid particles into the cells (Sec. 4.4.3), the f64
//!   reference of the `phase_evap_*` passes;
//! - [`emit`]: particle condensation, films → particles (Sec. 4.4.3), the f64 reference of the
//!   `phase_emit_*` passes;
//! - [`adjust`]: dynamic particle adjustment (Sec. 4.4.4, Eq. 4.12): merging small particles
//!   and redistributing mass between unequal ones;
//! - [`chart`]: the texel atlas's charts, the analytic maps of rigid surfaces onto texels;
//! - [`atlas`]: the texel atlas of a scene's textured boundaries (texels, seeds, footprints,
//!   the texel → rigid neighbourhood);
//! - [`contact`]: the wetting history (texels touched by liquid), the f64 reference of
//!   `phase_texel_contact`;
//! - [`gpu`]: the passes on the GPU;
//! - [`sim`]: [`sim::PhaseSim`], all of it coupled to the solver and the air, one step after
//!   every SPH step.

pub mod adjust;
pub mod atlas;
pub mod chart;
pub mod contact;
pub mod emit;
pub mod exchange;
pub mod gpu;
pub mod model;
pub mod particles;
pub mod sim;

pub use model::PhaseParams;

/// Every constant a `phase_texel_*` / `phase_evap_*` pass may use: the air's (the passes read
/// its grid) and the phase passes' own.
pub fn wgsl_constants() -> Vec<crate::gpu::Constant> {
    let mut all = crate::air::wgsl_constants();
    all.extend_from_slice(gpu::CONSTANTS);
    all
}
