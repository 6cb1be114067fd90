//! Number density and density (Alg. 3.1; Eq. 3.10, 3.11, boundary volumes after
//! Akinci et al. 2012): sph_density.wgsl, fields = (ρ, 0, ·, ·).

use super::buffers::SolverBuffers;
use super::shader;
use crate::gpu::pass::{storage_read, storage_rw, uniform};
use crate::gpu::{BoundKernel, GpuContext, ShaderError};
use crate::sim::gpu_types::args;
use crate::sim::ParticleBuffers;

pub struct DensityPass {
    density: BoundKernel,
}

impl DensityPass {
    pub fn new(
        ctx: &GpuContext,
        b: &SolverBuffers,
        a: &ParticleBuffers,
    ) -> Result<Self, ShaderError> {
        let density = shader(ctx, "sph_density.wgsl")?
            .compute(
                ctx,
                "density",
                &[
                    uniform("params"),
                    storage_read("cells"),
                    storage_read("boundary_cells"),
                    storage_read("boundary"),
                    storage_read("position"),
                    storage_read("velocity"),
                    storage_rw("fields"),
                    storage_read("boundary_volume"),
                    storage_read("live"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("params", &b.params),
                    ("cells", &b.cells),
                    ("boundary_cells", &b.boundary.cells),
                    ("boundary", &b.boundary.packed),
                    ("position", &b.sorted.position),
                    ("velocity", &b.sorted.velocity),
                    ("fields", &b.fields),
                    ("boundary_volume", &b.boundary.volume),
                    ("live", &a.live),
                ],
            )?;
        Ok(Self { density })
    }

    pub fn encode(&self, c: &mut wgpu::ComputePass<'_>, indirect: &wgpu::Buffer) {
        self.density.dispatch_indirect(c, indirect, args::PARTICLES);
    }
}
