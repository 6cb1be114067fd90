//! Rigid surfaces drawn as lit, wettable surfaces (dissertation Sec. 4.2.3, Fig. 4.6; design
//! note §2.13 "Rigid surfaces and wetness"). Shader: `shaders/rigid.wgsl`, its shading and film
//! functions in `shaders/common/rigid_film.wgsl` (CPU twins here: [`texel_area`],
//! [`fog_fraction`], [`trail_weight`], [`shade`]).
//!
//! The geometry comes from the texel atlas's charts ([`crate::phase::chart`]): every chart is an
//! instanced grid of quads over its parameter square, mapped onto the surface on the GPU, so a
//! fragment knows its (u, v), its exact normal and its texel. A texel's water film m_t fogs the
//! surface (fraction f = m_t / m^max_t, or m_t / (reference_film · A_t) where m^max_t = 0),
//! blending it towards a diffuse fog colour and roughening it — the thesis's "rough material
//! where the roughness was controlled by the water mass textures"; texels touched by a particle
//! less than `trail_time` ago show as darker, glossier trails (§2.10).
//!
//! Containers are cut away (`render.rigid.cutaway`): only the walls on the far side of their
//! inside are drawn. Each fragment records its view depth in the per-pixel clip buffer where
//! the volume ray casting stops (as the stream feathers do), so fluid behind a wall is hidden.

use bytemuck::{Pod, Zeroable};
use glam::{DVec3, Vec3};

use super::particles::CameraUniform;
use crate::gpu::pass::{storage_read, storage_rw, uniform, BindGroups, PassLayout, Shader};
use crate::gpu::{Constant, GpuContext};
use crate::phase::chart::{Chart, ChartShape, GpuChart};
use crate::settings::{Boundary, RenderSettings};

/// `RigidParams::flags`: the film buffers are bound (else every surface is dry).
pub const RIGID_TEXELS: u32 = 1;
/// `RigidStyle::flags`: cut the boundary's near walls away (containers).
pub const STYLE_CUTAWAY: u32 = 1;
/// How much a fresh trail darkens the albedo (fraction).
pub const TRAIL_DARKENING: f32 = 0.35;
/// A fresh trail's roughness relative to the dry surface's (< 1: glossier).
pub const TRAIL_ROUGHNESS: f32 = 0.6;
/// Quads per side of a chart's grid at most.
pub const MAX_TESSELLATION: u32 = 64;
/// Vertices of one quad (two triangles).
const QUAD_VERTICES: u32 = 6;

/// The prelude of rigid.wgsl.
pub fn wgsl_constants() -> Vec<Constant> {
    vec![
        Constant::u32("RIGID_TEXELS", RIGID_TEXELS),
        Constant::u32("STYLE_CUTAWAY", STYLE_CUTAWAY),
    ]
}

/// Keep in sync with `RigidParams` in shaders/rigid.wgsl (tests/shaders.rs checks the layout).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct RigidParams {
    pub view: [[f32; 4]; 4],
    pub proj: [[f32; 4]; 4],
    pub light: [f32; 3],
    pub ambient: f32,
    pub fog_color: [f32; 3],
    pub specular: f32,
    pub roughness: [f32; 2],
    pub trail_look: [f32; 2],
    pub time: f32,
    pub trail_time: f32,
    pub reference_film: f32,
    pub flags: u32,
    pub size: [u32; 2],
    pub _pad: [u32; 2],
}

/// Keep in sync with `RigidStyle` in shaders/rigid.wgsl: one per boundary.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct RigidStyle {
    /// Dry colour, linear.
    pub color: [f32; 3],
    /// STYLE_* bits.
    pub flags: u32,
    /// The centre a container's walls are cut away from.
    pub centre: [f32; 3],
    pub _pad: u32,
}

/// Keep in sync with `RigidChartDraw` in shaders/rigid.wgsl: one per chart.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct RigidChartDraw {
    /// Quads along u and v.
    pub tess: [u32; 2],
    pub _pad: [u32; 2],
}

/// Quads along u and v of a chart's grid: flat where the map is linear (planes, a cylinder's
/// axis), else about one per 3° of arc (a sphere face spans 90°, a cylinder or ring 360°),
/// at most [`MAX_TESSELLATION`] per side, so that spheres and cylinders look round.
pub fn tessellation(chart: &Chart) -> (u32, u32) {
    let cap = |n: u32| n.clamp(1, MAX_TESSELLATION);
    match chart.shape {
        ChartShape::Plane { .. } => (1, 1),
        ChartShape::SphereFace { .. } => (cap(32), cap(32)),
        ChartShape::Cylinder { .. } => (cap(MAX_TESSELLATION), 1),
        // r(u) = √(r0² + u(r1² − r0²)) is not linear in u: a few rings.
        ChartShape::Annulus { .. } => (cap(8), cap(MAX_TESSELLATION)),
    }
}

/// See [`crate::phase::atlas::surface_charts`] (geometry, kept beside the atlas's charts).
pub use crate::phase::atlas::surface_charts;

/// The exact area of atlas texel `texel` of `chart` (as `rigid_texel_area` in WGSL).
pub fn texel_area(chart: &Chart, texel: u32) -> f64 {
    let local = texel - chart.offset;
    chart.texel_area(local % chart.nu, local / chart.nu)
}

/// Fog fraction of a texel (as `rigid_fog` in WGSL): f = clamp(m_t / m_ref, 0, 1) with
/// m_ref = m^max_t, or `reference_film` (kg/m²) × A_t where m^max_t is 0.
pub fn fog_fraction(mass: f64, max_mass: f64, area: f64, reference_film: f64) -> f64 {
    let reference = if max_mass > 0.0 {
        max_mass
    } else {
        reference_film * area
    };
    if reference > 0.0 {
        (mass / reference).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// Trail weight of a texel last touched `age` = τ − t_contact seconds ago (as `rigid_trail`):
/// 1 at the contact, 0 from `trail_time` on, 0 for a future contact or without trails.
pub fn trail_weight(age: f64, trail_time: f64) -> f64 {
    if trail_time > 0.0 && age >= 0.0 && age < trail_time {
        1.0 - age / trail_time
    } else {
        0.0
    }
}

/// How a surface point is lit (the arguments of `rigid_shade` that are not per point).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shading {
    /// Towards the light, unit.
    pub light: DVec3,
    pub ambient: f64,
    pub specular: f64,
    /// Linear colours.
    pub fog_color: DVec3,
    /// [dry, wet].
    pub roughness: [f64; 2],
}

/// The lit colour, linear (CPU twin of `rigid_shade` in shaders/common/rigid_film.wgsl): `n`
/// and `view_dir` unit vectors, `base` the dry colour, `fog` and `trail` in [0, 1].
pub fn shade(s: &Shading, base: DVec3, n: DVec3, view_dir: DVec3, fog: f64, trail: f64) -> DVec3 {
    let [dry, wet] = s.roughness;
    let albedo = base.lerp(s.fog_color, fog) * (1.0 - TRAIL_DARKENING as f64 * trail);
    let r = (dry + (wet - dry) * fog) * (1.0 - trail) + TRAIL_ROUGHNESS as f64 * dry * trail;
    let shininess = (2.0 / (r * r) - 2.0).max(1.0);
    // Beckmann's peak ∝ 1/r², relative to the dry surface's: a fogged highlight dims.
    let peak = ((dry / r) * (dry / r)).min(2.0);
    let diffuse = n.dot(s.light).max(0.0);
    let h = (s.light + view_dir).normalize();
    let spec = s.specular * peak * n.dot(h).max(0.0).powf(shininess);
    (albedo * (s.ambient + (1.0 - s.ambient) * diffuse) + DVec3::splat(spec))
        .clamp(DVec3::ZERO, DVec3::ONE)
}

/// The film of the atlas's texels, per texel f32 at the atlas index (`chart.offset + j·nu + i`).
#[derive(Clone, Copy)]
pub struct RigidTexels<'a> {
    /// m_t (kg).
    pub film_mass: &'a wgpu::Buffer,
    /// m^max_t (kg); 0 where a texel takes the reference film.
    pub max_mass: &'a wgpu::Buffer,
    /// Simulated time of the last particle contact (s); never touched: below τ − trail_time
    /// (e.g. −1e30).
    pub last_contact: &'a wgpu::Buffer,
}

/// What a frame draws of the rigid surfaces when the texel atlas is there.
#[derive(Clone, Copy)]
pub struct RigidView<'a> {
    /// The atlas's charts (`Chart::boundary` indexes the frame's boundaries).
    pub charts: &'a [Chart],
    /// The film buffers; `None`: dry surfaces.
    pub texels: Option<RigidTexels<'a>>,
    /// Simulated time τ (s), against which the trails' ages are measured.
    pub time: f32,
}

/// The per-boundary styles: dry colour (linear) from `render.rigid.colors` / `color`, and the
/// cut-away of containers (with `render.rigid.cutaway`) about their centre. One entry more than
/// the boundaries: the style of charts whose boundary index lies beyond them.
pub fn styles(settings: &RenderSettings, boundaries: &[Boundary]) -> Vec<RigidStyle> {
    let r = &settings.rigid;
    let linear = |c: [f32; 3]| c.map(super::srgb_to_linear);
    let mut out: Vec<RigidStyle> = boundaries
        .iter()
        .enumerate()
        .map(|(i, b)| {
            let (flags, centre) = match b {
                Boundary::Container { min, max, .. } if r.cutaway => (
                    STYLE_CUTAWAY,
                    ((Vec3::from(*min) + Vec3::from(*max)) * 0.5).to_array(),
                ),
                _ => (0, [0.0; 3]),
            };
            RigidStyle {
                color: linear(r.color_of(i)),
                flags,
                centre,
                _pad: 0,
            }
        })
        .collect();
    out.push(RigidStyle {
        color: linear(r.color),
        ..Default::default()
    });
    out
}

/// Owns the surface pipeline, its checked layout, the chart buffers and the dummy film.
pub struct RigidRenderer {
    pipeline: wgpu::RenderPipeline,
    layout: PassLayout,
    params: wgpu::Buffer,
    /// Charts, their tessellations and styles, rebuilt when the charts or styles change.
    charts: Option<ChartBuffers>,
    /// One-entry film buffers of frames without texels.
    dry: wgpu::Buffer,
    /// The bind groups and what they point at: charts' generation, film buffers, clip buffer.
    group: Option<(BindGroups, u64, [wgpu::Buffer; 4])>,
}

struct ChartBuffers {
    built_for: (Vec<Chart>, Vec<RigidStyle>),
    generation: u64,
    charts: wgpu::Buffer,
    draws: wgpu::Buffer,
    styles: wgpu::Buffer,
    /// Quads per chart.
    quads: Vec<u32>,
}

impl RigidRenderer {
    pub fn new(
        ctx: &GpuContext,
        color_format: wgpu::TextureFormat,
        depth_format: wgpu::TextureFormat,
    ) -> Self {
        let device = &ctx.device;
        let (shader, layout) = Shader::new(ctx, "rigid.wgsl", &wgsl_constants())
            .and_then(|shader| {
                let layout = shader.layout(
                    ctx,
                    &["vs_main", "fs_main"],
                    wgpu::ShaderStages::VERTEX_FRAGMENT,
                    &[
                        uniform("params"),
                        storage_read("charts"),
                        storage_read("draws"),
                        storage_read("styles"),
                        storage_read("film_mass"),
                        storage_read("max_mass"),
                        storage_read("last_contact"),
                        storage_rw("clip_depth"),
                    ],
                )?;
                Ok((shader, layout))
            })
            .unwrap_or_else(|e| panic!("rigid surface pass: {e}"));
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("rigid surfaces"),
            layout: Some(&layout.pipeline_layout),
            vertex: wgpu::VertexState {
                module: &shader.module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                // Two-sided: the fragment decides (cut-away, walls seen from inside).
                cull_mode: None,
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: depth_format,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &shader.module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(color_format.into())],
            }),
            multiview_mask: None,
            cache: None,
        });
        let params = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("rigid params"),
            size: std::mem::size_of::<RigidParams>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let dry = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("rigid dry film"),
            size: 16,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self {
            pipeline,
            layout,
            params,
            charts: None,
            dry,
            group: None,
        }
    }

    /// Uploads the frame's parameters and, when they changed, the charts and styles; binds the
    /// film buffers of `texels` (dummies and dry surfaces without) and the clip buffer
    /// `clip_depth` (`size.0 × size.1` u32, cleared by the caller). No charts: nothing to draw.
    #[allow(clippy::too_many_arguments)]
    pub fn prepare(
        &mut self,
        ctx: &GpuContext,
        camera: &CameraUniform,
        size: (u32, u32),
        settings: &RenderSettings,
        charts: &[Chart],
        styles: Vec<RigidStyle>,
        texels: Option<RigidTexels<'_>>,
        time: f32,
        clip_depth: &wgpu::Buffer,
    ) {
        let r = &settings.rigid;
        let light = Vec3::from(settings.light_direction).normalize_or(Vec3::Z);
        let params = RigidParams {
            view: camera.view,
            proj: camera.proj,
            light: light.to_array(),
            ambient: settings.ambient.clamp(0.0, 1.0),
            fog_color: r.fog_color.map(super::srgb_to_linear),
            specular: settings.specular,
            roughness: r.roughness,
            trail_look: [TRAIL_DARKENING, TRAIL_ROUGHNESS],
            time,
            trail_time: r.trail_time,
            reference_film: r.reference_film,
            flags: if texels.is_some() { RIGID_TEXELS } else { 0 },
            size: [size.0, size.1],
            _pad: [0; 2],
        };
        ctx.queue
            .write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
        let stale = self
            .charts
            .as_ref()
            .is_none_or(|c| c.built_for.0 != charts || c.built_for.1 != styles);
        if stale {
            let generation = self.charts.as_ref().map_or(0, |c| c.generation + 1);
            self.charts = (!charts.is_empty()).then(|| {
                let gpu: Vec<GpuChart> = charts.iter().map(Chart::gpu).collect();
                let tess: Vec<(u32, u32)> = charts.iter().map(tessellation).collect();
                let draws: Vec<RigidChartDraw> = tess
                    .iter()
                    .map(|&(u, v)| RigidChartDraw {
                        tess: [u, v],
                        _pad: [0; 2],
                    })
                    .collect();
                let storage = |label, bytes: &[u8]| {
                    let buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
                        label: Some(label),
                        size: bytes.len() as u64,
                        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                        mapped_at_creation: false,
                    });
                    ctx.queue.write_buffer(&buffer, 0, bytes);
                    buffer
                };
                ChartBuffers {
                    generation,
                    charts: storage("rigid charts", bytemuck::cast_slice(&gpu)),
                    draws: storage("rigid chart draws", bytemuck::cast_slice(&draws)),
                    styles: storage("rigid styles", bytemuck::cast_slice(&styles)),
                    quads: tess.iter().map(|(u, v)| u * v).collect(),
                    built_for: (charts.to_vec(), styles),
                }
            });
            if self.charts.is_none() {
                // Keep the generation counting for the next charts.
                self.group = None;
            }
        }
        let Some(c) = &self.charts else {
            return;
        };
        let film = match texels {
            Some(t) => [
                t.film_mass.clone(),
                t.max_mass.clone(),
                t.last_contact.clone(),
            ],
            None => [self.dry.clone(), self.dry.clone(), self.dry.clone()],
        };
        let key = [
            film[0].clone(),
            film[1].clone(),
            film[2].clone(),
            clip_depth.clone(),
        ];
        if self
            .group
            .as_ref()
            .is_none_or(|(_, g, k)| *g != c.generation || *k != key)
        {
            let groups = self
                .layout
                .bind_buffers(
                    ctx,
                    &[
                        ("params", &self.params),
                        ("charts", &c.charts),
                        ("draws", &c.draws),
                        ("styles", &c.styles),
                        ("film_mass", &film[0]),
                        ("max_mass", &film[1]),
                        ("last_contact", &film[2]),
                        ("clip_depth", clip_depth),
                    ],
                )
                .unwrap_or_else(|e| panic!("rigid surface pass: {e}"));
            self.group = Some((groups, c.generation, key));
        }
    }

    /// True when the last [`Self::prepare`] left charts to draw.
    pub fn has_charts(&self) -> bool {
        self.charts.is_some() && self.group.is_some()
    }

    /// Draws every chart of the last [`Self::prepare`]: one instanced grid per chart.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>) {
        let (Some(c), Some((groups, _, _))) = (&self.charts, &self.group) else {
            return;
        };
        pass.set_pipeline(&self.pipeline);
        groups.set_render(pass);
        for (k, quads) in c.quads.iter().enumerate() {
            let k = k as u32;
            pass.draw(0..quads * QUAD_VERTICES, k..k + 1);
        }
    }
}
