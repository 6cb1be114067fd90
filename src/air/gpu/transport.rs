//! Transport of the air on the GPU (Alg. 4.1 lines 9–10):
//! - [`Advection`]: semi-Lagrangian advection of the face velocities, T_c and ρ_c
//!   (`air_advect.wgsl`, Eq. 4.1, 4.2, [Sta99]) into scratch buffers, then the conservation
//!   correction of the design note's A10 (`air_conserve.wgsl`), which writes T_c and ρ_c back
//!   into [`AirBuffers`], and a copy of the velocities back (every buffer keeps its identity);
//! - [`Diffusion`]: explicit, sub-stepped, conservative diffusion of T_c and ρ_c
//!   (`air_diffuse.wgsl`, line 10), the sub-step count decided on the GPU from Δτ.
//!
//! The f64 twin, and the reasons for each choice: [`crate::air::reference::transport`].

use crate::air::gpu::AirBuffers;
use crate::air::gpu_types::args::ONE;
use crate::air::gpu_types::AIR_WORKGROUP;
use crate::air::reference::transport::{
    Balance, ConservationReport, DiffusionPlan, DIFFUSE_MAX_LAMBDA, DIFFUSE_MAX_PAIRS,
};
use crate::air::wgsl_constants;
use crate::air::Axis;
use crate::gpu::pass::{storage_read, storage_rw, uniform};
use crate::gpu::{BoundKernel, Constant, GpuContext, ReadbackError, Shader, ShaderError};

/// Threads per workgroup of the conservation reductions (`TR_REDUCE_WG`).
pub const REDUCE_WORKGROUP: u32 = 128;
/// Summed terms per channel of one reduction partial (`TR_TERMS`, see `air_conserve.wgsl`).
pub const TERMS: u32 = 8;
/// Words per channel of the report (`TR_REPORT_WORDS`).
pub const REPORT_WORDS: u32 = 8;

/// Constants of these passes (composed into every `air_*.wgsl` prelude).
pub const CONSTANTS: &[Constant] = &[
    Constant::u32("TR_REDUCE_WG", REDUCE_WORKGROUP),
    Constant::u32("TR_TERMS", TERMS),
    Constant::u32("TR_REPORT_WORDS", REPORT_WORDS),
    Constant::u32("TR_DIFFUSE_MAX_PAIRS", DIFFUSE_MAX_PAIRS),
    Constant::f32("TR_DIFFUSE_MAX_LAMBDA", DIFFUSE_MAX_LAMBDA as f32),
    Constant::u32("TR_MAX_GROUPS", crate::gpu::live::MAX_GROUPS_PER_DIMENSION),
];

fn scratch(ctx: &GpuContext, label: &str, bytes: u64, extra: wgpu::BufferUsages) -> wgpu::Buffer {
    ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: bytes.max(16),
        usage: wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_SRC
            | wgpu::BufferUsages::COPY_DST
            | extra,
        mapped_at_creation: false,
    })
}

/// `a` followed by `b` (bindings by name).
fn join<'a>(
    a: &[(&'static str, &'a wgpu::Buffer)],
    b: &[(&'static str, &'a wgpu::Buffer)],
) -> Vec<(&'static str, &'a wgpu::Buffer)> {
    [a, b].concat()
}

/// Alg. 4.1 line 9: semi-Lagrangian advection with the vapour (and heat) correction.
pub struct Advection {
    faces: BoundKernel,
    cells: BoundKernel,
    partials: BoundKernel,
    total: BoundKernel,
    apply: BoundKernel,
    /// Copies the advected velocities back into `AirBuffers::velocity` (a kernel, not an
    /// encoder copy: it must do nothing when the step is skipped).
    commit: BoundKernel,
    /// Slots in `AirBuffers::args`: all faces, cells, reduction partials, one group.
    face_slot: u64,
    cell_slot: u64,
    partial_slot: u64,
    air_args: wgpu::Buffer,
    /// `array<f32>`, 2 × [`REPORT_WORDS`]: per channel (ρ_c, T_c) before, after, inflow,
    /// outflow, target, correction, k, mode, in units of one cell's value (×Δx³: kg, °C·m³).
    report: wgpu::Buffer,
}

impl Advection {
    pub fn new(ctx: &GpuContext, b: &AirBuffers) -> Result<Self, ShaderError> {
        let g = &b.grid;
        let n = g.cell_count() as u64;
        let face_counts = Axis::ALL.map(|a| g.face_count(a) as u64);
        let new_velocity = face_counts.map(|f| {
            scratch(
                ctx,
                "air advected velocity",
                f * 4,
                wgpu::BufferUsages::empty(),
            )
        });
        let new_temperature = scratch(ctx, "air advected T", n * 4, wgpu::BufferUsages::empty());
        let new_vapour = scratch(
            ctx,
            "air advected vapour",
            n * 4,
            wgpu::BufferUsages::empty(),
        );
        let groups = (n as u32).div_ceil(REDUCE_WORKGROUP) as u64;
        let partials = scratch(
            ctx,
            "air conserve partials",
            groups * 2 * TERMS as u64 * 4,
            wgpu::BufferUsages::empty(),
        );
        let report = scratch(
            ctx,
            "air conserve report",
            2 * REPORT_WORDS as u64 * 4,
            wgpu::BufferUsages::empty(),
        );
        let constants = wgsl_constants();
        let advect = Shader::new(ctx, "air_advect.wgsl", &constants)?;
        let common = [
            uniform("grid"),
            storage_read("dt"),
            storage_read("kind"),
            storage_read("vel_x"),
            storage_read("vel_y"),
            storage_read("vel_z"),
        ];
        let common_res = [
            ("grid", &b.grid_uniform),
            ("dt", &b.dt),
            ("kind", &b.kind),
            ("vel_x", &b.velocity[0]),
            ("vel_y", &b.velocity[1]),
            ("vel_z", &b.velocity[2]),
        ];
        let with = |extra: &[crate::gpu::Binding]| {
            let mut v = common.to_vec();
            v.extend_from_slice(extra);
            v
        };
        let faces = advect
            .compute(
                ctx,
                "advect_faces",
                &with(&[
                    storage_rw("new_vel_x"),
                    storage_rw("new_vel_y"),
                    storage_rw("new_vel_z"),
                ]),
            )?
            .bind(
                ctx,
                &join(
                    &common_res,
                    &[
                        ("new_vel_x", &new_velocity[0]),
                        ("new_vel_y", &new_velocity[1]),
                        ("new_vel_z", &new_velocity[2]),
                    ],
                ),
            )?;
        let cells = advect
            .compute(
                ctx,
                "advect_cells",
                &with(&[
                    storage_read("temperature"),
                    storage_read("vapour"),
                    storage_rw("new_temperature"),
                    storage_rw("new_vapour"),
                ]),
            )?
            .bind(
                ctx,
                &join(
                    &common_res,
                    &[
                        ("temperature", &b.temperature),
                        ("vapour", &b.vapour),
                        ("new_temperature", &new_temperature),
                        ("new_vapour", &new_vapour),
                    ],
                ),
            )?;
        let conserve = Shader::new(ctx, "air_conserve.wgsl", &constants)?;
        let partials_kernel = conserve
            .compute(
                ctx,
                "conserve_partials",
                &with(&[
                    storage_read("new_temperature"),
                    storage_read("new_vapour"),
                    storage_rw("temperature"),
                    storage_rw("vapour"),
                    storage_rw("partials"),
                ]),
            )?
            .bind(
                ctx,
                &join(
                    &common_res,
                    &[
                        ("new_temperature", &new_temperature),
                        ("new_vapour", &new_vapour),
                        ("temperature", &b.temperature),
                        ("vapour", &b.vapour),
                        ("partials", &partials),
                    ],
                ),
            )?;
        let total = conserve
            .compute(
                ctx,
                "conserve_total",
                &[
                    uniform("grid"),
                    storage_rw("partials"),
                    storage_rw("report"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("grid", &b.grid_uniform),
                    ("partials", &partials),
                    ("report", &report),
                ],
            )?;
        let apply = conserve
            .compute(
                ctx,
                "conserve_apply",
                &[
                    uniform("grid"),
                    storage_read("kind"),
                    storage_read("new_temperature"),
                    storage_read("new_vapour"),
                    storage_rw("temperature"),
                    storage_rw("vapour"),
                    storage_rw("report"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("grid", &b.grid_uniform),
                    ("kind", &b.kind),
                    ("new_temperature", &new_temperature),
                    ("new_vapour", &new_vapour),
                    ("temperature", &b.temperature),
                    ("vapour", &b.vapour),
                    ("report", &report),
                ],
            )?;
        let commit = Shader::new(ctx, "air_advect_commit.wgsl", &constants)?
            .compute(
                ctx,
                "commit_faces",
                &[
                    uniform("grid"),
                    storage_read("new_vel_x"),
                    storage_read("new_vel_y"),
                    storage_read("new_vel_z"),
                    storage_rw("vel_x"),
                    storage_rw("vel_y"),
                    storage_rw("vel_z"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("grid", &b.grid_uniform),
                    ("new_vel_x", &new_velocity[0]),
                    ("new_vel_y", &new_velocity[1]),
                    ("new_vel_z", &new_velocity[2]),
                    ("vel_x", &b.velocity[0]),
                    ("vel_y", &b.velocity[1]),
                    ("vel_z", &b.velocity[2]),
                ],
            )?;
        let face_total: u64 = face_counts.iter().sum();
        Ok(Advection {
            faces,
            cells,
            partials: partials_kernel,
            total,
            apply,
            commit,
            face_slot: b.dispatch_slot_for(ctx, face_total as u32, AIR_WORKGROUP),
            cell_slot: b.dispatch_slot_for(ctx, n as u32, AIR_WORKGROUP),
            partial_slot: b.dispatch_slot_for(ctx, n as u32, REDUCE_WORKGROUP),
            air_args: b.args.clone(),
            report,
        })
    }

    /// Records the advection step: advect into scratch, reduce, correct and write back. Every
    /// dispatch is indirect through `AirBuffers::args`, so a skipped step changes nothing
    /// (not even the report).
    pub fn encode(&self, encoder: &mut wgpu::CommandEncoder) {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("air advect"),
            timestamp_writes: None,
        });
        let args = &self.air_args;
        self.faces
            .dispatch_indirect(&mut pass, args, self.face_slot);
        self.cells
            .dispatch_indirect(&mut pass, args, self.cell_slot);
        // The correction reads the old scalars and velocities, so it runs before the
        // velocities are copied back.
        self.partials
            .dispatch_indirect(&mut pass, args, self.partial_slot);
        self.total.dispatch_indirect(&mut pass, args, ONE);
        self.apply
            .dispatch_indirect(&mut pass, args, self.cell_slot);
        self.commit
            .dispatch_indirect(&mut pass, args, self.face_slot);
    }

    /// The per-step balance buffer (see the field's comment), for the lead's bookkeeping.
    pub fn report_buffer(&self) -> &wgpu::Buffer {
        &self.report
    }

    /// Reads the last step's balance back (blocks until the GPU is done).
    pub fn read_report(&self, ctx: &GpuContext) -> Result<ConservationReport, ReadbackError> {
        let bytes = crate::gpu::read_buffer(ctx, &self.report, self.report.size())?;
        let w: &[f32] = bytemuck::cast_slice(&bytes);
        let balance = |r: usize| Balance {
            before: w[r] as f64,
            after: w[r + 1] as f64,
            inflow: w[r + 2] as f64,
            outflow: w[r + 3] as f64,
            target: w[r + 4] as f64,
            correction: w[r + 5] as f64,
        };
        Ok(ConservationReport {
            vapour: balance(0),
            temperature: balance(REPORT_WORDS as usize),
        })
    }
}

/// Alg. 4.1 line 10: diffusion of heat and vapour.
pub struct Diffusion {
    control: BoundKernel,
    forward: BoundKernel,
    backward: BoundKernel,
    plan: wgpu::Buffer,
    args: wgpu::Buffer,
}

impl Diffusion {
    pub fn new(ctx: &GpuContext, b: &AirBuffers) -> Result<Self, ShaderError> {
        let n = b.grid.cell_count() as u64;
        let temperature = scratch(ctx, "air diffusion T", n * 4, wgpu::BufferUsages::empty());
        let vapour = scratch(
            ctx,
            "air diffusion vapour",
            n * 4,
            wgpu::BufferUsages::empty(),
        );
        let plan = scratch(ctx, "air diffusion plan", 16, wgpu::BufferUsages::empty());
        let args = scratch(
            ctx,
            "air diffusion args",
            DIFFUSE_MAX_PAIRS as u64 * 12,
            wgpu::BufferUsages::INDIRECT,
        );
        let shader = Shader::new(ctx, "air_diffuse.wgsl", &wgsl_constants())?;
        let control = shader
            .compute(
                ctx,
                "diffuse_control",
                &[
                    uniform("grid"),
                    uniform("params"),
                    storage_read("dt"),
                    storage_read("air_args"),
                    storage_rw("plan"),
                    storage_rw("args"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("grid", &b.grid_uniform),
                    ("params", &b.params),
                    ("dt", &b.dt),
                    ("air_args", &b.args),
                    ("plan", &plan),
                    ("args", &args),
                ],
            )?;
        let step = shader.compute(
            ctx,
            "diffuse_step",
            &[
                uniform("grid"),
                storage_read("kind"),
                storage_read("src_temperature"),
                storage_read("src_vapour"),
                storage_rw("dst_temperature"),
                storage_rw("dst_vapour"),
                storage_rw("plan"),
            ],
        )?;
        let bind = |src: [&wgpu::Buffer; 2], dst: [&wgpu::Buffer; 2]| {
            step.bind(
                ctx,
                &[
                    ("grid", &b.grid_uniform),
                    ("kind", &b.kind),
                    ("src_temperature", src[0]),
                    ("src_vapour", src[1]),
                    ("dst_temperature", dst[0]),
                    ("dst_vapour", dst[1]),
                    ("plan", &plan),
                ],
            )
        };
        let forward = bind([&b.temperature, &b.vapour], [&temperature, &vapour])?;
        let backward = bind([&temperature, &vapour], [&b.temperature, &b.vapour])?;
        Ok(Diffusion {
            control,
            forward,
            backward,
            plan,
            args,
        })
    }

    /// Records the diffusion step: the plan, then [`DIFFUSE_MAX_PAIRS`] pairs of indirect
    /// sub-steps of which only those the plan needs have workgroups. The control pass runs
    /// every step (it must rewrite the sub-steps' arguments): when the step is skipped
    /// (`AirBuffers::args` zero) it zeroes them and leaves the plan as it was.
    pub fn encode(&self, encoder: &mut wgpu::CommandEncoder) {
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("air diffuse control"),
                timestamp_writes: None,
            });
            self.control.dispatch(&mut pass, 1, 1, 1);
        }
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("air diffuse"),
            timestamp_writes: None,
        });
        for p in 0..DIFFUSE_MAX_PAIRS as u64 {
            self.forward
                .dispatch_indirect(&mut pass, &self.args, p * 12);
            self.backward
                .dispatch_indirect(&mut pass, &self.args, p * 12);
        }
    }

    /// The last step's plan (words: λ_T, λ_ρ as f32 bits, sub-steps, limited).
    pub fn plan_buffer(&self) -> &wgpu::Buffer {
        &self.plan
    }

    /// Reads the last step's plan back (blocks until the GPU is done).
    pub fn read_plan(&self, ctx: &GpuContext) -> Result<DiffusionPlan, ReadbackError> {
        let bytes = crate::gpu::read_buffer(ctx, &self.plan, 16)?;
        let w: &[u32] = bytemuck::cast_slice(&bytes);
        Ok(DiffusionPlan {
            substeps: w[2],
            lambda: [f32::from_bits(w[0]) as f64, f32::from_bits(w[1]) as f64],
            limited: w[3] != 0,
        })
    }
}
