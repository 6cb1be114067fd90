//! The phase coupling's passes on the GPU (one struct per pass, WGSL in `shaders/phase_*.wgsl`).
//!
//! - [`contact`]: the wetting history (`phase_texel_contact`), twin of
//!   [`crate::phase::contact`];
//! - [`texels`]: Alg. 4.2, texels ↔ cells (`phase_texel_estimate`, `_cell_balance`,
//!   `_update`, `_cell_update`), twin of [`crate::phase::exchange`];
//! - [`particles`]: particle evaporation (`phase_evap_particles`, `phase_evap_cells`), twin of
//!   [`crate::phase::particles`];
//! - [`emit`]: particle condensation, films → particles (`phase_emit_*`), twin of
//!   [`crate::phase::emit`];
//! - [`texel_temperature`]: T_t of every texel from the rigid particles (Eq. 3.12), twin of
//!   [`crate::phase::atlas::TexelAtlas::texel_temperatures`].

pub mod contact;
pub mod emit;
pub mod particles;
pub mod texel_temperature;
pub mod texels;

use crate::gpu::Constant;

/// Threads per workgroup of the per-texel and per-particle phase passes (`PHASE_WG`).
pub const PHASE_WORKGROUP: u32 = 64;

/// Constants of the phase passes (composed into every `phase_*.wgsl` prelude).
pub const CONSTANTS: &[Constant] = &[Constant::u32("PHASE_WG", PHASE_WORKGROUP)];
