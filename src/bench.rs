//! `sphlux bench sph`: measures the GPU solver on dam breaks of several sizes. It measures and
//! reports; nothing here asserts a time.

use std::time::Instant;

use serde::Serialize;

use crate::gpu::{GpuContext, GpuOptions, GpuTimer};
use crate::settings::{apply_overrides, Settings};
use crate::sim::gpu::{GpuSolver, PHASES};
use crate::sim::reference::CpuSolver;
use crate::sim::setup::SolverSetup;

/// Options of `sphlux bench sph`.
#[derive(Clone, Debug)]
pub struct SphBenchOptions {
    pub particles: Vec<u32>,
    /// Steps measured per size (after a warm-up of simulated time).
    pub steps: u32,
    /// Simulated seconds before measuring, so the column is already collapsing.
    pub warmup_s: f32,
    pub dt_max: f32,
    pub overrides: Vec<String>,
}

impl Default for SphBenchOptions {
    fn default() -> Self {
        Self {
            particles: vec![10_000, 50_000, 100_000],
            steps: 20,
            warmup_s: 0.1,
            dt_max: 0.005,
            overrides: Vec::new(),
        }
    }
}

#[derive(Serialize, Debug, Clone)]
pub struct SphBenchRow {
    pub particles: u32,
    pub boundary_particles: u32,
    pub spacing_m: f32,
    pub steps: u32,
    pub avg_iterations: f64,
    pub avg_dt_ms: f64,
    pub steps_per_s: f64,
    pub particle_steps_per_s: f64,
    /// All solver buffers per fluid particle, and of that the grid and the boundary particles.
    pub gpu_bytes_per_particle: f64,
    pub grid_bytes_per_particle: f64,
    pub boundary_bytes_per_particle: f64,
    /// GPU time per phase of one step (ms); empty without timestamp queries.
    pub phase_ms: Vec<(String, f64)>,
    pub max_density_ratio: f32,
    pub compressed_over_5pct: f64,
    /// CPU reference time per step (ms) on the smallest size, and GPU/CPU speed ratio.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cpu_reference_ms_per_step: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cpu_reference_avg_iterations: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speedup_vs_cpu_reference: Option<f64>,
}

#[derive(Serialize, Debug)]
pub struct SphBenchReport {
    pub adapter: crate::gpu::AdapterSummary,
    pub scene: &'static str,
    pub dt_max_s: f32,
    pub rows: Vec<SphBenchRow>,
}

/// The Martin & Moyce dam break geometry (a column a wide, 2a high and a deep, a = 0.2 m, in a
/// tank 4a long and 2.5a high) with about `n` fluid particles.
pub fn dam_break_settings(n: u32, dt_max: f32, overrides: &[String]) -> anyhow::Result<Settings> {
    let (a, depth) = (0.2f32, 0.2f32);
    let spacing = (a * 2.0 * a * depth / n as f32).cbrt();
    let text = format!(
        "name = \"bench_dam_break\"\n[simulation]\nparticle_spacing = {spacing}\ntime_step = {{ max = {dt_max} }}\n\
         [[fluids]]\nshape = {{ kind = \"box\", min = [0, 0, 0], max = [{a}, {}, {depth}] }}\n\
         [[boundaries]]\nkind = \"container\"\nmin = [0, 0, 0]\nmax = [{}, {}, {depth}]\nopen_top = true\n",
        2.0 * a,
        4.0 * a,
        2.5 * a
    );
    let settings = crate::settings::parse_settings(&text, "bench", "bench_dam_break")?;
    Ok(apply_overrides(settings, overrides)?)
}

pub fn run_sph(
    gpu: &GpuOptions,
    opts: &SphBenchOptions,
    progress: bool,
) -> anyhow::Result<SphBenchReport> {
    let ctx = GpuContext::new_headless(gpu)?;
    let mut rows = Vec::new();
    let smallest = opts.particles.iter().copied().min().unwrap_or(0);
    for &n in &opts.particles {
        let settings = dam_break_settings(n, opts.dt_max, &opts.overrides)?;
        let setup = SolverSetup::from_settings(&settings);
        let mut solver = GpuSolver::new(&ctx, &setup)?;
        if progress {
            eprintln!(
                "bench sph: {} particles (spacing {:.4} m), warm-up to t = {} s ...",
                solver.particle_count(),
                settings.simulation.particle_spacing,
                opts.warmup_s
            );
        }
        solver.advance_to(&ctx, opts.warmup_s)?;
        // Timed steps: a far target, a fixed number of recorded steps, one wait.
        let t0 = Instant::now();
        let (before, after) = solver.run_batch(&ctx, opts.steps, 1e6, None)?;
        let wall = t0.elapsed().as_secs_f64();
        if after.failure != 0 {
            anyhow::bail!(
                "the {n}-particle dam break blew up at step {} (dt_max {} s)",
                after.failed_step,
                opts.dt_max
            );
        }
        let steps = after.step - before.step;
        let iterations = (after.total_iterations + after.iteration)
            - (before.total_iterations + before.iteration);
        // One more step with per-phase timestamps.
        let mut timer = GpuTimer::new(&ctx, PHASES.len() as u32);
        timer.begin_frame();
        solver.run_batch(&ctx, 1, 1e6, Some(&mut timer))?;
        let phase_ms = timer
            .read(&ctx)
            .into_iter()
            .map(|t| (t.pass.to_string(), t.ms))
            .collect();
        let snap = solver.snapshot(&ctx)?;
        let rho0 = setup.params.materials[0].rest_density as f32;
        let ratios: Vec<f32> = snap.fields.iter().map(|f| f.x / rho0).collect();
        let max_density_ratio = ratios.iter().copied().fold(0.0, f32::max);
        let compressed = ratios.iter().filter(|&&r| r > 1.05).count() as f64 / ratios.len() as f64;
        let count = solver.particle_count();
        let mut row = SphBenchRow {
            particles: count,
            boundary_particles: solver.boundary_count(),
            spacing_m: settings.simulation.particle_spacing,
            steps,
            avg_iterations: iterations as f64 / steps.max(1) as f64,
            avg_dt_ms: (after.time - before.time) as f64 * 1e3 / steps.max(1) as f64,
            steps_per_s: steps as f64 / wall,
            particle_steps_per_s: steps as f64 * count as f64 / wall,
            gpu_bytes_per_particle: solver.gpu_bytes() as f64 / count as f64,
            grid_bytes_per_particle: solver.boundary_and_grid_bytes().1 as f64 / count as f64,
            boundary_bytes_per_particle: solver.boundary_and_grid_bytes().0 as f64 / count as f64,
            phase_ms,
            max_density_ratio,
            compressed_over_5pct: compressed,
            cpu_reference_ms_per_step: None,
            cpu_reference_avg_iterations: None,
            speedup_vs_cpu_reference: None,
        };
        if n == smallest {
            // The CPU reference (f64, one thread) continues from the GPU's warmed-up state for
            // a few steps; the ratio compares time per step, normalised by PCISPH iterations
            // since both solvers then face the same state.
            let mut cpu = CpuSolver::from_snapshot(&setup, &snap, after.time as f64);
            let cpu_steps = 3;
            let mut cpu_iterations = 0;
            let t0 = Instant::now();
            for _ in 0..cpu_steps {
                cpu_iterations += cpu.step(1.0).iterations;
            }
            let ms = t0.elapsed().as_secs_f64() * 1e3 / cpu_steps as f64;
            row.cpu_reference_ms_per_step = Some(ms);
            row.cpu_reference_avg_iterations = Some(cpu_iterations as f64 / cpu_steps as f64);
            row.speedup_vs_cpu_reference = Some(ms / (1e3 / row.steps_per_s));
        }
        if progress {
            eprintln!("{}", format_row(&row));
        }
        rows.push(row);
    }
    Ok(SphBenchReport {
        adapter: ctx.summary.clone(),
        scene: "dam break (Martin & Moyce column a=0.2 m, 2a high, in a 4a tank)",
        dt_max_s: opts.dt_max,
        rows,
    })
}

fn format_row(r: &SphBenchRow) -> String {
    let phases: Vec<String> = r
        .phase_ms
        .iter()
        .map(|(p, ms)| format!("{p} {ms:.1}"))
        .collect();
    format!(
        "{:>8} {:>8} {:>7.2} {:>9.2} {:>12.3e} {:>5.0} ({:>3.0} grid, {:>3.0} boundary) {:>8.3} {:>7.2}%  {}{}",
        r.particles,
        r.steps,
        r.avg_iterations,
        r.steps_per_s,
        r.particle_steps_per_s,
        r.gpu_bytes_per_particle,
        r.grid_bytes_per_particle,
        r.boundary_bytes_per_particle,
        r.max_density_ratio,
        100.0 * r.compressed_over_5pct,
        phases.join(", "),
        match (r.cpu_reference_ms_per_step, r.speedup_vs_cpu_reference) {
            (Some(ms), Some(x)) => format!(
                "; CPU reference (f64, 1 thread) {ms:.0} ms/step at {:.1} iterations: GPU/CPU speed {x:.2}",
                r.cpu_reference_avg_iterations.unwrap_or(0.0)
            ),
            _ => String::new(),
        }
    )
}

/// A plain-text table of the report.
pub fn format_report(r: &SphBenchReport) -> String {
    let mut s = format!(
        "adapter: {} ({}, {}); {}; dt_max {} s\n{:>8} {:>8} {:>7} {:>9} {:>12} {:>31} {:>8} {:>8}  GPU ms per phase of one step\n",
        r.adapter.name,
        r.adapter.backend,
        r.adapter.device_type,
        r.scene,
        r.dt_max_s,
        "fluid",
        "steps",
        "iter",
        "steps/s",
        "part-steps/s",
        "B/part",
        "ρmax/ρ0",
        ">5%"
    );
    for row in &r.rows {
        s.push_str(&format_row(row));
        s.push('\n');
    }
    s
}

/// Options of `sphlux bench raycast`.
#[derive(Clone, Debug)]
pub struct RaycastBenchOptions {
    pub scene: String,
    pub frames: u32,
    pub size: (u32, u32),
    pub overrides: Vec<String>,
    /// Where to write each frame's images: the frame at every E_I, its error against full
    /// rate as a heat map (error / E_I through inferno; white above E_I), and the cell classes.
    pub images: Option<std::path::PathBuf>,
}

/// The error tolerances measured, 0 = off (full rate), as in the thesis's Table 5.1.
pub const RAYCAST_TOLERANCES: [f32; 4] = [0.0, 0.001, 0.004, 0.01];

#[derive(Serialize, Debug, Clone)]
pub struct RaycastBenchRow {
    pub frame: u32,
    pub time_s: f32,
    /// E_I; 0 = off (full rate).
    pub error_tolerance: f32,
    /// GPU times: grid construction, error analysis and greedy, ray casting, the frame.
    pub grid_ms: f64,
    pub adapt_ms: f64,
    pub raycast_ms: f64,
    pub total_ms: f64,
    /// Wall-clock time of the frame, from submit to the image read back.
    pub wall_ms: f64,
    pub pairs: u32,
    pub non_empty_cells: u32,
    pub depth_cells: u32,
    /// Samples evaluated (counts, independent of the machine) and relative to full rate.
    pub samples: u64,
    pub samples_vs_full: f64,
    /// Particles read into the bundle caches (cell merging reads fewer), and relative to full
    /// rate.
    pub particle_reads: u64,
    pub reads_vs_full: f64,
    /// Largest difference of a pixel (linear, I + T · background) to the full-rate frame, and
    /// the share of pixels above E_I.
    pub max_error: f32,
    pub share_above: f64,
}

/// One line of Table 5.1: means over the frames for one E_I.
#[derive(Serialize, Debug, Clone)]
pub struct RaycastBenchSummary {
    pub error_tolerance: f32,
    pub grid_ms: f64,
    pub adapt_ms: f64,
    pub raycast_ms: f64,
    pub total_ms: f64,
    pub speedup_raycast: f64,
    pub speedup_total: f64,
    pub wall_ms: f64,
    pub speedup_wall: f64,
    pub max_error: f32,
    pub share_above: f64,
    pub frames_above: u32,
    pub samples_vs_full: f64,
    pub reads_vs_full: f64,
}

#[derive(Serialize, Debug)]
pub struct RaycastBenchReport {
    pub adapter: crate::gpu::AdapterSummary,
    pub scene: String,
    pub particles: u32,
    pub size: (u32, u32),
    pub relax: f32,
    pub rows: Vec<RaycastBenchRow>,
    pub summary: Vec<RaycastBenchSummary>,
}

/// Renders `frames` frames of a scene in volume mode (the simulation advancing between them
/// when enabled), each at full rate and at every E_I of [`RAYCAST_TOLERANCES`], and reports
/// GPU times, work counts and errors against the full-rate frame.
pub fn run_raycast(
    gpu: &GpuOptions,
    opts: &RaycastBenchOptions,
    progress: bool,
) -> anyhow::Result<RaycastBenchReport> {
    use crate::render::{FrameInputs, FrameRenderer, OffscreenTarget, OFFSCREEN_FORMAT};
    use crate::settings::RenderMode;
    let mut scene = crate::scene::load(&opts.scene)?;
    scene.settings = apply_overrides(scene.settings, &opts.overrides)?;
    if !scene.settings.render.mode.shows_volume() {
        scene.settings.render.mode = RenderMode::Volume;
    }
    let path = scene.camera_path()?;
    let settings = &scene.settings;
    let ctx = GpuContext::new_headless(gpu)?;
    let set = crate::scene::sample_particles(settings);
    let mut solver = if settings.simulation.enabled {
        Some(GpuSolver::new(&ctx, &SolverSetup::from_settings(settings))?)
    } else {
        None
    };
    let still = match solver {
        Some(_) => None,
        None => Some(crate::sim::ParticleBuffers::upload(&ctx, &set, set.len())?),
    };
    let still_fields = still
        .as_ref()
        .map(|_| crate::sim::still_fields(&ctx, &set, settings.simulation.particle_spacing));
    let target = OffscreenTarget::new(&ctx, opts.size.0, opts.size.1);
    let mut renderer = FrameRenderer::new(&ctx, OFFSCREEN_FORMAT);
    let mut timer = GpuTimer::new(&ctx, 8);
    let bg = settings
        .render
        .background
        .map(crate::render::srgb_to_linear);
    let composite = |image: &[[f32; 4]]| -> Vec<[f32; 3]> {
        image
            .iter()
            .map(|p| std::array::from_fn(|c| p[c] + p[3] * bg[c]))
            .collect()
    };
    let mut rows = Vec::new();
    for frame in 0..opts.frames {
        let time_s = frame as f32 / settings.output.fps;
        if let Some(s) = solver.as_mut() {
            s.advance_to(&ctx, time_s)?;
        }
        let particles = solver
            .as_ref()
            .map(|s| &s.particles)
            .or(still.as_ref())
            .expect("a solver or still particles");
        let fields = solver
            .as_ref()
            .map(|s| s.fields())
            .or(still_fields.as_ref());
        let camera = path.camera_at(time_s);
        let mut full: Vec<[f32; 3]> = Vec::new();
        let mut full_samples = 0u64;
        let mut full_reads = 0u64;
        for &e_i in &RAYCAST_TOLERANCES {
            let mut render = settings.render.clone();
            render.volume.error_tolerance = e_i;
            let inputs = FrameInputs {
                camera: &camera,
                settings: &render,
                boundaries: &settings.boundaries,
                particle_spacing: settings.simulation.particle_spacing,
                particles,
                fields,
                feathers: None,
            };
            // Twice: the first frame at a tolerance may grow buffers; the second is timed.
            renderer.render_offscreen(&ctx, &target, &inputs, &mut timer)?;
            // Wall time of the whole frame (submit to readback) beside the GPU timestamps,
            // which llvmpipe does not always report for long passes.
            let started = std::time::Instant::now();
            let png = renderer.render_offscreen(&ctx, &target, &inputs, &mut timer)?;
            let wall_ms = started.elapsed().as_secs_f64() * 1e3;
            let times = timer.read(&ctx);
            let ms = |name: &str| {
                times
                    .iter()
                    .filter(|t| t.pass == name)
                    .map(|t| t.ms)
                    .sum::<f64>()
            };
            let volume = renderer.volume();
            let counters = volume.read_counters(&ctx)?;
            let non_empty_cells = volume.read_non_empty_cells(&ctx)?;
            let (info, image) = volume.read_image(&ctx)?;
            let image = composite(&image);
            let b = settings.render.volume.bundle as u64;
            let samples = counters.bundle_samples as u64 * b * b;
            if e_i == 0.0 {
                full = image.clone();
                full_samples = samples.max(1);
                full_reads = (counters.particle_reads as u64).max(1);
            }
            let errors: Vec<f32> = image
                .iter()
                .zip(&full)
                .map(|(p, q)| (0..3).map(|c| (p[c] - q[c]).abs()).fold(0.0, f32::max))
                .collect();
            let max_error = errors.iter().copied().fold(0.0, f32::max);
            if let Some(dir) = &opts.images {
                let tag = if e_i > 0.0 {
                    format!("ei{e_i}")
                } else {
                    "full".into()
                };
                std::fs::create_dir_all(dir)?;
                crate::output::write_png_atomic(
                    &dir.join(format!("frame{frame:03}_{tag}.png")),
                    &png,
                )?;
                if e_i > 0.0 {
                    // The colours of the live diagnostic (render.volume.diagnostic = "error").
                    let (w, h) = opts.size;
                    let map = image::RgbaImage::from_fn(w, h, |x, y| {
                        let e = errors[(y * w + x) as usize] / e_i;
                        let c = crate::render::raycast::error_heat(e)
                            .map(crate::render::linear_to_srgb);
                        image::Rgba([
                            (c[0] * 255.0) as u8,
                            (c[1] * 255.0) as u8,
                            (c[2] * 255.0) as u8,
                            255,
                        ])
                    });
                    crate::output::write_png_atomic(
                        &dir.join(format!("frame{frame:03}_{tag}_error.png")),
                        &map,
                    )?;
                    // The cell classes of this frame (Fig. 5.3 colours).
                    let mut diag = render.clone();
                    diag.volume.diagnostic = crate::settings::VolumeDiagnostic::Cells;
                    let classes = renderer.render_offscreen(
                        &ctx,
                        &target,
                        &FrameInputs {
                            settings: &diag,
                            ..inputs
                        },
                        &mut timer,
                    )?;
                    crate::output::write_png_atomic(
                        &dir.join(format!("frame{frame:03}_{tag}_cells.png")),
                        &classes,
                    )?;
                }
            }
            let above = if e_i > 0.0 {
                errors.iter().filter(|&&e| e > e_i).count()
            } else {
                0
            };
            let row = RaycastBenchRow {
                frame,
                time_s,
                error_tolerance: e_i,
                grid_ms: ms("volume grid"),
                adapt_ms: ms("volume adapt"),
                raycast_ms: ms("volume march"),
                total_ms: times.iter().map(|t| t.ms).sum(),
                wall_ms,
                pairs: counters.pairs,
                non_empty_cells,
                depth_cells: info.depth_cells,
                samples,
                samples_vs_full: samples as f64 / full_samples as f64,
                particle_reads: counters.particle_reads as u64,
                reads_vs_full: counters.particle_reads as f64 / full_reads as f64,
                max_error,
                share_above: above as f64 / errors.len().max(1) as f64,
            };
            if progress {
                eprintln!("{}", format_raycast_row(&row));
            }
            rows.push(row);
        }
    }
    let summary = RAYCAST_TOLERANCES
        .iter()
        .map(|&e_i| {
            let mine: Vec<&RaycastBenchRow> =
                rows.iter().filter(|r| r.error_tolerance == e_i).collect();
            let off: Vec<&RaycastBenchRow> =
                rows.iter().filter(|r| r.error_tolerance == 0.0).collect();
            let mean = |rs: &[&RaycastBenchRow], f: &dyn Fn(&RaycastBenchRow) -> f64| {
                rs.iter().map(|r| f(r)).sum::<f64>() / rs.len().max(1) as f64
            };
            let rc = mean(&mine, &|r| r.raycast_ms);
            let total = mean(&mine, &|r| r.total_ms);
            RaycastBenchSummary {
                error_tolerance: e_i,
                grid_ms: mean(&mine, &|r| r.grid_ms),
                adapt_ms: mean(&mine, &|r| r.adapt_ms),
                raycast_ms: rc,
                total_ms: total,
                speedup_raycast: mean(&off, &|r| r.raycast_ms) / rc.max(1e-9),
                speedup_total: mean(&off, &|r| r.total_ms) / total.max(1e-9),
                wall_ms: mean(&mine, &|r| r.wall_ms),
                speedup_wall: mean(&off, &|r| r.wall_ms) / mean(&mine, &|r| r.wall_ms).max(1e-9),
                max_error: mine.iter().map(|r| r.max_error).fold(0.0, f32::max),
                share_above: mean(&mine, &|r| r.share_above),
                frames_above: mine
                    .iter()
                    .filter(|r| e_i > 0.0 && r.max_error > e_i)
                    .count() as u32,
                samples_vs_full: mean(&mine, &|r| r.samples_vs_full),
                reads_vs_full: mean(&mine, &|r| r.reads_vs_full),
            }
        })
        .collect();
    Ok(RaycastBenchReport {
        adapter: ctx.summary.clone(),
        scene: settings.name.clone(),
        particles: set.len() as u32,
        size: opts.size,
        relax: settings.render.volume.relax,
        rows,
        summary,
    })
}

fn tolerance_label(e_i: f32) -> String {
    if e_i > 0.0 {
        format!("{e_i}")
    } else {
        "off".into()
    }
}

fn format_raycast_row(r: &RaycastBenchRow) -> String {
    format!(
        "frame {:>3} t {:>6.3}  E_I {:>6}  grid {:>8.1}  adapt {:>7.1}  RC {:>9.1}  total {:>9.1} ms  pairs {:>9}  cells {:>7}  samples {:>6.3}  reads {:>6.3}  max error {:.5}  above {:.4}",
        r.frame,
        r.time_s,
        tolerance_label(r.error_tolerance),
        r.grid_ms,
        r.adapt_ms,
        r.raycast_ms,
        r.total_ms,
        r.pairs,
        r.non_empty_cells,
        r.samples_vs_full,
        r.reads_vs_full,
        r.max_error,
        r.share_above
    )
}

/// A plain-text table of the ray-casting report (the columns of the thesis's Table 5.1).
pub fn format_raycast_report(r: &RaycastBenchReport) -> String {
    let mut s = format!(
        "adapter: {} ({}, {}); scene {} ({} particles), {}x{}, E_relax {}; means over {} frames\n\
         {:>6} {:>9} {:>9} {:>10} {:>10} {:>8} {:>8} {:>10} {:>7} {:>10} {:>9} {:>7} {:>8} {:>8}\n",
        r.adapter.name,
        r.adapter.backend,
        r.adapter.device_type,
        r.scene,
        r.particles,
        r.size.0,
        r.size.1,
        r.relax,
        r.rows.len() / RAYCAST_TOLERANCES.len().max(1),
        "E_I",
        "grid ms",
        "adapt ms",
        "RC ms",
        "total ms",
        "RC ×",
        "total ×",
        "wall ms",
        "wall ×",
        "max error",
        "rays >E_I",
        "frames",
        "samples",
        "reads"
    );
    for m in &r.summary {
        s.push_str(&format!(
            "{:>6} {:>9.1} {:>9.1} {:>10.1} {:>10.1} {:>8.2} {:>8.2} {:>10.1} {:>7.2} {:>10.5} {:>8.3}% {:>7} {:>8.3} {:>8.3}\n",
            tolerance_label(m.error_tolerance),
            m.grid_ms,
            m.adapt_ms,
            m.raycast_ms,
            m.total_ms,
            m.speedup_raycast,
            m.speedup_total,
            m.wall_ms,
            m.speedup_wall,
            m.max_error,
            100.0 * m.share_above,
            m.frames_above,
            m.samples_vs_full,
            m.reads_vs_full
        ));
    }
    s
}
