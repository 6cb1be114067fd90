//! The GPU volume ray caster (perspective grid + full-rate ray casting, dissertation ch. 5)
//! against the brute-force CPU ray caster, on a few hundred particles, on the software GPU.

use glam::{Vec3, Vec4};
use sphlux::camera::Camera;
use sphlux::gpu::{GpuContext, GpuTimer};
use sphlux::render::colormap::ColorMap;
use sphlux::render::raycast::adaptive::{
    merged_cells, render_adaptive, AdaptiveSettings, CellChoice,
};
use sphlux::render::raycast::{reference, support_radius, VolumeRenderer};
use sphlux::render::transfer::transfer_table;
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
    /// The greedy pass's choice per non-empty cell (adaptive frames).
    choices: Vec<u32>,
    /// Samples evaluated (rays × samples).
    samples: u64,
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
    render_gpu_spaced(ctx, set, s, size, pairs, cam, fields, SPACING)
}

/// As [`render_gpu_from`] for particles at `spacing`.
#[allow(clippy::too_many_arguments)]
fn render_gpu_spaced(
    ctx: &GpuContext,
    set: &ParticleSet,
    s: &RenderSettings,
    size: (u32, u32),
    pairs: u32,
    cam: &Camera,
    fields: Option<&wgpu::Buffer>,
    spacing: f32,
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
            support_radius(spacing),
            None,
        );
        ctx.queue.submit([encoder.finish()]);
        if !volume.grow_if_needed(ctx).unwrap() {
            break;
        }
        grew = true;
    }
    let (info, gpu) = volume.read_image(ctx).unwrap();
    let b = s.volume.bundle as u64;
    Rendered {
        gpu,
        non_empty_cells: volume.read_non_empty_cells(ctx).unwrap(),
        info,
        renderer_params: *volume.last_params(),
        grew,
        choices: volume.read_choices(ctx).unwrap(),
        samples: volume.read_counters(ctx).unwrap().bundle_samples as u64 * b * b,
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

/// Spacing of the slab lattice, and the camera's distance: far enough that the rays are nearly
/// parallel (within 0.3° of the axis) and the log-spaced samples nearly even.
const SLAB_SPACING: f32 = 0.01;
const SLAB_DISTANCE: f32 = 8.0;
/// Dye layers (the slab, 50 °C) and clear layers in front and behind (20 °C): 4 layers = 2 h,
/// so that the interpolated field near the slab's faces is that of an endless lattice.
const SLAB_LAYERS: i32 = 20;
const CLEAR_LAYERS: i32 = 4;

/// A slab of warm water inside cold water on a 17 × 17 × 28 lattice, seen head-on along −z by
/// a 16 × 16 image whose pixels are 4 mm wide at the slab. Every ray stays 4.7 cm = 2.4 h
/// inside the lattice's sides, so no ray sees a side face, nor the lattice's lateral edge in
/// the interpolated field.
fn warm_slab() -> (ParticleSet, Camera, (u32, u32)) {
    let mut set = ParticleSet::default();
    let half = 8;
    for k in -SLAB_LAYERS / 2 - CLEAR_LAYERS..SLAB_LAYERS / 2 + CLEAR_LAYERS {
        for j in -half..=half {
            for i in -half..=half {
                set.position
                    .push(Vec3::new(i as f32, j as f32, k as f32) * SLAB_SPACING);
                set.velocity.push(Vec3::ZERO);
                set.concentration.push(0.0);
                let warm = (-SLAB_LAYERS / 2..SLAB_LAYERS / 2).contains(&k);
                set.temperature.push(if warm { 50.0 } else { 20.0 });
                set.material.push(0);
            }
        }
    }
    let size = (16u32, 16u32);
    let pixel = 0.004f32;
    let camera = Camera {
        eye: Vec3::new(0.0, 0.0, SLAB_DISTANCE),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_deg: 2.0
            * (0.5 * size.1 as f32 * pixel / SLAB_DISTANCE)
                .atan()
                .to_degrees(),
    };
    (set, camera, size)
}

#[test]
fn a_uniform_slab_transmits_and_emits_as_beer_lambert_says() {
    // What the ray caster does with a value: Q = (T − range_min) / (range_max − range_min)
    // clamped to [0, 1] (here 1 in the slab, 0 around it), colour = the colour map's linear
    // RGB at Q, κ = absorption · opacity(Q) per metre. With one colour c and opacity(Q) = Q, a
    // slab of thickness L seen along a ray of slant |dir| must give T = e^(−κ L |dir|) and
    // I = c (1 − T): κ = 5 /m, L = 20 layers · 1 cm = 0.2 m, κ L = 1. The SPH field tapers
    // over ±h at the faces, but κ is linear in Q and the lattice is complete within 2 h of
    // them, so along a line parallel to the lattice axis each layer's share W_j / Σ W
    // integrates to exactly one spacing (the shares sum to 1 and are translates of each
    // other): the taper moves no absorption. (Q = 1 is a node of the transfer-function table,
    // so the analysis bounds κ exactly and the uniform cells can adapt.)
    let ctx = gpu();
    let (set, camera, size) = warm_slab();
    let colour_file = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("slab_colour.toml");
    std::fs::write(
        &colour_file,
        "name = \"slab\"\ncolors = [\"#e08a3c\", \"#e08a3c\"]\n",
    )
    .unwrap();
    let mut s = settings();
    s.color_by = sphlux::settings::Quantity::Temperature;
    s.range = [20.0, 50.0];
    s.colormap = colour_file.to_string_lossy().into_owned();
    s.background = [0.0; 3];
    s.volume.absorption = 5.0;
    s.volume.opacity = vec![[0.0, 0.0], [1.0, 1.0]];
    // D_z = 8: cells of 3 cm, so that several lie wholly inside the slab; bundles of 4 × 4
    // rays (1.2 cm at the slab), so that the analysis's coverage test, which takes each
    // particle's kernel at the farthest corner of the bundle, proves the cells full.
    s.volume.samples_per_cell = 8;
    s.volume.bundle = 4;
    s.volume.sampling_rate = 1.0;
    let colour =
        [0xe0, 0x8a, 0x3c].map(|c| sphlux::render::srgb_to_linear(c as f32 / 255.0) as f64);
    let (kappa, thickness) = (5.0f64, SLAB_LAYERS as f64 * SLAB_SPACING as f64);
    let expected = |px: usize, py: usize| {
        let tan_y = (camera.fov_deg.to_radians() as f64 * 0.5).tan();
        let tan_x = tan_y * size.0 as f64 / size.1 as f64;
        let ndc = |p: usize, n: u32| (p as f64 + 0.5) / n as f64 * 2.0 - 1.0;
        let dir = glam::DVec3::new(ndc(px, size.0) * tan_x, ndc(py, size.1) * tan_y, 1.0);
        (-kappa * thickness * dir.length()).exp()
    };
    // Largest |T − e^(−κ L |dir|)| and |I − c (1 − e^(−κ L |dir|))| over the pixels.
    let error = |image: &[[f32; 4]]| {
        assert_eq!(image.len(), (size.0 * size.1) as usize);
        let (mut t_err, mut i_err) = (0.0f64, 0.0f64);
        for (n, p) in image.iter().enumerate() {
            let t = expected(n % size.0 as usize, n / size.0 as usize);
            t_err = t_err.max((p[3] as f64 - t).abs());
            for c in 0..3 {
                i_err = i_err.max((p[c] as f64 - colour[c] * (1.0 - t)).abs());
            }
        }
        (t_err, i_err)
    };
    let positions: Vec<Vec4> = set.position.iter().map(|p| p.extend(1.0)).collect();
    let map = ColorMap::resolve(&s.colormap).unwrap();
    let transfer = transfer_table(&map, &s.volume);
    let spacing = SLAB_SPACING;
    // Full rate: the GPU and the brute-force CPU caster.
    let full = render_gpu_spaced(&ctx, &set, &s, size, 1 << 22, &camera, None, spacing);
    let params = full.renderer_params;
    let (info, cpu_full) = reference::render(
        &params,
        s.volume.samples_per_cell,
        &transfer,
        &positions,
        &set.temperature,
    );
    // Coarse levels: E_I = 0.001 with the greedy's levels only (super-pixels would take the
    // uniform cells instead). Uniform cells are exact at any level; the faces' cells, where
    // Q varies, stay at full rate.
    let a = AdaptiveSettings {
        error_tolerance: 0.001,
        relax: 0.0,
        super_pixels: false,
        greedy: true,
        surface_detection: true,
        adapt_surface_cells: true,
    };
    let mut sa = s.clone();
    sa.volume.error_tolerance = a.error_tolerance;
    sa.volume.super_pixels = false;
    let coarse = render_gpu_spaced(&ctx, &set, &sa, size, 1 << 22, &camera, None, spacing);
    let cpu_coarse = render_adaptive(
        &coarse.renderer_params,
        s.volume.samples_per_cell,
        s.volume.bundle,
        &transfer,
        &positions,
        &set.temperature,
        &vec![false; set.len()],
        &a,
        [0.0; 3],
    );
    // Cells per level 0 … 3 (D_z = 8), and super-pixels (none here).
    let levels = |cells: &mut dyn Iterator<Item = u32>| {
        let mut count = [0usize; 5];
        for l in cells {
            count[(l as usize).min(4)] += 1;
        }
        count
    };
    let gpu_levels = levels(&mut coarse.choices.iter().copied());
    let cpu_levels = levels(&mut cpu_coarse.cells.iter().map(|c| match c.2 {
        CellChoice::Level(l) => l,
        CellChoice::SuperPixel => 255,
    }));
    let merged: usize = cpu_coarse
        .cells
        .chunk_by(|x, y| x.0 == y.0)
        .map(|bundle| {
            let choices: Vec<CellChoice> = bundle.iter().map(|c| c.2).collect();
            merged_cells(&choices, s.volume.samples_per_cell)
                .iter()
                .filter(|g| g.len() > 1)
                .count()
        })
        .sum();
    let step = info.far as f64 * (info.log_ratio as f64 / info.samples as f64).exp_m1();
    println!(
        "{} particles, {} samples per ray (Δs {:.2} mm at the back, κ Δs {:.4}); cells per level 0…3 and super-pixels: GPU {gpu_levels:?}, CPU {cpu_levels:?}, {merged} merged cells (CPU); samples {:.1} % (GPU) and {:.1} % (CPU) of full rate",
        set.len(),
        info.samples,
        1e3 * step,
        kappa * step,
        100.0 * coarse.samples as f64 / full.samples.max(1) as f64,
        100.0 * cpu_coarse.samples as f64 / cpu_coarse.full_samples.max(1) as f64,
    );
    let mut wrong = Vec::new();
    for (name, image) in [
        ("GPU full rate", &full.gpu),
        ("CPU full rate", &cpu_full),
        ("GPU coarse levels", &coarse.gpu),
        ("CPU coarse levels", &cpu_coarse.image),
    ] {
        let (t_err, i_err) = error(image);
        println!(
            "{name:<18}: max |T − e^(−κL)| {t_err:.2e}, max |I − c (1 − e^(−κL))| {i_err:.2e}"
        );
        // Measured 9e-5 everywhere (the first-order error of left-point samples on log-spaced
        // depths: κ L (r − 1) / 2 · T); compositing with min(κ Δs, 1) instead of
        // 1 − e^(−κ Δs) gives 3.6e-3 at full rate and 2e-2 at the coarse levels.
        if t_err > 1e-3 || i_err > 1e-3 {
            wrong.push(format!("{name}: T off by {t_err:.2e}, I by {i_err:.2e}"));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("; "));
    // The coarse levels were used: uniform cells above level 0, merged. Measured 96 of 160
    // cells at level 3 (in each of the 16 bundles the 4 cells inside the slab and the clear
    // ends), 16 merged cells; at least two per bundle are asked for.
    let above = |l: &[usize; 5]| l[1..4].iter().sum::<usize>();
    let bundles = (size.0 / s.volume.bundle * size.1 / s.volume.bundle) as usize;
    assert!(
        above(&gpu_levels) >= 2 * bundles && above(&cpu_levels) >= 2 * bundles && merged > 0,
        "coarse cells: GPU {gpu_levels:?}, CPU {cpu_levels:?}, {merged} merged"
    );
}
