//! Alg. 4.1 line 8 on the GPU: "add forces, enforce boundary conditions".
//!
//! Passes, in the order [`ForcesPass::encode`] records them (after the classification):
//! 1. `air_boundary.wgsl`: every face that is not free gets its boundary velocity (closed
//!    walls and solid faces 0, liquid and inlet faces that cell's normal velocity);
//! 2. `air_curl.wgsl`: ω = ∇×u at the cell centres [FSJ01];
//! 3. `air_confine.wgsl`: f = ε Δx (N × ω), N = ∇|ω| / |∇|ω|| at the centres [FSJ01];
//! 4. `air_forces.wgsl`: u += Δτ (a_buoy + f) on free faces, a_buoy by Eq. 4.3 in its
//!    implementation form ([`crate::air::AirParams::alpha`]).
//!
//! The boundary runs first so that ω next to walls sees this step's wall velocities; forces
//! touch free faces only, so the boundary velocities stay exact. Face passes run once per
//! axis, each bound to that axis's velocity buffer. f64 twin:
//! [`crate::air::reference::forces`].

use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

use super::AirBuffers;
use crate::air::gpu_types::AIR_WORKGROUP;
use crate::air::Axis;
use crate::gpu::pass::{storage_read, storage_rw, uniform};
use crate::gpu::{BoundKernel, Constant, GpuContext, Shader, ShaderError};

/// Constants of these passes (composed into every `air_*.wgsl` prelude).
pub const CONSTANTS: &[Constant] = &[Constant::f32(
    "FORCES_CONFINE_TINY",
    crate::air::reference::forces::CONFINE_TINY as f32,
)];

/// `FaceAxis` in `air_forces.wgsl` and `air_boundary.wgsl`: which face velocities a face pass
/// is bound to.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct FaceAxisGpu {
    pub axis: u32,
    pub _pad0: u32,
    pub _pad1: u32,
    pub _pad2: u32,
}

/// The passes of line 8 and their scratch buffers.
pub struct ForcesPass {
    boundary: [BoundKernel; 3],
    curl: BoundKernel,
    confine: BoundKernel,
    forces: [BoundKernel; 3],
    /// Slots in [`AirBuffers::args`] of the cell and the per-axis face dispatches (zero when
    /// the step is skipped).
    cell_slot: u64,
    face_slots: [u64; 3],
    args: wgpu::Buffer,
    /// `array<vec4<f32>>` per cell: ω (xyz) [1/s] and |ω| (w), written by the curl pass.
    pub omega: wgpu::Buffer,
    /// `array<vec4<f32>>` per cell: the confinement force per unit mass (xyz) [m/s²].
    pub confinement: wgpu::Buffer,
    /// One [`FaceAxisGpu`] uniform per axis.
    pub axes: [wgpu::Buffer; 3],
}

impl ForcesPass {
    pub fn new(ctx: &GpuContext, air: &AirBuffers) -> Result<Self, ShaderError> {
        let n = air.grid.cell_count() as u64;
        let scratch = |label: &str| {
            ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: (n * 16).max(16),
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_SRC
                    | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let omega = scratch("air omega");
        let confinement = scratch("air confinement");
        let axes = Axis::ALL.map(|a| {
            ctx.device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("air face axis"),
                    contents: bytemuck::bytes_of(&FaceAxisGpu {
                        axis: a as u32,
                        _pad0: 0,
                        _pad1: 0,
                        _pad2: 0,
                    }),
                    usage: wgpu::BufferUsages::UNIFORM,
                })
        });
        let constants = crate::air::wgsl_constants();
        let shader = |file: &str| Shader::new(ctx, file, &constants);

        let boundary_kernel = shader("air_boundary.wgsl")?.compute(
            ctx,
            "boundary",
            &[
                uniform("grid"),
                uniform("face_axis"),
                storage_read("kind"),
                storage_read("cell_velocity"),
                storage_rw("velocity"),
            ],
        )?;
        let forces_kernel = shader("air_forces.wgsl")?.compute(
            ctx,
            "forces",
            &[
                uniform("grid"),
                uniform("params"),
                uniform("face_axis"),
                storage_read("dt"),
                storage_read("kind"),
                storage_read("temperature"),
                storage_read("vapour"),
                storage_read("confinement"),
                storage_rw("velocity"),
            ],
        )?;
        let mut boundary = Vec::new();
        let mut forces = Vec::new();
        for (axis, velocity) in axes.iter().zip(&air.velocity) {
            boundary.push(boundary_kernel.bind(
                ctx,
                &[
                    ("grid", &air.grid_uniform),
                    ("face_axis", axis),
                    ("kind", &air.kind),
                    ("cell_velocity", &air.cell_velocity),
                    ("velocity", velocity),
                ],
            )?);
            forces.push(forces_kernel.bind(
                ctx,
                &[
                    ("grid", &air.grid_uniform),
                    ("params", &air.params),
                    ("face_axis", axis),
                    ("dt", &air.dt),
                    ("kind", &air.kind),
                    ("temperature", &air.temperature),
                    ("vapour", &air.vapour),
                    ("confinement", &confinement),
                    ("velocity", velocity),
                ],
            )?);
        }
        let curl = shader("air_curl.wgsl")?
            .compute(
                ctx,
                "curl",
                &[
                    uniform("grid"),
                    storage_read("velocity_x"),
                    storage_read("velocity_y"),
                    storage_read("velocity_z"),
                    storage_rw("omega"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("grid", &air.grid_uniform),
                    ("velocity_x", &air.velocity[0]),
                    ("velocity_y", &air.velocity[1]),
                    ("velocity_z", &air.velocity[2]),
                    ("omega", &omega),
                ],
            )?;
        let confine = shader("air_confine.wgsl")?
            .compute(
                ctx,
                "confine",
                &[
                    uniform("grid"),
                    uniform("params"),
                    storage_read("omega"),
                    storage_rw("confinement"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("grid", &air.grid_uniform),
                    ("params", &air.params),
                    ("omega", &omega),
                    ("confinement", &confinement),
                ],
            )?;
        let three = |v: Vec<BoundKernel>| -> [BoundKernel; 3] {
            let mut it = v.into_iter();
            [(); 3].map(|_| it.next().expect("three axes"))
        };
        Ok(Self {
            boundary: three(boundary),
            curl,
            confine,
            forces: three(forces),
            cell_slot: air.dispatch_slot_for(ctx, n as u32, AIR_WORKGROUP),
            face_slots: Axis::ALL
                .map(|a| air.dispatch_slot_for(ctx, air.grid.face_count(a) as u32, AIR_WORKGROUP)),
            args: air.args.clone(),
            omega,
            confinement,
            axes,
        })
    }

    /// Records the boundary faces of every axis.
    pub fn encode_boundary(&self, pass: &mut wgpu::ComputePass<'_>) {
        for (k, slot) in self.boundary.iter().zip(self.face_slots) {
            k.dispatch_indirect(pass, &self.args, slot);
        }
    }

    /// Records ω and the confinement force at the cell centres.
    pub fn encode_vorticity(&self, pass: &mut wgpu::ComputePass<'_>) {
        self.curl
            .dispatch_indirect(pass, &self.args, self.cell_slot);
        self.confine
            .dispatch_indirect(pass, &self.args, self.cell_slot);
    }

    /// Records u += Δτ (a_buoy + f) on the free faces of every axis.
    pub fn encode_forces(&self, pass: &mut wgpu::ComputePass<'_>) {
        for (k, slot) in self.forces.iter().zip(self.face_slots) {
            k.dispatch_indirect(pass, &self.args, slot);
        }
    }

    /// Records all of line 8: boundary, vorticity, forces.
    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>) {
        self.encode_boundary(pass);
        self.encode_vorticity(pass);
        self.encode_forces(pass);
    }
}
