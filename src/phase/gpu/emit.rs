//! Particle condensation on the GPU, films → particles (Sec. 4.4.3, Alg. 4.1 line 17), the
//! twin of [`crate::phase::emit`]. Four steps, all deterministic:
//!
//! 1. `phase_emit_select` (per seed): footprint mass, wetting history, liquid near → the
//!    decision (weight, keep share, temperature) and a 0/1 flag;
//! 2. `phase_emit_scan`: the flags' exclusive prefix sum in seed order = the request slots;
//! 3. `phase_emit_write` (per seed): the append requests of the seeds whose slot fits below the
//!    particle capacity (the others keep their water for later), and the request count;
//! 4. `phase_emit_take` (per texel): the emitting footprints give their mass.
//!
//! The requests go to the solver's [`AppendPass`], which appends them after the step; emission
//! is recorded before it, in the same command buffer. A skipped SPH step emits nothing.

use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

use crate::gpu::pass::{storage_read, storage_rw, uniform};
use crate::gpu::{BoundKernel, Constant, GpuContext, Shader, ShaderError};
use crate::phase::emit::{EmitParams, Footprints};
use crate::sim::gpu::append::AppendPass;
use crate::sim::gpu::CouplingSources;
use crate::sim::gpu_types::{SCAN_BLOCK, WGSL_CONSTANTS, WORKGROUP};

/// The constants the `phase_emit_*` passes are composed with (the solver's: `WG`, the scan's
/// block size).
pub fn wgsl_constants() -> Vec<Constant> {
    WGSL_CONSTANTS.to_vec()
}

/// Kept in sync with `EmitParams` in `shaders/common/phase_emit.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct EmitParamsGpu {
    pub particle_mass: f32,
    pub emit_weight: f32,
    pub wetting_time: f32,
    pub contact_radius: f32,
    pub seed_count: u32,
    pub texel_count: u32,
    pub material: u32,
    pub scan_blocks: u32,
}

/// The texel state emission reads and changes (the atlas's buffers, f32 per texel).
pub struct EmitTexels<'a> {
    /// m_t [kg], changed in place.
    pub mass: &'a wgpu::Buffer,
    /// T_t [°C].
    pub temperature: &'a wgpu::Buffer,
    /// Time of the last liquid contact [s].
    pub last_contact: &'a wgpu::Buffer,
    /// The seed whose footprint holds each texel (`u32::MAX`: none), as on the CPU.
    pub seed_of: &'a [u32],
}

/// The four steps, bound to one solver, one atlas and one append pass.
pub struct EmitPass {
    select: BoundKernel,
    block_totals: BoundKernel,
    scan_totals: BoundKernel,
    scan_blocks: BoundKernel,
    write: BoundKernel,
    take: BoundKernel,
    seed_groups: u32,
    texel_groups: u32,
    scan_block_count: u32,
    /// `vec4<f32>` per seed: (w, keep, T, emits).
    pub decision: wgpu::Buffer,
    /// `u32` per seed: the request slots after the scan.
    pub slots: wgpu::Buffer,
    seed_count: u32,
    /// The `EmitParams` uniform and what it was made with.
    params: wgpu::Buffer,
    gpu_params: EmitParamsGpu,
}

fn groups(n: u32) -> u32 {
    n.div_ceil(WORKGROUP).max(1)
}

impl EmitPass {
    /// Emission from the seeds of `footprints` into `append`'s requests, for the solver whose
    /// buffers `sources` holds; `material` is the emitted particles' material index.
    pub fn new(
        ctx: &GpuContext,
        sources: &CouplingSources<'_>,
        append: &AppendPass,
        footprints: &Footprints,
        texels: &EmitTexels<'_>,
        params: &EmitParams,
        material: u32,
    ) -> Result<Self, ShaderError> {
        let device = &ctx.device;
        let seed_count = footprints.len() as u32;
        let texel_count = texels.seed_of.len() as u32;
        let scan_block_count = seed_count.div_ceil(SCAN_BLOCK).max(1);
        let gpu_params = EmitParamsGpu {
            particle_mass: params.particle_mass as f32,
            emit_weight: params.emit_weight as f32,
            wetting_time: params.wetting_time as f32,
            contact_radius: params.contact_radius as f32,
            seed_count,
            texel_count,
            material,
            scan_blocks: scan_block_count,
        };
        let init = |label: &str, contents: &[u8], usage: wgpu::BufferUsages| {
            // Storage buffers may not be empty: at least one element of zeros.
            let fallback = [0u8; 16];
            let contents = if contents.is_empty() {
                &fallback[..]
            } else {
                contents
            };
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage,
            })
        };
        let read_only = wgpu::BufferUsages::STORAGE;
        let scratch = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC;
        let uniform_buffer = init(
            "emit params",
            bytemuck::bytes_of(&gpu_params),
            wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        );
        let seeds: Vec<[f32; 4]> = footprints
            .positions
            .iter()
            .map(|p| p.as_vec3().extend(0.0).to_array())
            .collect();
        let seeds = init("emit seeds", bytemuck::cast_slice(&seeds), read_only);
        let seed_start = init(
            "emit seed start",
            bytemuck::cast_slice(&footprints.offsets),
            read_only,
        );
        let seed_texels = init(
            "emit seed texels",
            bytemuck::cast_slice(&footprints.texels),
            read_only,
        );
        let texel_seed = init(
            "emit texel seed",
            bytemuck::cast_slice(texels.seed_of),
            read_only,
        );
        let zeros = |label: &str, bytes: u64| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: bytes.max(16),
                usage: scratch,
                mapped_at_creation: false,
            })
        };
        let decision = zeros("emit decision", seed_count as u64 * 16);
        let slots = zeros("emit slots", seed_count as u64 * 4);
        let block_sums = zeros("emit block sums", scan_block_count as u64 * 4);

        let constants = wgsl_constants();
        let shader = |file: &str| Shader::new(ctx, file, &constants);
        let select = shader("phase_emit_select.wgsl")?
            .compute(
                ctx,
                "select_seeds",
                &[
                    uniform("params"),
                    uniform("emit"),
                    storage_read("state"),
                    storage_read("seeds"),
                    storage_read("seed_start"),
                    storage_read("seed_texels"),
                    storage_read("texel_mass"),
                    storage_read("texel_temperature"),
                    storage_read("texel_contact"),
                    storage_read("cells"),
                    storage_read("sorted_position"),
                    storage_rw("decision"),
                    storage_rw("slots"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("params", sources.params),
                    ("emit", &uniform_buffer),
                    ("state", sources.state),
                    ("seeds", &seeds),
                    ("seed_start", &seed_start),
                    ("seed_texels", &seed_texels),
                    ("texel_mass", texels.mass),
                    ("texel_temperature", texels.temperature),
                    ("texel_contact", texels.last_contact),
                    ("cells", sources.cells),
                    ("sorted_position", sources.sorted_position),
                    ("decision", &decision),
                    ("slots", &slots),
                ],
            )?;
        let scan = shader("phase_emit_scan.wgsl")?;
        let scan_bindings = [
            uniform("emit"),
            storage_rw("data"),
            storage_rw("block_sums"),
        ];
        let scan_buffers = [
            ("emit", &uniform_buffer),
            ("data", &slots),
            ("block_sums", &block_sums),
        ];
        let block_totals = scan
            .compute(ctx, "block_totals", &scan_bindings)?
            .bind(ctx, &scan_buffers)?;
        let scan_totals = scan
            .compute(
                ctx,
                "scan_totals",
                &[uniform("emit"), storage_rw("block_sums")],
            )?
            .bind(
                ctx,
                &[("emit", &uniform_buffer), ("block_sums", &block_sums)],
            )?;
        let scan_blocks = scan
            .compute(ctx, "scan_blocks", &scan_bindings)?
            .bind(ctx, &scan_buffers)?;
        let write = shader("phase_emit_write.wgsl")?
            .compute(
                ctx,
                "write_requests",
                &[
                    uniform("emit"),
                    storage_read("seeds"),
                    storage_rw("decision"),
                    storage_read("slots"),
                    storage_read("live"),
                    storage_rw("requests"),
                    storage_rw("request_count"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("emit", &uniform_buffer),
                    ("seeds", &seeds),
                    ("decision", &decision),
                    ("slots", &slots),
                    ("live", sources.live),
                    ("requests", append.requests()),
                    ("request_count", append.request_count()),
                ],
            )?;
        let take = shader("phase_emit_take.wgsl")?
            .compute(
                ctx,
                "take_mass",
                &[
                    uniform("emit"),
                    storage_read("texel_seed"),
                    storage_read("decision"),
                    storage_rw("texel_mass"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("emit", &uniform_buffer),
                    ("texel_seed", &texel_seed),
                    ("decision", &decision),
                    ("texel_mass", texels.mass),
                ],
            )?;
        Ok(Self {
            select,
            block_totals,
            scan_totals,
            scan_blocks,
            write,
            take,
            seed_groups: groups(seed_count),
            texel_groups: groups(texel_count),
            scan_block_count,
            decision,
            slots,
            seed_count,
            params: uniform_buffer,
            gpu_params,
        })
    }

    /// A live edit of the emission threshold or the wetting time (from the next recorded step
    /// on; the particle mass and the contact radius are the scene's).
    pub fn set_params(&self, ctx: &GpuContext, params: &EmitParams) {
        let p = EmitParamsGpu {
            emit_weight: params.emit_weight as f32,
            wetting_time: params.wetting_time as f32,
            ..self.gpu_params
        };
        ctx.queue
            .write_buffer(&self.params, 0, bytemuck::bytes_of(&p));
    }

    /// Records the four steps (nothing without seeds). Record the [`AppendPass`] after it.
    pub fn encode(&self, encoder: &mut wgpu::CommandEncoder) {
        if self.seed_count == 0 {
            return;
        }
        let mut c = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("emit particles"),
            timestamp_writes: None,
        });
        self.select.dispatch(&mut c, self.seed_groups, 1, 1);
        self.block_totals
            .dispatch(&mut c, self.scan_block_count, 1, 1);
        self.scan_totals.dispatch(&mut c, 1, 1, 1);
        self.scan_blocks
            .dispatch(&mut c, self.scan_block_count, 1, 1);
        self.write.dispatch(&mut c, self.seed_groups, 1, 1);
        self.take.dispatch(&mut c, self.texel_groups, 1, 1);
    }
}
