//! Simulation state on the GPU (dissertation ch. 3). This issue provides the particle buffers
//! that the renderer reads; the SPH solver passes (grid, PCISPH, transport) build on them.

pub mod kernels;
pub mod reference;
pub mod setup;
mod state;

pub use state::{ParticleBuffers, QuantityRange};
