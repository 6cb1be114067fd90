//! The ray-casting march split into dispatches over depth ranges of each bundle's cells
//! (render::raycast::march): llvmpipe ends every loop of a shader invocation, silently, once all
//! its loops together have run 65 535 iterations, so a single-dispatch march of a dense bundle
//! stops whole rows of pixels early. A dense ball at a tiny image is rendered against the
//! brute-force CPU ray caster; the split must change no pixel where one dispatch sufficed.

use glam::{Vec3, Vec4};
use sphlux::camera::Camera;
use sphlux::gpu::{GpuContext, GpuTimer};
use sphlux::render::colormap::ColorMap;
use sphlux::render::raycast::gpu_types::{MarchParams, RC_MARCH_FLAGS};
use sphlux::render::raycast::{reference, support_radius, VolumeRenderer};
use sphlux::render::transfer::transfer_table;
use sphlux::render::{DEPTH_FORMAT, OFFSCREEN_FORMAT};
use sphlux::scene::ParticleSet;
use sphlux::settings::{RenderMode, RenderSettings, VolumeDiagnostic};
use sphlux::sim::ParticleBuffers;

fn gpu() -> GpuContext {
    GpuContext::new_headless(&Default::default())
        .expect("a GPU adapter (install mesa-vulkan-drivers)")
}

fn software(ctx: &GpuContext) -> bool {
    ctx.adapter.get_info().device_type == wgpu::DeviceType::Cpu
}

/// A ball of radius `r` on a lattice of `spacing`, concentration rising along x with a step
/// in z.
fn ball(r: f32, spacing: f32) -> ParticleSet {
    let mut s = ParticleSet::default();
    let n = (r / spacing).ceil() as i32;
    for i in -n..=n {
        for j in -n..=n {
            for k in -n..=n {
                let p = Vec3::new(i as f32, j as f32, k as f32) * spacing;
                if p.length() <= r {
                    s.position.push(p);
                    s.velocity.push(Vec3::ZERO);
                    let step = if p.z > 0.3 * r { 0.4 } else { 0.0 };
                    s.concentration.push((0.5 + p.x / (2.0 * r)) * 0.6 + step);
                    s.temperature.push(20.0);
                    s.material.push(0);
                }
            }
        }
    }
    s
}

fn camera() -> Camera {
    Camera {
        eye: Vec3::new(0.25, 0.18, 0.45),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_deg: 30.0,
    }
}

fn settings(mode: RenderMode, bundle: u32) -> RenderSettings {
    let mut s = RenderSettings {
        mode,
        range: [0.0, 1.0],
        ..Default::default()
    };
    s.volume.bundle = bundle;
    s
}

struct Frame {
    image: Vec<[f32; 4]>,
    dispatches: u32,
    warnings: Vec<sphlux::settings::Warning>,
    params: sphlux::render::raycast::gpu_types::RaycastParams,
}

/// Renders `set` with the march's loop budget `budget` (None: the adapter's), growing buffers
/// and dispatches as the renderer asks.
fn render(
    ctx: &GpuContext,
    set: &ParticleSet,
    s: &RenderSettings,
    size: (u32, u32),
    spacing: f32,
    budget: Option<u32>,
) -> Frame {
    let particles = ParticleBuffers::upload(ctx, set, set.len()).unwrap();
    let mut volume = VolumeRenderer::new(ctx, OFFSCREEN_FORMAT, DEPTH_FORMAT);
    if let Some(b) = budget {
        volume = volume.with_loop_budget(b);
    }
    let mut timer = GpuTimer::new(ctx, 4);
    for attempt in 0.. {
        assert!(attempt < 6, "the renderer keeps growing");
        timer.begin_frame();
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        volume.prepare(
            ctx,
            &mut encoder,
            &mut timer,
            &camera(),
            size,
            s,
            &particles,
            None,
            support_radius(spacing),
            None,
        );
        ctx.queue.submit([encoder.finish()]);
        if !volume.grow_if_needed(ctx).unwrap() {
            break;
        }
    }
    let counters = volume.read_counters(ctx).unwrap();
    assert_eq!(
        counters.march_unfinished & !RC_MARCH_FLAGS,
        0,
        "bundles left unfinished"
    );
    Frame {
        image: volume.read_image(ctx).unwrap().1,
        dispatches: volume.march_dispatches(),
        warnings: volume.warnings(),
        params: *volume.last_params(),
    }
}

fn max_difference(a: &[[f32; 4]], b: &[[f32; 4]]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .flat_map(|(p, q)| (0..4).map(move |c| (p[c] - q[c]).abs()))
        .fold(0.0, f32::max)
}

fn cpu(set: &ParticleSet, s: &RenderSettings, f: &Frame) -> Vec<[f32; 4]> {
    let map = ColorMap::resolve(&s.colormap).unwrap();
    let positions: Vec<Vec4> = set.position.iter().map(|p| p.extend(1.0)).collect();
    reference::render(
        &f.params,
        s.volume.samples_per_cell,
        &transfer_table(&map, &s.volume),
        &positions,
        &set.concentration,
    )
    .1
}

#[test]
fn march_params_match_wgsl() {
    // 16 bytes, four u32 (the uniform `MarchParams` of raycast_march.wgsl).
    assert_eq!(std::mem::size_of::<MarchParams>(), 16);
}

/// The smallest dense case found: 16×16 pixels, one bundle of 16×16 rays through a ball of
/// about 14 k particles; its single-dispatch march needs more than 65 535 loop iterations.
const DENSE_SPACING: f32 = 0.0035;
const DENSE_SIZE: (u32, u32) = (16, 16);

#[test]
fn a_dense_bundle_is_rendered_completely_over_several_dispatches() {
    let ctx = gpu();
    let set = ball(0.07, DENSE_SPACING);
    let s = settings(RenderMode::Volume, 16);
    let split = render(&ctx, &set, &s, DENSE_SIZE, DENSE_SPACING, None);
    let reference = cpu(&set, &s, &split);
    let diff = max_difference(&split.image, &reference);
    let opaque = reference.iter().filter(|p| p[3] < 0.5).count();
    println!(
        "{} particles, {}x{}: {} march dispatches, max |GPU − CPU| = {diff:.2e}, {opaque} opaque pixels",
        set.len(),
        DENSE_SIZE.0,
        DENSE_SIZE.1,
        split.dispatches
    );
    assert!(
        opaque > 50,
        "the ball covers the image: {opaque} opaque pixels"
    );
    assert!(
        diff <= 1e-3,
        "the split march differs from the CPU by {diff}"
    );
    if software(&ctx) {
        assert!(
            split.dispatches > 1,
            "the case is not dense enough to split"
        );
        // The single-dispatch march (no budget) is what llvmpipe truncated: it must fail here,
        // or the case does not test the split.
        let single = render(&ctx, &set, &s, DENSE_SIZE, DENSE_SPACING, Some(u32::MAX));
        assert_eq!(single.dispatches, 1);
        let single_diff = max_difference(&single.image, &reference);
        println!("single dispatch: max |GPU − CPU| = {single_diff:.2e}");
        assert!(
            single_diff > 0.05,
            "the single-dispatch march was not truncated ({single_diff})"
        );
    }
}

#[test]
fn cells_too_dense_for_the_error_analysis_are_rendered_at_full_rate_with_a_warning() {
    let ctx = gpu();
    let set = ball(0.07, DENSE_SPACING);
    let mut s = settings(RenderMode::Volume, 16);
    let e_i = 0.01;
    s.volume.error_tolerance = e_i;
    let frame = render(&ctx, &set, &s, DENSE_SIZE, DENSE_SPACING, None);
    let reference = cpu(&set, &s, &frame);
    // The bound holds against the full-rate image (over black: the error is in I + T · 0).
    let diff = frame
        .image
        .iter()
        .zip(&reference)
        .flat_map(|(p, q)| (0..3).map(move |c| (p[c] - q[c]).abs()))
        .fold(0.0, f32::max);
    println!(
        "adaptive dense frame: max |I − I_full| = {diff:.2e}, warnings {:?}",
        frame.warnings
    );
    assert!(diff <= e_i + 1e-3, "the error {diff} exceeds E_I");
    if software(&ctx) {
        assert!(
            frame
                .warnings
                .iter()
                .any(|w| w.field == "render.volume.error_tolerance"),
            "no warning for the cells beyond the analysis's budget"
        );
    }
    // Sparse cells: no warning.
    let sparse = render(&ctx, &ball(0.1, 0.02), &s, (37, 29), 0.02, None);
    assert!(sparse.warnings.is_empty(), "{:?}", sparse.warnings);
}

#[test]
fn the_split_changes_no_pixel() {
    let ctx = gpu();
    let spacing = 0.02;
    let set = ball(0.1, spacing);
    let size = (37, 29);
    let mut adaptive = settings(RenderMode::Volume, 8);
    adaptive.volume.error_tolerance = 0.01;
    let mut heat = adaptive.clone();
    heat.volume.diagnostic = VolumeDiagnostic::Error;
    let cases = [
        ("volume", settings(RenderMode::Volume, 8)),
        ("volume_surface", settings(RenderMode::VolumeSurface, 8)),
        ("surface", settings(RenderMode::Surface, 4)),
        ("adaptive", adaptive),
        ("error heat map", heat),
    ];
    for (name, s) in cases {
        let whole = render(&ctx, &set, &s, size, spacing, Some(u32::MAX));
        assert_eq!(whole.dispatches, 1);
        let again = render(&ctx, &set, &s, size, spacing, Some(u32::MAX));
        println!(
            "{name}: two single-dispatch frames differ by {:e}",
            max_difference(&whole.image, &again.image)
        );
        // Budgets that end dispatches between cells and inside them.
        for budget in [8_000, 3_000] {
            let split = render(&ctx, &set, &s, size, spacing, Some(budget));
            let diff = max_difference(&whole.image, &split.image);
            println!(
                "{name}, budget {budget}: {} dispatches, max difference {diff:e}",
                split.dispatches
            );
            assert!(
                split.dispatches > 1,
                "{name}: budget {budget} did not split"
            );
            // The grid's scatter orders a cell's particles by atomics, so two frames differ in
            // the last bits of a sum (with or without the split; the surface's crossing and
            // normal amplify them to about 1e-6); a state lost between dispatches costs whole
            // samples (1e-2 and more).
            assert!(
                diff <= 1e-5,
                "{name}: the split march changed pixels by up to {diff}"
            );
        }
    }
}

#[test]
fn a_particle_whose_support_covers_too_many_grid_cells_is_an_error_naming_the_camera() {
    let ctx = gpu();
    let spacing = 0.02;
    let mut set = ball(0.1, spacing);
    // One particle just in front of the eye: its support covers the whole screen and most
    // depth cells.
    let cam = camera();
    let near = cam.eye + (cam.target - cam.eye).normalize() * 0.05;
    set.position.push(near);
    set.velocity.push(Vec3::ZERO);
    set.concentration.push(0.5);
    set.temperature.push(20.0);
    set.material.push(0);
    let particles = ParticleBuffers::upload(&ctx, &set, set.len()).unwrap();
    let s = settings(RenderMode::Volume, 4);
    let outcome = |budget: u32| {
        let mut volume =
            VolumeRenderer::new(&ctx, OFFSCREEN_FORMAT, DEPTH_FORMAT).with_loop_budget(budget);
        let mut timer = GpuTimer::new(&ctx, 4);
        let mut result = Ok(false);
        for _ in 0..6 {
            timer.begin_frame();
            let mut encoder = ctx.device.create_command_encoder(&Default::default());
            volume.prepare(
                &ctx,
                &mut encoder,
                &mut timer,
                &cam,
                (192, 192),
                &s,
                &particles,
                None,
                support_radius(spacing),
                None,
            );
            ctx.queue.submit([encoder.finish()]);
            result = volume.grow_if_needed(&ctx);
            if !matches!(result, Ok(true)) {
                break;
            }
        }
        result
    };
    // The software GPU's budget: an error that names the camera.
    let err = outcome(sphlux::render::raycast::SOFTWARE_LOOP_BUDGET)
        .expect_err("the grid's loops exceed the budget");
    println!("{err}");
    assert!(err.to_string().contains("camera.eye"), "{err}");
    // Unbounded (real GPUs): renders.
    assert!(outcome(u32::MAX).is_ok());
}
