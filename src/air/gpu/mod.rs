//! The air step on the GPU (Alg. 4.1 lines 7–10), one struct per pass, each with its WGSL file
//! in `shaders/air_*.wgsl`, and the buffers they share:
//! - [`buffers`]: [`AirBuffers`], the grid's state on the GPU;
//! - [`classify`]: cell kinds from the SPH particles and rigid bodies (line 7);
//! - [`forces`]: buoyancy (Eq. 4.3), vorticity confinement, boundary and inlet faces (line 8);
//! - [`heat`]: heat exchange air ↔ liquid particles (Eq. 4.7–4.9, Alg. 4.1 line 13);
//! - [`step`]: Δτ and the dispatch arguments from the SPH step (skipped steps skip the air);
//! - [`transport`]: semi-Lagrangian advection with the vapour correction, diffusion (lines 9–10).
//!
//! - [`projection`]: the pressure projection (line 11) on the GPU: MG-preconditioned CG with a
//!   GPU-side stop (operator and f64 twin: [`crate::air::pressure`]).

pub mod buffers;
pub mod classify;
pub mod forces;
pub mod heat;
pub mod projection;
pub mod step;
pub mod transport;

pub use buffers::AirBuffers;
