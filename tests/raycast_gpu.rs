//! The GPU volume ray caster (perspective grid + full-rate ray casting, dissertation ch. 5)
//! against the brute-force CPU ray caster, on a few hundred particles, on the software GPU.

use glam::{Vec3, Vec4};
use sphlux::camera::Camera;
use sphlux::gpu::{GpuContext, GpuTimer};
use sphlux::render::colormap::ColorMap;
use sphlux::render::raycast::adaptive::{render_adaptive, AdaptiveSettings};
use sphlux::render::raycast::{reference, support_radius, transfer_table, VolumeRenderer};
use sphlux::render::{DEPTH_FORMAT, OFFSCREEN_FORMAT};
use sphlux::scene::ParticleSet;
use sphlux::settings::{RenderMode, RenderSettings};
use sphlux::sim::ParticleBuffers;

const SPACING: f32 = 0.02;

fn gpu() -> GpuContext {
    GpuContext::new_headless(&Default::default())
        .expect("a GPU adapter (install mesa-vulkan-drivers)")
}

/// A ball of fluid on a lattice (about 500 particles) with a concentration that rises along x
/// and a sharp step in z, plus one particle half behind the camera's near plane range.
fn ball() -> ParticleSet {
    let mut s = ParticleSet::default();
    let r = 0.1f32;
    let n = (r / SPACING).ceil() as i32;
    for i in -n..=n {
        for j in -n..=n {
            for k in -n..=n {
                let p = Vec3::new(i as f32, j as f32, k as f32) * SPACING;
                if p.length() <= r {
                    s.position.push(p);
                    s.velocity.push(Vec3::ZERO);
                    let step = if p.z > 0.03 { 0.4 } else { 0.0 };
                    s.concentration.push((0.5 + p.x / (2.0 * r)) * 0.6 + step);
                    s.temperature.push(20.0);
                    s.material.push(0);
                }
            }
        }
    }
    s
}

fn settings() -> RenderSettings {
    let mut s = RenderSettings {
        mode: RenderMode::Volume,
        range: [0.0, 1.0],
        ..Default::default()
    };
    s.volume.samples_per_cell = 8;
    s.volume.sampling_rate = 2.0;
    s
}

fn camera() -> Camera {
    Camera {
        eye: Vec3::new(0.25, 0.18, 0.45),
        target: Vec3::new(0.02, 0.0, 0.0),
        up: Vec3::Y,
        fov_deg: 45.0,
    }
}

struct Rendered {
    gpu: Vec<[f32; 4]>,
    non_empty_cells: u32,
    info: sphlux::render::raycast::gpu_types::FrameInfo,
    renderer_params: sphlux::render::raycast::gpu_types::RaycastParams,
    grew: bool,
}

fn render_gpu(
    ctx: &GpuContext,
    set: &ParticleSet,
    s: &RenderSettings,
    size: (u32, u32),
    pairs: u32,
) -> Rendered {
    render_gpu_from(ctx, set, s, size, pairs, &camera(), None)
}

/// As [`render_gpu`] from `cam`, with the solver fields `fields` (None: still particles).
fn render_gpu_from(
    ctx: &GpuContext,
    set: &ParticleSet,
    s: &RenderSettings,
    size: (u32, u32),
    pairs: u32,
    cam: &Camera,
    fields: Option<&wgpu::Buffer>,
) -> Rendered {
    let particles = ParticleBuffers::upload(ctx, set, set.len()).unwrap();
    let mut volume =
        VolumeRenderer::new(ctx, OFFSCREEN_FORMAT, DEPTH_FORMAT).with_pair_capacity(pairs);
    let mut timer = GpuTimer::new(ctx, 4);
    let mut grew = false;
    for _ in 0..3 {
        timer.begin_frame();
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        volume.prepare(
            ctx,
            &mut encoder,
            &mut timer,
            cam,
            size,
            s,
            &particles,
            fields,
            support_radius(SPACING),
            None,
        );
        ctx.queue.submit([encoder.finish()]);
        if !volume.grow_if_needed(ctx).unwrap() {
            break;
        }
        grew = true;
    }
    let (info, gpu) = volume.read_image(ctx).unwrap();
    Rendered {
        gpu,
        non_empty_cells: volume.read_non_empty_cells(ctx).unwrap(),
        info,
        renderer_params: *volume.last_params(),
        grew,
    }
}

fn render_cpu(
    set: &ParticleSet,
    s: &RenderSettings,
    r: &Rendered,
    colormap: &str,
) -> (sphlux::render::raycast::gpu_types::FrameInfo, Vec<[f32; 4]>) {
    let map = ColorMap::resolve(colormap).unwrap();
    let positions: Vec<Vec4> = set.position.iter().map(|p| p.extend(1.0)).collect();
    reference::render(
        &r.renderer_params,
        s.volume.samples_per_cell,
        &transfer_table(&map, &s.volume),
        &positions,
        &set.concentration,
    )
}

fn max_difference(a: &[[f32; 4]], b: &[[f32; 4]]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .flat_map(|(p, q)| (0..4).map(move |c| (p[c] - q[c]).abs()))
        .fold(0.0, f32::max)
}

#[test]
fn full_rate_image_matches_brute_force_cpu_ray_caster() {
    let ctx = gpu();
    let set = ball();
    assert!((300..800).contains(&set.len()), "{} particles", set.len());
    let s = settings();
    // Not a multiple of the bundle size, so partial bundles at the edges are covered.
    let size = (61, 45);
    let r = render_gpu(&ctx, &set, &s, size, 1 << 16);
    let (info, cpu) = render_cpu(&set, &s, &r, &s.colormap);
    assert!(
        (info.near - r.info.near).abs() <= 1e-5 * info.near
            && (info.far - r.info.far).abs() <= 1e-5 * info.far
            && info.depth_cells == r.info.depth_cells,
        "frame info differs: GPU {:?} CPU {info:?}",
        r.info
    );
    assert!(info.samples >= 24, "only {} samples per ray", info.samples);
    let diff = max_difference(&r.gpu, &cpu);
    println!(
        "{} particles, {}x{} pixels, {} samples per ray ({} depth cells): max |GPU − CPU| = {diff:.2e}",
        set.len(),
        size.0,
        size.1,
        info.samples,
        info.depth_cells
    );
    assert!(diff <= 1e-3, "GPU and CPU images differ by {diff}");
    // The image shows something: opaque fluid, bright colour, and empty background.
    let opaque = cpu.iter().filter(|p| p[3] < 0.2).count();
    let empty = cpu.iter().filter(|p| p[3] == 1.0).count();
    let bright = cpu.iter().filter(|p| p[0] + p[1] + p[2] > 0.3).count();
    assert!(
        opaque > 100 && empty > 100 && bright > 100,
        "opaque {opaque}, empty {empty}, bright {bright}"
    );
    // The sparse grid keeps exactly the cells the CPU grid finds non-empty.
    let positions: Vec<Vec4> = set.position.iter().map(|p| p.extend(1.0)).collect();
    let cpu_grid = render_adaptive(
        &r.renderer_params,
        s.volume.samples_per_cell,
        s.volume.bundle,
        &transfer_table(&ColorMap::resolve(&s.colormap).unwrap(), &s.volume),
        &positions,
        &set.concentration,
        &vec![false; set.len()],
        &AdaptiveSettings {
            error_tolerance: 0.0,
            relax: 0.0,
            super_pixels: false,
            greedy: true,
            surface_detection: false,
            adapt_surface_cells: true,
        },
        [0.0; 3],
    );
    println!(
        "non-empty cells: GPU {}, CPU {}",
        r.non_empty_cells,
        cpu_grid.cells.len()
    );
    assert_eq!(r.non_empty_cells as usize, cpu_grid.cells.len());
    // The comparison can fail: another colour map gives a clearly different image.
    let (_, other) = render_cpu(&set, &s, &r, "inferno");
    assert!(max_difference(&r.gpu, &other) > 0.05);
}

#[test]
fn an_overflowing_pair_list_grows_and_the_frame_matches_again() {
    let ctx = gpu();
    let set = ball();
    let s = settings();
    let size = (32, 24);
    let r = render_gpu(&ctx, &set, &s, size, 64);
    assert!(
        r.grew,
        "64 pairs cannot hold a ball of {} particles",
        set.len()
    );
    let (_, cpu) = render_cpu(&set, &s, &r, &s.colormap);
    let diff = max_difference(&r.gpu, &cpu);
    assert!(diff <= 1e-3, "after growing, GPU and CPU differ by {diff}");
}

/// Per-channel differences sorted, for percentiles.
fn sorted_differences(a: &[[f32; 4]], b: &[[f32; 4]]) -> Vec<f32> {
    let mut d: Vec<f32> = a
        .iter()
        .zip(b)
        .flat_map(|(p, q)| (0..4).map(move |c| (p[c] - q[c]).abs()))
        .collect();
    d.sort_by(f32::total_cmp);
    d
}

#[test]
fn surface_modes_match_the_brute_force_cpu_ray_caster() {
    let ctx = gpu();
    let set = ball();
    let size = (61, 45);
    for mode in [RenderMode::Surface, RenderMode::VolumeSurface] {
        let mut s = settings();
        s.mode = mode;
        let r = render_gpu(&ctx, &set, &s, size, 1 << 20);
        let (_, cpu) = render_cpu(&set, &s, &r, "viridis");
        let d = sorted_differences(&r.gpu, &cpu);
        let (p99, max) = (d[d.len() * 99 / 100], d[d.len() - 1]);
        let hits = r.gpu.iter().filter(|p| p[3] < 0.999).count();
        println!(
            "{mode:?}: {hits} of {} pixels hit the surface, difference 99th percentile {p99:.2e}, max {max:.2e}",
            r.gpu.len()
        );
        // Where a ray grazes the iso value f32 and f64 may pick neighbouring samples: a few
        // pixels may differ more.
        assert!(p99 <= 1e-3 && max <= 0.05, "{mode:?}: p99 {p99}, max {max}");
        assert!(
            hits > 200,
            "{mode:?}: the surface covers only {hits} pixels"
        );
    }
}

#[test]
fn the_iso_surface_of_a_ball_has_the_ball_s_silhouette_and_faces_the_light() {
    // A lattice ball of radius R seen from the front: with iso 0.5 of the interior value the
    // surface lies within about half a spacing of R, so the silhouette's radius in pixels
    // follows from the projection; the lit normal faces the camera at the centre.
    let ctx = gpu();
    let set = ball();
    let mut s = settings();
    s.mode = RenderMode::Surface;
    s.light_direction = [0.0, 0.0, 1.0];
    s.specular = 0.0;
    let size = (96u32, 96u32);
    let cam = Camera {
        eye: Vec3::new(0.0, 0.0, 0.5),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_deg: 40.0,
    };
    let image = render_gpu_from(&ctx, &set, &s, size, 1 << 20, &cam, None).gpu;
    let covered = image.iter().filter(|p| p[3] < 0.5).count() as f32;
    // Radius in pixels of a sphere of radius R at distance D: the tangent cone's half angle.
    let radius_px = |r: f32| {
        let d = 0.5f32;
        let half = (r / d).asin().tan();
        half / (20f32.to_radians().tan()) * size.1 as f32 / 2.0
    };
    let measured = (covered / std::f32::consts::PI).sqrt();
    let (lo, hi) = (
        radius_px(0.1 - 1.5 * SPACING),
        radius_px(0.1 + 0.5 * SPACING),
    );
    println!("silhouette radius {measured:.1} px, expected {lo:.1} … {hi:.1}");
    assert!(measured > lo && measured < hi);
    // At the centre the normal faces the camera and the light: full diffuse.
    let c = image[(size.1 / 2 * size.0 + size.0 / 2) as usize];
    let colour = s.surface.color.map(sphlux::render::srgb_to_linear);
    for ch in 0..3 {
        assert!(
            (c[ch] - colour[ch]).abs() < 0.03,
            "centre {c:?} against the lit colour {colour:?}"
        );
    }
    // Towards the rim the surface turns away from the light: darker.
    let rim = image[(size.1 / 2 * size.0 + size.0 / 2 + (0.85 * measured) as u32) as usize];
    assert!(
        rim[1] < 0.8 * c[1],
        "rim {rim:?} not darker than centre {c:?}"
    );
}

#[test]
fn the_density_quantity_comes_from_the_solver_fields() {
    // Fields (ρ, p, q, A) with a density that varies across the ball: the volume must show ρ,
    // matching the brute-force caster fed the same values.
    let ctx = gpu();
    let set = ball();
    let density: Vec<f32> = set.position.iter().map(|p| 990.0 + 100.0 * p.x).collect();
    let fields: Vec<f32> = density.iter().flat_map(|&d| [d, 0.0, -1.0, 0.0]).collect();
    let fields_buf = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("test fields"),
        size: (fields.len() * 4) as u64,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    ctx.queue
        .write_buffer(&fields_buf, 0, bytemuck::cast_slice(&fields));
    let mut s = settings();
    s.color_by = sphlux::settings::Quantity::Density;
    s.range = [980.0, 1000.0];
    let size = (61, 45);
    let r = render_gpu_from(&ctx, &set, &s, size, 1 << 20, &camera(), Some(&fields_buf));
    let image = r.gpu;
    let map = ColorMap::resolve(&s.colormap).unwrap();
    let positions: Vec<Vec4> = set.position.iter().map(|p| p.extend(1.0)).collect();
    let (_, cpu) = reference::render(
        &r.renderer_params,
        s.volume.samples_per_cell,
        &transfer_table(&map, &s.volume),
        &positions,
        &density,
    );
    let diff = max_difference(&image, &cpu);
    println!("density volume: max |GPU − CPU| = {diff:.2e}");
    assert!(diff <= 1e-3, "{diff}");
    // And it is not the concentration's image.
    let (_, by_concentration) = reference::render(
        &r.renderer_params,
        s.volume.samples_per_cell,
        &transfer_table(&map, &s.volume),
        &positions,
        &set.concentration,
    );
    assert!(max_difference(&image, &by_concentration) > 0.05);
}
