//! Seeing the air (issue 17 item 6): the air ray caster (shaders/air_render.wgsl) against its
//! f64 CPU twin and against analytic values, its composition into the frame, and the stream
//! feathers' air flux (shaders/air_render_feathers.wgsl) against the CPU tracer and the exact
//! stream lines. Small inputs, on the software GPU.

use glam::{DVec3, Vec3};
use sphlux::air::gpu::AirBuffers;
use sphlux::air::{AirFields, AirGrid, AirParams, Axis, CellKind, FaceBoundary};
use sphlux::camera::Camera;
use sphlux::feathers::flux::AirFlux;
use sphlux::feathers::gpu::FeatherTracer;
use sphlux::feathers::gpu_types::StreamVertex;
use sphlux::feathers::trace::trace_air;
use sphlux::feathers::trace::{seed_points, TraceSettings};
use sphlux::gpu::{read_buffer, GpuContext, GpuTimer};
use sphlux::render::air::{
    air_transfer_table, composite_over, render_reference, AirPixel, AirRenderParams, AirRenderer,
    AirView,
};
use sphlux::render::colormap::ColorMap;
use sphlux::render::particles::CameraUniform;
use sphlux::render::{FrameInputs, FrameRenderer, OffscreenTarget, DEPTH_FORMAT, OFFSCREEN_FORMAT};
use sphlux::scene::ParticleSet;
use sphlux::settings::{AirQuantity, AirRenderSettings, FeatherSettings, FluxKind, RenderSettings};
use sphlux::sim::ParticleBuffers;

fn gpu() -> GpuContext {
    GpuContext::new_headless(&Default::default())
        .expect("a GPU adapter (install mesa-vulkan-drivers)")
}

/// An 8 × 6 × 5 grid of 5 cm cells at (−0.2, −0.15, −0.125).
fn grid() -> AirGrid {
    AirGrid::new(
        DVec3::new(-0.2, -0.15, -0.125),
        DVec3::new(0.2, 0.15, 0.125),
        0.025,
        2,
        [FaceBoundary::Closed; 6],
    )
}

/// Smooth, varied fields: temperature rising along x and y, vapour along z, a swirl, two solid
/// and one liquid cell (which weigh nothing).
fn varied_fields(g: &AirGrid) -> AirFields<f64> {
    let mut f = AirFields::uniform(g, 20.0, 0.0);
    for c in 0..g.cell_count() {
        let (i, j, k) = g.cell_coords(c);
        let p = g.cell_centre(i, j, k);
        f.temperature[c] = 20.0 + 40.0 * p.x + 30.0 * p.y + 5.0 * (8.0 * p.z).sin();
        f.vapour[c] = 0.012 + 0.03 * p.z + 0.01 * p.x;
    }
    for axis in Axis::ALL {
        for n in 0..g.face_count(axis) {
            let (i, j, k) = g.face_coords(axis, n);
            let p = g.face_centre(axis, i, j, k);
            f.velocity[axis.index()][n] = match axis {
                Axis::X => -3.0 * p.y + 0.2,
                Axis::Y => 3.0 * p.x,
                Axis::Z => 0.5 * p.x * p.y,
            };
        }
    }
    f.kind[g.cell_index(1, 1, 1)] = CellKind::Solid;
    f.kind[g.cell_index(2, 1, 1)] = CellKind::Solid;
    f.kind[g.cell_index(5, 3, 2)] = CellKind::Liquid;
    f
}

fn camera() -> Camera {
    Camera {
        eye: Vec3::new(0.35, 0.3, 0.6),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_deg: 50.0,
    }
}

/// A target and a depth texture, cleared to `background` (linear) and `depth`.
struct Frame {
    color: wgpu::Texture,
    view: wgpu::TextureView,
    depth: wgpu::TextureView,
    size: (u32, u32),
}

fn frame(
    ctx: &GpuContext,
    size: (u32, u32),
    format: wgpu::TextureFormat,
    background: [f64; 3],
    depth: f32,
) -> Frame {
    let extent = wgpu::Extent3d {
        width: size.0,
        height: size.1,
        depth_or_array_layers: 1,
    };
    let texture = |format, usage| {
        ctx.device.create_texture(&wgpu::TextureDescriptor {
            label: None,
            size: extent,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        })
    };
    let color = texture(
        format,
        wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
    );
    let depth_tex = texture(
        DEPTH_FORMAT,
        wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
    );
    let view = color.create_view(&Default::default());
    let depth_view = depth_tex.create_view(&Default::default());
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: None,
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: &view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(wgpu::Color {
                    r: background[0],
                    g: background[1],
                    b: background[2],
                    a: 1.0,
                }),
                store: wgpu::StoreOp::Store,
            },
        })],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: &depth_view,
            depth_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Clear(depth),
                store: wgpu::StoreOp::Store,
            }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    ctx.queue.submit([encoder.finish()]);
    Frame {
        color,
        view,
        depth: depth_view,
        size,
    }
}

/// The air pass alone over `f`, read back as raw texel bytes.
fn draw_air(
    ctx: &GpuContext,
    f: &Frame,
    format: wgpu::TextureFormat,
    camera: &Camera,
    settings: &AirRenderSettings,
    air: &AirBuffers,
) -> Vec<u8> {
    let mut renderer = AirRenderer::new(ctx, format).unwrap();
    let mut timer = GpuTimer::new(ctx, 4);
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    renderer.draw(
        ctx,
        &mut encoder,
        &f.view,
        &f.depth,
        f.size,
        &CameraUniform::new(camera, f.size.0, f.size.1),
        settings,
        AirView::new(air),
        &mut timer,
    );
    ctx.queue.submit([encoder.finish()]);
    let bytes = read_texture(ctx, &f.color, f.size, format);
    ctx.check_errors().unwrap();
    bytes
}

/// Texel bytes of `texture` (4 or 8 bytes per texel), rows packed.
fn read_texture(
    ctx: &GpuContext,
    texture: &wgpu::Texture,
    size: (u32, u32),
    format: wgpu::TextureFormat,
) -> Vec<u8> {
    let texel = if format == wgpu::TextureFormat::Rgba16Float {
        8
    } else {
        4
    };
    let row = (size.0 * texel).div_ceil(256) * 256;
    let buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: (row * size.1) as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(row),
                rows_per_image: None,
            },
        },
        wgpu::Extent3d {
            width: size.0,
            height: size.1,
            depth_or_array_layers: 1,
        },
    );
    ctx.queue.submit([encoder.finish()]);
    let raw = read_buffer(ctx, &buffer, buffer.size()).unwrap();
    raw.chunks(row as usize)
        .flat_map(|r| r[..(size.0 * texel) as usize].to_vec())
        .collect()
}

fn f16_to_f64(bits: u16) -> f64 {
    let sign = if bits >> 15 == 1 { -1.0 } else { 1.0 };
    let exp = ((bits >> 10) & 0x1f) as i32;
    let frac = (bits & 0x3ff) as f64;
    sign * match exp {
        0 => frac / 1024.0 * 2f64.powi(-14),
        31 => f64::INFINITY,
        e => (1.0 + frac / 1024.0) * 2f64.powi(e - 15),
    }
}

/// The largest channel difference and the share of pixels above `tol`.
fn compare(a: &[u8], b: &[u8], tol: u8) -> (u8, f64) {
    let mut worst = 0;
    let mut bad = 0;
    for (pa, pb) in a.chunks(4).zip(b.chunks(4)) {
        let d = (0..3).map(|k| pa[k].abs_diff(pb[k])).max().unwrap();
        worst = worst.max(d);
        bad += (d > tol) as usize;
    }
    (worst, bad as f64 / (a.len() / 4) as f64)
}

/// The depth a plane at view distance `z` in front of the camera writes.
fn depth_at(camera: &Camera, size: (u32, u32), z: f32) -> f32 {
    let proj = CameraUniform::new(camera, size.0, size.1).proj();
    let clip = proj * glam::Vec4::new(0.0, 0.0, -z, 1.0);
    clip.z / clip.w
}

/// GPU image vs the f64 twin, every quantity, with the depth buffer cutting the rays part way.
#[test]
fn gpu_matches_cpu_twin() {
    let ctx = gpu();
    let g = grid();
    let fields = varied_fields(&g);
    let air = AirBuffers::new(&ctx, &g, &AirParams::default(), &[], &fields.to_f32());
    let cam = camera();
    let size = (64, 48);
    let bg = [0.02, 0.05, 0.1];
    for (quantity, cut) in [
        (AirQuantity::Temperature, false),
        (AirQuantity::Temperature, true),
        (AirQuantity::Vapour, false),
        (AirQuantity::RelativeHumidity, false),
        (AirQuantity::Speed, true),
    ] {
        let settings = AirRenderSettings {
            quantity,
            absorption: 12.0,
            ..Default::default()
        };
        // A plane through the box's middle, or nothing.
        let d = if cut {
            depth_at(&cam, size, cam.eye.length())
        } else {
            1.0
        };
        let f = frame(&ctx, size, OFFSCREEN_FORMAT, bg, 1.0);
        let background = read_texture(&ctx, &f.color, size, OFFSCREEN_FORMAT);
        let f = frame(&ctx, size, OFFSCREEN_FORMAT, bg, d);
        let gpu_image = draw_air(&ctx, &f, OFFSCREEN_FORMAT, &cam, &settings, &air);
        let params = AirRenderParams::new(
            &CameraUniform::new(&cam, size.0, size.1),
            size,
            &settings,
            &g,
        );
        let table = air_transfer_table(&ColorMap::resolve(&settings.colormap).unwrap(), &settings);
        let pixels = render_reference(&g, &fields, &params, &table, &|_, _| d);
        let mut cpu_image = background.clone();
        composite_over(&mut cpu_image, &pixels);
        let (worst, bad) = compare(&gpu_image, &cpu_image, 2);
        let (shown, _) = compare(&cpu_image, &background, 4);
        println!("{quantity:?} cut {cut}: worst {worst}/255, {bad:.4} of pixels > 2/255");
        assert!(
            shown > 40,
            "{quantity:?}: the air should show ({shown}/255)"
        );
        assert!(
            worst <= 3 && bad < 0.01,
            "{quantity:?} cut {cut}: GPU vs CPU twin worst {worst}/255, {bad} of pixels > 2/255"
        );
        if cut {
            // The depth buffer must shorten the rays.
            let full = render_reference(&g, &fields, &params, &table, &|_, _| 1.0);
            let mut full_image = background.clone();
            composite_over(&mut full_image, &full);
            let (diff, _) = compare(&full_image, &cpu_image, 0);
            assert!(diff > 10, "depth made no difference ({diff}/255)");
        }
    }
}

/// Looking straight down −z through a uniform slab of depth L: transmittance exp(−σ L)
/// (CPU twin exactly, GPU through an Rgba16Float target), and a black colour map emits nothing.
#[test]
fn uniform_slab_transmits_exp_minus_sigma_l() {
    let ctx = gpu();
    let g = grid();
    let fields = AirFields::<f64>::uniform(&g, 10.0, 0.0);
    let air = AirBuffers::new(&ctx, &g, &AirParams::default(), &[], &fields.to_f32());
    let sigma = 7.0f64;
    let settings = AirRenderSettings {
        quantity: AirQuantity::Temperature,
        range: [10.0, 40.0],
        colormap: "grayscale".into(),
        opacity: vec![[0.0, 1.0], [1.0, 1.0]],
        absorption: sigma as f32,
        step: 0.37,
    };
    let centre = g.origin + 0.5 * (g.max_corner() - g.origin);
    let cam = Camera {
        eye: Vec3::new(centre.x as f32, centre.y as f32, 1.0),
        target: Vec3::new(centre.x as f32, centre.y as f32, 0.0),
        up: Vec3::Y,
        fov_deg: 30.0,
    };
    let size = (33, 33);
    let length = g.max_corner().z - g.origin.z;
    let exact = (-sigma * length).exp();
    let params = AirRenderParams::new(
        &CameraUniform::new(&cam, size.0, size.1),
        size,
        &settings,
        &g,
    );
    let table = air_transfer_table(&ColorMap::resolve("grayscale").unwrap(), &settings);
    assert_eq!(table[0][..3], [0.0, 0.0, 0.0], "grayscale starts black");
    let pixels: Vec<AirPixel> = render_reference(&g, &fields, &params, &table, &|_, _| 1.0);
    let (c, t) = pixels[16 * 33 + 16].expect("the centre ray meets the box");
    println!("CPU twin: T = {t:.6}, exp(-σL) = {exact:.6}");
    assert!((t - exact).abs() < 1e-3, "CPU T {t} vs {exact}");
    assert!(c.iter().all(|&v| v.abs() < 1e-9));

    let format = wgpu::TextureFormat::Rgba16Float;
    let f = frame(&ctx, size, format, [1.0, 1.0, 1.0], 1.0);
    let bytes = draw_air(&ctx, &f, format, &cam, &settings, &air);
    let texel = &bytes[(16 * 33 + 16) * 8..][..8];
    let red = f16_to_f64(u16::from_le_bytes([texel[0], texel[1]]));
    println!("GPU: out = T · 1 = {red:.6}");
    assert!((red - exact).abs() < 1e-3, "GPU T {red} vs {exact}");
    // A corner pixel misses the box: the white background stays.
    let corner = f16_to_f64(u16::from_le_bytes([bytes[0], bytes[1]]));
    assert_eq!(corner, 1.0);
}

/// T_c linear in x seen from far away through a thin, almost parallel view: each pixel shows
/// the colour map at its x, times 1 − exp(−κ L) (black background).
#[test]
fn linear_temperature_maps_to_the_colour_map() {
    let ctx = gpu();
    let g = grid();
    let mut fields = AirFields::<f64>::uniform(&g, 0.0, 0.0);
    let (t_at, slope) = (25.0, 60.0); // T = 25 + 60 x [°C, x in m]
    for c in 0..g.cell_count() {
        let (i, j, k) = g.cell_coords(c);
        fields.temperature[c] = t_at + slope * g.cell_centre(i, j, k).x;
    }
    let air = AirBuffers::new(&ctx, &g, &AirParams::default(), &[], &fields.to_f32());
    let length = g.max_corner().z - g.origin.z;
    let kappa_l = 2.0;
    let settings = AirRenderSettings {
        quantity: AirQuantity::Temperature,
        range: [10.0, 40.0],
        colormap: "inferno".into(),
        opacity: vec![[0.0, 1.0], [1.0, 1.0]],
        absorption: (kappa_l / length) as f32,
        step: 0.5,
    };
    let cam = Camera {
        eye: Vec3::new(0.0, 0.0, 20.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_deg: 0.3,
    };
    let size = (64, 16);
    let f = frame(&ctx, size, OFFSCREEN_FORMAT, [0.0; 3], 1.0);
    let image = draw_air(&ctx, &f, OFFSCREEN_FORMAT, &cam, &settings, &air);
    let map = ColorMap::resolve("inferno").unwrap();
    let u = CameraUniform::new(&cam, size.0, size.1);
    let inv = (u.proj() * u.view()).inverse();
    let mut checked = 0;
    let mut worst = 0u8;
    let y = 8;
    for x in 0..size.0 {
        let ndc = glam::Vec2::new(
            (x as f32 + 0.5) / size.0 as f32 * 2.0 - 1.0,
            1.0 - (y as f32 + 0.5) / size.1 as f32 * 2.0,
        );
        let at = |z: f32| {
            let p = inv * ndc.extend(z).extend(1.0);
            (p.truncate() / p.w).as_dvec3()
        };
        let (o, dir) = (at(0.0), (at(0.5) - at(0.0)).normalize());
        // T is linear along the ray and the slab symmetric about z = 0: the ray's x there.
        let wx = o.x - o.z / dir.z * dir.x;
        // Only where the field is linear (between the first and last cell centres).
        let inner = g.origin.x + 0.5 * g.dx..g.max_corner().x - 0.5 * g.dx;
        if !inner.contains(&wx) {
            continue;
        }
        let q = ((t_at + slope * wx - 10.0) / 30.0) as f32;
        let c = map.sample(q);
        let a = 1.0 - (-kappa_l).exp();
        let px = &image[(y * size.0 + x) as usize * 4..][..3];
        for k in 0..3 {
            let expect = sphlux::render::linear_to_srgb(c[k] * a as f32) * 255.0;
            worst = worst.max((px[k] as f32 - expect).abs().round() as u8);
        }
        checked += 1;
    }
    println!("{checked} pixels checked, worst {worst}/255");
    assert!(checked > 30);
    assert!(worst <= 3, "colours off by {worst}/255");
}

/// Quantity "none" (and no air) leave the frame bit-identical; a quantity changes it.
#[test]
fn quantity_none_draws_nothing() {
    let ctx = gpu();
    let g = grid();
    let fields = varied_fields(&g);
    let air = AirBuffers::new(&ctx, &g, &AirParams::default(), &[], &fields.to_f32());
    let mut set = ParticleSet::default();
    for i in 0..12 {
        let t = i as f32 / 12.0;
        set.position
            .push(Vec3::new(0.3 * t - 0.15, 0.05 * (7.0 * t).sin(), 0.0));
        set.velocity.push(Vec3::ZERO);
        set.concentration.push(t);
        set.temperature.push(20.0);
        set.material.push(0);
    }
    let particles = ParticleBuffers::upload(&ctx, &set, set.len()).unwrap();
    let mut renderer = FrameRenderer::new(&ctx, OFFSCREEN_FORMAT);
    let target = OffscreenTarget::new(&ctx, 64, 48);
    let mut timer = GpuTimer::new(&ctx, 8);
    let cam = camera();
    let mut render = |settings: &RenderSettings, with_air: bool| {
        let inputs = FrameInputs {
            camera: &cam,
            settings,
            boundaries: &[],
            particle_spacing: 0.04,
            particles: &particles,
            fields: None,
            feathers: None,
            air: with_air.then(|| AirView::new(&air)),
            rigid: None,
        };
        renderer
            .render_offscreen_unread(&ctx, &target, &inputs, &mut timer)
            .unwrap();
        target.read(&ctx).unwrap().into_raw()
    };
    let plain = RenderSettings::default();
    let without = render(&plain, false);
    let none = render(&plain, true);
    assert!(without == none, "quantity none changed the frame");
    let mut shown = plain.clone();
    shown.air.quantity = AirQuantity::Temperature;
    let with = render(&shown, true);
    let (diff, _) = compare(&with, &without, 0);
    assert!(diff > 20, "the air did not show ({diff}/255)");
    ctx.check_errors().unwrap();
}

/// Fields of a solid-body rotation about the z axis through `centre` at ω, plus a uniform
/// drift `u0`: u = u0 + ω ẑ × (x − centre), set on every face.
fn rotating(g: &AirGrid, centre: DVec3, omega: f64, u0: DVec3) -> AirFields<f64> {
    let mut f = AirFields::uniform(g, 20.0, 0.0);
    for axis in Axis::ALL {
        for n in 0..g.face_count(axis) {
            let (i, j, k) = g.face_coords(axis, n);
            let r = g.face_centre(axis, i, j, k) - centre;
            let u = u0 + omega * DVec3::new(-r.y, r.x, 0.0);
            f.velocity[axis.index()][n] = u[axis.index()];
        }
    }
    f
}

/// u = (b + a x, −a y, 0): divergence free, linear, so trilinear sampling is exact.
fn stretching(g: &AirGrid, a: f64, b: f64) -> AirFields<f64> {
    let mut f = AirFields::uniform(g, 20.0, 0.0);
    for axis in Axis::ALL {
        for n in 0..g.face_count(axis) {
            let (i, j, k) = g.face_coords(axis, n);
            let p = g.face_centre(axis, i, j, k);
            f.velocity[axis.index()][n] = DVec3::new(b + a * p.x, -a * p.y, 0.0)[axis.index()];
        }
    }
    f
}

/// The air's stream lines (feathers.flux = "air"): uniform drift, solid-body rotation and a
/// stretching flow,
/// CPU tracer vs the exact path and GPU tracer vs CPU.
#[test]
fn air_stream_lines_follow_the_air() {
    let ctx = gpu();
    let g = grid();
    let centre = DVec3::new(0.0, 0.0, 0.0);
    let omega = 4.0;
    let mut settings = FeatherSettings {
        enabled: true,
        flux: FluxKind::Air,
        duration: 0.6,
        step: 0.01,
        ..Default::default()
    };
    settings.seeds.center = [0.04, 0.0, 0.0];
    settings.seeds.normal = [0.0, 0.0, 1.0];
    settings.seeds.size = [0.06, 0.02];
    settings.seeds.resolution = [3, 2];
    let s = TraceSettings::of(&settings);
    for (name, fields, exact) in [
        (
            "uniform",
            rotating(&g, centre, 0.0, DVec3::new(0.15, -0.05, 0.02)),
            Box::new(|x0: DVec3, t: f64| x0 + t * DVec3::new(0.15, -0.05, 0.02))
                as Box<dyn Fn(DVec3, f64) -> DVec3>,
        ),
        (
            "rotating",
            rotating(&g, centre, omega, DVec3::ZERO),
            Box::new(move |x0: DVec3, t: f64| {
                let (s, c) = (omega * t).sin_cos();
                let r = x0 - centre;
                centre + DVec3::new(c * r.x - s * r.y, s * r.x + c * r.y, r.z)
            }),
        ),
        (
            // u_x grows along x: catches a component sampled at the wrong stagger.
            "stretching",
            stretching(&g, 0.8, 0.1),
            Box::new(|x0: DVec3, t: f64| {
                let (a, b) = (0.8, 0.1);
                DVec3::new(
                    (x0.x + b / a) * (a * t).exp() - b / a,
                    x0.y * (-a * t).exp(),
                    x0.z,
                )
            }),
        ),
    ] {
        let flux = AirFlux {
            grid: &g,
            fields: &fields,
        };
        let seeds = seed_points(&settings.seeds);
        let cpu: Vec<_> = seeds.iter().map(|&x| trace_air(&flux, x, &s).0).collect();
        let mut worst_exact = 0.0f64;
        for (line, &x0) in cpu.iter().zip(&seeds) {
            assert!(line.len() > 20, "{name}: a line of {} points", line.len());
            for (n, p) in line.iter().enumerate() {
                let e = (p.position - exact(x0, n as f64 * s.step)).length();
                worst_exact = worst_exact.max(e);
            }
        }
        println!("{name}: CPU vs exact, worst {worst_exact:.2e} m");
        assert!(
            worst_exact < 1e-6,
            "{name}: CPU tracer off the exact path by {worst_exact}"
        );

        let air = AirBuffers::new(&ctx, &g, &AirParams::default(), &[], &fields.to_f32());
        let mut tracer = FeatherTracer::new(&ctx);
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        let shape = tracer
            .trace_air(&ctx, &mut encoder, &air, &settings, None)
            .unwrap();
        ctx.queue.submit([encoder.finish()]);
        let lines = tracer.lines().unwrap();
        let lengths: Vec<u32> =
            bytemuck::cast_slice(&read_buffer(&ctx, lines.lengths, lines.lengths.size()).unwrap())
                .to_vec();
        let points: Vec<StreamVertex> =
            bytemuck::cast_slice(&read_buffer(&ctx, lines.points, lines.points.size()).unwrap())
                .to_vec();
        ctx.check_errors().unwrap();
        let mut worst_gpu = 0.0f64;
        for (l, line) in cpu.iter().enumerate() {
            assert_eq!(
                lengths[l] as usize,
                line.len(),
                "{name}: line {l} has {} points on the GPU, {} on the CPU",
                lengths[l],
                line.len()
            );
            for (n, p) in line.iter().enumerate() {
                let v = points[l * shape.max_points as usize + n];
                let e = (Vec3::from(v.position).as_dvec3() - p.position).length();
                worst_gpu = worst_gpu.max(e);
            }
        }
        println!("{name}: GPU vs CPU, worst {worst_gpu:.2e} m");
        assert!(
            worst_gpu < 2e-5,
            "{name}: GPU tracer off the CPU's by {worst_gpu}"
        );
    }
}
