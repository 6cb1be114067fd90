//! `sphlux bench feathers`: the columns of the thesis's Table 6.1 — scene and particles, seed
//! resolution, duration, step, streamline integration time and stream feather frame rate —
//! plus the CPU reference tracer's time on the same data as a ratio. It measures and reports;
//! nothing here asserts a time.

use std::time::Instant;

use serde::Serialize;

use crate::feathers::flux::ParticleFluid;
use crate::feathers::gpu::{FeatherTracer, TraceShape};
use crate::feathers::trace::{seed_points, trace, TraceSettings};
use crate::gpu::{GpuContext, GpuOptions, GpuTimer};
use crate::render::{FrameInputs, FrameRenderer, OffscreenTarget, OFFSCREEN_FORMAT};
use crate::runtime::ParticleSource;
use crate::settings::apply_overrides;

/// The configurations of Table 6.1: (scene, seeds per side, duration s, step s).
pub const TABLE_6_1: &[(&str, u32, f32, f32)] = &[
    ("t_sensor", 64, 0.75, 0.0025),
    ("feather_drop", 4, 2.0, 0.005),
    ("feather_drop", 64, 1.0, 0.005),
    ("feather_checker", 32, 1.0, 0.0075),
    ("feather_checker", 32, 2.0, 0.0075),
    ("feather_checker", 64, 1.0, 0.0075),
    ("feather_checker", 64, 2.0, 0.0075),
];

#[derive(Clone, Debug)]
pub struct FeatherBenchOptions {
    /// Only the rows of this scene (all when None).
    pub scene: Option<String>,
    /// Simulated time before tracing (s), so that the fluxes have developed.
    pub time: f32,
    /// Frame size of the visualisation timing.
    pub size: (u32, u32),
    /// Lines the CPU reference traces per row (its time is scaled to all seeds).
    pub cpu_lines: u32,
    pub overrides: Vec<String>,
}

impl Default for FeatherBenchOptions {
    fn default() -> Self {
        Self {
            scene: None,
            time: 0.3,
            size: (1280, 720),
            cpu_lines: 64,
            overrides: Vec::new(),
        }
    }
}

#[derive(Serialize, Debug, Clone)]
pub struct FeatherBenchRow {
    pub scene: String,
    pub particles: u32,
    pub resolution: [u32; 2],
    pub duration_s: f32,
    pub step_ms: f32,
    /// Streamline integration: GPU timestamp of the trace pass (0 where unsupported) and wall
    /// time from submit to finish (median of 3).
    pub integration_gpu_ms: f64,
    pub integration_wall_ms: f64,
    /// Frames per second of the stream feathers alone (Table 6.1's Vis.: the frame with the
    /// tubes, arrows and barbs and nothing else, readback included), of the volume frame with
    /// them, and of the volume frame without them.
    pub visualisation_fps: f64,
    pub volume_with_feathers_fps: f64,
    pub volume_fps: f64,
    /// Retracing every frame: 1 / (integration + feathers frame).
    pub retrace_fps: f64,
    /// The CPU reference tracer (f64, one thread) on the same particles: time for all seeds,
    /// scaled from `cpu_lines` lines, and its ratio to the GPU wall time.
    pub cpu_ms: f64,
    pub cpu_lines: u32,
    pub cpu_vs_gpu: f64,
    /// Counts independent of the machine: lines, points traced, flux evaluations (4 per RK4
    /// step and 1 per seed).
    pub lines: u32,
    pub points: u64,
    pub flux_samples: u64,
}

#[derive(Serialize, Debug)]
pub struct FeatherBenchReport {
    pub adapter: crate::gpu::AdapterSummary,
    pub time_s: f32,
    pub size: (u32, u32),
    pub rows: Vec<FeatherBenchRow>,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Runs the rows of [`TABLE_6_1`] (those of `opts.scene`).
pub fn run(
    gpu: &GpuOptions,
    opts: &FeatherBenchOptions,
    progress: bool,
) -> anyhow::Result<FeatherBenchReport> {
    let ctx = GpuContext::new_headless(gpu)?;
    let target = OffscreenTarget::new(&ctx, opts.size.0, opts.size.1);
    let mut renderer = FrameRenderer::new(&ctx, OFFSCREEN_FORMAT);
    let mut timer = GpuTimer::new(&ctx, 8);
    let mut tracer = FeatherTracer::new(&ctx);
    let no_particles =
        crate::sim::ParticleBuffers::upload(&ctx, &crate::scene::ParticleSet::default(), 1)?;
    let mut rows = Vec::new();
    let mut scenes: Vec<&str> = TABLE_6_1.iter().map(|r| r.0).collect();
    scenes.dedup();
    if let Some(only) = &opts.scene {
        scenes.retain(|s| s == only);
        if scenes.is_empty() {
            anyhow::bail!(
                "bench feathers: no Table 6.1 row for scene \"{only}\"; the rows use {}",
                TABLE_6_1
                    .iter()
                    .map(|r| r.0)
                    .collect::<std::collections::BTreeSet<_>>()
                    .into_iter()
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
    }
    for name in scenes {
        let mut scene = crate::scene::load(name)?;
        scene.settings = apply_overrides(scene.settings, &opts.overrides)?;
        let settings = scene.settings.clone();
        let path = scene.camera_path()?;
        if progress {
            eprintln!("{name}: simulating to t = {} s …", opts.time);
        }
        let mut source = ParticleSource::new(&ctx, &settings)?;
        let Some(solver) = source.solver_mut() else {
            anyhow::bail!("bench feathers: scene \"{name}\" is not simulated (simulation.enabled)");
        };
        solver.advance_to(&ctx, opts.time.max(crate::feathers::gpu::FIRST_FLUX_TIME))?;
        let solver = &*solver;
        let snap = solver.flux_snapshot(&ctx)?;
        let fluid = ParticleFluid::from_snapshot(&snap);
        let camera = path.camera_at(opts.time);
        for &(_, res, duration, step) in TABLE_6_1.iter().filter(|r| r.0 == name) {
            let mut f = settings.feathers.clone();
            f.seeds.resolution = [res, res];
            f.duration = duration;
            f.step = step;
            // GPU trace: three timed runs after a warm-up.
            let mut walls = Vec::new();
            let mut gpus = Vec::new();
            let mut shape = TraceShape::of(&f);
            for attempt in 0..4 {
                timer.begin_frame();
                let mut encoder = ctx.device.create_command_encoder(&Default::default());
                shape = tracer
                    .trace(
                        &ctx,
                        &mut encoder,
                        &solver.flux_sources(),
                        &solver.particles,
                        &f,
                        Some(&mut timer),
                    )
                    .map_err(anyhow::Error::msg)?;
                timer.resolve(&mut encoder);
                let started = Instant::now();
                ctx.queue.submit([encoder.finish()]);
                ctx.wait_idle()?;
                let wall = started.elapsed().as_secs_f64() * 1e3;
                if attempt > 0 {
                    walls.push(wall);
                    gpus.push(timer.read(&ctx).iter().map(|t| t.ms).sum::<f64>());
                }
            }
            let lines = tracer.read(&ctx)?;
            let points: u64 = lines.iter().map(|l| l.len() as u64).sum();
            // 4 samples per completed step, 1 at the seed (an upper bound for ended lines).
            let flux_samples = lines
                .iter()
                .map(|l| 1 + 4 * l.len().saturating_sub(1) as u64)
                .sum();
            let integration_wall_ms = median(walls);
            // The frame with and without feathers (each twice: the first may grow buffers).
            let concentration_ref = crate::feathers::gpu::concentration_ref(&solver.particles);
            let mut frame_ms = |with: bool, volume: bool| -> anyhow::Result<f64> {
                let mut best = f64::INFINITY;
                let mut render = settings.render.clone();
                if !volume {
                    // Nothing but the feathers: particles mode without particles.
                    render.mode = crate::settings::RenderMode::Particles;
                }
                for _ in 0..2 {
                    let inputs = FrameInputs {
                        camera: &camera,
                        settings: &render,
                        boundaries: &settings.boundaries,
                        particle_spacing: settings.simulation.particle_spacing,
                        particles: if volume {
                            &solver.particles
                        } else {
                            &no_particles
                        },
                        fields: Some(solver.fields()),
                        feathers: if with {
                            crate::render::feathers::FeatherDraw::traced(
                                &tracer,
                                &f,
                                concentration_ref,
                            )
                        } else {
                            None
                        },
                        air: None,
                        rigid: None,
                    };
                    let started = Instant::now();
                    renderer.render_offscreen_unread(&ctx, &target, &inputs, &mut timer)?;
                    ctx.wait_idle()?;
                    best = best.min(started.elapsed().as_secs_f64() * 1e3);
                }
                Ok(best)
            };
            let feathers_ms = frame_ms(true, false)?;
            let with_ms = frame_ms(true, true)?;
            let without_ms = frame_ms(false, true)?;
            // CPU reference on a spread subset of the seeds.
            let ts = TraceSettings::of(&f);
            let seeds = seed_points(&f.seeds);
            let n = (opts.cpu_lines as usize).clamp(1, seeds.len());
            let stride = seeds.len() / n;
            let started = Instant::now();
            for seed in seeds.iter().step_by(stride.max(1)).take(n) {
                std::hint::black_box(trace(&fluid, f.flux, *seed, &ts));
            }
            let cpu_ms = started.elapsed().as_secs_f64() * 1e3 * seeds.len() as f64 / n as f64;
            let row = FeatherBenchRow {
                scene: name.to_string(),
                particles: solver.particle_count(),
                resolution: [res, res],
                duration_s: duration,
                step_ms: step * 1e3,
                integration_gpu_ms: median(gpus),
                integration_wall_ms,
                visualisation_fps: 1e3 / feathers_ms,
                volume_with_feathers_fps: 1e3 / with_ms,
                volume_fps: 1e3 / without_ms,
                retrace_fps: 1e3 / (integration_wall_ms + feathers_ms),
                cpu_ms,
                cpu_lines: n as u32,
                cpu_vs_gpu: cpu_ms / integration_wall_ms.max(1e-9),
                lines: shape.seeds,
                points,
                flux_samples,
            };
            if progress {
                eprintln!("{}", format_row(&row));
            }
            rows.push(row);
        }
    }
    Ok(FeatherBenchReport {
        adapter: ctx.summary.clone(),
        time_s: opts.time,
        size: opts.size,
        rows,
    })
}

const HEADER: &str = "scene (particles)              res.    dur. s  step ms   int. ms (GPU / wall)   vis. fps  volume fps (+ feathers)  retrace fps   CPU ms    CPU ×   points     flux samples";

fn format_row(r: &FeatherBenchRow) -> String {
    format!(
        "{:<30} {:>3}x{:<3} {:>6.2} {:>8.2} {:>9.1} / {:>9.1} {:>10.2} {:>11.2} ({:>9.2}) {:>12.2} {:>8.0} {:>8.1} {:>8} {:>16}",
        format!("{} ({})", r.scene, r.particles),
        r.resolution[0],
        r.resolution[1],
        r.duration_s,
        r.step_ms,
        r.integration_gpu_ms,
        r.integration_wall_ms,
        r.visualisation_fps,
        r.volume_fps,
        r.volume_with_feathers_fps,
        r.retrace_fps,
        r.cpu_ms,
        r.cpu_vs_gpu,
        r.points,
        r.flux_samples
    )
}

/// A plain-text table of the report (the columns of the thesis's Table 6.1 and more).
pub fn format_report(r: &FeatherBenchReport) -> String {
    let mut s = format!(
        "adapter: {} ({}, {}); fluxes at t = {} s; frames {}x{}\n{HEADER}\n",
        r.adapter.name, r.adapter.backend, r.adapter.device_type, r.time_s, r.size.0, r.size.1
    );
    for row in &r.rows {
        s.push_str(&format_row(row));
        s.push('\n');
    }
    s
}
