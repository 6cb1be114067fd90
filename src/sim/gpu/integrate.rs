//! Euler–Cromer integration (Alg. 3.1; Eq. 3.14): B + rates → A, the dye inlet,
//! domain clamping, the maxima for the next CFL step and blow-up detection:
//! sph_integrate.wgsl.

use super::buffers::SolverBuffers;
use super::shader;
use crate::gpu::pass::{storage_read, storage_rw, uniform};
use crate::gpu::{BoundKernel, GpuContext, ShaderError};
use crate::sim::gpu_types::args;
use crate::sim::ParticleBuffers;

pub struct IntegratePass {
    integrate: BoundKernel,
}

impl IntegratePass {
    pub fn new(
        ctx: &GpuContext,
        b: &SolverBuffers,
        a: &ParticleBuffers,
    ) -> Result<Self, ShaderError> {
        let s = &b.sorted;
        let integrate = shader(ctx, "sph_integrate.wgsl")?
            .compute(
                ctx,
                "integrate",
                &[
                    uniform("params"),
                    storage_read("state"),
                    storage_read("b_position"),
                    storage_read("b_velocity"),
                    storage_read("b_concentration"),
                    storage_read("b_temperature"),
                    storage_rw("a_position"),
                    storage_rw("a_velocity"),
                    storage_rw("a_concentration"),
                    storage_rw("a_temperature"),
                    storage_rw("reduce"),
                    storage_read("live"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("params", &b.params),
                    ("state", &b.state),
                    ("b_position", &s.position),
                    ("b_velocity", &s.velocity),
                    ("b_concentration", &s.concentration),
                    ("b_temperature", &s.temperature),
                    ("a_position", &a.position),
                    ("a_velocity", &a.velocity),
                    ("a_concentration", &a.concentration),
                    ("a_temperature", &a.temperature),
                    ("reduce", &b.reduce),
                    ("live", &a.live),
                ],
            )?;
        Ok(Self { integrate })
    }

    pub fn encode(&self, c: &mut wgpu::ComputePass<'_>, indirect: &wgpu::Buffer) {
        self.integrate
            .dispatch_indirect(c, indirect, args::PARTICLES);
    }
}
