//! Texel temperatures on the GPU (Eq. 3.12, design note §2.4; Alg. 4.1 l. 14):
//! `shaders/phase_texel_temperature.wgsl`, one thread per texel gathering its static CSR list of
//! rigid particles ([`crate::phase::atlas::TexelRigid`]) from the solver's `boundary_thermal`.
//! The twin is [`crate::phase::atlas::TexelAtlas::texel_temperatures`] (f64). The dispatch is
//! indirect over a fixed argument buffer (the texel count is static); the pass is a pure gather
//! of the current T_k, so running it on a skipped step changes nothing.

use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

use crate::gpu::pass::{storage_read, storage_rw, uniform};
use crate::gpu::{BoundKernel, Constant, GpuContext, Shader, ShaderError};
use crate::phase::atlas::{BoundaryTemperature, TexelAtlas, TexelRigid};

/// Threads per workgroup.
pub const TEXEL_WG: u32 = 64;
/// Most workgroups along x (then rows along y).
pub const TEXEL_MAX_GROUPS: u32 = 65_535;

pub const CONSTANTS: &[Constant] = &[
    Constant::u32("TEXEL_WG", TEXEL_WG),
    Constant::u32("TEXEL_MAX_GROUPS", TEXEL_MAX_GROUPS),
];

/// Kept in sync with `TexelTemperatureParams` in shaders/phase_texel_temperature.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct TexelTemperatureParams {
    pub texel_count: u32,
    pub _pad0: u32,
    pub _pad1: u32,
    pub _pad2: u32,
}

/// (x, y, 1) workgroups for `n` threads of [`TEXEL_WG`], (0, 0, 0) for none.
pub fn texel_groups(n: u32) -> [u32; 3] {
    let groups = n.div_ceil(TEXEL_WG);
    let x = groups.min(TEXEL_MAX_GROUPS);
    if x == 0 {
        return [0, 0, 0];
    }
    [x, groups.div_ceil(x), 1]
}

/// The pass, bound to one atlas and the solver's `boundary_thermal`.
pub struct TexelTemperaturePass {
    kernel: BoundKernel,
    args: wgpu::Buffer,
    /// T_t per texel (`f32`, °C), written by [`Self::record`].
    pub temperature: wgpu::Buffer,
    /// The boundary of each texel (`u32`).
    pub texel_boundary: wgpu::Buffer,
    pub texel_count: u32,
}

impl TexelTemperaturePass {
    /// The pass for `atlas` with `per_boundary` ([`TexelAtlas::boundary_temperatures`]),
    /// `rigid` (the atlas's neighbourhood with particle indices in `boundary_thermal`'s order:
    /// [`TexelRigid::remapped`]) and `boundary_thermal` ((T_k, κ) per boundary particle,
    /// `vec2<f32>`).
    pub fn new(
        ctx: &GpuContext,
        atlas: &TexelAtlas,
        per_boundary: &[BoundaryTemperature],
        rigid: &TexelRigid,
        boundary_thermal: &wgpu::Buffer,
    ) -> Result<Self, ShaderError> {
        let device = &ctx.device;
        let texel_count = atlas.texel_count() as u32;
        // Bindings must not be empty: one placeholder word.
        let init = |label: &str, bytes: &[u8], usage: wgpu::BufferUsages| {
            let placeholder = [0u8; 16];
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: if bytes.is_empty() {
                    &placeholder
                } else {
                    bytes
                },
                usage,
            })
        };
        let storage = wgpu::BufferUsages::STORAGE;
        let params = init(
            "texel temperature params",
            bytemuck::bytes_of(&TexelTemperatureParams {
                texel_count,
                ..Default::default()
            }),
            wgpu::BufferUsages::UNIFORM,
        );
        let texel_boundary = init(
            "texel boundary",
            bytemuck::cast_slice(&atlas.boundaries),
            storage | wgpu::BufferUsages::COPY_SRC,
        );
        let boundary_temperature: Vec<[f32; 2]> = per_boundary
            .iter()
            .map(|b| [b.value as f32, b.dynamic as u8 as f32])
            .collect();
        let boundary_temperature = init(
            "texel boundary temperature",
            bytemuck::cast_slice(&boundary_temperature),
            storage,
        );
        let start = init(
            "texel rigid start",
            bytemuck::cast_slice(&rigid.start),
            storage,
        );
        let particle = init(
            "texel rigid particle",
            bytemuck::cast_slice(&rigid.particle),
            storage,
        );
        let weight: Vec<f32> = rigid.weight.iter().map(|&w| w as f32).collect();
        let weight = init("texel rigid weight", bytemuck::cast_slice(&weight), storage);
        let temperature = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("texel temperature"),
            size: (texel_count.max(1) as u64) * 4,
            usage: storage | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let args = init(
            "texel temperature args",
            bytemuck::cast_slice(&texel_groups(texel_count)),
            storage | wgpu::BufferUsages::INDIRECT,
        );
        let kernel = Shader::new(ctx, "phase_texel_temperature.wgsl", CONSTANTS)?
            .compute(
                ctx,
                "texel_temperature_main",
                &[
                    uniform("params"),
                    storage_read("texel_boundary"),
                    storage_read("boundary_temperature"),
                    storage_read("rigid_start"),
                    storage_read("rigid_particle"),
                    storage_read("rigid_weight"),
                    storage_read("boundary_thermal"),
                    storage_rw("texel_temperature"),
                ],
            )?
            .bind(
                ctx,
                &[
                    ("params", &params),
                    ("texel_boundary", &texel_boundary),
                    ("boundary_temperature", &boundary_temperature),
                    ("rigid_start", &start),
                    ("rigid_particle", &particle),
                    ("rigid_weight", &weight),
                    ("boundary_thermal", boundary_thermal),
                    ("texel_temperature", &temperature),
                ],
            )?;
        Ok(Self {
            kernel,
            args,
            temperature,
            texel_boundary,
            texel_count,
        })
    }

    /// Records the pass into `pass`.
    pub fn record(&self, pass: &mut wgpu::ComputePass<'_>) {
        self.kernel.dispatch_indirect(pass, &self.args, 0);
    }
}
