//! The phase coupling's passes on the GPU (one struct per pass, WGSL in `shaders/phase_*.wgsl`).
//!
//! - [`emit`]: particle condensation, films → particles (`phase_emit_*`), twin of
//!   [`crate::phase::emit`].

pub mod emit;
