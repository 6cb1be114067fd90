//! The air grid's state on the GPU, shared by every air pass. Each pass owns its scratch
//! buffers; these are the fields that pass from one to the next, in the layouts of
//! [`crate::air::grid`], f32.

use wgpu::util::DeviceExt;

use crate::air::gpu_types::{args, step_args, AirGridGpu, AirInletGpu, AirParamsGpu};

/// Slots [`step_args`] fills: cells, x/y/z faces, one group.
const FIXED_SLOTS: usize = 5;
use crate::air::{AirFields, AirGrid, AirInlet, AirParams, Axis, CellKind};
use crate::gpu::GpuContext;

pub struct AirBuffers {
    pub grid: AirGrid,
    /// [`AirGridGpu`] (uniform).
    pub grid_uniform: wgpu::Buffer,
    /// [`AirParamsGpu`] (uniform).
    pub params: wgpu::Buffer,
    /// `array<AirInlet>` ([`AirInletGpu`]), at least one entry (`params.inlet_count` says how
    /// many are real).
    pub inlets: wgpu::Buffer,
    /// `array<f32>`, word 0: Δτ of this step [s] (the SPH step's; copied from its `StepState`
    /// on the GPU by the coupling, written by the CPU in tests).
    pub dt: wgpu::Buffer,
    /// `array<f32>` face velocities per axis (x, y, z faces) [m/s].
    pub velocity: [wgpu::Buffer; 3],
    /// `array<f32>` T_c per cell [°C].
    pub temperature: wgpu::Buffer,
    /// `array<f32>` ρ_c per cell [kg/m³].
    pub vapour: wgpu::Buffer,
    /// `array<u32>` [`CellKind`] per cell, written by the classify pass each step.
    pub kind: wgpu::Buffer,
    /// `array<u32>` per cell: 1 where a rigid body is (static, from set-up), else 0.
    pub solid: wgpu::Buffer,
    /// The same mask on the CPU (the projection labels its closed regions from it).
    pub solid_cells: Vec<bool>,
    /// `array<vec4<f32>>` per cell: boundary velocity of liquid and inlet cells (xyz), w unused.
    pub cell_velocity: wgpu::Buffer,
    /// `array<f32>` φ = p Δτ / ρ_air per cell (the pressure solve's result).
    pub pressure: wgpu::Buffer,
    /// Indirect dispatch arguments of the air passes (offsets in [`crate::air::gpu_types::args`]
    /// and those [`Self::dispatch_slot`] hands out): a step's arguments, or all zero when the
    /// SPH step is skipped (`air_step_args.wgsl` rewrites them before every step).
    pub args: wgpu::Buffer,
    /// The arguments of a step that runs, per slot (what `args` holds unless a skipped step
    /// zeroed it).
    slots: std::sync::Mutex<Vec<[u32; 3]>>,
    /// The same per slot on the GPU: `air_step_args.wgsl` copies it into `args` when the step
    /// runs. Every registration writes its slot here too, so passes may be built in any order
    /// (the phase coupling registers its slots after the air's step-args pass exists).
    pub args_template: wgpu::Buffer,
}

fn storage(ctx: &GpuContext, label: &str, bytes: u64) -> wgpu::Buffer {
    ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: bytes.max(16),
        usage: wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_DST
            | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    })
}

impl AirBuffers {
    /// Buffers for `grid`, filled with `fields` (cell kinds: its `kind`, solid mask: its solid
    /// cells), `params` and `inlets`.
    pub fn new(
        ctx: &GpuContext,
        grid: &AirGrid,
        params: &AirParams,
        inlets: &[AirInlet],
        fields: &AirFields<f32>,
    ) -> AirBuffers {
        let device = &ctx.device;
        let n = grid.cell_count() as u64;
        let uniform = |label: &str, bytes: &[u8]| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytes,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            })
        };
        let grid_uniform = uniform("air grid", bytemuck::bytes_of(&AirGridGpu::new(grid)));
        let params_buf = uniform(
            "air params",
            bytemuck::bytes_of(&AirParamsGpu::new(params, inlets.len())),
        );
        let inlet_gpu: Vec<AirInletGpu> = inlets.iter().map(AirInletGpu::new).collect();
        let inlets_buf = storage(
            ctx,
            "air inlets",
            (inlet_gpu.len().max(1) * std::mem::size_of::<AirInletGpu>()) as u64,
        );
        let solid_cells: Vec<bool> = fields.kind.iter().map(|k| *k == CellKind::Solid).collect();
        let fixed_slots: Vec<[u32; 3]> = step_args(grid)
            .chunks(3)
            .take(FIXED_SLOTS)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        let buffers = AirBuffers {
            grid: *grid,
            solid_cells,
            grid_uniform,
            params: params_buf,
            inlets: inlets_buf,
            dt: storage(ctx, "air dt", 16),
            velocity: Axis::ALL
                .map(|a| storage(ctx, "air face velocity", grid.face_count(a) as u64 * 4)),
            temperature: storage(ctx, "air temperature", n * 4),
            vapour: storage(ctx, "air vapour", n * 4),
            kind: storage(ctx, "air cell kind", n * 4),
            solid: storage(ctx, "air solid", n * 4),
            cell_velocity: storage(ctx, "air cell velocity", n * 16),
            pressure: storage(ctx, "air pressure", n * 4),
            args: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("air dispatch args"),
                contents: bytemuck::cast_slice(&step_args(grid)),
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::INDIRECT
                    | wgpu::BufferUsages::COPY_DST
                    | wgpu::BufferUsages::COPY_SRC,
            }),
            args_template: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("air dispatch args template"),
                contents: bytemuck::cast_slice(&template_words(&fixed_slots)),
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            }),
            slots: std::sync::Mutex::new(fixed_slots),
        };
        if !inlet_gpu.is_empty() {
            ctx.queue
                .write_buffer(&buffers.inlets, 0, bytemuck::cast_slice(&inlet_gpu));
        }
        buffers.upload(ctx, fields);
        let solid: Vec<u32> = buffers.solid_cells.iter().map(|&s| s as u32).collect();
        ctx.queue
            .write_buffer(&buffers.solid, 0, bytemuck::cast_slice(&solid));
        buffers
    }

    /// The byte offset in [`Self::args`] of a slot dispatching `groups` when the step runs
    /// (and nothing when it is skipped): passes register the sizes they dispatch at set-up and
    /// dispatch them with [`Self::dispatch`]. Identical sizes share a slot.
    pub fn dispatch_slot(&self, ctx: &GpuContext, groups: [u32; 3]) -> u64 {
        let mut slots = self.slots.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(i) = slots.iter().position(|g| *g == groups) {
            return i as u64 * args::SLOT;
        }
        assert!(
            (slots.len() as u64) < args::SLOTS,
            "more than {} air dispatch sizes: raise air::gpu_types::args::SLOTS",
            args::SLOTS
        );
        let offset = slots.len() as u64 * args::SLOT;
        slots.push(groups);
        ctx.queue
            .write_buffer(&self.args, offset, bytemuck::cast_slice(&groups));
        ctx.queue
            .write_buffer(&self.args_template, offset, bytemuck::cast_slice(&groups));
        offset
    }

    /// The slot of a one-dimensional dispatch of `threads` threads, `workgroup` per group.
    pub fn dispatch_slot_for(&self, ctx: &GpuContext, threads: u32, workgroup: u32) -> u64 {
        self.dispatch_slot(ctx, crate::gpu::live::dispatch_for(threads, workgroup))
    }

    /// Every slot's arguments for a step that runs, as words (what [`Self::args_template`]
    /// holds).
    pub fn template(&self) -> Vec<u32> {
        template_words(&self.slots.lock().unwrap_or_else(|p| p.into_inner()))
    }

    /// Sets `kernel` and dispatches it through slot `slot` (a byte offset in [`Self::args`]).
    pub fn dispatch(
        &self,
        pass: &mut wgpu::ComputePass<'_>,
        kernel: &crate::gpu::BoundKernel,
        slot: u64,
    ) {
        kernel.set(pass);
        pass.dispatch_workgroups_indirect(&self.args, slot);
    }

    /// Write Δτ for the next step (tests and stand-alone runs; coupled runs copy the SPH's).
    pub fn write_dt(&self, ctx: &GpuContext, dt: f32) {
        ctx.queue.write_buffer(&self.dt, 0, bytemuck::bytes_of(&dt));
    }

    /// Replace the physical constants (a panel edit).
    pub fn write_params(&self, ctx: &GpuContext, params: &AirParams, inlet_count: usize) {
        ctx.queue.write_buffer(
            &self.params,
            0,
            bytemuck::bytes_of(&AirParamsGpu::new(params, inlet_count)),
        );
    }

    /// Replace the inlets (a panel edit of their shape, velocity, temperature or humidity; their
    /// number is fixed by the buffer).
    pub fn write_inlets(&self, ctx: &GpuContext, inlets: &[AirInlet]) {
        let gpu: Vec<AirInletGpu> = inlets.iter().map(AirInletGpu::new).collect();
        if !gpu.is_empty() && (std::mem::size_of_val(gpu.as_slice()) as u64) <= self.inlets.size() {
            ctx.queue
                .write_buffer(&self.inlets, 0, bytemuck::cast_slice(&gpu));
        }
    }

    /// Overwrite the fields (velocity, T_c, ρ_c, kinds, cell velocities) with `fields`.
    pub fn upload(&self, ctx: &GpuContext, fields: &AirFields<f32>) {
        let q = &ctx.queue;
        for a in 0..3 {
            q.write_buffer(
                &self.velocity[a],
                0,
                bytemuck::cast_slice(&fields.velocity[a]),
            );
        }
        q.write_buffer(
            &self.temperature,
            0,
            bytemuck::cast_slice(&fields.temperature),
        );
        q.write_buffer(&self.vapour, 0, bytemuck::cast_slice(&fields.vapour));
        let kind: Vec<u32> = fields.kind.iter().map(|k| *k as u32).collect();
        q.write_buffer(&self.kind, 0, bytemuck::cast_slice(&kind));
        let cv: Vec<[f32; 4]> = fields
            .cell_velocity
            .iter()
            .map(|v| [v[0], v[1], v[2], 0.0])
            .collect();
        q.write_buffer(&self.cell_velocity, 0, bytemuck::cast_slice(&cv));
    }

    /// Read the fields back (tests, statistics; blocks until the GPU is done).
    pub fn download(&self, ctx: &GpuContext) -> Result<AirFields<f32>, crate::gpu::ReadbackError> {
        let f32s = |b: &wgpu::Buffer| -> Result<Vec<f32>, crate::gpu::ReadbackError> {
            Ok(bytemuck::cast_slice(&crate::gpu::read_buffer(ctx, b, b.size())?).to_vec())
        };
        let n = self.grid.cell_count();
        let kind: Vec<u32> =
            bytemuck::cast_slice(&crate::gpu::read_buffer(ctx, &self.kind, self.kind.size())?)
                .to_vec();
        let cv: Vec<[f32; 4]> = bytemuck::cast_slice(&crate::gpu::read_buffer(
            ctx,
            &self.cell_velocity,
            self.cell_velocity.size(),
        )?)
        .to_vec();
        let mut velocity = [
            f32s(&self.velocity[0])?,
            f32s(&self.velocity[1])?,
            f32s(&self.velocity[2])?,
        ];
        for (a, v) in velocity.iter_mut().enumerate() {
            v.truncate(self.grid.face_count(Axis::ALL[a]));
        }
        let mut temperature = f32s(&self.temperature)?;
        let mut vapour = f32s(&self.vapour)?;
        temperature.truncate(n);
        vapour.truncate(n);
        Ok(AirFields {
            velocity,
            temperature,
            vapour,
            kind: kind[..n].iter().map(|&k| CellKind::from_u32(k)).collect(),
            cell_velocity: cv[..n].iter().map(|v| [v[0], v[1], v[2]]).collect(),
        })
    }

    /// Read one f32 buffer back, trimmed to `len` values.
    pub fn read_f32(
        &self,
        ctx: &GpuContext,
        buffer: &wgpu::Buffer,
        len: usize,
    ) -> Result<Vec<f32>, crate::gpu::ReadbackError> {
        let mut v: Vec<f32> =
            bytemuck::cast_slice(&crate::gpu::read_buffer(ctx, buffer, buffer.size())?).to_vec();
        v.truncate(len);
        Ok(v)
    }
}

/// The words of a template holding `slots`, the rest zero.
fn template_words(slots: &[[u32; 3]]) -> Vec<u32> {
    let mut words = vec![0u32; (args::BYTES / args::WORD) as usize];
    for (i, g) in slots.iter().enumerate() {
        words[i * 3..i * 3 + 3].copy_from_slice(g);
    }
    words
}
