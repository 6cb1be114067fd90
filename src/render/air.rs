//! Seeing the air (ch. 4, issue 17 item 6): the air grid's temperature, vapour density,
//! relative humidity or speed ray cast through the grid box by emission–absorption and
//! composited over the frame (shaders/air_render.wgsl).
//!
//! Composition order (`render::frame`): the feathers, the particles or the particle volume and
//! the outlines are drawn first; then one full-screen pass marches each pixel's ray through
//! the grid box from the near plane to the depth buffer (what the opaque parts wrote) and puts
//! the air over the colour: out = C + T · dst. The particle volume writes no depth, so air
//! behind the liquid is drawn over it too (thin air barely shows there; a correct interleave
//! needs the volume's per-pixel depth, which the ray caster does not keep).
//!
//! Sampling: the cell fields trilinear between cell centres over the air (and inlet) cells
//! only, their weight (the "coverage") scaling the absorption, so liquid and solid cells read as
//! empty; velocity trilinear per component on its own staggered grid. Relative humidity is
//! computed from the interpolated T_c and ρ_c (Eq. 4.4 in kelvin over Magnus, Eq. 4.5).
//! Steps: equal steps of at most `render.air.step` cells spanning the ray's segment in the box
//! exactly, one midpoint sample each, at most [`MAX_STEPS`]; the ray stops at transmittance
//! [`MIN_TRANSMITTANCE`].
//!
//! [`render_reference`] is the f64 CPU twin, [`sample_cells`] and [`velocity_at`] the twins of
//! shaders/common/air_sample.wgsl (the stream feathers' air flux reads them too).

use bytemuck::{Pod, Zeroable};
use glam::{DMat4, DVec3, DVec4, Mat4};

use super::colormap::{opacity_at, ColorMap};
use super::particles::CameraUniform;
use super::transfer::{transfer_at, TF_SIZE};
use crate::air::gpu::AirBuffers;
pub use crate::air::sample::{holds, sample_cells, velocity_at};
use crate::air::{AirFields, AirGrid};
use crate::gpu::{GpuContext, GpuTimer, Shader, ShaderError};
use crate::settings::{AirQuantity, AirRenderSettings};

/// Specific gas constant of water vapour R_w [J/(kg K)] (design note §1.2, Eq. 4.4).
pub const R_W: f64 = 461.5;
/// Magnus formula (Eq. 4.5, Sonntag/WMO over water): p_sat = P · exp(A T / (B + T)), T in °C.
pub const MAGNUS_P: f64 = 611.2;
pub const MAGNUS_A: f64 = 17.62;
pub const MAGNUS_B: f64 = 243.12;
pub const KELVIN: f64 = 273.15;

/// Most march steps of one ray (`render.max_steps`); more would be limited by llvmpipe's
/// 65 535 loop iterations per invocation (each step runs up to 25 corner iterations).
pub const MAX_STEPS: u32 = 1024;
/// Transmittance at which a ray stops (opacity 0.99; `AIR_RS_MIN_T` in WGSL).
pub const MIN_TRANSMITTANCE: f64 = 0.01;

/// Saturation vapour pressure [Pa] at `t` °C (Magnus, Eq. 4.5).
pub fn saturation_pressure(t: f64) -> f64 {
    MAGNUS_P * (MAGNUS_A * t / (MAGNUS_B + t)).exp()
}

/// Relative humidity p_c / p_sat(T) of vapour density `rho` [kg/m³] at `t` °C: the ideal gas
/// p_c = ρ_c R_w T_K (Eq. 4.4 with kelvin, design note A1) over Eq. 4.5.
pub fn relative_humidity(rho: f64, t: f64) -> f64 {
    rho * R_W * (t + KELVIN) / saturation_pressure(t)
}

/// The air a frame shows: the grid's buffers (which hold the grid).
#[derive(Clone, Copy)]
pub struct AirView<'a> {
    pub buffers: &'a AirBuffers,
}

impl<'a> AirView<'a> {
    pub fn new(buffers: &'a AirBuffers) -> Self {
        Self { buffers }
    }
    pub fn grid(&self) -> &AirGrid {
        &self.buffers.grid
    }
}

/// Parameters of the air pass (`AirRenderParams` in shaders/air_render.wgsl).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct AirRenderParams {
    /// (proj · view)⁻¹.
    pub inv_view_proj: [[f32; 4]; 4],
    pub size: [u32; 2],
    /// [`AirQuantity::index`].
    pub quantity: u32,
    pub max_steps: u32,
    pub range_min: f32,
    pub range_max: f32,
    /// κ where the opacity curve is 1 [1/m].
    pub absorption: f32,
    /// March step [m].
    pub step: f32,
}

impl AirRenderParams {
    pub fn new(
        camera: &CameraUniform,
        size: (u32, u32),
        settings: &AirRenderSettings,
        grid: &AirGrid,
    ) -> Self {
        let inv: Mat4 = (camera.proj() * camera.view()).inverse();
        let [lo, hi] = settings.value_range();
        Self {
            inv_view_proj: inv.to_cols_array_2d(),
            size: [size.0.max(1), size.1.max(1)],
            quantity: settings.quantity.index(),
            max_steps: MAX_STEPS,
            range_min: lo,
            range_max: hi,
            absorption: settings.absorption,
            step: (settings.step as f64 * grid.dx) as f32,
        }
    }
}

/// The air's transfer function table: the colour map's linear RGB and the opacity curve at
/// [`TF_SIZE`] points over [0, 1].
pub fn air_transfer_table(colormap: &ColorMap, settings: &AirRenderSettings) -> Vec<[f32; 4]> {
    let curve = settings.opacity_curve();
    (0..TF_SIZE)
        .map(|i| {
            let q = i as f32 / (TF_SIZE - 1) as f32;
            let c = colormap.sample(q);
            [c[0], c[1], c[2], opacity_at(curve, q)]
        })
        .collect()
}

/// The quantity shown at `p` and the air coverage there (`quantity_at` in air_render.wgsl).
pub fn quantity_at(
    grid: &AirGrid,
    fields: &AirFields<f64>,
    quantity: AirQuantity,
    p: DVec3,
) -> (f64, f64) {
    let (t, rho, coverage) = sample_cells(grid, fields, p);
    let v = match quantity {
        AirQuantity::Temperature => t,
        AirQuantity::Vapour => rho,
        AirQuantity::RelativeHumidity => relative_humidity(rho, t),
        AirQuantity::Speed | AirQuantity::None => velocity_at(grid, &fields.velocity, p).length(),
    };
    (v, coverage)
}

/// One pixel of the air pass: the radiance C (linear RGB) and transmittance T it puts over the
/// frame (out = C + T · dst), or `None` where the ray misses the grid box (nothing drawn).
pub type AirPixel = Option<([f64; 3], f64)>;

fn unproject(m: &DMat4, ndc: [f64; 2], z: f64) -> DVec3 {
    let v: DVec4 = *m * DVec4::new(ndc[0], ndc[1], z, 1.0);
    v.truncate() / v.w
}

/// The f64 CPU twin of shaders/air_render.wgsl: every pixel of a `params.size` image, row 0
/// at the top; `depth(x, y)` is the depth buffer's value there (1 = nothing drawn).
pub fn render_reference(
    grid: &AirGrid,
    fields: &AirFields<f64>,
    params: &AirRenderParams,
    transfer: &[[f32; 4]],
    depth: &dyn Fn(u32, u32) -> f32,
) -> Vec<AirPixel> {
    let m = DMat4::from_cols_array_2d(&params.inv_view_proj.map(|c| c.map(|v| v as f64)));
    let [w, h] = params.size;
    let quantity = AirQuantity::ALL
        .get(params.quantity as usize)
        .copied()
        .unwrap_or(AirQuantity::Speed);
    let lo = grid.origin;
    let hi = grid.max_corner();
    let span = (params.range_max as f64 - params.range_min as f64).max(1e-30);
    let mut out = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let ndc = [
                (x as f64 + 0.5) / w as f64 * 2.0 - 1.0,
                1.0 - (y as f64 + 0.5) / h as f64 * 2.0,
            ];
            let o = unproject(&m, ndc, 0.0);
            let dir = (unproject(&m, ndc, 0.5) - o).normalize();
            let d = depth(x, y) as f64;
            let t_depth = if d < 1.0 {
                (unproject(&m, ndc, d) - o).dot(dir)
            } else {
                f64::INFINITY
            };
            let nz = dir.to_array().map(|c| {
                if c.abs() < 1e-20 {
                    1e-20f64.copysign(c)
                } else {
                    c
                }
            });
            let inv = DVec3::ONE / DVec3::from(nz);
            let (ta, tb) = ((lo - o) * inv, (hi - o) * inv);
            let t0 = ta.min(tb).max_element().max(0.0);
            let t1 = ta.max(tb).min_element().min(t_depth);
            // Also a miss when either is NaN.
            if t1.partial_cmp(&t0) != Some(std::cmp::Ordering::Greater) {
                out.push(None);
                continue;
            }
            let step = params.step as f64;
            let n = (((t1 - t0) / step).ceil() as u32).clamp(1, params.max_steps);
            let ds = (t1 - t0) / n as f64;
            let mut c = [0.0f64; 3];
            let mut t = 1.0f64;
            for i in 0..n {
                let p = o + (t0 + (i as f64 + 0.5) * ds) * dir;
                let (v, coverage) = quantity_at(grid, fields, quantity, p);
                let (rgb, kappa) = transfer_at(
                    transfer,
                    params.absorption as f64,
                    (v - params.range_min as f64) / span,
                );
                let a = 1.0 - (-kappa * coverage * ds).exp();
                for k in 0..3 {
                    c[k] += t * a * rgb[k];
                }
                t *= 1.0 - a;
                if t < MIN_TRANSMITTANCE {
                    break;
                }
            }
            out.push(Some((c, t)));
        }
    }
    out
}

/// The air pixels over an sRGB RGBA8 image (out = C + T · dst in linear light, as the blend
/// does), in place.
pub fn composite_over(image: &mut [u8], pixels: &[AirPixel]) {
    for (px, air) in image.chunks_mut(4).zip(pixels) {
        let Some((c, t)) = air else { continue };
        for k in 0..3 {
            let dst = super::srgb_to_linear(px[k] as f32 / 255.0) as f64;
            let v = c[k] + t * dst;
            px[k] = (super::linear_to_srgb(v as f32) * 255.0 + 0.5) as u8;
        }
    }
}

/// The bindings of air_render.wgsl's fragment stage, in binding order (checked against the
/// shader's reflection in [`AirRenderer::new`]).
const BINDINGS: [&str; 10] = [
    "render",
    "air_grid",
    "air_temperature",
    "air_vapour",
    "air_kind",
    "air_velocity_x",
    "air_velocity_y",
    "air_velocity_z",
    "transfer",
    "depth",
];

/// The air pass: its pipeline (an explicit layout: the depth texture is bound as a depth
/// texture, which `gpu::pass` does not declare), parameters and transfer table.
pub struct AirRenderer {
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::RenderPipeline,
    params: wgpu::Buffer,
    transfer: wgpu::Buffer,
    /// The colour map and opacity curve the table holds.
    transfer_key: Option<(String, Vec<[f32; 2]>)>,
}

impl AirRenderer {
    pub fn new(ctx: &GpuContext, color_format: wgpu::TextureFormat) -> Result<Self, ShaderError> {
        let shader = Shader::new(ctx, "air_render.wgsl", &crate::air::wgsl_constants())?;
        let used = shader.uses("fs_main")?;
        for r in used {
            if r.group != 0 || BINDINGS.get(r.binding as usize) != Some(&r.name.as_str()) {
                return Err(ShaderError::Binding {
                    file: shader.file.clone(),
                    entry: "fs_main".into(),
                    what: format!(
                        "binding `{}` (group {}, binding {}) is not where AirRenderer binds it",
                        r.name, r.group, r.binding
                    ),
                });
            }
        }
        let buffer = |binding: u32, ty: wgpu::BufferBindingType| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let read = wgpu::BufferBindingType::Storage { read_only: true };
        let mut entries = vec![
            buffer(0, wgpu::BufferBindingType::Uniform),
            buffer(1, wgpu::BufferBindingType::Uniform),
        ];
        entries.extend((2..9).map(|b| buffer(b, read)));
        entries.push(wgpu::BindGroupLayoutEntry {
            binding: 9,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Depth,
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        });
        let device = &ctx.device;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("air render"),
            entries: &entries,
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("air render"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("air render"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &shader.module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &shader.module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                // out = C + T · dst (the shader returns (C, T)); the target's alpha stays.
                targets: &[Some(wgpu::ColorTargetState {
                    format: color_format,
                    blend: Some(crate::render::raycast::EMISSION_OVER_TRANSMITTANCE),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        let params = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("air render params"),
            size: std::mem::size_of::<AirRenderParams>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let transfer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("air render transfer function"),
            size: TF_SIZE as u64 * 16,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Ok(Self {
            layout,
            pipeline,
            params,
            transfer,
            transfer_key: None,
        })
    }

    /// Records the air pass over `target` (its depth in `depth`, a Depth32Float view with
    /// TEXTURE_BINDING) for `settings`; nothing for quantity "none". A colour map that no longer
    /// resolves (a file removed since validation) draws nothing rather than failing the frame.
    #[allow(clippy::too_many_arguments)]
    pub fn draw(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        depth: &wgpu::TextureView,
        size: (u32, u32),
        camera: &CameraUniform,
        settings: &AirRenderSettings,
        air: AirView<'_>,
        timer: &mut GpuTimer,
    ) {
        if settings.quantity == AirQuantity::None {
            return;
        }
        let key = (settings.colormap.clone(), settings.opacity.clone());
        if self.transfer_key.as_ref() != Some(&key) {
            let Ok(map) = ColorMap::resolve(&settings.colormap) else {
                return;
            };
            let table = air_transfer_table(&map, settings);
            ctx.queue
                .write_buffer(&self.transfer, 0, bytemuck::cast_slice(&table));
            self.transfer_key = Some(key);
        }
        let b = air.buffers;
        let params = AirRenderParams::new(camera, size, settings, &b.grid);
        ctx.queue
            .write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
        let buffers: [&wgpu::Buffer; 9] = [
            &self.params,
            &b.grid_uniform,
            &b.temperature,
            &b.vapour,
            &b.kind,
            &b.velocity[0],
            &b.velocity[1],
            &b.velocity[2],
            &self.transfer,
        ];
        let mut entries: Vec<wgpu::BindGroupEntry<'_>> = buffers
            .iter()
            .enumerate()
            .map(|(i, buf)| wgpu::BindGroupEntry {
                binding: i as u32,
                resource: buf.as_entire_binding(),
            })
            .collect();
        entries.push(wgpu::BindGroupEntry {
            binding: 9,
            resource: wgpu::BindingResource::TextureView(depth),
        });
        let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("air render"),
            layout: &self.layout,
            entries: &entries,
        });
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("air"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Load,
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: timer.render_pass_writes("air"),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &group, &[]);
        pass.draw(0..3, 0..1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Eq. 4.5 against the design note's table (§1.2, computed there independently).
    #[test]
    fn magnus_matches_the_design_table() {
        for (t, p) in [
            (0.0, 611.2),
            (20.0, 2332.6),
            (50.0, 12345.0),
            (100.0, 103845.0),
        ] {
            let got = saturation_pressure(t);
            assert!((got - p).abs() / p < 5e-4, "p_sat({t}) = {got}, table {p}");
        }
        // ρ_sat(20 °C) = 17.24 g/m³ (table): saturated air has RH 1.
        assert!((relative_humidity(0.01724, 20.0) - 1.0).abs() < 1e-3);
    }
}
