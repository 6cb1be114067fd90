//! Appending particles (design note §2.11; condensation, Sec. 4.4.3): `sph_append` takes
//! requests from a buffer (written by a GPU producer, e.g. a deterministic prefix scan of the
//! emitting seeds, or by the host) and appends them after the live particles of state A, in
//! request order, up to the capacity. Requests beyond it are dropped and counted
//! ([`AppendCounters::dropped_total`]), so the caller can warn. The live count moves on on the
//! GPU; every later stage follows it (the next step's time-step pass, `gpu::LiveArgs`).
//!
//! Record it between steps (after a step's integrate pass: [`AppendPass`] is a
//! [`StepExtension`] for that), when state A holds the particles and nothing else. The
//! appended particles take part from the next step on (its grid build sorts them in).

use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

use super::{read_buffers, shader, GpuSolver, SimError, StepExtension};
use crate::gpu::pass::{storage_read, storage_rw, uniform};
use crate::gpu::{BoundKernel, GpuContext, ShaderError};

/// One particle to append (keep in sync with `AppendRequest` in `shaders/sph_append.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct AppendRequest {
    /// xyz position [m], w mass weight in (0, 1].
    pub position: [f32; 4],
    /// Velocity [m/s].
    pub velocity: [f32; 3],
    /// Material index.
    pub material: u32,
    /// Temperature [°C].
    pub temperature: f32,
    pub concentration: f32,
    pub _pad0: u32,
    pub _pad1: u32,
}

/// What the pass did (keep in sync with `AppendCounters` in `shaders/sph_append.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct AppendCounters {
    /// Index of the first particle the last recorded pass appended.
    pub base: u32,
    /// Requests the last recorded pass accepted.
    pub accepted: u32,
    /// Particles appended since the pass was made.
    pub appended_total: u32,
    /// Requests dropped since the pass was made (no room left below the capacity).
    pub dropped_total: u32,
}

/// The append pass of one solver, with its request buffer.
pub struct AppendPass {
    plan: BoundKernel,
    append: BoundKernel,
    /// [`AppendRequest`]s, `request_capacity` of them.
    requests: wgpu::Buffer,
    /// The number of valid requests in the first word (`u32`); zeroed when taken.
    request_count: wgpu::Buffer,
    counters: wgpu::Buffer,
    args: wgpu::Buffer,
    request_capacity: u32,
}

impl AppendPass {
    /// The pass appending to `solver`'s particles from a buffer of `request_capacity`
    /// requests (at least one).
    pub fn new(
        ctx: &GpuContext,
        solver: &GpuSolver,
        request_capacity: u32,
    ) -> Result<Self, ShaderError> {
        let request_capacity = request_capacity.max(1);
        let device = &ctx.device;
        let usage = wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_DST
            | wgpu::BufferUsages::COPY_SRC;
        let requests = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("append requests"),
            size: request_capacity as u64 * std::mem::size_of::<AppendRequest>() as u64,
            usage,
            mapped_at_creation: false,
        });
        let init = |label: &str, usage| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: &[0u8; 16],
                usage,
            })
        };
        let request_count = init("append request count", usage);
        let counters = init("append counters", usage);
        let args = init("append args", usage | wgpu::BufferUsages::INDIRECT);
        let a = &solver.particles;
        let params = solver.coupling_sources().params;
        let file = shader(ctx, "sph_append.wgsl")?;
        let plan = file
            .compute(
                ctx,
                "plan",
                &[
                    storage_read("requests"),
                    storage_rw("request_count"),
                    storage_rw("live"),
                    storage_rw("counters"),
                    storage_rw("append_args"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("requests", &requests),
                    ("request_count", &request_count),
                    ("live", &a.live),
                    ("counters", &counters),
                    ("append_args", &args),
                ],
            )?;
        let append = file
            .compute(
                ctx,
                "append",
                &[
                    uniform("params"),
                    storage_read("requests"),
                    storage_read("plan_counters"),
                    storage_rw("position"),
                    storage_rw("velocity"),
                    storage_rw("temperature"),
                    storage_rw("concentration"),
                    storage_rw("fields"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("params", params),
                    ("requests", &requests),
                    ("plan_counters", &counters),
                    ("position", &a.position),
                    ("velocity", &a.velocity),
                    ("temperature", &a.temperature),
                    ("concentration", &a.concentration),
                    ("fields", solver.fields()),
                ],
            )?;
        Ok(Self {
            plan,
            append,
            requests,
            request_count,
            counters,
            args,
            request_capacity,
        })
    }

    /// The request buffer a GPU producer writes ([`AppendRequest`]s from the start).
    pub fn requests(&self) -> &wgpu::Buffer {
        &self.requests
    }

    /// The request count a GPU producer writes (`u32` in the first word).
    pub fn request_count(&self) -> &wgpu::Buffer {
        &self.request_count
    }

    /// Requests the buffer holds.
    pub fn request_capacity(&self) -> u32 {
        self.request_capacity
    }

    /// Writes `requests` from the host (those beyond [`Self::request_capacity`] are counted as
    /// dropped when the pass runs).
    pub fn write_requests(&self, ctx: &GpuContext, requests: &[AppendRequest]) {
        let held = requests.len().min(self.request_capacity as usize);
        ctx.queue
            .write_buffer(&self.requests, 0, bytemuck::cast_slice(&requests[..held]));
        ctx.queue.write_buffer(
            &self.request_count,
            0,
            bytemuck::bytes_of(&(requests.len() as u32)),
        );
    }

    /// Records the append (the plan thread, then one thread per accepted request).
    pub fn encode(&self, encoder: &mut wgpu::CommandEncoder) {
        let mut c = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("append particles"),
            timestamp_writes: None,
        });
        self.plan.dispatch(&mut c, 1, 1, 1);
        self.append.dispatch_indirect(&mut c, &self.args, 0);
    }

    /// The counters now (one small readback that waits for the GPU).
    pub fn read_counters(&self, ctx: &GpuContext) -> Result<AppendCounters, SimError> {
        let bytes = read_buffers(ctx, &[(&self.counters, 16)])?;
        Ok(bytemuck::pod_read_unaligned(&bytes[0]))
    }
}

impl StepExtension for AppendPass {
    fn encode_step(&self, encoder: &mut wgpu::CommandEncoder) {
        self.encode(encoder);
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}
