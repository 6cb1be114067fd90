//! The phase transitions of ch. 4 (Sec. 4.2.3, 4.4): water films in textures on rigid
//! surfaces, evaporation and condensation between liquid particles, the air's vapour and the
//! films, and the particles that appear, shrink, merge and vanish.
//!
//! - [`chart`]: the texel atlas's charts, the analytic maps of rigid surfaces onto texels.
//! - [`atlas`]: the texel atlas of a scene's textured boundaries (texels, seeds, footprints,
//!   the texel → rigid neighbourhood).
//! - [`gpu`]: the phase passes on the GPU (texel temperature).

pub mod atlas;
pub mod chart;
pub mod gpu;
