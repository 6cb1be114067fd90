//! The air phase of ch. 4 (Sec. 4.1.1, 4.2.2; Alg. 4.1 lines 7–11): an Eulerian MAC grid over
//! the SPH domain carrying face velocities, air temperature T_c and vapour density ρ_c.
//!
//! - [`grid`]: the grid's geometry (cell size a whole multiple of h, aligned with the SPH
//!   neighbour grid), cell and face indexing, cell kinds and domain faces;
//! - [`fields`]: the fields themselves, generic over f32 (GPU layout) and f64 (reference);
//! - [`params`]: the physical and numerical constants of one air step;
//! - [`gpu_types`]: `#[repr(C)]` twins of `shaders/common/air.wgsl` and the air passes' constants;
//! - [`gpu`]: the air step's passes on the GPU;
//! - [`pressure`]: the pressure projection (∇·u = 0): its operator, the f64 reference solve and
//!   the GPU solve;
//! - [`reference`]: the f64 twin of the rest of the air step;
//! - [`heat`]: the f64 reference of the heat exchange air ↔ particles (Eq. 4.7–4.9);
//! - [`sample`]: trilinear sampling of the grid's fields at any point (render, feathers);
//! - [`humidity`]: Eq. 4.4 and 4.5 (vapour pressure, saturation, relative humidity);
//! - [`setup`]: the air grid and its initial state from the settings and the scene.
//! - [`stats`]: what the air is doing, for `run.json` (vapour mass, temperatures, speed).

pub mod fields;
pub mod gpu;
pub mod gpu_types;
pub mod grid;
pub mod heat;
pub mod humidity;
pub mod params;
pub mod pressure;
pub mod reference;
pub mod sample;
pub mod setup;
pub mod sim;
pub mod stats;

pub use fields::AirFields;
pub use grid::{AirGrid, Axis, CellKind, DomainFace, FaceBoundary};
pub use params::{AirInlet, AirParams, InletShape};

/// Every constant an `air_*.wgsl` pass may use: the common ones ([`gpu_types`]) and those of
/// the step, heat and pressure passes (each list owned by its module). Here, in the parent, so
/// that the children depend on it and not on each other.
pub fn wgsl_constants() -> Vec<crate::gpu::Constant> {
    let mut all = gpu_types::COMMON_CONSTANTS.to_vec();
    all.extend_from_slice(gpu::classify::CONSTANTS);
    all.extend_from_slice(gpu::forces::CONSTANTS);
    all.extend_from_slice(gpu::heat::CONSTANTS);
    all.extend_from_slice(gpu::transport::CONSTANTS);
    all.extend_from_slice(gpu::projection::GPU_CONSTANTS);
    all
}
