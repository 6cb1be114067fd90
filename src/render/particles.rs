//! The "particles" render mode: lit sphere impostors coloured through a colour map.
//! Shader: `shaders/particles.wgsl`; CPU twin: [`super::reference`].

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};

use super::colormap::ColorMap;
use crate::camera::Camera;
use crate::gpu::pass::{storage_read, uniform, BindGroups, PassLayout, Shader};
use crate::gpu::{GpuContext, LiveArgs};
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
    /// x: specular strength, y: shininess; z, w unused (the draw follows the live count on
    /// the GPU).
    pub shading: [f32; 4],
}

/// Exponent of the Blinn highlight.
pub const SHININESS: f32 = 48.0;

impl ParticleParams {
    /// Parameters for `settings`; `auto_range` is used when `settings.range` is `[0, 0]`.
    pub fn new(settings: &RenderSettings, particle_spacing: f32, auto_range: [f32; 2]) -> Self {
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
            shading: [settings.specular.max(0.0), SHININESS, 0.0, 0.0],
        }
    }
}

/// Owns the impostor pipeline, its checked layout and uniforms.
pub struct ParticleRenderer {
    pipeline: wgpu::RenderPipeline,
    layout: PassLayout,
    camera: wgpu::Buffer,
    params: wgpu::Buffer,
    colormap: wgpu::Buffer,
    colormap_name: String,
    /// What the last prepared particles are drawn with (rebuilt when their buffers change).
    bound: Option<Bound>,
    /// Fields of particles without a solver (density 1000 kg/m³).
    no_fields: wgpu::Buffer,
}

/// The bind groups and the live-count draw of one set of particle buffers.
struct Bound {
    /// The particle position, live count and fields buffers the groups point at.
    key: [wgpu::Buffer; 3],
    groups: BindGroups,
    /// One instance per live particle (`ParticleBuffers::live`), written on the GPU.
    live: LiveArgs,
}

/// Vertices of one impostor quad (two triangles).
const QUAD_VERTICES: u32 = 6;

impl ParticleRenderer {
    pub fn new(
        ctx: &GpuContext,
        color_format: wgpu::TextureFormat,
        depth_format: wgpu::TextureFormat,
    ) -> Self {
        let device = &ctx.device;
        let (shader, layout) = Shader::new(ctx, "particles.wgsl", &[])
            .and_then(|shader| {
                let layout = shader.layout(
                    ctx,
                    &["vs_main", "fs_main"],
                    wgpu::ShaderStages::VERTEX_FRAGMENT,
                    &[
                        uniform("camera"),
                        uniform("params"),
                        storage_read("positions"),
                        storage_read("velocities"),
                        storage_read("concentration"),
                        storage_read("temperature"),
                        storage_read("colormap"),
                        storage_read("fields"),
                    ],
                )?;
                Ok((shader, layout))
            })
            .unwrap_or_else(|e| panic!("particle impostor pass: {e}"));
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("particles"),
            layout: Some(&layout.pipeline_layout),
            vertex: wgpu::VertexState {
                module: &shader.module,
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
                module: &shader.module,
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
            bound: None,
        }
    }

    /// Uploads the colour map named in the settings when it changed. A map that fails to load
    /// keeps the previous one (`Runtime::new` and settings validation report a bad map before
    /// this point; a map edited in the window that fails to load is logged).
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

    /// Uploads the frame's uniforms and records, into `encoder`, the draw arguments of every
    /// live particle (from the count on the GPU) for [`Self::draw`].
    #[allow(clippy::too_many_arguments)]
    pub fn prepare(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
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
        let key = [particles.position.clone(), particles.live.clone(), fields];
        if self.bound.as_ref().is_none_or(|b| b.key != key) {
            let bound = self
                .layout
                .bind_buffers(
                    ctx,
                    &[
                        ("camera", &self.camera),
                        ("params", &self.params),
                        ("positions", &particles.position),
                        ("velocities", &particles.velocity),
                        ("concentration", &particles.concentration),
                        ("temperature", &particles.temperature),
                        ("colormap", &self.colormap),
                        ("fields", &key[2]),
                    ],
                )
                .and_then(|groups| {
                    // Only the draw arguments are read: any workgroup size serves.
                    let live = LiveArgs::new(
                        ctx,
                        "particle impostors",
                        &particles.live,
                        1,
                        QUAD_VERTICES,
                    )?;
                    Ok(Bound { key, groups, live })
                })
                .unwrap_or_else(|e| panic!("particle impostor pass: {e}"));
            self.bound = Some(bound);
        }
        let bound = self.bound.as_ref().expect("bound above");
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("particle draw arguments"),
            timestamp_writes: None,
        });
        bound.live.encode(&mut pass);
    }

    /// Draws every live particle of the last [`Self::prepare`] into `pass`.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>) {
        let Some(bound) = &self.bound else {
            return;
        };
        pass.set_pipeline(&self.pipeline);
        bound.groups.set_render(pass);
        bound.live.draw(pass);
    }
}
