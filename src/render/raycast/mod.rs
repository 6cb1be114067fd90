//! Volume ray casting straight from the particles (dissertation ch. 5): a sparse perspective
//! grid built on the GPU every frame (Sec. 5.5.1) and thread-coherent ray casting of ray
//! bundles through it (Alg. 5.2), composited over the frame.
//!
//! Passes, in order (one WGSL file each): raycast_prepare (clear, view-space particles, depth
//! range), raycast_frame (near, far, M_z), raycast_grid count, raycast_scan, raycast_grid
//! scatter, raycast_compact (non-empty cells, with raycast_scan), raycast_march,
//! raycast_composite. A CPU twin of the whole image is in
//! [`reference`].
//!
//! This is the full-rate renderer (E_I off); the error analysis of Sec. 5.3–5.4 is still to come.

pub mod adaptive;
pub mod gpu_types;
pub mod reference;

use self::gpu_types::{FrameCounters, FrameInfo, RaycastParams};
use crate::camera::Camera;
use crate::gpu::{read_buffer, shaders, ComputeStage, GpuContext, GpuError, GpuTimer};
use crate::render::colormap::{opacity_at, ColorMap};
use crate::settings::{RenderSettings, VolumeDiagnostic, VolumeSettings};
use crate::sim::ParticleBuffers;

/// Kernel sum Σ V_j (1 − r²/h²)³ below which a sample counts as outside the fluid
/// (`RC_MIN_COVERAGE` in WGSL): without it the corrected-SPH quotient jumps from nothing to a
/// full sample at the very edge of a lone particle's support, where f32 and f64 round
/// differently.
pub const MIN_COVERAGE: f64 = 1e-3;

/// Entries of the transfer-function table.
pub const TF_SIZE: usize = 256;
const WG: u32 = gpu_types::RC_WG;

/// The transfer function as the GPU reads it: the colour map's linear RGB and the opacity curve.
pub fn transfer_table(colormap: &ColorMap, volume: &VolumeSettings) -> Vec<[f32; 4]> {
    let curve = volume.opacity_curve(colormap);
    (0..TF_SIZE)
        .map(|i| {
            let q = i as f32 / (TF_SIZE - 1) as f32;
            let c = colormap.sample(q);
            [c[0], c[1], c[2], opacity_at(curve, q)]
        })
        .collect()
}

/// The value range mapped onto [0, 1]: `settings.range`, or `auto` when that is [0, 0].
pub fn value_range(settings: &RenderSettings, auto: [f32; 2]) -> [f32; 2] {
    if settings.range == [0.0, 0.0] {
        auto
    } else {
        settings.range
    }
}

/// The diagnostic heat map's colour (linear RGB) of an error relative to E_I, as `error_heat`
/// in shaders/raycast_march.wgsl: black → red → yellow → white at 1, magenta above.
pub fn error_heat(x: f32) -> [f32; 3] {
    if x > 1.0 {
        return [1.0, 0.0, 1.0];
    }
    [3.0 * x, 3.0 * x - 1.0, 3.0 * x - 2.0].map(|c| c.clamp(0.0, 1.0))
}

/// Σ (1 − r²/h_s²)³ over a full neighbourhood of unit-volume particles at spacing s, for
/// h_s / s = `ratio`: the integral (32π/105) (h_s / s)³, which the iso value is relative to.
pub fn surface_full_sum(ratio: f32) -> f32 {
    32.0 * std::f32::consts::PI / 105.0 * ratio.powi(3)
}

/// Everything the passes need to know about one frame, derived on the CPU.
pub fn raycast_params(
    camera: &Camera,
    size: (u32, u32),
    settings: &RenderSettings,
    h: f32,
    particle_count: u32,
    range: [f32; 2],
    pair_capacity: u32,
) -> RaycastParams {
    let v = &settings.volume;
    let (w, ht) = (size.0.max(1), size.1.max(1));
    let tan_y = (camera.fov_deg.to_radians() * 0.5).tan();
    let tan_x = tan_y * w as f32 / ht as f32;
    let bundles = [w.div_ceil(v.bundle), ht.div_ceil(v.bundle)];
    // The scan handles at most 65 535 blocks of 512 cells.
    let depth_cap = (65_535 * 512 / (bundles[0] * bundles[1]).max(1)).max(1);
    let pixel_angle = 2.0 * tan_y / ht as f32;
    let span = range[1] - range[0];
    let mode = settings.mode;
    let sf = &settings.surface;
    let surface_h = h * sf.support_scale;
    let grid_h = match (mode.shows_volume(), mode.shows_surface()) {
        (true, true) => h.max(surface_h),
        (false, true) => surface_h,
        _ => h,
    };
    let l = glam::Vec3::from(settings.light_direction).normalize_or(glam::Vec3::Z);
    RaycastParams {
        view: camera.view().to_cols_array_2d(),
        size: [w, ht],
        bundles,
        tan_half: [tan_x, tan_y],
        h,
        inv_h2: 1.0 / (h * h),
        particle_count,
        max_depth_cells: v.max_depth_cells.min(depth_cap),
        pair_capacity,
        near_clip: camera.eye.distance(camera.target).max(1e-4) * 0.01,
        log_step: (pixel_angle / v.sampling_rate).ln_1p(),
        quantity: settings.color_by.index(),
        range_min: range[0],
        range_scale: if span > 0.0 { 1.0 / span } else { 0.0 },
        absorption: v.absorption,
        // The surface alone has nothing to adapt.
        error_tolerance: if mode.shows_volume() {
            v.error_tolerance
        } else {
            0.0
        },
        relax: v.relax,
        flags: ((v.super_pixels as u32) * gpu_types::RC_SUPER_PIXELS)
            | ((v.greedy as u32) * gpu_types::RC_GREEDY)
            | ((v.surface_detection as u32) * gpu_types::RC_SURFACE_DETECTION)
            | ((v.merge_cells as u32) * gpu_types::RC_MERGE_CELLS)
            | ((v.adapt_surface_cells as u32) * gpu_types::RC_ADAPT_SURFACE)
            | (((v.diagnostic == VolumeDiagnostic::Cells) as u32) * gpu_types::RC_DIAGNOSTIC_CELLS)
            | (((v.diagnostic == VolumeDiagnostic::Error) as u32) * gpu_types::RC_DIAGNOSTIC_ERROR)
            | ((mode.shows_volume() as u32) * gpu_types::RC_VOLUME)
            | ((mode.shows_surface() as u32) * gpu_types::RC_SURFACE),
        background: settings.background.map(crate::render::srgb_to_linear),
        surface_color: sf.color.map(crate::render::srgb_to_linear),
        surface_h,
        surface_inv_h2: 1.0 / (surface_h * surface_h),
        surface_iso: sf.iso * surface_full_sum(surface_h / (0.5 * h)),
        surface_opacity: if mode.shows_volume() { sf.opacity } else { 1.0 },
        grid_h,
        // View space has z towards the viewer; depth points away.
        light: [l.x, l.y, -l.z],
        ambient: settings.ambient,
        specular: settings.specular,
        ..Default::default()
    }
}

/// Sizes that decide the buffers and pipelines; a change rebuilds them.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Layout {
    size: (u32, u32),
    bundle: u32,
    samples: u32,
    max_depth_cells: u32,
    particle_capacity: u32,
    pair_capacity: u32,
    /// Non-empty cells the error analysis has room for (the rest are rendered at full rate).
    cell_capacity: u32,
}

struct Stages {
    layout: Layout,
    /// The particle and fields buffers the bind groups point at.
    positions: wgpu::Buffer,
    fields: wgpu::Buffer,
    clip: wgpu::Buffer,
    counters: wgpu::Buffer,
    frame: wgpu::Buffer,
    image: wgpu::Buffer,
    clear: ComputeStage,
    prepare: ComputeStage,
    frame_info: ComputeStage,
    count: ComputeStage,
    block_totals: ComputeStage,
    scan_totals: ComputeStage,
    scan_blocks: ComputeStage,
    scatter: ComputeStage,
    mark: ComputeStage,
    compact_totals: ComputeStage,
    compact_scan_totals: ComputeStage,
    compact_blocks: ComputeStage,
    gather: ComputeStage,
    analyse: ComputeStage,
    greedy: ComputeStage,
    march: ComputeStage,
    cell_choice: wgpu::Buffer,
    cell_bounds: wgpu::Buffer,
    composite: wgpu::BindGroup,
    bytes: u64,
}

/// Owns the ray caster's pipelines and buffers.
pub struct VolumeRenderer {
    params: wgpu::Buffer,
    transfer: wgpu::Buffer,
    /// Bounds of colour and κ over every value interval (the 2-D table of Sec. 5.3.1).
    transfer_bounds: wgpu::Buffer,
    transfer_key: Option<(String, Vec<[f32; 2]>, u32)>,
    /// All-interior fields for frames without any.
    no_fields: wgpu::Buffer,
    /// Clip buffer of frames without stream feathers (never read: RC_CLIP is off).
    no_clip: wgpu::Buffer,
    cell_capacity: u32,
    composite_layout: wgpu::BindGroupLayout,
    composite_pipeline: wgpu::RenderPipeline,
    stages: Option<Stages>,
    pair_capacity: u32,
    last_params: RaycastParams,
    /// A frame was prepared since the last overflow check.
    unchecked: bool,
}

fn storage(ctx: &GpuContext, label: &str, bytes: u64) -> wgpu::Buffer {
    ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: bytes.max(16),
        usage: wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_DST
            | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    })
}

fn groups_2d(items: u32) -> (u32, u32) {
    crate::sim::gpu_types::dispatch_2d(items.div_ceil(WG))
}

impl VolumeRenderer {
    pub fn new(
        ctx: &GpuContext,
        color_format: wgpu::TextureFormat,
        depth_format: wgpu::TextureFormat,
    ) -> Self {
        let device = &ctx.device;
        let params = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("raycast params"),
            size: std::mem::size_of::<RaycastParams>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let transfer = storage(ctx, "raycast transfer function", TF_SIZE as u64 * 16);
        let transfer_bounds = storage(
            ctx,
            "raycast transfer-function bounds",
            (TF_SIZE * TF_SIZE) as u64 * 32,
        );
        let no_fields = storage(ctx, "raycast no fields", 16);
        let no_clip = storage(ctx, "raycast no clip", 16);
        ctx.queue.write_buffer(
            &no_fields,
            0,
            bytemuck::cast_slice(&[1000.0f32, 0.0, -1.0, 0.0]),
        );
        let fs = wgpu::ShaderStages::FRAGMENT;
        let composite_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("raycast composite"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: fs,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: fs,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Storage { read_only: true },
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
            ],
        });
        let module = crate::gpu::shader_module(
            device,
            "raycast_composite.wgsl",
            &shaders::source(
                "raycast_composite.wgsl",
                &gpu_types::wgsl_constants(gpu_types::DEFAULT_BUNDLE, gpu_types::DEFAULT_SAMPLES),
            )
            .expect("compiled-in shaders compose"),
        );
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("raycast composite"),
            bind_group_layouts: &[Some(&composite_layout)],
            immediate_size: 0,
        });
        let composite_pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("raycast composite"),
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
                depth_write_enabled: Some(false),
                depth_compare: Some(wgpu::CompareFunction::Always),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                // out = I + T · dst.
                targets: &[Some(wgpu::ColorTargetState {
                    format: color_format,
                    blend: Some(wgpu::BlendState {
                        color: wgpu::BlendComponent {
                            src_factor: wgpu::BlendFactor::One,
                            dst_factor: wgpu::BlendFactor::SrcAlpha,
                            operation: wgpu::BlendOperation::Add,
                        },
                        alpha: wgpu::BlendComponent {
                            src_factor: wgpu::BlendFactor::Zero,
                            dst_factor: wgpu::BlendFactor::One,
                            operation: wgpu::BlendOperation::Add,
                        },
                    }),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        Self {
            params,
            transfer,
            transfer_bounds,
            transfer_key: None,
            no_fields,
            no_clip,
            cell_capacity: 1 << 14,
            composite_layout,
            composite_pipeline,
            stages: None,
            pair_capacity: 1 << 16,
            last_params: RaycastParams::default(),
            unchecked: false,
        }
    }

    /// Starts with room for `pairs` particle–cell pairs (tests of the growth path).
    pub fn with_pair_capacity(mut self, pairs: u32) -> Self {
        self.pair_capacity = pairs.max(1);
        self
    }

    /// GPU memory of the grid, pair list and image (bytes), 0 before the first frame.
    pub fn gpu_bytes(&self) -> u64 {
        self.stages.as_ref().map_or(0, |s| s.bytes)
    }

    /// The parameters of the last prepared frame.
    pub fn last_params(&self) -> &RaycastParams {
        &self.last_params
    }

    fn build(
        &mut self,
        ctx: &GpuContext,
        layout: Layout,
        particles: &ParticleBuffers,
        fields: &wgpu::Buffer,
        clip: &wgpu::Buffer,
    ) -> Stages {
        let levels = layout.samples.trailing_zeros() as u64 + 1;
        let cc = layout.cell_capacity as u64;
        let cell_bounds = storage(ctx, "raycast cell bounds", cc * levels * 32);
        let cell_info = storage(ctx, "raycast cell info", cc * 4);
        let cell_choice = storage(ctx, "raycast cell choice", cc * 4);
        let cells_cap = {
            let (w, h) = layout.size;
            w.div_ceil(layout.bundle) as u64
                * h.div_ceil(layout.bundle) as u64
                * layout.max_depth_cells as u64
        };
        let n = layout.particle_capacity as u64;
        let counters = storage(ctx, "raycast counters", 32);
        let frame = storage(ctx, "raycast frame", 32);
        // One entry more than cells: the scans end with the total.
        let cells = storage(ctx, "raycast cells", (cells_cap + 1) * 4);
        let block_sums = storage(
            ctx,
            "raycast scan blocks",
            (cells_cap + 1).div_ceil(512) * 4,
        );
        let compact = storage(ctx, "raycast compact index", (cells_cap + 1) * 4);
        let cell_list = storage(ctx, "raycast cell list", cells_cap * 4);
        let view_particles = storage(ctx, "raycast view particles", n * 16);
        let view_volume = storage(ctx, "raycast view volume", n * 4);
        let pairs = storage(ctx, "raycast pairs", layout.pair_capacity as u64 * 4);
        let image = storage(
            ctx,
            "raycast image",
            layout.size.0 as u64 * layout.size.1 as u64 * 16,
        );
        let bytes = [
            &counters,
            &frame,
            &cells,
            &block_sums,
            &compact,
            &cell_list,
            &cell_bounds,
            &cell_info,
            &cell_choice,
            &view_particles,
            &view_volume,
            &pairs,
            &image,
        ]
        .iter()
        .map(|b| b.size())
        .sum();
        let constants = gpu_types::wgsl_constants(layout.bundle, layout.samples);
        let source =
            |file: &str| shaders::source(file, &constants).expect("compiled-in shaders compose");
        let stage = |file: &str, entry: &str, group0: &[Option<&wgpu::Buffer>]| {
            ComputeStage::new(ctx, file, &source(file), entry, group0, None)
        };
        let p = Some(&self.params);
        let a = particles;
        let clear = stage(
            "raycast_prepare.wgsl",
            "clear",
            &[p, Some(&counters), Some(&cells)],
        );
        let prepare = stage(
            "raycast_prepare.wgsl",
            "prepare",
            &[
                p,
                Some(&counters),
                None,
                Some(&a.position),
                Some(&a.velocity),
                Some(&a.concentration),
                Some(&a.temperature),
                Some(&view_particles),
                Some(&view_volume),
                Some(fields),
            ],
        );
        let frame_info = stage(
            "raycast_frame.wgsl",
            "frame_info",
            &[p, Some(&counters), Some(&frame)],
        );
        let grid = |entry: &str| {
            stage(
                "raycast_grid.wgsl",
                entry,
                &[
                    p,
                    (entry == "count").then_some(&counters),
                    Some(&frame),
                    Some(&cells),
                    Some(&view_particles),
                    (entry == "scatter").then_some(&pairs),
                ],
            )
        };
        let count = grid("count");
        let scatter = grid("scatter");
        let scan = |entry: &str, data: Option<&wgpu::Buffer>| {
            stage(
                "raycast_scan.wgsl",
                entry,
                &[Some(&frame), data, Some(&block_sums)],
            )
        };
        let block_totals = scan("block_totals", Some(&cells));
        let scan_totals = scan("scan_totals", None);
        let scan_blocks = scan("scan_blocks", Some(&cells));
        let compact_totals = scan("block_totals", Some(&compact));
        let compact_scan_totals = scan("scan_totals", None);
        let compact_blocks = scan("scan_blocks", Some(&compact));
        let compaction = |entry: &str| {
            stage(
                "raycast_compact.wgsl",
                entry,
                &[
                    p,
                    Some(&frame),
                    Some(&cells),
                    Some(&compact),
                    (entry == "gather").then_some(&cell_list),
                    (entry == "gather").then_some(&counters),
                ],
            )
        };
        let mark = compaction("mark");
        let gather = compaction("gather");
        let analyse = stage(
            "raycast_analyse.wgsl",
            "analyse",
            &[
                p,
                Some(&frame),
                Some(&cells),
                Some(&pairs),
                Some(&view_particles),
                Some(&compact),
                Some(&cell_list),
                Some(&self.transfer_bounds),
                Some(fields),
                Some(&cell_bounds),
                Some(&cell_info),
                Some(&view_volume),
            ],
        );
        let greedy = stage(
            "raycast_greedy.wgsl",
            "greedy",
            &[
                p,
                Some(&frame),
                Some(&compact),
                Some(&cell_bounds),
                Some(&cell_info),
                Some(&cell_choice),
            ],
        );
        let march = stage(
            "raycast_march.wgsl",
            "march",
            &[
                p,
                Some(&frame),
                Some(&cells),
                Some(&pairs),
                Some(&view_particles),
                Some(&view_volume),
                Some(&self.transfer),
                Some(&image),
                Some(&counters),
                Some(&compact),
                Some(&cell_list),
                Some(&cell_choice),
                Some(&cell_bounds),
                Some(clip),
            ],
        );
        let composite = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("raycast composite"),
            layout: &self.composite_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: self.params.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: image.as_entire_binding(),
                },
            ],
        });
        Stages {
            layout,
            positions: particles.position.clone(),
            fields: fields.clone(),
            clip: clip.clone(),
            counters,
            frame,
            image,
            clear,
            prepare,
            frame_info,
            count,
            block_totals,
            scan_totals,
            scan_blocks,
            scatter,
            mark,
            compact_totals,
            compact_scan_totals,
            compact_blocks,
            gather,
            analyse,
            greedy,
            march,
            cell_choice,
            cell_bounds,
            composite,
            bytes,
        }
    }

    /// Records the grid and ray-casting passes of one frame into `encoder`.
    #[allow(clippy::too_many_arguments)]
    pub fn prepare(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        timer: &mut GpuTimer,
        camera: &Camera,
        size: (u32, u32),
        settings: &RenderSettings,
        particles: &ParticleBuffers,
        fields: Option<&wgpu::Buffer>,
        h: f32,
        clip: Option<&wgpu::Buffer>,
    ) {
        let v = &settings.volume;
        let key = (
            settings.colormap.clone(),
            v.opacity.clone(),
            v.absorption.to_bits(),
        );
        if self.transfer_key.as_ref() != Some(&key) {
            match ColorMap::resolve(&settings.colormap) {
                Ok(map) => {
                    let table = transfer_table(&map, v);
                    ctx.queue
                        .write_buffer(&self.transfer, 0, bytemuck::cast_slice(&table));
                    let bounds = adaptive::TransferBounds::new(&table, v.absorption);
                    ctx.queue.write_buffer(
                        &self.transfer_bounds,
                        0,
                        bytemuck::cast_slice(bounds.entries()),
                    );
                }
                Err(e) => log::warn!("colour map: {e}"),
            }
            self.transfer_key = Some(key);
        }
        let fields = fields.unwrap_or(&self.no_fields).clone();
        let clip_on = clip.is_some();
        let clip = clip.unwrap_or(&self.no_clip).clone();
        let range = particles.range(settings.color_by);
        let range = value_range(settings, [range.min, range.max]);
        let mut params = raycast_params(
            camera,
            size,
            settings,
            h,
            particles.count,
            range,
            self.pair_capacity,
        );
        if clip_on {
            params.flags |= gpu_types::RC_CLIP;
        }
        let layout = Layout {
            size: (params.size[0], params.size[1]),
            bundle: v.bundle,
            samples: v.samples_per_cell,
            max_depth_cells: params.max_depth_cells,
            particle_capacity: particles.capacity,
            pair_capacity: self.pair_capacity,
            cell_capacity: self.cell_capacity,
        };
        if self.stages.as_ref().is_none_or(|s| {
            s.layout != layout
                || s.positions != particles.position
                || s.fields != fields
                || s.clip != clip
        }) {
            self.stages = Some(self.build(ctx, layout, particles, &fields, &clip));
        }
        ctx.queue
            .write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
        self.last_params = params;
        self.unchecked = true;
        let s = self.stages.as_ref().expect("built above");
        let cells_cap = params.bundles[0] * params.bundles[1] * params.max_depth_cells;
        let (px, py) = groups_2d(particles.count);
        let (cx, cy) = groups_2d(cells_cap + 1);
        let blocks = (cells_cap + 1).div_ceil(512);
        {
            let mut c = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("volume grid"),
                timestamp_writes: timer.compute_pass_writes("volume grid"),
            });
            let run = |c: &mut wgpu::ComputePass<'_>, st: &ComputeStage, x: u32, y: u32| {
                st.bind(c);
                c.dispatch_workgroups(x, y, 1);
            };
            run(&mut c, &s.clear, cx, cy);
            if particles.count > 0 {
                run(&mut c, &s.prepare, px, py);
            }
            run(&mut c, &s.frame_info, 1, 1);
            if particles.count > 0 {
                run(&mut c, &s.count, px, py);
            }
            run(&mut c, &s.block_totals, blocks, 1);
            run(&mut c, &s.scan_totals, 1, 1);
            run(&mut c, &s.scan_blocks, blocks, 1);
            if particles.count > 0 {
                run(&mut c, &s.scatter, px, py);
            }
            run(&mut c, &s.mark, cx, cy);
            run(&mut c, &s.compact_totals, blocks, 1);
            run(&mut c, &s.compact_scan_totals, 1, 1);
            run(&mut c, &s.compact_blocks, blocks, 1);
            run(&mut c, &s.gather, cx, cy);
        }
        if params.error_tolerance > 0.0 {
            let mut c = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("volume adapt"),
                timestamp_writes: timer.compute_pass_writes("volume adapt"),
            });
            let (ax, ay) = groups_2d(self.cell_capacity);
            s.analyse.bind(&mut c);
            c.dispatch_workgroups(ax, ay, 1);
            let (gx, gy) = groups_2d(params.bundles[0] * params.bundles[1]);
            s.greedy.bind(&mut c);
            c.dispatch_workgroups(gx, gy, 1);
        }
        let mut c = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("volume march"),
            timestamp_writes: timer.compute_pass_writes("volume march"),
        });
        s.march.bind(&mut c);
        c.dispatch_workgroups(params.bundles[0], params.bundles[1], 1);
    }

    /// Composites the last ray-cast image into `pass`.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>) {
        if let Some(s) = &self.stages {
            pass.set_pipeline(&self.composite_pipeline);
            pass.set_bind_group(0, &s.composite, &[]);
            pass.draw(0..3, 0..1);
        }
    }

    /// After a submitted frame: whether the pair list (the frame lacked particles) or the
    /// analysis buffers (some cells fell back to full rate) were too small. If so they have
    /// been grown and the frame should be rendered again.
    pub fn grow_if_needed(&mut self, ctx: &GpuContext) -> Result<bool, GpuError> {
        let Some(s) = &self.stages else {
            return Ok(false);
        };
        if !std::mem::take(&mut self.unchecked) {
            return Ok(false);
        }
        let counters: FrameCounters = *bytemuck::from_bytes(&read_buffer(ctx, &s.counters, 32)?);
        self.grow_for(ctx, &counters)
    }

    /// The counters buffer of the last frame (32 bytes of [`FrameCounters`]), for an
    /// asynchronous readback; none before the first volume frame.
    pub fn counters_buffer(&self) -> Option<&wgpu::Buffer> {
        self.stages.as_ref().map(|s| &s.counters)
    }

    /// [`Self::grow_if_needed`] on counters read back some frames later (the window, which
    /// never waits for the GPU): the frames in between may miss particles or run at full rate.
    pub fn grow_for(
        &mut self,
        ctx: &GpuContext,
        counters: &FrameCounters,
    ) -> Result<bool, GpuError> {
        let Some(s) = &self.stages else {
            return Ok(false);
        };
        // Cells beyond the analysis capacity were drawn at full rate (correct, slower): make
        // room, and render the frame again so that it does not depend on the frames before.
        let cells = counters.non_empty_cells;
        let mut grew = false;
        // The bounds of every level of a cell: LEVELS × 32 bytes. Cells beyond what a binding
        // holds stay at full rate.
        let levels = s.layout.samples.trailing_zeros() + 1;
        let limits = ctx.device.limits();
        let binding = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size);
        let most_cells = (binding / (levels as u64 * 32)).min(u32::MAX as u64) as u32;
        if self.last_params.error_tolerance > 0.0
            && cells > self.cell_capacity
            && self.cell_capacity < most_cells
        {
            self.cell_capacity = (cells + cells / 4).min(most_cells);
            grew = true;
        }
        if counters.pairs <= self.pair_capacity {
            return Ok(grew);
        }
        let limits = ctx.device.limits();
        let allowed = (limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size)
            / 4)
        .min(u32::MAX as u64) as u32;
        if counters.pairs > allowed {
            return Err(GpuError::Runtime(format!(
                "the volume renderer needs {} particle–cell pairs but this adapter binds at most {allowed}: \
                 lower output.width/height, raise render.volume.bundle or use fewer particles",
                counters.pairs
            )));
        }
        self.pair_capacity = (counters.pairs + counters.pairs / 4).min(allowed);
        Ok(true)
    }

    /// The last frame's counters (pairs, samples, particle reads), after it was submitted.
    pub fn read_counters(&self, ctx: &GpuContext) -> Result<FrameCounters, GpuError> {
        let Some(s) = &self.stages else {
            return Ok(FrameCounters::default());
        };
        Ok(*bytemuck::from_bytes(&read_buffer(ctx, &s.counters, 32)?))
    }

    /// Non-empty cells of the last frame.
    pub fn read_non_empty_cells(&self, ctx: &GpuContext) -> Result<u32, GpuError> {
        Ok(self.read_counters(ctx)?.non_empty_cells)
    }

    /// The greedy pass's choice per non-empty cell (a level, or `RC_SUPER_PIXEL`), in compact
    /// order (tests, statistics).
    pub fn read_choices(&self, ctx: &GpuContext) -> Result<Vec<u32>, GpuError> {
        let Some(s) = &self.stages else {
            return Ok(Vec::new());
        };
        let n = self.read_non_empty_cells(ctx)?.min(s.layout.cell_capacity);
        Ok(bytemuck::cast_slice(&read_buffer(ctx, &s.cell_choice, n as u64 * 4)?).to_vec())
    }

    /// The error analysis's bounds of the first `cells` analysed cells: per cell and level,
    /// (lo rgb, T lo) and (hi rgb, T hi) (tests).
    pub fn read_cell_bounds(
        &self,
        ctx: &GpuContext,
        cells: u32,
    ) -> Result<Vec<[f32; 4]>, GpuError> {
        let Some(s) = &self.stages else {
            return Ok(Vec::new());
        };
        let levels = s.layout.samples.trailing_zeros() as u64 + 1;
        let n = cells.min(s.layout.cell_capacity) as u64 * levels * 2;
        Ok(bytemuck::cast_slice(&read_buffer(ctx, &s.cell_bounds, n * 16)?).to_vec())
    }

    /// The last frame's (I.rgb, T) per pixel and its frame info (tests).
    pub fn read_image(&self, ctx: &GpuContext) -> Result<(FrameInfo, Vec<[f32; 4]>), GpuError> {
        let Some(s) = &self.stages else {
            return Ok((FrameInfo::default(), Vec::new()));
        };
        let info: FrameInfo = *bytemuck::from_bytes(&read_buffer(ctx, &s.frame, 32)?);
        let n = s.layout.size.0 as u64 * s.layout.size.1 as u64;
        let image = bytemuck::cast_slice(&read_buffer(ctx, &s.image, n * 16)?).to_vec();
        Ok((info, image))
    }
}

/// Rendering support radius for particles of spacing `s`: the solver's h = 2 s.
pub fn support_radius(spacing: f32) -> f32 {
    2.0 * spacing
}
