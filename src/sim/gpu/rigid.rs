//! Dynamic solid temperatures (design note §2.3; Eq. 3.20): `sph_rigid_rates` (dT_k/dt of every
//! dynamic boundary particle from the fluid and the other boundary particles, antisymmetric
//! with the fluid's wall term in `sph_forces`) and `sph_rigid_commit` (explicit Euler at the SPH
//! Δt). Both follow `args::RIGID`, which the time-step pass zeroes on a skipped step and without
//! a dynamic solid. The CPU twin is in `sim::reference`.

use super::buffers::SolverBuffers;
use super::shader;
use crate::gpu::pass::{storage_read, storage_rw, uniform};
use crate::gpu::{BoundKernel, GpuContext, ShaderError};
use crate::sim::gpu_types::args;

pub struct RigidHeatPasses {
    rates: BoundKernel,
    commit: BoundKernel,
}

impl RigidHeatPasses {
    pub fn new(ctx: &GpuContext, b: &SolverBuffers) -> Result<Self, ShaderError> {
        let s = &b.sorted;
        let bd = &b.boundary;
        let rates = shader(ctx, "sph_rigid_rates.wgsl")?
            .compute(
                ctx,
                "rigid_rates",
                &[
                    uniform("params"),
                    storage_read("state"),
                    storage_read("cells"),
                    storage_read("boundary_cells"),
                    storage_read("boundary"),
                    storage_read("position"),
                    storage_read("velocity"),
                    storage_read("fields"),
                    storage_read("temperature"),
                    storage_read("boundary_volume"),
                    storage_read("boundary_thermal"),
                    storage_read("boundary_rigid"),
                    storage_rw("rate"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("params", &b.params),
                    ("state", &b.state),
                    ("cells", &b.cells),
                    ("boundary_cells", &bd.cells),
                    ("boundary", &bd.packed),
                    ("position", &s.position),
                    ("velocity", &s.velocity),
                    ("fields", &b.fields),
                    ("temperature", &s.temperature),
                    ("boundary_volume", &bd.volume),
                    ("boundary_thermal", &bd.thermal),
                    ("boundary_rigid", &bd.rigid),
                    ("rate", &bd.rate),
                ],
            )?;
        let commit = shader(ctx, "sph_rigid_commit.wgsl")?
            .compute(
                ctx,
                "rigid_commit",
                &[
                    uniform("params"),
                    storage_read("state"),
                    storage_read("boundary_rigid"),
                    storage_read("rate"),
                    storage_rw("boundary_thermal"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("params", &b.params),
                    ("state", &b.state),
                    ("boundary_rigid", &bd.rigid),
                    ("rate", &bd.rate),
                    ("boundary_thermal", &bd.thermal),
                ],
            )?;
        Ok(Self { rates, commit })
    }

    /// After the forces pass (which read the start-of-step T_k) and before the integration.
    pub fn encode(&self, c: &mut wgpu::ComputePass<'_>, indirect: &wgpu::Buffer) {
        self.rates.dispatch_indirect(c, indirect, args::RIGID);
        self.commit.dispatch_indirect(c, indirect, args::RIGID);
    }
}
