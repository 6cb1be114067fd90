//! The PCISPH pressure solve (Solenthaler & Pajarola 2009; Alg. 3.1's pressure loop): per
//! iteration `sph_pcisph_predict` (predicted positions and density, pressure correction with
//! δ), `sph_pcisph_control` (fixed-order error sum, convergence, skipping the remaining
//! iterations without a readback) and `sph_pcisph_accel` (pressure accelerations, Eq. 3.7).

use super::buffers::SolverBuffers;
use super::shader;
use crate::gpu::pass::{storage_read, storage_rw, uniform};
use crate::gpu::{BoundKernel, GpuContext, ShaderError};
use crate::sim::gpu_types::args;
use crate::sim::ParticleBuffers;

pub struct PressureSolve {
    predict: BoundKernel,
    control: BoundKernel,
    accel: BoundKernel,
}

impl PressureSolve {
    pub fn new(
        ctx: &GpuContext,
        b: &SolverBuffers,
        a: &ParticleBuffers,
    ) -> Result<Self, ShaderError> {
        let s = &b.sorted;
        // v* (from the forces pass) is in state A's velocity buffer, the pressure
        // accelerations in its position buffer.
        let predict = shader(ctx, "sph_pcisph_predict.wgsl")?
            .compute(
                ctx,
                "predict",
                &[
                    uniform("params"),
                    storage_read("state"),
                    storage_read("cells"),
                    storage_read("boundary_cells"),
                    storage_read("boundary"),
                    storage_read("position"),
                    storage_read("velocity"),
                    storage_read("v_star"),
                    storage_read("a_pressure"),
                    storage_rw("fields"),
                    storage_rw("partials"),
                    storage_rw("reduce"),
                    storage_read("boundary_volume"),
                    storage_read("live"),
                ],
            )?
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
                    ("v_star", &a.velocity),
                    ("a_pressure", &a.position),
                    ("fields", &b.fields),
                    ("partials", &b.partials),
                    ("reduce", &b.reduce),
                    ("boundary_volume", &b.boundary.volume),
                    ("live", &a.live),
                ],
            )?;
        let control = shader(ctx, "sph_pcisph_control.wgsl")?
            .compute(
                ctx,
                "control",
                &[
                    uniform("params"),
                    storage_rw("state"),
                    storage_read("partials"),
                    storage_rw("reduce"),
                    storage_rw("args"),
                    storage_read("live"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("params", &b.params),
                    ("state", &b.state),
                    ("partials", &b.partials),
                    ("reduce", &b.reduce),
                    ("args", &b.args),
                    ("live", &a.live),
                ],
            )?;
        let accel = shader(ctx, "sph_pcisph_accel.wgsl")?
            .compute(
                ctx,
                "accel",
                &[
                    uniform("params"),
                    storage_read("cells"),
                    storage_read("boundary_cells"),
                    storage_read("boundary"),
                    storage_read("position"),
                    storage_read("velocity"),
                    storage_read("fields"),
                    storage_rw("a_pressure"),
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
                    ("position", &s.position),
                    ("velocity", &s.velocity),
                    ("fields", &b.fields),
                    ("a_pressure", &a.position),
                    ("boundary_volume", &b.boundary.volume),
                    ("live", &a.live),
                ],
            )?;
        Ok(Self {
            predict,
            control,
            accel,
        })
    }

    /// Records `iterations` iterations; those after convergence dispatch nothing (the
    /// control pass zeroes their arguments in `indirect`).
    pub fn encode(&self, c: &mut wgpu::ComputePass<'_>, indirect: &wgpu::Buffer, iterations: u32) {
        for _ in 0..iterations {
            self.predict.dispatch_indirect(c, indirect, args::PREDICT);
            // One workgroup of CONTROL_THREADS reduces all partial sums.
            self.control.dispatch(c, 1, 1, 1);
            self.accel.dispatch_indirect(c, indirect, args::ACCEL);
        }
    }
}
