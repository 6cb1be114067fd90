//! The free surface (Alg. 3.1): normals n_i = h Σ_j V_j ∇W_ij (Akinci et al. 2013, for
//! Eq. 3.16) and the surface indicator q = φ/d of Eq. 3.17 (sph_normals.wgsl), then the surface
//! area of Eq. 3.18 (sph_surface_area.wgsl).

use super::buffers::SolverBuffers;
use super::shader;
use crate::gpu::pass::{storage_read, storage_rw, uniform};
use crate::gpu::{BoundKernel, GpuContext, ShaderError};
use crate::sim::gpu_types::args;
use crate::sim::ParticleBuffers;

pub struct SurfacePasses {
    normals: BoundKernel,
    surface_area: BoundKernel,
}

impl SurfacePasses {
    pub fn new(
        ctx: &GpuContext,
        b: &SolverBuffers,
        a: &ParticleBuffers,
    ) -> Result<Self, ShaderError> {
        let s = &b.sorted;
        // The normals go to the scratch use of state A's position buffer (read by the forces
        // pass, overwritten by the pressure accelerations).
        let normals = shader(ctx, "sph_normals.wgsl")?
            .compute(
                ctx,
                "normals_and_surface",
                &[
                    uniform("params"),
                    storage_read("cells"),
                    storage_read("position"),
                    storage_read("velocity"),
                    storage_rw("fields"),
                    storage_rw("normals"),
                    storage_read("live"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("params", &b.params),
                    ("cells", &b.cells),
                    ("position", &s.position),
                    ("velocity", &s.velocity),
                    ("fields", &b.fields),
                    ("normals", &a.position),
                    ("live", &a.live),
                ],
            )?;
        let surface_area = shader(ctx, "sph_surface_area.wgsl")?
            .compute(
                ctx,
                "surface_area",
                &[
                    uniform("params"),
                    storage_read("cells"),
                    storage_read("position"),
                    storage_read("velocity"),
                    storage_rw("fields"),
                    storage_read("live"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("params", &b.params),
                    ("cells", &b.cells),
                    ("position", &s.position),
                    ("velocity", &s.velocity),
                    ("fields", &b.fields),
                    ("live", &a.live),
                ],
            )?;
        Ok(Self {
            normals,
            surface_area,
        })
    }

    pub fn encode(&self, c: &mut wgpu::ComputePass<'_>, indirect: &wgpu::Buffer) {
        self.normals.dispatch_indirect(c, indirect, args::PARTICLES);
        self.surface_area
            .dispatch_indirect(c, indirect, args::PARTICLES);
    }
}
