//! Stream feathers drawn (dissertation Sec. 6.4, shaders/feathers_draw.wgsl): tubes with arrows
//! and barbs expanded in the vertex shader from the traced lines of
//! [`crate::feathers::gpu::FeatherTracer`], depth-tested with the rest of the scene. Each
//! fragment also records its view depth in the clip buffer, where the volume ray casting stops.

use glam::Vec3;

use super::particles::CameraUniform;
use crate::feathers::gpu::{kind_index, TraceShape};
use crate::feathers::gpu_types::{DrawParams, DRAW_COLOR_BY_FLUX};
use crate::gpu::{shader_module, shaders, GpuContext};
use crate::settings::{FeatherSettings, RenderSettings};

/// Integration time per arrow at arrow_scale 1 (s).
pub const ARROW_PERIOD: f32 = 0.1;
/// Tube colour when not coloured by flux (sRGB).
const BASE_COLOR: [f32; 3] = [0.85, 0.85, 0.8];

/// The traced lines a frame draws.
pub struct FeatherLines<'a> {
    pub points: &'a wgpu::Buffer,
    pub lengths: &'a wgpu::Buffer,
    /// The tracer's draw lists and indirect draws (tubes at byte 0, barbs at 16).
    pub segments: &'a wgpu::Buffer,
    pub barb_points: &'a wgpu::Buffer,
    pub draw_args: &'a wgpu::Buffer,
    pub shape: TraceShape,
    pub settings: &'a FeatherSettings,
    /// Concentration at which a tube has `tube_radius` (the data's largest).
    pub concentration_ref: f32,
}

pub struct FeatherRenderer {
    layout: wgpu::BindGroupLayout,
    tube: wgpu::RenderPipeline,
    barb: wgpu::RenderPipeline,
    params: wgpu::Buffer,
    group: Option<(wgpu::BindGroup, [wgpu::Buffer; 5])>,
    draw_args: Option<wgpu::Buffer>,
    shape: TraceShape,
}

impl FeatherRenderer {
    pub fn new(
        ctx: &GpuContext,
        color_format: wgpu::TextureFormat,
        depth_format: wgpu::TextureFormat,
    ) -> Self {
        let device = &ctx.device;
        let entry = |binding: u32, visibility: wgpu::ShaderStages, ty: wgpu::BufferBindingType| {
            wgpu::BindGroupLayoutEntry {
                binding,
                visibility,
                ty: wgpu::BindingType::Buffer {
                    ty,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }
        };
        let vf = wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT;
        let read = wgpu::BufferBindingType::Storage { read_only: true };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("feathers draw"),
            entries: &[
                entry(0, vf, wgpu::BufferBindingType::Uniform),
                entry(1, wgpu::ShaderStages::VERTEX, read),
                entry(2, wgpu::ShaderStages::VERTEX, read),
                entry(
                    3,
                    wgpu::ShaderStages::FRAGMENT,
                    wgpu::BufferBindingType::Storage { read_only: false },
                ),
                entry(4, wgpu::ShaderStages::VERTEX, read),
                entry(5, wgpu::ShaderStages::VERTEX, read),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("feathers draw"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let source = shaders::source(
            "feathers_draw.wgsl",
            &crate::feathers::gpu::wgsl_constants(),
        )
        .expect("compiled-in shaders compose");
        let module = shader_module(device, "feathers_draw.wgsl", &source);
        let pipeline = |label: &str, vs: &str| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some(vs),
                    compilation_options: Default::default(),
                    buffers: &[],
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    // Two-sided: barbs, and open tube ends.
                    cull_mode: None,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: depth_format,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::LessEqual),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("feathers_fs"),
                    compilation_options: Default::default(),
                    targets: &[Some(color_format.into())],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let tube = pipeline("feather tubes", "tube_vs");
        let barb = pipeline("feather barbs", "barb_vs");
        let params = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("feathers draw params"),
            size: std::mem::size_of::<DrawParams>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self {
            layout,
            tube,
            barb,
            params,
            group: None,
            draw_args: None,
            shape: TraceShape {
                seeds: 0,
                max_points: 2,
            },
        }
    }

    /// Uploads the frame's parameters and binds `lines` and the clip buffer `tube_depth`
    /// (`size.0 × size.1` u32, cleared by the caller).
    pub fn prepare(
        &mut self,
        ctx: &GpuContext,
        camera: &CameraUniform,
        size: (u32, u32),
        render: &RenderSettings,
        lines: &FeatherLines<'_>,
        tube_depth: &wgpu::Buffer,
    ) {
        let f = lines.settings;
        let l = Vec3::from(render.light_direction).normalize_or(Vec3::Z);
        let params = DrawParams {
            view: camera.view,
            proj: camera.proj,
            light: l.to_array(),
            ambient: render.ambient.clamp(0.0, 1.0),
            base_color: BASE_COLOR.map(super::srgb_to_linear),
            specular: render.specular,
            tube_radius: f.tube_radius,
            concentration_ref: lines.concentration_ref,
            arrow_period: ARROW_PERIOD * f.arrow_scale,
            barb_scale: f.barb_scale,
            epsilon: f.epsilon,
            max_diffusive_speed: f.max_diffusive_speed,
            kind: kind_index(f.flux),
            flags: if f.color_by_flux {
                DRAW_COLOR_BY_FLUX
            } else {
                0
            },
            size: [size.0, size.1],
            max_points: lines.shape.max_points,
            seed_count: lines.shape.seeds,
        };
        ctx.queue
            .write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
        let key = [
            lines.points.clone(),
            lines.lengths.clone(),
            tube_depth.clone(),
            lines.segments.clone(),
            lines.barb_points.clone(),
        ];
        if self.group.as_ref().is_none_or(|(_, k)| *k != key) {
            let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("feathers draw"),
                layout: &self.layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: self.params.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: lines.points.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: lines.lengths.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 3,
                        resource: tube_depth.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 4,
                        resource: lines.segments.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 5,
                        resource: lines.barb_points.as_entire_binding(),
                    },
                ],
            });
            self.group = Some((group, key));
        }
        self.shape = lines.shape;
        self.draw_args = Some(lines.draw_args.clone());
    }

    /// Draws the tubes and barbs of the last prepared lines.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>) {
        let (Some((group, _)), Some(args)) = (&self.group, &self.draw_args) else {
            return;
        };
        let TraceShape { seeds, max_points } = self.shape;
        if seeds == 0 || max_points < 2 {
            return;
        }
        // Instance counts from the trace: only traced segments and barb points are drawn.
        pass.set_bind_group(0, group, &[]);
        pass.set_pipeline(&self.tube);
        pass.draw_indirect(args, 0);
        pass.set_pipeline(&self.barb);
        pass.draw_indirect(args, 16);
    }
}
