//! Outlines of the static boundaries, so the fluid is seen in its container.
//! Shader: `shaders/bounds.wgsl`.

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use super::particles::CameraUniform;
use crate::gpu::pass::{uniform, BindGroups, Shader};
use crate::gpu::GpuContext;
use crate::settings::Boundary;

/// Keep in sync with `BoundsParams` in shaders/bounds.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct BoundsParams {
    pub color: [f32; 4],
}

/// Segments per great circle of a sphere boundary.
const CIRCLE_SEGMENTS: usize = 48;

/// Line-list vertices (pairs) outlining `boundaries`: the 12 edges of each box and container,
/// three great circles of each sphere, the rims and sides of each cup.
pub fn boundary_lines(boundaries: &[Boundary]) -> Vec<[Vec3; 2]> {
    let mut lines = Vec::new();
    for b in boundaries {
        match b {
            Boundary::Container { min, max, .. } | Boundary::Box { min, max, .. } => {
                let (lo, hi) = (Vec3::from(*min), Vec3::from(*max));
                let corner = |i: usize| {
                    Vec3::new(
                        if i & 1 == 0 { lo.x } else { hi.x },
                        if i & 2 == 0 { lo.y } else { hi.y },
                        if i & 4 == 0 { lo.z } else { hi.z },
                    )
                };
                for i in 0..8 {
                    for bit in [1, 2, 4] {
                        if i & bit == 0 {
                            lines.push([corner(i), corner(i | bit)]);
                        }
                    }
                }
            }
            Boundary::Sphere { center, radius, .. } => {
                let c = Vec3::from(*center);
                for (u, v) in [(Vec3::X, Vec3::Y), (Vec3::Y, Vec3::Z), (Vec3::Z, Vec3::X)] {
                    let p = |k: usize| {
                        let a = k as f32 / CIRCLE_SEGMENTS as f32 * std::f32::consts::TAU;
                        c + *radius * (a.cos() * u + a.sin() * v)
                    };
                    for k in 0..CIRCLE_SEGMENTS {
                        lines.push([p(k), p(k + 1)]);
                    }
                }
            }
            Boundary::Cup {
                bottom,
                radius,
                height,
                wall,
                ..
            } => {
                // Circles at the inner floor, the outer bottom and the rim (inside and
                // outside), and four vertical lines on each side.
                let c = Vec3::from(*bottom);
                let circle = |r: f32, y: f32, k: usize| {
                    let a = k as f32 / CIRCLE_SEGMENTS as f32 * std::f32::consts::TAU;
                    c + Vec3::new(r * a.cos(), y, r * a.sin())
                };
                let (inner, outer) = (*radius, radius + wall);
                for (r, y) in [
                    (inner, 0.0),
                    (inner, *height),
                    (outer, -wall),
                    (outer, *height),
                ] {
                    for k in 0..CIRCLE_SEGMENTS {
                        lines.push([circle(r, y, k), circle(r, y, k + 1)]);
                    }
                }
                for k in (0..CIRCLE_SEGMENTS).step_by(CIRCLE_SEGMENTS / 4) {
                    lines.push([circle(inner, 0.0, k), circle(inner, *height, k)]);
                    lines.push([circle(outer, -wall, k), circle(outer, *height, k)]);
                }
            }
        }
    }
    lines
}

/// Owns the line pipeline and the vertex buffer of the current boundaries.
pub struct BoundsRenderer {
    pipeline: wgpu::RenderPipeline,
    groups: BindGroups,
    camera: wgpu::Buffer,
    params: wgpu::Buffer,
    vertices: Option<wgpu::Buffer>,
    vertex_count: u32,
    /// The boundaries the vertex buffer was built from.
    built_for: Vec<Boundary>,
}

impl BoundsRenderer {
    pub fn new(
        ctx: &GpuContext,
        color_format: wgpu::TextureFormat,
        depth_format: wgpu::TextureFormat,
    ) -> Self {
        let device = &ctx.device;
        let (shader, layout) = Shader::new(ctx, "bounds.wgsl", &[])
            .and_then(|shader| {
                let layout = shader.layout(
                    ctx,
                    &["vs_main", "fs_main"],
                    wgpu::ShaderStages::VERTEX_FRAGMENT,
                    &[uniform("camera"), uniform("params")],
                )?;
                Ok((shader, layout))
            })
            .unwrap_or_else(|e| panic!("boundary outline pass: {e}"));
        let buffer = |label, size: usize| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let camera = buffer("bounds camera", std::mem::size_of::<CameraUniform>());
        let params = buffer("bounds params", std::mem::size_of::<BoundsParams>());
        let groups = layout
            .bind_buffers(ctx, &[("camera", &camera), ("params", &params)])
            .unwrap_or_else(|e| panic!("boundary outline pass: {e}"));
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("bounds"),
            layout: Some(&layout.pipeline_layout),
            vertex: wgpu::VertexState {
                module: &shader.module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: 12,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &wgpu::vertex_attr_array![0 => Float32x3],
                })],
            },
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::LineList,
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
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(color_format.into())],
            }),
            multiview_mask: None,
            cache: None,
        });
        Self {
            pipeline,
            groups,
            camera,
            params,
            vertices: None,
            vertex_count: 0,
            built_for: Vec::new(),
        }
    }

    /// Uploads uniforms, and the outline vertices when the boundaries changed.
    pub fn prepare(
        &mut self,
        ctx: &GpuContext,
        camera: &CameraUniform,
        color_linear: [f32; 3],
        boundaries: &[Boundary],
    ) {
        ctx.queue
            .write_buffer(&self.camera, 0, bytemuck::bytes_of(camera));
        let params = BoundsParams {
            color: [color_linear[0], color_linear[1], color_linear[2], 1.0],
        };
        ctx.queue
            .write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
        if self.vertices.is_none() || self.built_for != boundaries {
            let lines = boundary_lines(boundaries);
            let flat: Vec<[f32; 3]> = lines.iter().flatten().map(|v| v.to_array()).collect();
            self.vertex_count = flat.len() as u32;
            self.vertices = (!flat.is_empty()).then(|| {
                let buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("bounds vertices"),
                    size: (flat.len() * 12) as u64,
                    usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                ctx.queue
                    .write_buffer(&buffer, 0, bytemuck::cast_slice(&flat));
                buffer
            });
            self.built_for = boundaries.to_vec();
        }
    }

    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>) {
        if let Some(v) = &self.vertices {
            pass.set_pipeline(&self.pipeline);
            self.groups.set_render(pass);
            pass.set_vertex_buffer(0, v.slice(..));
            pass.draw(0..self.vertex_count, 0..1);
        }
    }
}
