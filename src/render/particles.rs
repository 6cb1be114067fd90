//! The "particles" render mode: lit sphere impostors coloured through a colour map.
//! Shader: `shaders/particles.wgsl`; CPU twin: [`super::reference`].

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};

use super::colormap::ColorMap;
use crate::camera::Camera;
use crate::gpu::{shader_module, shaders, GpuContext};
use crate::settings::RenderSettings;
use crate::sim::ParticleBuffers;

/// Keep in sync with `Camera` in shaders/particles.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct CameraUniform {
    pub view: [[f32; 4]; 4],
    pub proj: [[f32; 4]; 4],
    pub viewport: [f32; 4],
}

impl CameraUniform {
    pub fn new(camera: &Camera, width: u32, height: u32) -> Self {
        let (w, h) = (width.max(1) as f32, height.max(1) as f32);
        Self {
            view: camera.view().to_cols_array_2d(),
            proj: camera.projection(w / h).to_cols_array_2d(),
            viewport: [w, h, 1.0 / w, 1.0 / h],
        }
    }
    pub fn view(&self) -> Mat4 {
        Mat4::from_cols_array_2d(&self.view)
    }
    pub fn proj(&self) -> Mat4 {
        Mat4::from_cols_array_2d(&self.proj)
    }
}

/// Keep in sync with `ParticleParams` in shaders/particles.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct ParticleParams {
    pub radius: f32,
    pub quantity: u32,
    pub range_min: f32,
    pub range_max: f32,
    /// xyz: normalised direction towards the light (view space); w: ambient fraction.
    pub light: [f32; 4],
    /// x: specular strength, y: shininess, z: live particle count.
    pub shading: [f32; 4],
}

/// Exponent of the Blinn highlight.
pub const SHININESS: f32 = 48.0;

impl ParticleParams {
    /// Parameters for `settings`; `auto_range` is used when `settings.range` is `[0, 0]`.
    pub fn new(
        settings: &RenderSettings,
        particle_spacing: f32,
        auto_range: [f32; 2],
        count: u32,
    ) -> Self {
        let range = if settings.range == [0.0, 0.0] {
            auto_range
        } else {
            settings.range
        };
        let l = Vec3::from(settings.light_direction)
            .try_normalize()
            .unwrap_or(Vec3::Z);
        Self {
            radius: 0.5 * particle_spacing * settings.particle_scale,
            quantity: settings.color_by.index(),
            range_min: range[0],
            range_max: range[1],
            light: [l.x, l.y, l.z, settings.ambient.clamp(0.0, 1.0)],
            shading: [settings.specular.max(0.0), SHININESS, count as f32, 0.0],
        }
    }
}

/// Owns the impostor pipeline, its bind group layout and uniforms.
pub struct ParticleRenderer {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    camera: wgpu::Buffer,
    params: wgpu::Buffer,
    colormap: wgpu::Buffer,
    colormap_name: String,
    /// Bind group for the particle buffers it was made with (rebuilt when they change).
    /// The bind group and the particle and fields buffers it points at.
    bind_group: Option<(wgpu::Buffer, wgpu::Buffer, wgpu::BindGroup)>,
    /// Fields of particles without a solver (density 1000 kg/m³).
    no_fields: wgpu::Buffer,
}

fn entry(
    binding: u32,
    visibility: wgpu::ShaderStages,
    ty: wgpu::BufferBindingType,
) -> wgpu::BindGroupLayoutEntry {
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
}

impl ParticleRenderer {
    pub fn new(
        ctx: &GpuContext,
        color_format: wgpu::TextureFormat,
        depth_format: wgpu::TextureFormat,
    ) -> Self {
        let device = &ctx.device;
        let vs = wgpu::ShaderStages::VERTEX;
        let vf = wgpu::ShaderStages::VERTEX_FRAGMENT;
        let ro = wgpu::BufferBindingType::Storage { read_only: true };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("particles"),
            entries: &[
                entry(0, vf, wgpu::BufferBindingType::Uniform),
                entry(1, vf, wgpu::BufferBindingType::Uniform),
                entry(2, vs, ro),
                entry(3, vs, ro),
                entry(4, vs, ro),
                entry(5, vs, ro),
                entry(7, wgpu::ShaderStages::FRAGMENT, ro),
                entry(8, vs, ro),
            ],
        });
        let module = shader_module(
            device,
            "particles.wgsl",
            &shaders::source("particles.wgsl", &[]).expect("compiled-in shaders compose"),
        );
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("particles"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("particles"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: Some(wgpu::DepthStencilState {
                format: depth_format,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(color_format.into())],
            }),
            multiview_mask: None,
            cache: None,
        });
        let uniform = |label, size: usize| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let colormap = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("colormap"),
            size: (super::colormap::LUT_SIZE * 16) as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let no_fields = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("particle no fields"),
            size: 16,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        ctx.queue.write_buffer(
            &no_fields,
            0,
            bytemuck::cast_slice(&[1000.0f32, 0.0, -1.0, 0.0]),
        );
        Self {
            no_fields,
            pipeline,
            layout,
            camera: uniform("particle camera", std::mem::size_of::<CameraUniform>()),
            params: uniform("particle params", std::mem::size_of::<ParticleParams>()),
            colormap,
            colormap_name: String::new(),
            bind_group: None,
        }
    }

    /// Uploads the colour map named in the settings when it changed. A map that fails to load
    /// keeps the previous one (settings validation reports the name before this point).
    fn update_colormap(&mut self, ctx: &GpuContext, name: &str) {
        if self.colormap_name == name {
            return;
        }
        match ColorMap::resolve(name) {
            Ok(map) => ctx
                .queue
                .write_buffer(&self.colormap, 0, bytemuck::cast_slice(&map.lut)),
            Err(e) => log::warn!("colour map: {e}"),
        }
        self.colormap_name = name.to_string();
    }

    /// Draws every live particle into the current pass.
    pub fn prepare(
        &mut self,
        ctx: &GpuContext,
        camera: &CameraUniform,
        params: &ParticleParams,
        colormap: &str,
        particles: &ParticleBuffers,
        fields: Option<&wgpu::Buffer>,
    ) {
        let fields = fields.unwrap_or(&self.no_fields).clone();
        self.update_colormap(ctx, colormap);
        ctx.queue
            .write_buffer(&self.camera, 0, bytemuck::bytes_of(camera));
        ctx.queue
            .write_buffer(&self.params, 0, bytemuck::bytes_of(params));
        if self
            .bind_group
            .as_ref()
            .is_none_or(|(b, f, _)| *b != particles.position || *f != fields)
        {
            fn e(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
                wgpu::BindGroupEntry {
                    binding,
                    resource: buffer.as_entire_binding(),
                }
            }
            let bg = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("particles"),
                layout: &self.layout,
                entries: &[
                    e(0, &self.camera),
                    e(1, &self.params),
                    e(2, &particles.position),
                    e(3, &particles.velocity),
                    e(4, &particles.concentration),
                    e(5, &particles.temperature),
                    e(7, &self.colormap),
                    e(8, &fields),
                ],
            });
            self.bind_group = Some((particles.position.clone(), fields, bg));
        }
    }

    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>, count: u32) {
        let Some((_, _, bg)) = &self.bind_group else {
            return;
        };
        if count == 0 {
            return;
        }
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, bg, &[]);
        pass.draw(0..6, 0..count);
    }
}
