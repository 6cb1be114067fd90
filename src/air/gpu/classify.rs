//! Alg. 4.1 line 7 on the GPU (`shaders/air_classify.wgsl`): every air cell classified as
//! solid (rigid body mask), inlet, liquid (at least one fluid particle in its k³ SPH cells, with
//! their mean velocity as boundary velocity) or air, straight from the SPH solver's buffers.
//! f64 twin: [`crate::air::reference::forces::classify`].

use bytemuck::{Pod, Zeroable};
use glam::UVec3;
use wgpu::util::DeviceExt;

use super::AirBuffers;
use crate::air::gpu_types::AIR_WORKGROUP;
use crate::gpu::pass::{storage_read, storage_rw, uniform};
use crate::gpu::{BoundKernel, Constant, GpuContext, Shader, ShaderError};

/// Constants of these passes (composed into every `air_*.wgsl` prelude).
pub const CONSTANTS: &[Constant] = &[];

/// What the classification reads from the SPH solver, on the GPU: the neighbour grid's cell
/// ends (`SolverBuffers::cells` after the scan: `cells[c]` is the end of SPH cell c in the
/// sorted order), the sorted velocities (`SortedState::velocity`, `vec4<f32>`) and the SPH
/// grid's cells along each axis (`NeighbourGrid::dims`). The air grid's origin must equal the
/// SPH grid's and its Δx be `k` SPH cells ([`crate::air::AirGrid::k`]).
pub struct ClassifyInputs<'a> {
    pub sph_cells: &'a wgpu::Buffer,
    pub sorted_velocity: &'a wgpu::Buffer,
    pub sph_dims: UVec3,
}

/// `ClassifyParams` in `air_classify.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct ClassifyParamsGpu {
    pub sph_dims: [u32; 3],
    pub _pad: u32,
}

/// The classification pass, bound to one air grid and one SPH solver's buffers.
pub struct ClassifyPass {
    kernel: BoundKernel,
    /// Its slot in [`AirBuffers::args`] (nothing runs when the step is skipped).
    slot: u64,
    args: wgpu::Buffer,
    /// [`ClassifyParamsGpu`] (uniform).
    pub params: wgpu::Buffer,
}

impl ClassifyPass {
    pub fn new(
        ctx: &GpuContext,
        air: &AirBuffers,
        inputs: &ClassifyInputs<'_>,
    ) -> Result<Self, ShaderError> {
        let params = ctx
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("air classify params"),
                contents: bytemuck::bytes_of(&ClassifyParamsGpu {
                    sph_dims: inputs.sph_dims.to_array(),
                    _pad: 0,
                }),
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            });
        let shader = Shader::new(ctx, "air_classify.wgsl", &crate::air::wgsl_constants())?;
        let kernel = shader
            .compute(
                ctx,
                "classify",
                &[
                    uniform("grid"),
                    uniform("params"),
                    uniform("classify_params"),
                    storage_read("inlets"),
                    storage_read("solid"),
                    storage_read("sph_cells"),
                    storage_read("sorted_velocity"),
                    storage_rw("kind"),
                    storage_rw("cell_velocity"),
                    storage_rw("temperature"),
                    storage_rw("vapour"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("grid", &air.grid_uniform),
                    ("params", &air.params),
                    ("classify_params", &params),
                    ("inlets", &air.inlets),
                    ("solid", &air.solid),
                    ("sph_cells", inputs.sph_cells),
                    ("sorted_velocity", inputs.sorted_velocity),
                    ("kind", &air.kind),
                    ("cell_velocity", &air.cell_velocity),
                    ("temperature", &air.temperature),
                    ("vapour", &air.vapour),
                ],
            )?;
        Ok(Self {
            kernel,
            slot: air.dispatch_slot_for(ctx, air.grid.cell_count() as u32, AIR_WORKGROUP),
            args: air.args.clone(),
            params,
        })
    }

    /// Records the classification of every cell (indirect: none when the step is skipped).
    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>) {
        self.kernel.dispatch_indirect(pass, &self.args, self.slot);
    }
}
