//! The GPU impostor pass against its CPU reference, on small inputs, on the software GPU.

use glam::Vec3;
use sphlux::camera::Camera;
use sphlux::gpu::{GpuContext, GpuTimer};
use sphlux::render::colormap::ColorMap;
use sphlux::render::particles::{CameraUniform, ParticleParams};
use sphlux::render::{reference, FrameInputs, FrameRenderer, OffscreenTarget, OFFSCREEN_FORMAT};
use sphlux::scene::ParticleSet;
use sphlux::settings::{Quantity, RenderMode, RenderSettings};
use sphlux::sim::ParticleBuffers;

fn gpu() -> GpuContext {
    GpuContext::new_headless(&Default::default())
        .expect("a GPU adapter (install mesa-vulkan-drivers)")
}

/// A few particles at varied depths, overlapping, partly off screen.
fn particles() -> ParticleSet {
    let mut s = ParticleSet::default();
    let mut rng = 12345u32;
    let mut next = || {
        rng = rng.wrapping_mul(1664525).wrapping_add(1013904223);
        (rng >> 8) as f32 / (1u32 << 24) as f32
    };
    for i in 0..40 {
        s.position.push(Vec3::new(
            next() * 1.4 - 0.7,
            next() * 1.0 - 0.5,
            next() * 1.0 - 0.5,
        ));
        s.velocity.push(Vec3::new(next(), 0.0, next()) * 2.0);
        s.concentration.push(next());
        s.temperature.push(20.0 + 40.0 * next());
        s.material.push(i % 2);
    }
    s
}

fn render_both(quantity: Quantity, width: u32, height: u32) -> (Vec<u8>, Vec<u8>) {
    let ctx = gpu();
    let set = particles();
    let settings = RenderSettings {
        color_by: quantity,
        particle_scale: 1.0,
        ..Default::default()
    };
    let spacing = 0.2;
    let camera = Camera {
        eye: Vec3::new(0.3, 0.5, 2.2),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_deg: 45.0,
    };
    let buffers = ParticleBuffers::upload(&ctx, &set, set.len() + 10).unwrap();
    let mut renderer = FrameRenderer::new(&ctx, OFFSCREEN_FORMAT);
    let target = OffscreenTarget::new(&ctx, width, height);
    let mut timer = GpuTimer::new(&ctx, 4);
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    renderer.render(
        &ctx,
        &mut encoder,
        &target.view,
        target.size,
        &FrameInputs {
            camera: &camera,
            settings: &settings,
            boundaries: &[],
            particle_spacing: spacing,
            particles: &buffers,
            fields: None,
            feathers: None,
            air: None,
            rigid: None,
        },
        &mut timer,
    );
    ctx.queue.submit([encoder.finish()]);
    let gpu_image = target.read(&ctx).unwrap().into_raw();
    ctx.check_errors().unwrap();

    let range = buffers.range(quantity);
    let params = ParticleParams::new(&settings, spacing, [range.min, range.max]);
    let cpu_image = reference::render_particles(
        &set,
        &CameraUniform::new(&camera, width, height),
        &params,
        &ColorMap::resolve(&settings.colormap).unwrap(),
        settings.background,
        width,
        height,
    );
    (gpu_image, cpu_image)
}

/// Fraction of pixels differing by more than `tol` in any channel, and the mean abs difference.
fn compare(a: &[u8], b: &[u8], tol: u8) -> (f64, f64) {
    assert_eq!(a.len(), b.len());
    let px = a.len() / 4;
    let mut bad = 0;
    let mut sum = 0u64;
    for (pa, pb) in a.chunks(4).zip(b.chunks(4)) {
        let d = pa
            .iter()
            .zip(pb)
            .map(|(x, y)| x.abs_diff(*y))
            .max()
            .unwrap();
        sum += pa
            .iter()
            .zip(pb)
            .map(|(x, y)| x.abs_diff(*y) as u64)
            .sum::<u64>();
        if d > tol {
            bad += 1;
        }
    }
    (bad as f64 / px as f64, sum as f64 / a.len() as f64)
}

#[test]
fn gpu_impostors_match_cpu_reference() {
    for quantity in [
        Quantity::Concentration,
        Quantity::Speed,
        Quantity::Temperature,
    ] {
        // 67 px wide: rows are not a multiple of 256 bytes, so readback padding is exercised.
        let (gpu, cpu) = render_both(quantity, 67, 48);
        let covered = cpu
            .chunks(4)
            .filter(|p| p[0] > 40 || p[1] > 40 || p[2] > 40)
            .count();
        assert!(
            covered > 300,
            "the test scene should cover many pixels, covers {covered}"
        );
        let (bad, mean) = compare(&gpu, &cpu, 3);
        eprintln!(
            "{quantity:?}: {covered} covered pixels, {:.3}% differ by > 3, mean |diff| {mean:.4}",
            bad * 100.0
        );
        // Edge pixels may differ where rasterisation ties go the other way.
        assert!(
            bad < 0.02,
            "{quantity:?}: {:.2}% of pixels differ (mean {mean:.3})",
            bad * 100.0
        );
        assert!(mean < 0.5, "{quantity:?}: mean difference {mean}");
    }
}

#[test]
fn cpu_reference_detects_a_wrong_colour_map() {
    // The comparison above must be able to fail: another colour map changes most covered pixels.
    let (gpu, cpu) = render_both(Quantity::Concentration, 64, 48);
    let set = particles();
    let camera = Camera {
        eye: Vec3::new(0.3, 0.5, 2.2),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_deg: 45.0,
    };
    let settings = RenderSettings::default();
    let params = ParticleParams::new(&settings, 0.2, [0.0, 1.0]);
    let other = reference::render_particles(
        &set,
        &CameraUniform::new(&camera, 64, 48),
        &params,
        &ColorMap::resolve("grayscale").unwrap(),
        settings.background,
        64,
        48,
    );
    assert!(compare(&gpu, &other, 3).0 > 0.05);
    assert!(compare(&gpu, &cpu, 3).0 < 0.02);
}

#[test]
fn colour_maps_hit_their_end_colours() {
    let map = ColorMap::resolve("viridis").unwrap();
    let to_srgb =
        |c: [f32; 3]| c.map(|v| (sphlux::render::linear_to_srgb(v) * 255.0).round() as u8);
    assert_eq!(to_srgb(map.sample(0.0)), [0x44, 0x01, 0x54]);
    assert_eq!(to_srgb(map.sample(1.0)), [0xfd, 0xe7, 0x25]);
    let gray = ColorMap::resolve("grayscale").unwrap();
    // Halfway in sRGB between black and white.
    assert_eq!(to_srgb(gray.sample(0.5)), [128, 128, 128]);
    for a in sphlux::assets::TRANSFER_FUNCTIONS {
        ColorMap::resolve(sphlux::assets::stem(a.path)).unwrap();
    }
    let bad = ColorMap::parse("colors = [\"#12345\", \"#000000\"]", "bad.toml").unwrap_err();
    assert!(bad.to_string().contains("#12345"));
}

#[test]
fn boundary_outlines_land_where_the_edges_project() {
    use sphlux::render::bounds::boundary_lines;
    use sphlux::settings::Boundary;
    let ctx = gpu();
    let (w, h) = (96u32, 72u32);
    let boundaries = [Boundary::Container {
        min: [-0.5, -0.4, -0.3],
        max: [0.5, 0.4, 0.3],
        open_top: false,
        temperature: None,
        heat_conductivity: 1.0,
        thermal: Default::default(),
        density: 2500.0,
        heat_capacity: 840.0,
        texture: None,
    }];
    let mut settings = RenderSettings {
        boundary_color: [1.0, 1.0, 1.0],
        background: [0.0, 0.0, 0.0],
        ..Default::default()
    };
    // The outlines alone (not the walls' surfaces).
    settings.rigid.show = false;
    let camera = Camera {
        eye: Vec3::new(1.2, 0.9, 1.6),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_deg: 50.0,
    };
    let empty = ParticleBuffers::upload(&ctx, &ParticleSet::default(), 1).unwrap();
    let mut renderer = FrameRenderer::new(&ctx, OFFSCREEN_FORMAT);
    let target = OffscreenTarget::new(&ctx, w, h);
    let mut timer = GpuTimer::new(&ctx, 4);
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    renderer.render(
        &ctx,
        &mut encoder,
        &target.view,
        target.size,
        &FrameInputs {
            camera: &camera,
            settings: &settings,
            boundaries: &boundaries,
            particle_spacing: 0.1,
            particles: &empty,
            fields: None,
            feathers: None,
            air: None,
            rigid: None,
        },
        &mut timer,
    );
    ctx.queue.submit([encoder.finish()]);
    let img = target.read(&ctx).unwrap();
    let lines = boundary_lines(&boundaries);
    assert_eq!(lines.len(), 12);
    // CPU projection of points along each edge: a lit pixel lies within one pixel of each.
    let u = CameraUniform::new(&camera, w, h);
    let vp = u.proj() * u.view();
    let lit = |x: i32, y: i32| {
        (x - 1..=x + 1).any(|xx| {
            (y - 1..=y + 1).any(|yy| {
                xx >= 0
                    && yy >= 0
                    && (xx as u32) < w
                    && (yy as u32) < h
                    && img.get_pixel(xx as u32, yy as u32)[0] > 200
            })
        })
    };
    let mut checked = 0;
    for [a, b] in &lines {
        for s in [0.25f32, 0.5, 0.75] {
            let clip = vp * a.lerp(*b, s).extend(1.0);
            let ndc = clip.truncate() / clip.w;
            let (x, y) = (
                (ndc.x * 0.5 + 0.5) * w as f32,
                (0.5 - ndc.y * 0.5) * h as f32,
            );
            assert!(
                lit(x as i32, y as i32),
                "edge {a}→{b} at {s}: pixel ({x:.1}, {y:.1}) not lit"
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 36);
    // Lines are thin: most of the image stays background.
    let lit_count = img.pixels().filter(|p| p[0] > 200).count();
    assert!(
        lit_count > 150 && lit_count < (w * h / 5) as usize,
        "{lit_count} lit pixels"
    );
}

/// Renders `buffers` with `settings` into a 64 × 48 image.
fn frame_of(ctx: &GpuContext, buffers: &ParticleBuffers, settings: &RenderSettings) -> Vec<u8> {
    let camera = Camera {
        eye: Vec3::new(0.3, 0.5, 2.2),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_deg: 45.0,
    };
    let mut renderer = FrameRenderer::new(ctx, OFFSCREEN_FORMAT);
    let target = OffscreenTarget::new(ctx, 64, 48);
    let mut timer = GpuTimer::new(ctx, 8);
    let inputs = FrameInputs {
        camera: &camera,
        settings,
        boundaries: &[],
        particle_spacing: 0.2,
        particles: buffers,
        fields: None,
        feathers: None,
        air: None,
        rigid: None,
    };
    renderer
        .render_offscreen_unread(ctx, &target, &inputs, &mut timer)
        .unwrap();
    let image = target.read(ctx).unwrap();
    ctx.check_errors().unwrap();
    image.into_raw()
}

#[test]
fn the_renderers_draw_the_live_particle_count_on_the_gpu() {
    // A count lowered on the GPU (as a later pass that removes particles will) hides the
    // particles beyond it: the frame equals that of only the first particles, in every mode.
    let ctx = gpu();
    let set = particles();
    let live = 25;
    let first = ParticleSet {
        position: set.position[..live].to_vec(),
        velocity: set.velocity[..live].to_vec(),
        concentration: set.concentration[..live].to_vec(),
        temperature: set.temperature[..live].to_vec(),
        material: set.material[..live].to_vec(),
    };
    let capacity = set.len() + 10;
    let all = ParticleBuffers::upload(&ctx, &set, capacity).unwrap();
    let lowered = ParticleBuffers::upload(&ctx, &set, capacity).unwrap();
    ctx.queue.write_buffer(
        &lowered.live,
        0,
        bytemuck::cast_slice(&[live as u32, capacity as u32, 0, 0]),
    );
    let prefix = ParticleBuffers::upload(&ctx, &first, capacity).unwrap();
    for mode in [RenderMode::Particles, RenderMode::Volume] {
        let settings = RenderSettings {
            mode,
            // The automatic range follows the uploaded data; fix it.
            range: [0.0, 1.0],
            ..Default::default()
        };
        let want = frame_of(&ctx, &prefix, &settings);
        let differing = |image: Vec<u8>| image.iter().zip(&want).filter(|(a, b)| a != b).count();
        assert_eq!(
            differing(frame_of(&ctx, &lowered, &settings)),
            0,
            "{mode:?}: the frame follows the live count on the GPU"
        );
        // The comparison can fail: all 40 particles draw another frame.
        assert!(differing(frame_of(&ctx, &all, &settings)) > 100, "{mode:?}");
    }
}
