//! Stream feathers drawn (dissertation Sec. 6.4, shaders/feathers_draw.wgsl): tubes with arrows
//! and barbs expanded in the vertex shader from the traced lines of
//! [`crate::feathers::gpu::FeatherTracer`] ([`FeatherLines`]), depth-tested with the rest of the
//! scene. Each fragment also records its view depth in the clip buffer, where the volume ray
//! casting stops.

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use super::particles::CameraUniform;
use crate::feathers::gpu::{kind_index, FeatherLines, FeatherTracer, TraceShape};
use crate::gpu::pass::{storage_read, storage_rw, uniform, BindGroups, PassLayout, Shader};
use crate::gpu::{Constant, GpuContext};
use crate::settings::{FeatherSettings, RenderSettings};

/// Integration time per arrow at arrow_scale 1 (s).
pub const ARROW_PERIOD: f32 = 0.1;
/// Tube colour when not coloured by flux (sRGB).
const BASE_COLOR: [f32; 3] = [0.85, 0.85, 0.8];

/// `DrawParams` in feathers_draw.wgsl (keep in sync; tests/shaders.rs checks the layout).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct DrawParams {
    pub view: [[f32; 4]; 4],
    pub proj: [[f32; 4]; 4],
    pub light: [f32; 3],
    pub ambient: f32,
    pub base_color: [f32; 3],
    pub specular: f32,
    pub tube_radius: f32,
    pub concentration_ref: f32,
    pub arrow_period: f32,
    pub barb_scale: f32,
    pub epsilon: f32,
    pub max_diffusive_speed: f32,
    pub kind: u32,
    pub flags: u32,
    pub size: [u32; 2],
    pub max_points: u32,
    pub seed_count: u32,
}

/// `DrawParams::flags`: colour the tubes by flux instead of [`BASE_COLOR`].
pub const DRAW_COLOR_BY_FLUX: u32 = 1;

/// The prelude of feathers_draw.wgsl: the feathers' constants (tube sides, barbs) and the
/// draw's flags.
pub fn wgsl_constants() -> Vec<Constant> {
    let mut constants = crate::feathers::gpu::wgsl_constants();
    constants.push(Constant::u32("DRAW_COLOR_BY_FLUX", DRAW_COLOR_BY_FLUX));
    constants
}

/// What a frame draws of the stream feathers: the traced lines and how to draw them.
pub struct FeatherDraw<'a> {
    pub lines: FeatherLines<'a>,
    pub settings: &'a FeatherSettings,
    /// Concentration at which a tube has `tube_radius` (the data's largest).
    pub concentration_ref: f32,
}

impl<'a> FeatherDraw<'a> {
    /// The last trace of `tracer` drawn with `settings` (none before the first trace).
    pub fn traced(
        tracer: &'a FeatherTracer,
        settings: &'a FeatherSettings,
        concentration_ref: f32,
    ) -> Option<Self> {
        Some(Self {
            lines: tracer.lines()?,
            settings,
            concentration_ref,
        })
    }
}

pub struct FeatherRenderer {
    layout: PassLayout,
    tube: wgpu::RenderPipeline,
    barb: wgpu::RenderPipeline,
    params: wgpu::Buffer,
    /// The bind groups and the buffers they point at (lines and clip buffer).
    group: Option<(BindGroups, [wgpu::Buffer; 5])>,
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
        let shader = Shader::new(ctx, "feathers_draw.wgsl", &wgsl_constants()).and_then(|shader| {
            // One layout for both pipelines (each vertex entry reads its own draw list).
            let layout = shader.layout(
                ctx,
                &["tube_vs", "barb_vs", "feathers_fs"],
                wgpu::ShaderStages::VERTEX_FRAGMENT,
                &[
                    uniform("draw"),
                    storage_read("points"),
                    storage_read("lengths"),
                    storage_rw("tube_depth"),
                    storage_read("segments"),
                    storage_read("barb_points"),
                ],
            )?;
            Ok((shader, layout))
        });
        let (shader, layout) = shader.unwrap_or_else(|e| panic!("stream feather draw pass: {e}"));
        let pipeline = |label: &str, vs: &str| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&layout.pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &shader.module,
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
                    module: &shader.module,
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

    /// Uploads the frame's parameters and binds the lines of `feathers` and the clip buffer
    /// `tube_depth` (`size.0 × size.1` u32, cleared by the caller).
    pub fn prepare(
        &mut self,
        ctx: &GpuContext,
        camera: &CameraUniform,
        size: (u32, u32),
        render: &RenderSettings,
        feathers: &FeatherDraw<'_>,
        tube_depth: &wgpu::Buffer,
    ) {
        let f = feathers.settings;
        let lines = &feathers.lines;
        let l = Vec3::from(render.light_direction).normalize_or(Vec3::Z);
        let params = DrawParams {
            view: camera.view,
            proj: camera.proj,
            light: l.to_array(),
            ambient: render.ambient.clamp(0.0, 1.0),
            base_color: BASE_COLOR.map(super::srgb_to_linear),
            specular: render.specular,
            tube_radius: f.tube_radius,
            concentration_ref: feathers.concentration_ref,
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
            let groups = self
                .layout
                .bind_buffers(
                    ctx,
                    &[
                        ("draw", &self.params),
                        ("points", lines.points),
                        ("lengths", lines.lengths),
                        ("tube_depth", tube_depth),
                        ("segments", lines.segments),
                        ("barb_points", lines.barb_points),
                    ],
                )
                .unwrap_or_else(|e| panic!("stream feather draw pass: {e}"));
            self.group = Some((groups, key));
        }
        self.shape = lines.shape;
        self.draw_args = Some(lines.draw_args.clone());
    }

    /// Draws the tubes and barbs of the last prepared lines.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>) {
        let (Some((groups, _)), Some(args)) = (&self.group, &self.draw_args) else {
            return;
        };
        let TraceShape { seeds, max_points } = self.shape;
        if seeds == 0 || max_points < 2 {
            return;
        }
        // Instance counts from the trace: only traced segments and barb points are drawn.
        groups.set_render(pass);
        pass.set_pipeline(&self.tube);
        pass.draw_indirect(args, 0);
        pass.set_pipeline(&self.barb);
        pass.draw_indirect(args, 16);
    }
}
