//! The GPU streamline tracer (shaders/feathers_trace.wgsl) against the CPU reference tracer
//! (src/feathers/trace.rs) on the solver's own particle data, for every flux decomposition.

use glam::DVec3;
use sphlux::feathers::decompose::FluxKind;
use sphlux::feathers::flux::ParticleFluid;
use sphlux::feathers::gpu::FeatherTracer;
use sphlux::feathers::trace::{seed_points, trace, TraceSettings};
use sphlux::gpu::GpuContext;
use sphlux::settings::{parse_settings, Settings};
use sphlux::sim::gpu::GpuSolver;
use sphlux::sim::setup::SolverSetup;

fn gpu() -> GpuContext {
    GpuContext::new_headless(&Default::default())
        .expect("a GPU adapter (CI installs mesa-vulkan-drivers)")
}

/// A block of water with a dye gradient across it, pushed sideways into a tank: advection and
/// diffusion in different directions. The seeds' top row lies above the block (no lines), the
/// others leave it at its front or stagnate at different times, and each line takes 100 steps
/// through dense fluid (more loop iterations than llvmpipe allows one invocation: a single-pass
/// tracer ended its lines early there).
fn settings(kind: &str) -> Settings {
    let text = format!(
        r#"
[simulation]
particle_spacing = 0.02
time_step = {{ max = 0.004 }}

[[materials]]
name = "water"
diffusivity = 2e-3

[[fluids]]
shape = {{ kind = "box", min = [0.02, 0.0, 0.02], max = [0.18, 0.12, 0.14] }}
velocity = [0.3, 0.0, 0.0]
concentration = {{ kind = "linear", start = [0.0, 0.0, 0.0], end = [0.0, 0.0, 0.14], start_value = 0.0, end_value = 1.0 }}

[[boundaries]]
kind = "container"
min = [0.0, 0.0, 0.0]
max = [0.3, 0.3, 0.2]
open_top = true

[feathers]
enabled = true
flux = "{kind}"
duration = 0.4
step = 0.004
max_diffusive_speed = 0.05
seeds = {{ center = [0.1, 0.09, 0.07], normal = [1.0, 0.0, 0.0], size = [0.1, 0.08], resolution = [4, 3] }}
"#
    );
    parse_settings(&text, "feathers_gpu.toml", "feathers_gpu").unwrap()
}

#[test]
fn gpu_tracer_matches_the_cpu_reference_on_sph_data() {
    let ctx = gpu();
    let base = settings("unified_mean");
    let mut solver = GpuSolver::new(&ctx, &SolverSetup::from_settings(&base)).unwrap();
    solver.advance_to(&ctx, 0.02).unwrap();
    let snap = solver.flux_snapshot(&ctx).unwrap();
    let fluid = ParticleFluid::from_snapshot(&snap);
    let mut tracer = FeatherTracer::new(&ctx);
    let mut summary = Vec::new();
    // The air's flux is traced through the air grid, not the particles (tests/air_render.rs).
    for kind in FluxKind::ALL.into_iter().filter(|k| *k != FluxKind::Air) {
        let kind_name = serde_json::to_value(kind).unwrap();
        let s = settings(kind_name.as_str().unwrap());
        let f = &s.feathers;
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        tracer
            .trace(
                &ctx,
                &mut encoder,
                &solver.flux_sources(),
                &solver.particles,
                f,
                None,
            )
            .unwrap();
        ctx.queue.submit([encoder.finish()]);
        let lines = tracer.read(&ctx).unwrap();
        // The draw lists hold every traced segment and every third point (from the second).
        let (segments, barb_points) = tracer.read_draw_counts(&ctx).unwrap();
        let want_segments: usize = lines.iter().map(|l| l.len().saturating_sub(1)).sum();
        let want_barbs: usize = lines.iter().map(|l| (l.len() + 1) / 3).sum();
        assert_eq!(
            (segments as usize, barb_points as usize),
            (want_segments, want_barbs)
        );
        let ts = TraceSettings::of(f);
        let seeds = seed_points(&f.seeds);
        assert_eq!(lines.len(), seeds.len());
        let (mut max_err, mut points, mut max_c_err) = (0.0f64, 0usize, 0.0f64);
        let mut ends = Vec::new();
        for (line, seed) in lines.iter().zip(&seeds) {
            let (cpu, _end) = trace(&fluid, kind, *seed, &ts);
            ends.push((line.len(), cpu.len()));
            // A line that ends at the edge of the fluid may end one step apart in f32 and f64.
            assert!(
                line.len().abs_diff(cpu.len()) <= 1,
                "{kind:?}: seed {seed}: GPU {} points, CPU {}",
                line.len(),
                cpu.len()
            );
            for (g, c) in line.iter().zip(&cpu) {
                let gp = DVec3::from(g.position.map(|x| x as f64));
                max_err = max_err.max((gp - c.position).length());
                max_c_err = max_c_err.max((g.concentration as f64 - c.concentration).abs());
                points += 1;
            }
        }
        assert!(
            points > 4 * seeds.len(),
            "{kind:?}: only {points} points traced"
        );
        // f32 on the GPU against f64 over 20 RK4 steps through the same particles: measured
        // at most 2.5e-7 m (lines of centimetres) and 5.5e-7 in c (range 0..1).
        assert!(max_err < 2e-6, "{kind:?}: positions differ by {max_err} m");
        assert!(
            max_c_err < 5e-6,
            "{kind:?}: concentrations differ by {max_c_err}"
        );
        summary.push(format!(
            "{kind:?}: {points} points, max |Δx| {max_err:.2e} m, max |Δc| {max_c_err:.2e}"
        ));
    }
    eprintln!("{}", summary.join("\n"));
}

#[test]
fn no_lines_before_the_first_step() {
    let ctx = gpu();
    let s = settings("advective");
    let solver = GpuSolver::new(&ctx, &SolverSetup::from_settings(&s)).unwrap();
    let mut tracer = FeatherTracer::new(&ctx);
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    tracer
        .trace(
            &ctx,
            &mut encoder,
            &solver.flux_sources(),
            &solver.particles,
            &s.feathers,
            None,
        )
        .unwrap();
    ctx.queue.submit([encoder.finish()]);
    let lines = tracer.read(&ctx).unwrap();
    assert_eq!(lines.len(), 12);
    assert!(lines.iter().all(|l| l.is_empty()));
}

#[test]
fn the_lookups_gather_the_live_particles_on_the_gpu() {
    // The trace gathers the particles up to the live count on the GPU, not a count the CPU
    // holds: with the count lowered to 0 no seed lies in the fluid.
    let ctx = gpu();
    let s = settings("advective");
    let mut solver = GpuSolver::new(&ctx, &SolverSetup::from_settings(&s)).unwrap();
    solver.advance_to(&ctx, 0.02).unwrap();
    let points = |ctx: &GpuContext, solver: &GpuSolver| -> usize {
        let mut tracer = FeatherTracer::new(ctx);
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        tracer
            .trace(
                ctx,
                &mut encoder,
                &solver.flux_sources(),
                &solver.particles,
                &s.feathers,
                None,
            )
            .unwrap();
        ctx.queue.submit([encoder.finish()]);
        tracer.read(ctx).unwrap().iter().map(|l| l.len()).sum()
    };
    // The comparison can fail: at the full count the lines run through the block.
    assert!(points(&ctx, &solver) > 12);
    let live: Vec<u32> = bytemuck::pod_collect_to_vec(
        &sphlux::gpu::read_buffer(&ctx, &solver.particles.live, 16).unwrap(),
    );
    assert_eq!(live[0], solver.particles.count);
    ctx.queue.write_buffer(
        &solver.particles.live,
        0,
        bytemuck::cast_slice(&[0, live[1], 0, 0]),
    );
    assert_eq!(points(&ctx, &solver), 0);
}
