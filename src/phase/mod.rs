//! The phase transitions of ch. 4 (Sec. 4.2.3, 4.4): water films in textures on rigid
//! surfaces, evaporation and condensation between liquid particles, the air's vapour and the
//! films, and the particles that appear, shrink, merge and vanish.
//!
//! - [`adjust`]: dynamic particle adjustment (Sec. 4.4.4, Eq. 4.12): merging small particles
//!   and redistributing mass between unequal ones;
//! - [`chart`]: the texel atlas's charts, the analytic maps of rigid surfaces onto texels;
//! - [`emit`]: particle condensation, films → particles (Sec. 4.4.3), the f64 reference;
//! - [`gpu`]: the passes on the GPU.

pub mod adjust;
pub mod chart;
pub mod emit;
pub mod gpu;
