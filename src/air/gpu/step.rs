//! The start of each air step in a coupled run: `air_step_args` turns the SPH step state into
//! the air's Δτ and dispatch arguments on the GPU (no readback), so the air steps exactly when
//! the SPH steps.

use crate::air::gpu::AirBuffers;
use crate::air::wgsl_constants;
use crate::gpu::pass::{storage_read, storage_rw};
use crate::gpu::{BoundKernel, GpuContext, Shader, ShaderError};

pub struct StepArgsPass {
    kernel: BoundKernel,
}

impl StepArgsPass {
    /// The pass reading `step_state` (the SPH solver's `StepState` buffer) into `air`. Passes
    /// may register dispatch slots before or after it is built ([`AirBuffers::args_template`]).
    pub fn new(
        ctx: &GpuContext,
        air: &AirBuffers,
        step_state: &wgpu::Buffer,
    ) -> Result<Self, ShaderError> {
        let kernel = Shader::new(ctx, "air_step_args.wgsl", &wgsl_constants())?
            .compute(
                ctx,
                "step_args",
                &[
                    storage_read("step_state"),
                    storage_read("template_args"),
                    storage_rw("args"),
                    storage_rw("dt"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("step_state", step_state),
                    ("template_args", &air.args_template),
                    ("args", &air.args),
                    ("dt", &air.dt),
                ],
            )?;
        Ok(StepArgsPass { kernel })
    }

    pub fn encode(&self, c: &mut wgpu::ComputePass<'_>) {
        self.kernel.set(c);
        c.dispatch_workgroups(1, 1, 1);
    }
}
