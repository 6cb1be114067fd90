//! Non-pressure forces and transport (Alg. 3.1, lines 8–12): gravity and body forces,
//! viscosity (Eq. 3.15), surface tension and adhesion (Eq. 3.16, Akinci et al. 2013), the
//! predicted velocity v* (Eq. 3.13), concentration and heat rates (Eq. 3.19, 3.20) and the
//! diffusive flux j_d (Eq. 6.13): sph_forces.wgsl.

use super::buffers::SolverBuffers;
use super::shader;
use crate::gpu::pass::{storage_read, storage_rw, uniform};
use crate::gpu::{BoundKernel, GpuContext, ShaderError};
use crate::sim::gpu_types::args;
use crate::sim::ParticleBuffers;

pub struct ForcesPass {
    forces: BoundKernel,
}

impl ForcesPass {
    pub fn new(
        ctx: &GpuContext,
        b: &SolverBuffers,
        a: &ParticleBuffers,
    ) -> Result<Self, ShaderError> {
        let s = &b.sorted;
        let forces = shader(ctx, "sph_forces.wgsl")?
            .compute(
                ctx,
                "forces",
                &[
                    uniform("params"),
                    storage_read("state"),
                    storage_read("cells"),
                    storage_read("boundary_cells"),
                    storage_read("boundary"),
                    storage_read("position"),
                    storage_read("velocity"),
                    storage_read("concentration"),
                    storage_read("temperature"),
                    storage_rw("fields"),
                    storage_read("normals"),
                    storage_rw("v_star"),
                    storage_rw("dc_dt"),
                    storage_rw("dtemp_dt"),
                    storage_rw("jd"),
                    storage_read("boundary_thermal"),
                    storage_read("boundary_volume"),
                    storage_read("live"),
                    storage_read("boundary_rigid"),
                ],
            )?
            // State A's buffers are scratch during the step: the normals (from the surface
            // pass) in `position`, and the outputs v*, dc/dt, dT/dt, which the integration
            // reads back.
            .bind(
                ctx,
                &[
                    ("params", &b.params),
                    ("state", &b.state),
                    ("cells", &b.cells),
                    ("boundary_cells", &b.boundary.cells),
                    ("boundary", &b.boundary.packed),
                    ("position", &s.position),
                    ("velocity", &s.velocity),
                    ("concentration", &s.concentration),
                    ("temperature", &s.temperature),
                    ("fields", &b.fields),
                    ("normals", &a.position),
                    ("v_star", &a.velocity),
                    ("dc_dt", &a.concentration),
                    ("dtemp_dt", &a.temperature),
                    ("jd", &b.jd),
                    ("boundary_thermal", &b.boundary.thermal),
                    ("boundary_volume", &b.boundary.volume),
                    ("live", &a.live),
                    ("boundary_rigid", &b.boundary.rigid),
                ],
            )?;
        Ok(Self { forces })
    }

    pub fn encode(&self, c: &mut wgpu::ComputePass<'_>, indirect: &wgpu::Buffer) {
        self.forces.dispatch_indirect(c, indirect, args::PARTICLES);
    }
}
