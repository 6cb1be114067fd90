//! The render seam: window and headless output both call [`FrameRenderer::render`] (through
//! `runtime::Runtime`) with their own target view; they differ only in the target.

use super::air::{AirRenderer, AirView};
use super::bounds::BoundsRenderer;
use super::feathers::{FeatherDraw, FeatherRenderer};
use super::particles::{CameraUniform, ParticleParams, ParticleRenderer};
use super::raycast::VolumeRenderer;
use super::rigid::{RigidRenderer, RigidView};
use crate::camera::Camera;
use crate::gpu::{GpuContext, GpuTimer};
use crate::render::raycast::support_radius;
use crate::render::srgb_to_linear;
use crate::settings::{Boundary, RenderMode, RenderSettings};
use crate::sim::ParticleBuffers;

pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// Everything a frame shows.
pub struct FrameInputs<'a> {
    pub camera: &'a Camera,
    pub settings: &'a RenderSettings,
    /// Outlined when `settings.show_boundaries`.
    pub boundaries: &'a [Boundary],
    pub particle_spacing: f32,
    pub particles: &'a ParticleBuffers,
    /// Per-particle (ρ, p, q = φ/d, A): the solver's, or `sim::still_fields`; the volume
    /// renderer's surface detection reads q. `None`: no particle counts as surface.
    pub fields: Option<&'a wgpu::Buffer>,
    /// Stream feathers traced for this frame (drawn first; the volume stops at them).
    pub feathers: Option<FeatherDraw<'a>>,
    /// The air grid (ch. 4), ray cast over the rest when `settings.air.quantity` is not
    /// "none" (drawn last, its rays ending at the depth buffer).
    pub air: Option<AirView<'a>>,
    /// The texel atlas's charts and films (ch. 4), drawn as lit surfaces with
    /// `settings.rigid.show`; `None`: the surfaces of `boundaries`, dry
    /// (`rigid::surface_charts`).
    pub rigid: Option<RigidView<'a>>,
}

/// Owns every pass and the depth buffer; composes them in a fixed order.
pub struct FrameRenderer {
    color_format: wgpu::TextureFormat,
    particles: ParticleRenderer,
    volume: VolumeRenderer,
    bounds: BoundsRenderer,
    feathers: FeatherRenderer,
    air: AirRenderer,
    rigid: RigidRenderer,
    /// The charts of frames without an atlas, and the boundaries they were made from.
    boundary_charts: (Vec<Boundary>, Vec<crate::phase::chart::Chart>),
    depth: Option<(wgpu::TextureView, (u32, u32))>,
    /// Per pixel the nearest feather's or rigid surface's view depth (inverted f32 bits,
    /// 0 = none): the volume ray casting's clip depth.
    tube_depth: Option<(wgpu::Buffer, (u32, u32))>,
}

impl FrameRenderer {
    pub fn new(ctx: &GpuContext, color_format: wgpu::TextureFormat) -> Self {
        Self {
            color_format,
            particles: ParticleRenderer::new(ctx, color_format, DEPTH_FORMAT),
            volume: VolumeRenderer::new(ctx, color_format, DEPTH_FORMAT),
            bounds: BoundsRenderer::new(ctx, color_format, DEPTH_FORMAT),
            feathers: FeatherRenderer::new(ctx, color_format, DEPTH_FORMAT),
            air: AirRenderer::new(ctx, color_format)
                .unwrap_or_else(|e| panic!("air renderer pass: {e}")),
            rigid: RigidRenderer::new(ctx, color_format, DEPTH_FORMAT),
            boundary_charts: (Vec::new(), Vec::new()),
            depth: None,
            tube_depth: None,
        }
    }

    /// The volume ray caster (its last image and parameters, for tests and statistics).
    pub fn volume(&self) -> &VolumeRenderer {
        &self.volume
    }

    /// The volume renderer, to grow its buffers from counters read back asynchronously.
    pub fn volume_mut(&mut self) -> &mut VolumeRenderer {
        &mut self.volume
    }

    /// Bounded degradations of the renderer so far ([`VolumeRenderer::warnings`]), for the log
    /// and run.json.
    pub fn warnings(&self) -> Vec<crate::settings::Warning> {
        self.volume.warnings()
    }

    /// After a submitted frame: true when a buffer was too small for it and has been grown, so
    /// the frame should be rendered again.
    pub fn grow_if_needed(&mut self, ctx: &GpuContext) -> Result<bool, crate::gpu::GpuError> {
        self.volume.grow_if_needed(ctx)
    }

    /// Renders one frame into `target` with timestamps and submits it; a frame whose buffers
    /// were too small (the volume renderer's pair list) is rendered again once they have grown.
    /// The one grow-and-retry path: `runtime::Runtime::render_offscreen` and the benches use
    /// it; the window grows from counters read back asynchronously instead (`grow_for`). Nothing
    /// is read back: the caller reads `target` (or draws more over it first).
    pub fn render_offscreen_unread(
        &mut self,
        ctx: &GpuContext,
        target: &super::OffscreenTarget,
        frame: &FrameInputs<'_>,
        timer: &mut GpuTimer,
    ) -> Result<(), crate::gpu::GpuError> {
        // Growth of the pair list, the analysis and the march's dispatches and spill.
        const ATTEMPTS: usize = 6;
        for _attempt in 0..ATTEMPTS {
            timer.begin_frame();
            let mut encoder = ctx.device.create_command_encoder(&Default::default());
            self.render(ctx, &mut encoder, &target.view, target.size, frame, timer);
            timer.resolve(&mut encoder);
            ctx.queue.submit([encoder.finish()]);
            if !self.grow_if_needed(ctx)? {
                return Ok(());
            }
        }
        // Never an incomplete frame without a word.
        Err(crate::gpu::GpuError::Runtime(format!(
            "the volume renderer still needed larger buffers or more march dispatches after \
             {ATTEMPTS} attempts at this frame; lower output.width/height or raise \
             render.volume.bundle"
        )))
    }

    pub fn color_format(&self) -> wgpu::TextureFormat {
        self.color_format
    }

    fn depth_view(&mut self, ctx: &GpuContext, size: (u32, u32)) -> wgpu::TextureView {
        if self.depth.as_ref().is_none_or(|(_, s)| *s != size) {
            let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
                label: Some("depth"),
                size: wgpu::Extent3d {
                    width: size.0.max(1),
                    height: size.1.max(1),
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: DEPTH_FORMAT,
                // The air pass reads it to end its rays.
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            });
            self.depth = Some((texture.create_view(&Default::default()), size));
        }
        self.depth.as_ref().expect("created above").0.clone()
    }

    /// The charts, films and time the rigid pass draws this frame: the atlas's, or the
    /// boundaries' own surfaces (dry); `None` when there is nothing to draw.
    #[allow(clippy::type_complexity)]
    fn rigid_inputs<'f>(
        &mut self,
        frame: &FrameInputs<'f>,
    ) -> Option<(
        Vec<crate::phase::chart::Chart>,
        Option<super::rigid::RigidTexels<'f>>,
        f32,
    )> {
        let (charts, texels, time) = match &frame.rigid {
            Some(view) => (view.charts.to_vec(), view.texels, view.time),
            None => {
                if self.boundary_charts.0 != frame.boundaries {
                    self.boundary_charts = (
                        frame.boundaries.to_vec(),
                        super::rigid::surface_charts(frame.boundaries),
                    );
                }
                (self.boundary_charts.1.clone(), None, 0.0)
            }
        };
        (!charts.is_empty()).then_some((charts, texels, time))
    }

    fn tube_depth(&mut self, ctx: &GpuContext, size: (u32, u32)) -> wgpu::Buffer {
        if self.tube_depth.as_ref().is_none_or(|(_, s)| *s != size) {
            let buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("tube depth"),
                size: (size.0.max(1) as u64 * size.1.max(1) as u64 * 4).max(16),
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            self.tube_depth = Some((buffer, size));
        }
        self.tube_depth.as_ref().expect("created above").0.clone()
    }

    /// Records the frame into `encoder`, drawing into `target` (of `size` pixels and the
    /// colour format given at creation).
    pub fn render(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        size: (u32, u32),
        frame: &FrameInputs<'_>,
        timer: &mut GpuTimer,
    ) {
        let depth = self.depth_view(ctx, size);
        let s = frame.settings;
        let camera = CameraUniform::new(frame.camera, size.0, size.1);
        let range = frame.particles.range(s.color_by);
        let params = ParticleParams::new(s, frame.particle_spacing, [range.min, range.max]);
        let bg = s.background.map(|c| srgb_to_linear(c) as f64);
        let clear = wgpu::Color {
            r: bg[0],
            g: bg[1],
            b: bg[2],
            a: 1.0,
        };
        // Stream feathers and rigid surfaces first, into colour and depth, recording their depth
        // for the volume.
        let feathers = frame.feathers.as_ref().filter(|f| f.lines.shape.seeds > 0);
        let rigid = s.rigid.show.then(|| self.rigid_inputs(frame)).flatten();
        let clip = (feathers.is_some() || rigid.is_some()).then(|| {
            let tube_depth = self.tube_depth(ctx, size);
            encoder.clear_buffer(&tube_depth, 0, None);
            if let Some(lines) = feathers {
                self.feathers
                    .prepare(ctx, &camera, size, s, lines, &tube_depth);
            }
            if let Some((charts, texels, time)) = &rigid {
                let styles = super::rigid::styles(s, frame.boundaries);
                self.rigid.prepare(
                    ctx,
                    &camera,
                    size,
                    s,
                    charts,
                    styles,
                    *texels,
                    *time,
                    &tube_depth,
                );
            }
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("feathers and rigid surfaces"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: target,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(clear),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &depth,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: timer.render_pass_writes(if feathers.is_some() {
                    "feathers"
                } else {
                    "rigid"
                }),
                occlusion_query_set: None,
                multiview_mask: None,
            });
            if feathers.is_some() {
                self.feathers.draw(&mut pass);
            }
            if rigid.is_some() {
                self.rigid.draw(&mut pass);
            }
            tube_depth
        });
        match s.mode {
            RenderMode::Particles => self.particles.prepare(
                ctx,
                encoder,
                &camera,
                &params,
                &s.colormap,
                frame.particles,
                frame.fields,
            ),
            RenderMode::Volume | RenderMode::Surface | RenderMode::VolumeSurface => {
                self.volume.prepare(
                    ctx,
                    encoder,
                    timer,
                    frame.camera,
                    size,
                    s,
                    frame.particles,
                    frame.fields,
                    support_radius(frame.particle_spacing),
                    clip.as_ref(),
                );
            }
        }
        let show_bounds = s.show_boundaries && !frame.boundaries.is_empty();
        if show_bounds {
            self.bounds.prepare(
                ctx,
                &camera,
                s.boundary_color.map(srgb_to_linear),
                frame.boundaries,
            );
        }
        // After the feathers and rigid surfaces, keep what they drew.
        let (color_load, depth_load) = if clip.is_some() {
            (wgpu::LoadOp::Load, wgpu::LoadOp::Load)
        } else {
            (wgpu::LoadOp::Clear(clear), wgpu::LoadOp::Clear(1.0))
        };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("scene"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: color_load,
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &depth,
                depth_ops: Some(wgpu::Operations {
                    load: depth_load,
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: timer.render_pass_writes("scene"),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        match s.mode {
            RenderMode::Particles => self.particles.draw(&mut pass),
            RenderMode::Volume | RenderMode::Surface | RenderMode::VolumeSurface => {}
        }
        if show_bounds {
            self.bounds.draw(&mut pass);
        }
        // The volume over everything else (it writes no depth).
        if s.mode.ray_cast() {
            self.volume.draw(&mut pass);
        }
        drop(pass);
        // The air last, over the colour, each ray ending at the depth of what is opaque.
        if let Some(air) = frame.air {
            self.air.draw(
                ctx, encoder, target, &depth, size, &camera, &s.air, air, timer,
            );
        }
    }
}
