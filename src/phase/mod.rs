//! The phase transitions of ch. 4 (Sec. 4.2.3, 4.4): water films in textures on rigid
//! surfaces, evaporation and condensation between liquid particles, the air's vapour and the
//! films, and the particles that appear, shrink, merge and vanish.
//!
//! - [`chart`]: the texel atlas's charts, the analytic maps of rigid surfaces onto texels;
//! - [`emit`]: particle condensation, films → particles (Sec. 4.4.3), the f64 reference.

pub mod chart;
pub mod emit;
