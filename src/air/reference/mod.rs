//! The f64 CPU reference of the air step (Alg. 4.1 lines 7–11), one function per GPU pass, so
//! tests compare each pass and the whole step with the GPU on small grids:
//! - [`forces`]: buoyancy, vorticity confinement, boundary and inlet faces;
//! - [`transport`]: advection with the vapour correction, diffusion.
//!
//! The projection is [`crate::air::pressure`].

pub mod forces;
pub mod transport;
