//! The sampling error analysis of dissertation Sec. 5.3–5.4 on the CPU: interval arithmetic,
//! the transfer-function bounds table, and the strict screen-space bound of adaptive ray
//! casting against the full-rate image, on five small scenes.

use std::collections::HashSet;

use glam::{IVec3, Vec3, Vec4};
use sphlux::camera::Camera;
use sphlux::gpu::{GpuContext, GpuTimer};
use sphlux::render::colormap::ColorMap;
use sphlux::render::raycast::adaptive::{
    merged_cells, over_background, render_adaptive, AdaptiveSettings, Bounds, CellChoice,
};
use sphlux::render::raycast::gpu_types::{RaycastParams, RC_SUPER_PIXEL};
use sphlux::render::raycast::{
    error_heat, raycast_params, reference, support_radius, VolumeRenderer,
};
use sphlux::render::transfer::{transfer_table, TransferBounds};
use sphlux::render::{srgb_to_linear, DEPTH_FORMAT, OFFSCREEN_FORMAT};
use sphlux::scene::ParticleSet;
use sphlux::settings::{RenderMode, RenderSettings, VolumeDiagnostic};
use sphlux::sim::ParticleBuffers;

const S: f32 = 0.02;
const SIZE: (u32, u32) = (96, 72);
/// The default background, linear (what the GPU composites over).
fn background() -> [f32; 3] {
    RenderSettings::default().background.map(srgb_to_linear)
}

struct Scene {
    name: &'static str,
    positions: Vec<Vec4>,
    quantity: Vec<f32>,
    surface: Vec<bool>,
    settings: RenderSettings,
}

/// Lattice particles inside `inside`, with the surface flag set where a lattice neighbour is
/// missing (what the solver's surface detection finds on a lattice).
fn lattice(
    name: &'static str,
    extent: i32,
    inside: impl Fn(Vec3) -> bool,
    value: impl Fn(Vec3) -> f32,
) -> Scene {
    let mut cells = Vec::new();
    for i in -extent..=extent {
        for j in -extent..=extent {
            for k in -extent..=extent {
                let c = IVec3::new(i, j, k);
                if inside(c.as_vec3() * S) {
                    cells.push(c);
                }
            }
        }
    }
    let set: HashSet<IVec3> = cells.iter().copied().collect();
    let axes = [IVec3::X, IVec3::Y, IVec3::Z];
    let surface = cells
        .iter()
        .map(|c| {
            axes.iter()
                .any(|a| !set.contains(&(*c + *a)) || !set.contains(&(*c - *a)))
        })
        .collect();
    let mut settings = RenderSettings {
        mode: RenderMode::Volume,
        range: [0.0, 1.0],
        ..Default::default()
    };
    settings.volume.samples_per_cell = 8;
    settings.volume.sampling_rate = 2.0;
    Scene {
        name,
        positions: cells
            .iter()
            .map(|c| (c.as_vec3() * S).extend(1.0))
            .collect(),
        quantity: cells.iter().map(|c| value(c.as_vec3() * S)).collect(),
        surface,
        settings,
    }
}

fn scenes() -> Vec<Scene> {
    let slab = lattice(
        "slab: uniform half and a vertical gradient",
        11,
        |p| p.x.abs() <= 0.2 && p.y.abs() <= 0.14 && p.z.abs() <= 0.14,
        |p| {
            if p.x < 0.0 {
                0.6
            } else {
                0.2 + 0.6 * (p.y + 0.14) / 0.28
            }
        },
    );
    let ball = lattice(
        "ball with a gradient and a step",
        6,
        |p| p.length() <= 0.1,
        |p| (0.5 + p.x / 0.2) * 0.6 + if p.z > 0.03 { 0.4 } else { 0.0 },
    );
    let checker = lattice(
        "checker board block",
        6,
        |p| p.x.abs() <= 0.1 && p.y.abs() <= 0.06 && p.z.abs() <= 0.06,
        |p| {
            let c = ((p.x + 0.1) / 0.06).floor() as i32
                + ((p.y + 0.06) / 0.06).floor() as i32
                + ((p.z + 0.06) / 0.06).floor() as i32;
            if c % 2 == 0 {
                0.25
            } else {
                0.75
            }
        },
    );
    let mut radial = lattice(
        "radial concentration, high-frequency transfer function",
        6,
        |p| p.length() <= 0.1,
        |p| (p.length() / 0.1).min(1.0),
    );
    // Opacity bands like Fig. 5.3.
    radial.settings.volume.opacity = (0..=40)
        .map(|i| {
            let q = i as f32 / 40.0;
            [q, if i % 2 == 0 { 0.05 } else { 0.9 }]
        })
        .collect();
    // A gentle gradient along the first camera's view, faint: cells whose own bounds are
    // narrow, where coarse levels change pixels (the error bound is tested where it is used).
    let mut gradient = lattice(
        "faint block, gentle gradient along the view",
        11,
        |p| p.x.abs() <= 0.2 && p.y.abs() <= 0.14 && p.z.abs() <= 0.14,
        |p| 0.4 + 0.2 * (p.z + 0.14) / 0.28,
    );
    gradient.settings.volume.absorption = 4.0;
    vec![slab, ball, checker, radial, gradient]
}

fn cameras() -> Vec<Camera> {
    vec![
        Camera {
            eye: Vec3::new(0.03, 0.02, 0.6),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_deg: 40.0,
        },
        Camera {
            eye: Vec3::new(0.25, 0.18, 0.45),
            target: Vec3::new(0.02, 0.0, 0.0),
            up: Vec3::Y,
            fov_deg: 45.0,
        },
        Camera {
            eye: Vec3::new(-0.05, 0.4, 0.3),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_deg: 40.0,
        },
    ]
}

/// The frame parameters and colour map of `scene` seen from `camera`.
fn params_for(scene: &Scene, camera: &Camera) -> (RaycastParams, ColorMap) {
    let s = &scene.settings;
    let params = raycast_params(camera, SIZE, s, support_radius(S), s.range, 1 << 20);
    (params, ColorMap::resolve(&s.colormap).unwrap())
}

struct Measured {
    max_error: f32,
    samples: u64,
    full_samples: u64,
    super_pixels: usize,
    coarse_cells: usize,
    /// Merged cells (Sec. 5.5.2) of two or more sampled cells.
    merged: usize,
}

/// Merged cells of two or more cells in `cells` (bundle by bundle, front to back).
fn merged_groups(cells: &[(u32, u32, CellChoice, bool)], samples_per_cell: u32) -> usize {
    cells
        .chunk_by(|a, b| a.0 == b.0)
        .map(|bundle| {
            let choices: Vec<CellChoice> = bundle.iter().map(|c| c.2).collect();
            merged_cells(&choices, samples_per_cell)
                .iter()
                .filter(|g| g.len() > 1)
                .count()
        })
        .sum()
}

fn measure(scene: &Scene, camera: &Camera, a: &AdaptiveSettings) -> Measured {
    measure_against(scene, camera, a, &full_rate(scene, camera))
}

/// The brute-force full-rate image of `scene` from `camera`, over the background.
fn full_rate(scene: &Scene, camera: &Camera) -> Vec<[f32; 4]> {
    let s = &scene.settings;
    let (params, map) = params_for(scene, camera);
    let transfer = transfer_table(&map, &s.volume);
    let dz = s.volume.samples_per_cell;
    let (_, full) = reference::render(&params, dz, &transfer, &scene.positions, &scene.quantity);
    over_background(&full, background())
}

/// The CPU twin's adaptive frame against the full-rate image `full`.
fn measure_against(
    scene: &Scene,
    camera: &Camera,
    a: &AdaptiveSettings,
    full: &[[f32; 4]],
) -> Measured {
    let s = &scene.settings;
    let (params, map) = params_for(scene, camera);
    let transfer = transfer_table(&map, &s.volume);
    let dz = s.volume.samples_per_cell;
    let frame = render_adaptive(
        &params,
        dz,
        s.volume.bundle,
        &transfer,
        &scene.positions,
        &scene.quantity,
        &scene.surface,
        a,
        background(),
    );
    let max_error = full
        .iter()
        .zip(&frame.image)
        .flat_map(|(p, q)| (0..3).map(move |c| (p[c] - q[c]).abs()))
        .fold(0.0, f32::max);
    Measured {
        max_error,
        samples: frame.samples,
        full_samples: frame.full_samples,
        super_pixels: frame
            .cells
            .iter()
            .filter(|c| c.2 == CellChoice::SuperPixel)
            .count(),
        coarse_cells: frame
            .cells
            .iter()
            .filter(|c| matches!(c.2, CellChoice::Level(l) if l > 0))
            .count(),
        merged: merged_groups(&frame.cells, dz),
    }
}

fn strict(e_i: f32) -> AdaptiveSettings {
    AdaptiveSettings {
        error_tolerance: e_i,
        relax: 0.0,
        super_pixels: true,
        greedy: true,
        surface_detection: true,
        adapt_surface_cells: true,
    }
}

#[test]
fn interval_compositing_contains_every_composite_of_values_inside() {
    let mut rng = 7u32;
    let mut next = || {
        rng = rng.wrapping_mul(1664525).wrapping_add(1013904223);
        (rng >> 8) as f64 / (1u32 << 24) as f64
    };
    for _ in 0..200 {
        let mut bounds = Vec::new();
        let mut values = Vec::new();
        for _ in 0..5 {
            let (a, b) = (next(), next());
            let (ta, tb) = (next(), next());
            let (lo, hi) = (a.min(b), a.max(b));
            let (tlo, thi) = (ta.min(tb), ta.max(tb));
            bounds.push(Bounds {
                lo: [lo; 3],
                hi: [hi; 3],
                t_lo: tlo,
                t_hi: thi,
            });
            let (f, g) = (next(), next());
            values.push((lo + f * (hi - lo), tlo + g * (thi - tlo)));
        }
        let total = bounds
            .iter()
            .rev()
            .fold(Bounds::EMPTY, |back, b| b.then(&back));
        let (mut i, mut t) = (0.0, 1.0);
        for (v, tv) in &values {
            i += t * v;
            t *= tv;
        }
        assert!(total.lo[0] <= i + 1e-12 && i <= total.hi[0] + 1e-12);
        assert!(total.t_lo <= t + 1e-12 && t <= total.t_hi + 1e-12);
    }
}

#[test]
fn transfer_bounds_contain_every_value_on_random_intervals() {
    let map = ColorMap::resolve("viridis").unwrap();
    let mut v = RenderSettings::default().volume;
    v.opacity = vec![[0.0, 0.1], [0.3, 0.9], [0.31, 0.0], [0.7, 1.0], [1.0, 0.2]];
    let table = transfer_table(&map, &v);
    let absorption = 30.0;
    let bounds = TransferBounds::new(&table, absorption);
    let at = |q: f32| {
        let x = q * 255.0;
        let i = (x.floor() as usize).min(254);
        let f = x - i as f32;
        let t: [f32; 4] = std::array::from_fn(|k| table[i][k] * (1.0 - f) + table[i + 1][k] * f);
        [t[0], t[1], t[2], t[3] * absorption]
    };
    let mut rng = 99u32;
    let mut next = || {
        rng = rng.wrapping_mul(1664525).wrapping_add(1013904223);
        (rng >> 8) as f32 / (1u32 << 24) as f32
    };
    for _ in 0..500 {
        let (a, b) = (next(), next());
        let (lo, hi) = (a.min(b), a.max(b));
        let bnd = bounds.over(lo, hi);
        for step in 0..=20 {
            let q = lo + (hi - lo) * step as f32 / 20.0;
            let v = at(q);
            for c in 0..4 {
                let tol = 1e-5 * (1.0 + v[c].abs());
                assert!(
                    bnd[c] <= v[c] + tol && v[c] <= bnd[4 + c] + tol,
                    "channel {c} at {q} in [{lo}, {hi}]: {} outside [{}, {}]",
                    v[c],
                    bnd[c],
                    bnd[4 + c]
                );
            }
        }
    }
}

#[test]
fn with_no_tolerance_the_adaptive_image_is_the_full_rate_image() {
    let scene = &scenes()[0];
    let m = measure(scene, &cameras()[0], &strict(0.0));
    assert_eq!(m.samples, m.full_samples);
    assert!(m.max_error < 1e-5, "error {}", m.max_error);
}

#[test]
fn strict_bound_holds_and_the_renderer_adapts() {
    // Two configurations: with super-pixels (the default), which take every cell they can (a
    // super-pixel's own error, half the level-0 width, is below any level's, so no cell goes
    // to a coarser level), and with the greedy's levels only, where coarse and merged cells
    // carry the savings.
    let (mut merged, mut worst) = (0usize, 0.0f32);
    for scene in scenes() {
        let (mut samples, mut full_samples, mut coarse) = (0, 0, 0);
        for (f, camera) in cameras().iter().enumerate() {
            let full = full_rate(&scene, camera);
            for (super_pixels, e_i) in [
                (true, 0.001f32),
                (true, 0.004),
                (true, 0.01),
                (false, 0.004),
                (false, 0.01),
            ] {
                let a = AdaptiveSettings {
                    super_pixels,
                    ..strict(e_i)
                };
                let m = measure_against(&scene, camera, &a, &full);
                println!(
                    "{:<55} frame {f} {:<12} E_I {e_i:<6} max error {:.5}  samples {:5.1} % of full rate, {} coarse cells ({} merged), {} super-pixels",
                    scene.name,
                    if super_pixels { "super-pixels" } else { "levels only" },
                    m.max_error,
                    100.0 * m.samples as f64 / m.full_samples as f64,
                    m.coarse_cells,
                    m.merged,
                    m.super_pixels
                );
                assert!(
                    m.max_error <= e_i,
                    "{} frame {f}: error {} above E_I = {e_i}",
                    scene.name,
                    m.max_error
                );
                if e_i == 0.01 {
                    samples += m.samples;
                    full_samples += m.full_samples;
                }
                if !super_pixels {
                    coarse += m.coarse_cells;
                    merged += m.merged;
                    worst = worst.max(m.max_error / e_i);
                }
            }
        }
        assert!(
            samples < full_samples,
            "{}: no samples saved at E_I = 0.01",
            scene.name
        );
        assert!(coarse > 0, "{}: no cell above level 0", scene.name);
    }
    // The bound is tested where the levels change pixels: at levels only, the faint gradient's
    // frames reach 0.27 E_I (the other scenes' coarse cells change nothing: uniform or hidden),
    // and coarse cells merge (71 merged cells in the gradient, 110 in the slab).
    println!("levels only: {merged} merged cells, largest error {worst:.3} E_I");
    assert!(merged > 0, "no merged cells");
    assert!(
        worst > 0.1,
        "coarse levels change no pixel by 0.1 E_I ({worst:.3} E_I)"
    );
}

#[test]
fn relaxed_estimate_saves_at_least_as_many_samples() {
    for scene in scenes() {
        let camera = &cameras()[0];
        let strict_m = measure(&scene, camera, &strict(0.004));
        let relaxed = measure(
            &scene,
            camera,
            &AdaptiveSettings {
                relax: 1.0,
                ..strict(0.004)
            },
        );
        println!(
            "{:<55} E_I 0.004: strict {:5.1} % samples (error {:.4}), E_relax = 1 {:5.1} % (error {:.4})",
            scene.name,
            100.0 * strict_m.samples as f64 / strict_m.full_samples as f64,
            strict_m.max_error,
            100.0 * relaxed.samples as f64 / relaxed.full_samples as f64,
            relaxed.max_error
        );
        assert!(relaxed.samples <= strict_m.samples, "{}", scene.name);
    }
}

/// The GPU with one volume renderer kept from frame to frame, as the viewer keeps it, and the
/// particle buffers of the last scene: building the renderer's pipelines (when the buffers
/// change) costs llvmpipe more than a frame, 0.5 s against 0.3 s.
struct Gpu {
    ctx: GpuContext,
    volume: VolumeRenderer,
    timer: GpuTimer,
    scene: Option<(&'static str, ParticleBuffers, wgpu::Buffer)>,
}

impl Gpu {
    fn new() -> Self {
        let ctx = GpuContext::new_headless(&Default::default())
            .expect("a GPU adapter (install mesa-vulkan-drivers)");
        let volume = VolumeRenderer::new(&ctx, OFFSCREEN_FORMAT, DEPTH_FORMAT);
        let timer = GpuTimer::new(&ctx, 4);
        Self {
            ctx,
            volume,
            timer,
            scene: None,
        }
    }
}

/// One GPU frame: the image over the background, samples evaluated, particles read, and the
/// greedy's choice per non-empty cell.
struct GpuFrame {
    image: Vec<[f32; 4]>,
    samples: u64,
    reads: u64,
    choices: Vec<u32>,
}

impl GpuFrame {
    /// Cells sampled above level 0.
    fn coarse_cells(&self) -> usize {
        self.choices
            .iter()
            .filter(|&&c| c > 0 && c != RC_SUPER_PIXEL)
            .count()
    }
}

/// The GPU's adaptive frame (E_I from `a`) composited over the background, and its samples.
fn render_gpu(
    gpu: &mut Gpu,
    scene: &Scene,
    camera: &Camera,
    a: &AdaptiveSettings,
) -> (Vec<[f32; 4]>, u64) {
    let f = render_gpu_with(gpu, scene, camera, a, true, VolumeDiagnostic::None);
    (f.image, f.samples)
}

/// As [`render_gpu`], with cell merging on or off and the diagnostic view `diagnostic`.
fn render_gpu_with(
    gpu: &mut Gpu,
    scene: &Scene,
    camera: &Camera,
    a: &AdaptiveSettings,
    merge: bool,
    diagnostic: VolumeDiagnostic,
) -> GpuFrame {
    let ctx = &gpu.ctx;
    if gpu.scene.as_ref().is_none_or(|c| c.0 != scene.name) {
        let set = ParticleSet {
            position: scene.positions.iter().map(|p| p.truncate()).collect(),
            velocity: vec![Vec3::ZERO; scene.positions.len()],
            concentration: scene.quantity.clone(),
            temperature: vec![20.0; scene.positions.len()],
            material: vec![0; scene.positions.len()],
        };
        let particles = ParticleBuffers::upload(ctx, &set, set.len()).unwrap();
        let fields: Vec<f32> = scene
            .surface
            .iter()
            .flat_map(|&s| [1.0, 0.0, if s { 0.0 } else { -1.0 }, 0.0])
            .collect();
        let fields_buf = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("test fields"),
            size: (fields.len() * 4) as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        ctx.queue
            .write_buffer(&fields_buf, 0, bytemuck::cast_slice(&fields));
        gpu.scene = Some((scene.name, particles, fields_buf));
    }
    let (_, particles, fields_buf) = gpu.scene.as_ref().expect("set above");
    let mut s = scene.settings.clone();
    s.volume.error_tolerance = a.error_tolerance;
    s.volume.relax = a.relax;
    s.volume.super_pixels = a.super_pixels;
    s.volume.greedy = a.greedy;
    s.volume.surface_detection = a.surface_detection;
    s.volume.adapt_surface_cells = a.adapt_surface_cells;
    s.volume.merge_cells = merge;
    s.volume.diagnostic = diagnostic;
    let (volume, timer) = (&mut gpu.volume, &mut gpu.timer);
    for _ in 0..3 {
        timer.begin_frame();
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        volume.prepare(
            ctx,
            &mut encoder,
            timer,
            camera,
            SIZE,
            &s,
            particles,
            Some(fields_buf),
            support_radius(S),
            None,
        );
        ctx.queue.submit([encoder.finish()]);
        if !volume.grow_if_needed(ctx).unwrap() {
            break;
        }
    }
    let (_, image) = volume.read_image(ctx).unwrap();
    let counters = volume.read_counters(ctx).unwrap();
    let b = s.volume.bundle as u64;
    GpuFrame {
        image: over_background(&image, background()),
        samples: counters.bundle_samples as u64 * b * b,
        reads: counters.particle_reads as u64,
        choices: if a.error_tolerance > 0.0 {
            volume.read_choices(ctx).unwrap()
        } else {
            Vec::new()
        },
    }
}

#[test]
fn gpu_adaptive_frames_keep_the_strict_bound_and_save_samples() {
    let mut gpu = Gpu::new();
    for scene in scenes() {
        let (mut saved, mut all, mut coarse) = (0u64, 0u64, 0usize);
        for (f, camera) in cameras().iter().enumerate() {
            // The promise: within E_I of the same renderer's full-rate image.
            let (full, full_samples) = render_gpu(&mut gpu, &scene, camera, &strict(0.0));
            // With super-pixels, and with the greedy's levels only (as in the CPU sweep).
            for (super_pixels, e_i) in
                [(true, 0.001f32), (true, 0.004), (true, 0.01), (false, 0.01)]
            {
                let a = AdaptiveSettings {
                    super_pixels,
                    ..strict(e_i)
                };
                let frame =
                    render_gpu_with(&mut gpu, &scene, camera, &a, true, VolumeDiagnostic::None);
                let err = full
                    .iter()
                    .zip(&frame.image)
                    .flat_map(|(p, q)| (0..3).map(move |c| (p[c] - q[c]).abs()))
                    .fold(0.0, f32::max);
                println!(
                    "GPU {:<55} frame {f} {:<12} E_I {e_i:<6} max error {err:.5}  samples {:5.1} %, {} coarse cells",
                    scene.name,
                    if super_pixels { "super-pixels" } else { "levels only" },
                    100.0 * frame.samples as f64 / full_samples as f64,
                    frame.coarse_cells(),
                );
                assert!(
                    err <= e_i,
                    "{} frame {f}: GPU error {err} above E_I = {e_i}",
                    scene.name
                );
                if e_i == 0.01 {
                    saved += full_samples - frame.samples.min(full_samples);
                    all += full_samples;
                    // The same choices as the CPU twin, up to rounding at the thresholds.
                    let cpu = cpu_adaptive(&scene, camera, &a);
                    let cpu_coarse = cpu
                        .cells
                        .iter()
                        .filter(|c| matches!(c.2, CellChoice::Level(l) if l > 0))
                        .count();
                    assert!(
                        (cpu.samples as f64 - frame.samples as f64).abs()
                            <= 0.02 * cpu.samples as f64,
                        "{} frame {f}: GPU {} samples, CPU {}",
                        scene.name,
                        frame.samples,
                        cpu.samples
                    );
                    if !super_pixels {
                        coarse += frame.coarse_cells();
                        assert!(
                            frame.coarse_cells().abs_diff(cpu_coarse) <= 2 + cpu_coarse / 50,
                            "{} frame {f}: GPU {} coarse cells, CPU {cpu_coarse}",
                            scene.name,
                            frame.coarse_cells()
                        );
                    }
                }
            }
        }
        assert!(
            saved > 0 && all > 0,
            "{}: the GPU saved no samples",
            scene.name
        );
        assert!(coarse > 0, "{}: no GPU cell above level 0", scene.name);
    }
}

/// The CPU twin's adaptive frame of `scene` from `camera`.
fn cpu_adaptive(
    scene: &Scene,
    camera: &Camera,
    a: &AdaptiveSettings,
) -> sphlux::render::raycast::adaptive::AdaptiveFrame {
    let s = &scene.settings;
    let (params, map) = params_for(scene, camera);
    render_adaptive(
        &params,
        s.volume.samples_per_cell,
        s.volume.bundle,
        &transfer_table(&map, &s.volume),
        &scene.positions,
        &scene.quantity,
        &scene.surface,
        a,
        background(),
    )
}

#[test]
fn merged_cells_keep_d_z_samples_and_skip_super_pixels() {
    use CellChoice::{Level as L, SuperPixel as Sp};
    // D_z = 16: level 1 = 8 samples, level 2 = 4, level 3 = 2, level 4 = 1.
    let choices = [
        L(0),
        L(1),
        L(1),
        L(2),
        L(2),
        Sp,
        L(1),
        L(3),
        L(4),
        L(2),
        L(0),
        L(4),
    ];
    let groups = merged_cells(&choices, 16);
    assert_eq!(groups, vec![0..1, 1..3, 3..5, 6..10, 10..11, 11..12]);
    // A level-1 cell after a full group starts a new one.
    assert_eq!(merged_cells(&[L(1), L(1), L(1)], 16), vec![0..2, 2..3]);
    assert!(merged_cells(&[Sp, Sp], 16).is_empty());
}

#[test]
fn cell_merging_changes_no_pixel_and_reads_each_particle_once() {
    let mut gpu = Gpu::new();
    // The thesis's relaxed estimate (E_relax = 1), with the surface cells of these small
    // scenes (nearly all cells) free to adapt: many cells at coarser levels.
    let a = AdaptiveSettings {
        relax: 1.0,
        surface_detection: false,
        adapt_surface_cells: true,
        ..strict(0.01)
    };
    let (mut merged_all, mut unmerged_all) = (0u64, 0u64);
    for scene in scenes() {
        let camera = &cameras()[0];
        let none = VolumeDiagnostic::None;
        let m = render_gpu_with(&mut gpu, &scene, camera, &a, true, none);
        let (merged, samples_m, reads_m) = (m.image, m.samples, m.reads);
        let u = render_gpu_with(&mut gpu, &scene, camera, &a, false, none);
        let (unmerged, samples_u, reads_u) = (u.image, u.samples, u.reads);
        let diff = merged
            .iter()
            .zip(&unmerged)
            .flat_map(|(p, q)| (0..3).map(move |c| (p[c] - q[c]).abs()))
            .fold(0.0, f32::max);
        // The CPU twin counts reads as the size of each merged cell's particle set.
        let cpu = cpu_adaptive(&scene, camera, &a);
        let coarse = cpu
            .cells
            .iter()
            .filter(|c| matches!(c.2, CellChoice::Level(l) if l > 0))
            .count();
        let surface = cpu.cells.iter().filter(|c| c.3).count();
        println!(
            "{:<55} {} cells ({surface} surface, {coarse} coarse): reads merged {reads_m} (CPU {}), unmerged {reads_u} (CPU {}), max diff {diff:.2e}",
            scene.name, cpu.cells.len(), cpu.particle_reads, cpu.unmerged_reads
        );
        assert!(
            diff <= 1e-5,
            "{}: merging changed a pixel by {diff}",
            scene.name
        );
        assert_eq!(samples_m, samples_u, "{}", scene.name);
        assert!(reads_m <= reads_u, "{}", scene.name);
        for (gpu, cpu, what) in [
            (reads_m, cpu.particle_reads, "merged"),
            (reads_u, cpu.unmerged_reads, "unmerged"),
        ] {
            assert!(
                (gpu as f64 - cpu as f64).abs() <= 0.03 * cpu as f64,
                "{} {what}: GPU read {gpu} particles, CPU twin {cpu}",
                scene.name
            );
        }
        merged_all += reads_m;
        unmerged_all += reads_u;
    }
    assert!(
        merged_all < unmerged_all,
        "merging saved no particle reads ({merged_all} vs {unmerged_all})"
    );
}

/// A column seen end-on: a dark front part whose opacity rises along the view, in front of a
/// bright opaque end. Coarse sampling in front changes the transparency, and so the bright end
/// seen through it; a cell's own bound (what l_max looks at) charges that only against the
/// dark background, the greedy against the radiance behind.
fn column() -> (Scene, Camera) {
    const LEN: f32 = 0.4;
    let mut scene = lattice(
        "column: dark rising opacity in front of a bright end",
        20,
        |p| p.x.abs() <= 0.16 && p.y.abs() <= 0.12 && p.z.abs() <= LEN,
        |p| {
            if p.z < -0.2 {
                1.0
            } else if (0.09..0.11).contains(&p.z) {
                0.0
            } else {
                0.05
            }
        },
    );
    scene.settings.volume.absorption = 10.0;
    scene.settings.volume.opacity =
        vec![[0.0, 1.0], [0.01, 1.0], [0.04, 0.0], [0.9, 0.0], [1.0, 1.0]];
    scene.settings.colormap = "grayscale".into();
    scene.settings.volume.samples_per_cell = 16;
    scene.settings.volume.sampling_rate = 1.0;
    let camera = Camera {
        eye: Vec3::new(0.0, 0.0, LEN + 0.15),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_deg: 30.0,
    };
    (scene, camera)
}

#[test]
fn without_the_greedy_the_error_exceeds_e_i() {
    // The thesis's "No greedy alg." row: every cell at its own l_max. A black opaque layer in
    // front of a bright end passes each cell's own test (dark, against a dark background), so
    // coarse sampling thins the layer and the bright end shows through; the greedy bounds the
    // change against the radiance behind and keeps E_I.
    let (scene, camera) = column();
    let mut gpu = Gpu::new();
    let (gpu_full, _) = render_gpu(&mut gpu, &scene, &camera, &strict(0.0));
    let mut gpu_error = |a: &AdaptiveSettings| {
        let (image, _) = render_gpu(&mut gpu, &scene, &camera, a);
        gpu_full
            .iter()
            .zip(&image)
            .flat_map(|(p, q)| (0..3).map(move |c| (p[c] - q[c]).abs()))
            .fold(0.0, f32::max)
    };
    for e_i in [0.004f32, 0.01] {
        let no_greedy_settings = AdaptiveSettings {
            greedy: false,
            ..strict(e_i)
        };
        let greedy = measure(&scene, &camera, &strict(e_i));
        let no_greedy = measure(&scene, &camera, &no_greedy_settings);
        let (gpu_greedy, gpu_no_greedy) = (gpu_error(&strict(e_i)), gpu_error(&no_greedy_settings));
        println!(
            "E_I {e_i}: greedy max error {:.5} (GPU {gpu_greedy:.5}), samples {:5.1} %; \
             no greedy {:.5} (GPU {gpu_no_greedy:.5}), samples {:5.1} %, {} coarse cells",
            greedy.max_error,
            100.0 * greedy.samples as f64 / greedy.full_samples as f64,
            no_greedy.max_error,
            100.0 * no_greedy.samples as f64 / no_greedy.full_samples as f64,
            no_greedy.coarse_cells
        );
        assert!(greedy.max_error <= e_i, "greedy: {}", greedy.max_error);
        assert!(gpu_greedy <= e_i, "GPU greedy: {gpu_greedy}");
        assert!(
            no_greedy.max_error > e_i && gpu_no_greedy > e_i,
            "every cell at its own l_max stayed within E_I = {e_i} (CPU {}, GPU {gpu_no_greedy})",
            no_greedy.max_error
        );
    }
}

#[test]
fn the_error_heat_map_shows_the_difference_to_full_rate() {
    let mut gpu = Gpu::new();
    let scene = &scenes()[0];
    let camera = &cameras()[2];
    let a = strict(0.01);
    let none = VolumeDiagnostic::None;
    let full = render_gpu_with(&mut gpu, scene, camera, &strict(0.0), true, none).image;
    let adaptive = render_gpu_with(&mut gpu, scene, camera, &a, true, none).image;
    let heat = render_gpu_with(&mut gpu, scene, camera, &a, true, VolumeDiagnostic::Error).image;
    let mut lit = 0;
    for ((f, p), h) in full.iter().zip(&adaptive).zip(&heat) {
        let e = (0..3).map(|c| (f[c] - p[c]).abs()).fold(0.0, f32::max);
        let want = error_heat(e / a.error_tolerance);
        for c in 0..3 {
            assert!(
                (h[c] - want[c]).abs() < 2e-3,
                "heat {h:?} for error {e}, expected {want:?}"
            );
        }
        lit += (want[0] > 0.0) as usize;
    }
    // Some pixels differ (the adaptive frame saves samples), none above E_I (no magenta).
    assert!(lit > 0, "the heat map is black everywhere");
    assert!(heat
        .iter()
        .all(|h| !(h[0] > 0.99 && h[1] < 0.01 && h[2] > 0.99)));
}
