//! The phase passes on the GPU (ch. 4), twins of the f64 code in [`crate::phase`].
//!
//! - [`texel_temperature`]: T_t of every texel from the rigid particles (Eq. 3.12).

pub mod texel_temperature;

/// Constants of the `phase_*.wgsl` passes (composed into their prelude).
pub fn wgsl_constants() -> Vec<crate::gpu::Constant> {
    texel_temperature::CONSTANTS.to_vec()
}
