//! The SPH simulation (dissertation ch. 3): particle buffers that the renderer reads, the GPU
//! solver ([`gpu`]), its CPU reference ([`reference`]) and the set-up both start from.

pub mod estimate;
pub mod gpu;
pub mod gpu_types;
pub mod kernels;
pub mod neighbours;
pub mod reference;
pub mod setup;
pub mod snapshot;
mod state;

pub use gpu::guard;
pub use snapshot::Snapshot;
pub use state::{still_fields, surface_flags, ParticleBuffers, QuantityRange};
